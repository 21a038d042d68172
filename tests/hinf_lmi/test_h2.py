"""H2 norm (Gramian) against independent references, and H2 synthesis on SGC 1997 Example 7."""

from __future__ import annotations

import json
import math
from pathlib import Path

import control as ct
import numpy as np
import pytest
from scipy import integrate

import hinf_lmi
from hinf_lmi.errors import DiscreteTimeError, InputError
from hinf_lmi.gramian import h2norm
from hinf_lmi.h2 import H2_VERIFY_RTOL, h2syn

DATA = Path(__file__).resolve().parents[1] / "data" / "scherer_ex7.json"

#: Gramian H2 norm vs the frequency integral (1/2π)∫‖G(jω)‖_F² dω by adaptive quadrature (quad's own accuracy).
FREQ_INTEGRAL_RTOL = 1e-6
#: Gramian H2 norm vs the time integral ∫‖g(t)‖_F² dt of the impulse response (trapezoid on a fine grid).
IMPULSE_RTOL = 1e-3
#: Example 7's H2 optimum (ν = 7.748) by either h2syn route (absolute, the task's acceptance bound).
EX7_H2_ATOL = 1e-3
#: The LMI route's ν_opt is the stage-1 optimum of a bounded (‖X‖, ‖Y‖ ≤ KAPPA) problem solved by Clarabel;
#: it matches SB10HD's optimum to this relative accuracy.
LMI_VS_RICCATI_RTOL = 1e-5


def ex7_plant(channel: str) -> ct.StateSpace:
    d = json.loads(DATA.read_text())
    ch = d[channel]
    A, B1, B2, C2, D21, D22 = (np.array(d[k], dtype=float) for k in ("A", "B1", "B2", "C2", "D21", "D22"))
    C1, D11, D12 = (np.array(ch[k], dtype=float) for k in ("C1", "D11", "D12"))
    return ct.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), np.block([[D11, D12], [D21, D22]]))


def _freq_h2(sys: ct.StateSpace) -> float:
    A, B, C = (np.asarray(M) for M in (sys.A, sys.B, sys.C))
    n = A.shape[0]

    def f(w):
        G = C @ np.linalg.solve(1j * w * np.eye(n) - A, B)
        return float(np.sum(np.abs(G) ** 2))

    val, _ = integrate.quad(f, 0, np.inf, limit=500, epsabs=0, epsrel=1e-10)
    return math.sqrt(val / math.pi)  # ∫_{-∞}^{∞} = 2 ∫_0^∞ (conjugate symmetry)


def _impulse_h2(sys: ct.StateSpace) -> float:
    A = np.asarray(sys.A)
    slow = np.min(-np.linalg.eigvals(A).real)
    t = np.linspace(0, 40 / slow, 40001)
    tot = 0.0
    for j in range(sys.ninputs):
        resp = ct.impulse_response(sys, T=t, input=j)
        y = np.asarray(resp.outputs).reshape(sys.noutputs, -1)
        tot += integrate.trapezoid(np.sum(y ** 2, axis=0), t)
    return math.sqrt(tot)


@pytest.mark.parametrize("seed", range(6))
def test_h2norm_matches_frequency_integral(seed):
    rng = np.random.default_rng(seed)
    n, m, p = rng.integers(1, 6), rng.integers(1, 3), rng.integers(1, 3)
    sys = ct.rss(int(n), int(p), int(m))
    A = np.asarray(sys.A, dtype=float)
    # rss can return a pole on the axis: shift the spectrum left so that every draw is a stable test system
    A = A - max(0.0, float(np.max(np.linalg.eigvals(A).real)) + 0.5) * np.eye(A.shape[0])
    sys = ct.ss(A, sys.B, sys.C, np.zeros((p, m)))
    assert hinf_lmi.is_stable(sys)
    assert h2norm(sys) == pytest.approx(_freq_h2(sys), rel=FREQ_INTEGRAL_RTOL)


def test_h2norm_matches_impulse_response():
    sys = ct.ss(ct.tf([1.0, 3.0], [1.0, 2.0, 5.0]) * ct.tf([2.0], [1.0, 1.0]))
    assert h2norm(sys) == pytest.approx(_impulse_h2(sys), rel=IMPULSE_RTOL)


