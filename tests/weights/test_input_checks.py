"""Bad input to the weights package: typed errors naming the culprit, found before any work
(an audit of the user-facing behaviour; each case below used to hang, crash with a traceback, or return a result
that breaks its own contract)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from hinf_lmi.errors import ConfigError, InfeasibleError, InputError

#: The Butterworth pattern's crossover at the highest accepted order (polynomial from its roots).
MAX_ORDER_CROSSOVER_RTOL = 1e-10


def test_tune_spec_limits():
    from weights.tune import TuneSpec, _violations

    for field in ("gm_min_db", "pm_min_deg", "gamma_max"):
        with pytest.raises(ConfigError, match=f"TuneSpec.{field} = inf must be finite"):
            TuneSpec(**{field: math.inf})
    # a zero limit is a requirement in absolute units, not a division by zero
    m = {"gamma": 0.9, "gm_db": 10.0, "pm_deg": -5.0, "s0": 1e-3, "overshoot": 0.0, "ks_peak": 1.0,
         "settling_time": 1.0, "bandwidth": 1.0}
    v = _violations(m, TuneSpec(gm_min_db=0.0, pm_min_deg=0.0))
    assert v["gm"] == -10.0 and v["pm"] == 5.0


def test_tune_seed_and_workers():
    from weights.tune import tune

    G = control.tf([0.0119], [1.0, 563.33, 1.809])
    with pytest.raises(InputError, match="seed must be a non-negative integer"):
        tune(G, seed=-1)
    for bad in (0, 2.7, "x"):
        with pytest.raises(InputError, match="workers must be an integer >= 1"):
            tune(G, workers=bad)


def test_tune_spec_file_is_a_directory(tmp_path):
    from weights.tune import TuneSpec

    with pytest.raises(ConfigError, match="cannot read tune spec file"):
        TuneSpec.from_toml(tmp_path)


def test_magshape_hard_bounds_are_kept_or_refused():
    from weights import magshape

    w = np.logspace(-2, 3, 40)
    m = np.where(w < 1, 100, np.where(w > 100, 0.5, 100 / w ** 1.15))
    for kwargs in ({"upper": [(10, 1e-3)]}, {"upper": [(10, 1)], "lower": [(10, 2)]}):
        with pytest.raises(InfeasibleError, match="misses the upper bound"):
            magshape(w, m, 2, **kwargs)
    fit = magshape(w, m, 2, upper=[(10, 20)])
    assert fit.upper_violation_db <= 0


def test_makeweight_order_and_range():
    from weights import makeweight

    W = makeweight(5, 1, 0.1, order=20)
    assert abs(abs(complex(np.squeeze(control.evalfr(W, 1j)))) - 1) < MAX_ORDER_CROSSOVER_RTOL
    assert np.max(np.real(W.poles())) < 0
    with pytest.raises(InputError, match="order must be an integer from 1 to 20"):
        makeweight(5, 1, 0.1, order=21)
    for args in ((1e160, 1, 0.1), (1e308, 1, 0.1), (1e-300, (1e-301, 5e-301), 1e-310)):
        with pytest.raises(InputError, match="over- or underflow floating point"):
            makeweight(*args)
