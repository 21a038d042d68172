"""Inputs that used to hang, overflow or design nonsense get one typed error naming the culprit and the limit."""

from __future__ import annotations

import concurrent.futures as cf
import ctypes
import multiprocessing as mp

import control as ct
import numpy as np
import pytest

from hinf_lmi import hinf_norm, margins, mixsyn
from hinf_lmi.checks import MAX_TF_DEGREE
from hinf_lmi.errors import DiscreteTimeError, ImproperWeightError, InputError
from hinf_lmi.parallel import OPENBLAS_API, limit_blas_threads, restore_blas_threads, worker_initializer
from weights import plot_sigma, tune

NAN = float("nan")
W1 = ct.tf([0.09, 1], [1, 0.2])
W3 = ct.tf([2.522], [1, 0.23])
G = ct.tf([0.0119], [1, 563.33, 1.809])


@pytest.mark.parametrize("call", [
    lambda: hinf_norm(ct.tf([NAN], [1, 1])),
    lambda: margins(ct.tf([NAN], [1, 1]), 1.0),
    lambda: margins(G, ct.tf([1], [NAN, 1])),
    lambda: plot_sigma(ct.tf([NAN], [1, 1]), 1.0, W1),
    lambda: mixsyn(ct.tf([1], [1, NAN]), W1, 0.1),
], ids=["hinf_norm", "margins", "margins-K", "plot_sigma", "mixsyn"])
def test_nan_coefficients_are_named_not_hung(call):
    with pytest.raises(InputError, match="non-finite coefficients"):
        call()


def test_nan_denominator_is_not_called_improper():
    with pytest.raises(InputError, match="non-finite") as info:
        hinf_norm(ct.tf([1], [NAN, 1]))
    assert not isinstance(info.value, ImproperWeightError)


def test_degree_limit_names_the_limit_and_the_way_round_it():
    big = ct.tf([1], np.poly(-np.linspace(1, 2, MAX_TF_DEGREE + 1)))
    limit = rf"degree {MAX_TF_DEGREE + 1}, above the limit of {MAX_TF_DEGREE}.*StateSpace"
    with pytest.raises(InputError, match=limit):
        mixsyn(big, W1, 0.1)
    with pytest.raises(InputError, match="above the limit"):
        hinf_norm(big)


def test_huge_coefficient_asks_for_rescaling_not_a_cancellation():
    with pytest.raises(InputError, match="rescale G") as info:
        mixsyn(ct.tf([1e300], [1, 1]), W1, 0.1)
    assert "cancellation" not in str(info.value)


@pytest.mark.parametrize("G_, W1_", [(ct.tf([0], [1, 1]), W1), (G, 0.0), (G, ct.tf([0], [1, 2])),
                                     (ct.ss([[-1.0]], [[0.0]], [[1.0]], [[0.0]]), W1)],
                         ids=["zero-plant", "W1=0", "W1=0/(s+2)", "uncontrollable-zero-plant"])
def test_zero_plant_or_zero_w1_is_refused(G_, W1_):
    with pytest.raises(InputError, match="identically zero"):
        mixsyn(G_, W1_, 0.1, W3)


def test_discrete_time_message_names_no_missing_function():
    """python-control has no d2c: the remedy names what exists (the discrete route)."""
    from hinf_lmi import generalized_plant

    with pytest.raises(DiscreteTimeError) as info:
        generalized_plant(ct.tf([0.01], [1, -0.9], 0.01), W1, 0.1)
    assert "d2c" not in str(info.value) and "discrete_generalized_plant" in str(info.value)


def test_tune_refuses_a_discrete_plant_before_starting_workers():
    Gd = ct.tf([0.01], [1, -0.9], 0.01)
    with pytest.raises(DiscreteTimeError):
        tune(Gd, workers=2)


def test_design_repr_is_one_line_and_unpacks_like_control_mixsyn(paper_problem):
    d = mixsyn(*paper_problem)
    text = repr(d)
    assert "\n" not in text and len(text) < 200 and "status='ok'" in text
    K, CL, (gamma, rcond) = d
    assert K is d.K and CL is d.closed_loop and gamma == d.gamma and rcond is None
    _, _, (_, rcond_r) = mixsyn(*paper_problem, method="riccati")
    assert len(rcond_r) == 4


def _threads_in_worker() -> list[int]:
    """The thread count of every OpenBLAS in this (worker) process."""
    counts = []
    previous = limit_blas_threads(7)   # learn the libraries, then put the counts back
    restore_blas_threads(previous)
    for path in previous:
        lib = ctypes.CDLL(path)
        for _set_name, get_name in OPENBLAS_API:
            getter = getattr(lib, get_name, None)
            if getter is not None:
                counts.append(int(getter()))
                break
    return counts


def test_pool_workers_run_single_threaded_blas():
    """Every pool the library starts uses :func:`worker_initializer`: its workers' OpenBLAS run one thread."""
    if not limit_blas_threads(1):
        pytest.skip("no OpenBLAS is loaded in this process (another BLAS: nothing to pin)")
    ctx = mp.get_context("fork")
    with cf.ProcessPoolExecutor(max_workers=1, mp_context=ctx, initializer=worker_initializer) as pool:
        counts = pool.submit(_threads_in_worker).result(timeout=60)
    assert counts and all(c == 1 for c in counts)