def test_h2norm_closed_form_and_special_cases():
    # ‖1/(s + a)‖₂ = 1/√(2a)
    assert h2norm(ct.tf([1.0], [1.0, 4.0])) == pytest.approx(1 / math.sqrt(8.0), rel=1e-12)
    assert h2norm(ct.tf([1.0, 0.0], [1.0, 1.0])) == math.inf        # D ≠ 0
    assert h2norm(ct.tf([1.0], [1.0, -1.0])) == math.inf            # unstable
    assert h2norm(ct.tf([1.0], [1.0, 0.0])) == math.inf             # integrator
    assert h2norm(ct.ss([], [], [], [[0.0]])) == 0.0
    with pytest.raises(DiscreteTimeError):
        h2norm(ct.tf([1.0], [1.0, 0.5], 0.1))
    with pytest.raises(InputError, match="not a control"):
        h2norm("1/(s+1)")


def test_h2norm_badly_scaled():
    # the seed paper's plant: poles -563 and -0.0032 (its H2 norm by the closed form of a 2nd-order system)
    G = ct.tf([0.0119], [1.0, 563.33, 1.809])
    a1, a0, b0 = 563.33, 1.809, 0.0119
    exact = math.sqrt(b0 ** 2 / (2 * a0 * a1))
    assert h2norm(G) == pytest.approx(exact, rel=1e-9)


# ------------------------------------------------------------------------------------------------------------
# Example 7 of Scherer, Gahinet & Chilali (1997)
# ------------------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ex7_h2():
    return ex7_plant("h2")


def test_ex7_h2_riccati(ex7_h2):
    ref = json.loads(DATA.read_text())["h2_optimum_nu"]
    d = h2syn(ex7_h2, 1, 1, method="riccati")
    assert d.status == "ok"
    assert d.nu_opt == pytest.approx(ref, abs=EX7_H2_ATOL)
    assert d.h2 == pytest.approx(7.748, abs=EX7_H2_ATOL)
    assert d.objective == pytest.approx(d.nu_opt ** 2)  # ν² ≈ 60.04: 7.748 is ν, not ν²
    assert d.objective == pytest.approx(60.037, abs=0.01)


def test_ex7_h2_lmi(ex7_h2):
    ref = json.loads(DATA.read_text())["h2_optimum_nu"]
    d = h2syn(ex7_h2, 1, 1, method="lmi")
    r = h2syn(ex7_h2, 1, 1, method="riccati")
    assert d.status == "ok", d.diagnostics
    assert d.diagnostics["form"] == "sgc"   # Ã = A − B1 D21⁻¹ C2 is unstable here: the SGC output-feedback LMIs
    assert d.nu_opt == pytest.approx(7.748, abs=EX7_H2_ATOL)
    assert d.nu_opt == pytest.approx(ref, abs=EX7_H2_ATOL)
    assert d.nu_opt == pytest.approx(r.nu_opt, rel=LMI_VS_RICCATI_RTOL)
    assert d.h2 <= d.nu_bound * (1 + H2_VERIFY_RTOL)
    assert d.h2 >= r.h2 * (1 - 1e-9)   # nothing beats the H2 optimum
    assert hinf_lmi.is_stable(d.closed_loop)
    # the achieved norm is independent of the method: recompute from the closed loop
    cl = hinf_lmi.closed_loop(ex7_h2, d.K, 1, 1)
    assert h2norm(cl) == pytest.approx(d.h2, rel=1e-9)


def test_h2syn_bad_input(ex7_h2):
    P = ex7_plant("h2")
    D = np.asarray(P.D).copy()
    D[0, 0] = 0.5
    Pbad = ct.ss(P.A, P.B, P.C, D)
    with pytest.raises(InputError, match=r"D11\[0, 0\]") as exc:
        h2syn(Pbad, 1, 1)
    assert "\n" not in str(exc.value)
    with pytest.raises(InputError, match="method"):
        h2syn(ex7_h2, 1, 1, method="newton")
    with pytest.raises(InputError, match="nmeas"):
        h2syn(ex7_h2, 9, 1)
