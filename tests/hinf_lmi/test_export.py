"""C code generation (hinf_lmi.export): compile with the system cc, run, compare with the Python simulation."""

from __future__ import annotations

import shutil
import subprocess

import control as ct
import numpy as np
import pytest
import scipy.signal as sig

import hinf_lmi
from hinf_lmi.errors import DiscreteTimeError, InputError
from hinf_lmi.export import (
    controller_bandwidth,
    discretize_controller,
    export_c,
    simulate_discrete,
    sos_coefficients,
    write_export,
)

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler on PATH")

RATE_HZ = 1000.0
N_SAMPLES = 3000
#: Double-precision C against the Python recursion of the same matrices: the brief's bound (the sums are
#: evaluated in the same order, so only rounding of the printed 17-digit coefficients differs).
DOUBLE_RTOL = 1e-9
#: Single precision (float, eps 6e-8): the paper controller's pole at z = 1 − 9e-6 (W1's pole at 0.009 rad/s)
#: amplifies rounding of the coefficients by ~1/(1 − |p|) ~ 1e5 in the slow mode.  State-space form: measured
#: 3.5e-5 of the output range over 3 s.  Second-order sections cannot hold that pole pair in float (the section's
#: DC factor (1 − p1)(1 − p2) ≈ 2e-9 is below the rounding of a1, a2), so export refuses them; on a controller
#: whose sections fit (poles no closer to z = 1 than 0.995) the measured error is 4.6e-5 of the range.
SINGLE_SS_RTOL = 1e-4
SINGLE_SOS_RTOL = 5e-4

