"""The full-information LMI route's γ certification in the Riccati (X) form and its failure message."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hinf_lmi import generalized_plant, mixsyn, split_plant
from hinf_lmi.errors import SolverError
from hinf_lmi.methods.lmi import compiled
from hinf_lmi.methods.lmi.certify import certify_gamma_r, certify_gamma_x, gamma_data
from hinf_lmi.methods.lmi.full_information import central_fi_gain
from hinf_lmi.methods.lmi.scaling import lqr_coordinates, normalize_blocks

#: Away from γ_opt (X and R = X⁻¹ both well conditioned) the X-form and the R-form certify the same γ to this
#: (both are Newton roots to ~1e-12 of congruent matrix pencils).
FORMS_AGREE_RTOL = 1e-9


def _data_and_x(paper_problem, rel: float):
    P, nmeas, ncon = generalized_plant(*paper_problem)
    b = split_plant(P, nmeas, ncon)
    N = normalize_blocks(b)
    T = lqr_coordinates(N.A, N.B2, N.C1, N.D12)
    Ti = np.linalg.inv(T)
    nza = b.nz - b.nu
    g = 4.974827 * (1 + rel)             # the paper's γ_opt (§4.4), 4.9748
    cen = central_fi_gain(Ti @ N.A @ T, Ti @ N.B1, Ti @ N.B2, N.C1 @ T, N.D11, nza, g, schur=True)
    assert cen is not None
    return gamma_data(N, T), cen[2], g


@pytest.mark.parametrize("rel", [1e-1, 1e-2])
def test_x_form_certifies_what_the_r_form_certifies(paper_problem, rel):
    data, X, g = _data_and_x(paper_problem, rel)
    gx = certify_gamma_x(data, X, g)
    gr = certify_gamma_r(data, np.linalg.inv(X), g)[0]
    assert np.isfinite(gx) and gx <= g * (1 + 1e-9)
    assert abs(gx - gr) <= FORMS_AGREE_RTOL * gr
    # an X that is not positive definite certifies nothing
    assert certify_gamma_x(data, -X, g) == np.inf


def test_gamma_solver_error_says_what_was_tried(monkeypatch, paper_problem):
    def failing(self, values, tol=compiled.SOLVER_TOL, max_iter=200, accept_max_iter=False, decompose=True,
                scaled=False, refine=True):
        return {}, {"status": "NumericalError", "iterations": 3, "solve_time": 0.0, "obj_primal": np.nan,
                    "obj_dual": np.nan, "compile_time": 0.0, "compile_source": "test"}

    monkeypatch.setattr(compiled.CompiledProblem, "solve", failing)
    with pytest.raises(SolverError) as info:
        mixsyn(*paper_problem, method="lmi")
    msg = str(info.value)
    assert "NumericalError" in msg and "state-feedback" in msg and "recentred" in msg and "method='riccati'" in msg
    assert "scaled to unit column norms" in msg and "unscaled:" in msg
    assert not re.search(r":\s*(;|$|\))", msg)


#: The two routes' γ_opt agree to this on the badly scaled random problems (the benchmark's acceptance).
ROUTES_AGREE_RTOL = 1e-4


def test_badly_scaled_problem_is_solved():
    """Problem 61 of the badly scaled random set, seed 1 (columns of the γ-minimisation's data of norm 6e3 to 4e6):
    with some BLAS Clarabel stops with a numerical error at its first iteration in every basis, and the solve in
    variables scaled to unit column norms recovers it; the design is "ok" and agrees with the Riccati route."""
    from tests.benchmarks.bench_random_problems import random_extreme_problem

    rng = np.random.default_rng(1)
    problems = [random_extreme_problem(rng) for _ in range(62)]
    d = mixsyn(*problems[61], method="lmi")
    r = mixsyn(*problems[61], method="riccati")
    assert d.status == "ok" and r.status == "ok"
    assert abs(d.gamma_opt - r.gamma_opt) <= ROUTES_AGREE_RTOL * r.gamma_opt


#: Two trusted γ solves certify γ_opt within RECENTER_GAP (1e-7) of their own solver γ, which agree to the solver
#: tolerance (1e-9): their γ_opt agree to twice the first.
TRUSTED_SOLVES_AGREE_RTOL = 2e-7


def test_unrefined_first_solve_is_kept_when_trusted(monkeypatch, paper_problem):
    """The first γ solve of a small problem runs without Clarabel's iterative refinement; trusted, it is the
    certified γ_opt, and agrees with the search that starts with a refined solve."""
    from hinf_lmi.methods.lmi import full_information as fi

    d = mixsyn(*paper_problem, method="lmi")
    first = d.diagnostics["gamma_solves"][0]
    assert first.get("refinement") is False and first["status"] == "Solved"
    assert len(d.diagnostics["gamma_solves"]) == 1 and d.status == "ok"
    monkeypatch.setattr(fi, "UNREFINED_STATES", 0)
    ref = mixsyn(*paper_problem, method="lmi")
    assert "refinement" not in ref.diagnostics["gamma_solves"][0]
    assert abs(d.gamma_opt - ref.gamma_opt) <= TRUSTED_SOLVES_AGREE_RTOL * ref.gamma_opt


def test_untrusted_unrefined_solve_is_discarded(monkeypatch, paper_problem):
    """An unrefined first solve whose γ its own R does not certify is discarded: the search then gives exactly what
    it gives without it, and the diagnostics say why it was dropped."""
    from hinf_lmi.methods.lmi import full_information as fi

    original = compiled.CompiledProblem.solve

    def inaccurate(self, values, *args, refine=True, **kwargs):
        sol, info = original(self, values, *args, refine=refine, **kwargs)
        if not refine and sol:
            sol = dict(sol, g=sol["g"] * (1 + 1e-5))     # a γ 1e-5 above what its R certifies
        return sol, info

    monkeypatch.setattr(compiled.CompiledProblem, "solve", inaccurate)
    d = mixsyn(*paper_problem, method="lmi")
    assert "certified γ" in d.diagnostics["gamma_unrefined_solve"]["rejected"]
    assert all("refinement" not in s for s in d.diagnostics["gamma_solves"])
    monkeypatch.setattr(fi, "UNREFINED_STATES", 0)
    ref = mixsyn(*paper_problem, method="lmi")
    assert d.gamma_opt == ref.gamma_opt and d.gamma == ref.gamma and d.status == ref.status == "ok"
