"""Bad input to the weights and experiments packages: typed errors naming the culprit, found before any work
(an audit of the user-facing behaviour; each case below used to hang, crash with a traceback, or return a result
that breaks its own contract)."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest

from hinf_lmi.errors import InputError


def test_nan_transfer_functions_fail_fast():
    """slycot's realisation of a NaN polynomial never returns: the coefficients are checked first."""
    from experiments.models.ehss import EHSSParams
    from experiments.models.pid import tune_pid
    from experiments.simulation.closed_loop import simulate

    nan_tf = control.tf([np.nan], [1, 1])
    with pytest.raises(InputError, match="the controller has non-finite coefficients"):
        simulate(EHSSParams.paper_calibrated(), nan_tf, "step", 0.1)
    with pytest.raises(InputError, match="the plant G has non-finite coefficients"):
        tune_pid(nan_tf)
    with pytest.raises(InputError, match="the LTI plant has non-finite coefficients"):
        simulate(control.tf([np.nan], [1, 1, 1]), control.tf([1], [1, 1]), "step", 0.1)


def test_simulate_argument_types():
    from experiments.models.ehss import EHSSParams
    from experiments.simulation.closed_loop import simulate

    p, K = EHSSParams.paper_calibrated(), control.tf([1], [1, 1])
    for kwargs, match in (({"rtol": "a"}, "rtol"), ({"sample_time": "a"}, "sample_time"),
                          ({"n_points": 2.5}, "n_points")):
        with pytest.raises(InputError, match=match):
            simulate(p, K, "step", 0.1, **kwargs)
    assert simulate(p, K, "step", np.float32(0.1)).t[-1] == pytest.approx(0.1)


def test_experiment_argument_types():
    from experiments.models.ehss import EHSSParams, operating_point
    from experiments.simulation.closed_loop import section53_disturbance
    from hinf_lmi.errors import ParameterError
    from weights.tune import build_weights

    with pytest.raises(ParameterError, match="EHSSParams.A must be a real number"):
        dataclasses.replace(EHSSParams.paper_calibrated(), A=True)
    with pytest.raises(InputError, match="force = None must be a number"):
        operating_point(EHSSParams.paper_calibrated(), None)
    with pytest.raises(InputError, match="plant must be an EHSSParams"):
        section53_disturbance("P")
    with pytest.raises(InputError, match="are missing"):
        build_weights({"w1_dc": 100})