DRIVER = r"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
    {name}_state_t s;
    int n, k;
    double y;
    {name}_init(&s);
    if (scanf("%d", &n) != 1) return 1;
    for (k = 0; k < n; ++k) {{
        if (scanf("%lf", &y) != 1) return 2;
        printf("%.17g\n", (double){name}_step(&s, ({name}_real_t)y));
    }}
    {name}_reset(&s);
    printf("%.17g\n", (double){name}_step(&s, ({name}_real_t)0));
    return 0;
}}
"""


@pytest.fixture(scope="module")
def paper_controller(paper_problem):
    d = hinf_lmi.mixsyn(*paper_problem)
    assert d.status == "ok" and d.K.nstates == 4
    return d.K


def moderate_controller() -> ct.StateSpace:
    """A 4th-order controller with poles from 4.6 to 141 rad/s (z ≥ 0.87 and ≤ 0.9955 at 1 kHz)."""
    return ct.ss(ct.tf([2.0e3, 1.0e5, 4.0e6], [1.0, 260.0, 2.5e4, 1.2e6, 5.0e6]))


@needs_cc
def test_single_precision_sections_refused_near_unit_pole_pair(paper_controller, tmp_path):
    """The paper controller's pole pair at z ≈ 1 − 9e-6, 1 − 2e-4 cannot be held by a float section (its rounded
    denominator has another DC gain, or a pole at z = 1): export says so instead of generating drifting code; the
    state-space form in single precision is still exported and accurate."""
    Kd = discretize_controller(paper_controller, RATE_HZ)
    with pytest.raises(InputError, match=r"cannot run in single precision.*form='ss' or precision='double'"):
        export_c(Kd, name="ctrl", precision="single", form="sos")
    files = export_c(Kd, name="ctrl", precision="single", form="ss")
    y = signals()["step"]
    u_c, _ = build_and_run(files, "ctrl", tmp_path, y)
    u_py = simulate_discrete(Kd, y)
    assert np.max(np.abs(u_c - u_py)) <= SINGLE_SS_RTOL * np.max(np.abs(u_py))


def signals():
    t = np.arange(N_SAMPLES) / RATE_HZ
    return {"step": np.ones_like(t), "sine": np.sin(2 * np.pi * 5.0 * t)}


def build_and_run(files, name, tmp_path, y):
    write_export(files, tmp_path)
    (tmp_path / "main.c").write_text(DRIVER.format(name=name))
    exe = tmp_path / "prog"
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe),
                    str(tmp_path / "main.c"), str(tmp_path / f"{name}.c")], check=True, capture_output=True)
    inp = f"{len(y)}\n" + "\n".join(repr(float(v)) for v in y) + "\n"
    out = subprocess.run([str(exe)], input=inp, capture_output=True, text=True, check=True).stdout.split()
    vals = np.array(out, dtype=float)
    return vals[:-1], vals[-1]


@needs_cc
@pytest.mark.parametrize("form", ["ss", "sos"])
@pytest.mark.parametrize("precision", ["double", "single"])
def test_generated_code_matches_python(paper_controller, tmp_path, precision, form):
    # single-precision sections of the paper controller are refused (test below): a controller whose sections fit
    K = moderate_controller() if (precision, form) == ("single", "sos") else paper_controller
    Kd = discretize_controller(K, RATE_HZ)
    name = f"ctrl_{form}_{precision}"
    files = export_c(Kd, name=name, precision=precision, form=form, input_unit="N (force error)",
                     output_unit="A (servo-valve current)")
    assert set(files) == {f"{name}.h", f"{name}.c", "README.md"}
    assert "N (force error)" in files["README.md"]
    for label, y in signals().items():
        u_c, u_after_reset = build_and_run(files, name, tmp_path / label, y)
        u_ss = simulate_discrete(Kd, y)
        scale = np.max(np.abs(u_ss))
        err_ss = float(np.max(np.abs(u_c - u_ss)) / scale)
        if form == "sos":
            sos, g = sos_coefficients(Kd)
            u_sos = sig.sosfilt(sos, g * y)
            err_own = float(np.max(np.abs(u_c - u_sos)) / scale)
        else:
            err_own = err_ss
        print(f"{form}/{precision}/{label}: max |u_C − u_py| / max |u| = {err_ss:.3e} (vs own recursion "
              f"{err_own:.3e})")
        assert u_after_reset == 0.0  # reset returns to the zero state; the controller has no feedthrough of 0
        if precision == "double":
            assert err_own <= DOUBLE_RTOL
            assert err_ss <= DOUBLE_RTOL
        else:
            assert err_ss <= (SINGLE_SS_RTOL if form == "ss" else SINGLE_SOS_RTOL)


@needs_cc
def test_export_4th_order_compiles_and_runs(paper_controller, tmp_path):
    """The exported 4th-order controller compiles and its C code reproduces the discrete controller (the time of
    export + compile is printed by ``bench_discrete.py``)."""
    y = signals()["step"]
    Kd = discretize_controller(paper_controller, RATE_HZ)
    files = export_c(Kd, name="hinf_ctrl")
    u_c, _ = build_and_run(files, "hinf_ctrl", tmp_path, y)
    assert np.max(np.abs(u_c - simulate_discrete(Kd, y))) <= DOUBLE_RTOL * np.max(np.abs(u_c))


def test_discretize_methods(paper_controller):
    K = paper_controller
    wc = 10.0
    Kt = discretize_controller(K, RATE_HZ)
    Kp = discretize_controller(K, RATE_HZ, method="prewarp", prewarp_frequency=wc)
    Kz = discretize_controller(K, RATE_HZ, method="zoh")
    for Kd in (Kt, Kp, Kz):
        assert Kd.dt == pytest.approx(1 / RATE_HZ)
    # prewarping makes the response exact at the prewarp frequency
    exact = K(1j * wc)
    assert abs(Kp(np.exp(1j * wc / RATE_HZ)) - exact) <= 1e-9 * abs(exact)
    # ZOH keeps the DC gain exactly, Tustin too (z = 1 ↔ s = 0)
    for Kd in (Kt, Kz):
        assert ct.dcgain(Kd) == pytest.approx(ct.dcgain(K), rel=1e-8)


def test_sos_realises_the_transfer_function(paper_controller):
    Kd = discretize_controller(paper_controller, RATE_HZ)
    sos, g = sos_coefficients(Kd)
    zz = np.exp(1j * np.array([1e-4, 1e-2, 0.3, 2.0]))
    _, h = sig.sosfreqz(sos, worN=np.angle(zz))
    assert np.allclose(g * h, Kd(zz), rtol=1e-8)


# ---------------------------------------------------------------------------------------------------------
# bad input
# ---------------------------------------------------------------------------------------------------------
def test_rate_below_twice_the_bandwidth(paper_controller):
    bw = controller_bandwidth(paper_controller)
    assert bw.omega == pytest.approx(563.33, rel=1e-3)
    with pytest.raises(InputError, match=r"below twice the controller's bandwidth.*sample at ≥ 179"):
        discretize_controller(paper_controller, 150.0)
    Kd = discretize_controller(paper_controller, 200.0)
    with pytest.raises(InputError, match="below twice"):
        export_c(Kd, bandwidth=1000.0)
    # a discrete pole on the negative real axis oscillates at the Nyquist frequency and beyond
    with pytest.raises(InputError, match="below twice the controller's bandwidth for export"):
        export_c(ct.ss([[-0.5]], [[1.0]], [[1.0]], [[0.0]], 1e-3))


def test_export_rejects_continuous_and_bad_options(paper_controller):
    with pytest.raises(DiscreteTimeError, match="discretize_controller"):
        export_c(paper_controller)
    Kd = discretize_controller(paper_controller, RATE_HZ)
    with pytest.raises(InputError, match="precision"):
        export_c(Kd, precision="half")
    with pytest.raises(InputError, match="C identifier"):
        export_c(Kd, name="my-ctrl")
    with pytest.raises(InputError, match="SISO"):
        export_c(ct.ss(np.eye(1) * 0.5, np.ones((1, 2)), np.ones((2, 1)), np.zeros((2, 2)), 1e-3), form="sos")
    with pytest.raises(DiscreteTimeError, match="already discrete"):
        discretize_controller(Kd, RATE_HZ)
    with pytest.raises(InputError, match="prewarp_frequency"):
        discretize_controller(paper_controller, RATE_HZ, method="prewarp")
    with pytest.raises(InputError, match="prewarp_frequency must lie"):
        discretize_controller(paper_controller, RATE_HZ, method="prewarp", prewarp_frequency=1e5)


def test_write_export_refuses_paths(tmp_path):
    with pytest.raises(InputError, match="plain name"):
        write_export({"../x.c": ""}, tmp_path)
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(InputError, match="not a directory"):
        write_export({"a.c": ""}, f)


MIMO_DRIVER = r"""
#include <stdio.h>
#include "{name}.h"
int main(void) {{
    {name}_state_t s;
    {name}_real_t y[{N}_NY], u[{N}_NU];
    int n, k, i;
    {name}_init(&s);
    if (scanf("%d", &n) != 1) return 1;
    for (k = 0; k < n; ++k) {{
        for (i = 0; i < {N}_NY; ++i) {{
            double v;
            if (scanf("%lf", &v) != 1) return 2;
            y[i] = ({name}_real_t)v;
        }}
        {name}_step(&s, y, u);
        for (i = 0; i < {N}_NU; ++i) printf("%.17g\n", (double)u[i]);
    }}
    return 0;
}}
"""


@needs_cc
def test_mimo_state_space_export(tmp_path):
    """A 2-input, 3-output, 3-state controller (state-space form) against the Python recursion."""
    rng = np.random.default_rng(7)
    A = np.diag([0.9, 0.5, 0.3]) + 0.05 * rng.standard_normal((3, 3))
    K = ct.ss(A, rng.standard_normal((3, 2)), rng.standard_normal((3, 3)), rng.standard_normal((3, 2)), 1e-3)
    name = "mimo"
    files = export_c(K, name=name)
    write_export(files, tmp_path)
    (tmp_path / "main.c").write_text(MIMO_DRIVER.format(name=name, N=name.upper()))
    exe = tmp_path / "prog"
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-o", str(exe),
                    str(tmp_path / "main.c"), str(tmp_path / f"{name}.c")], check=True, capture_output=True)
    Y = np.column_stack([np.ones(200), np.sin(0.05 * np.arange(200))])
    inp = f"{len(Y)}\n" + "\n".join(" ".join(repr(float(v)) for v in row) for row in Y) + "\n"
    out = subprocess.run([str(exe)], input=inp, capture_output=True, text=True, check=True).stdout.split()
    U = np.array(out, dtype=float).reshape(len(Y), 3)
    ref = simulate_discrete(K, Y)
    assert np.max(np.abs(U - ref)) <= DOUBLE_RTOL * np.max(np.abs(ref))


@needs_cc
@pytest.mark.parametrize("form", ["ss", "sos"])
def test_static_gain_export(tmp_path, form):
    K = ct.ss([], [], [], [[2.5]], 1e-3)
    files = export_c(K, name="gain", form=form)
    u, _ = build_and_run(files, "gain", tmp_path, np.array([1.0, -2.0, 0.5]))
    assert u.tolist() == [2.5, -5.0, 1.25]
