"""From the certified continuous design to code: reduce, discretise, re-verify on the sampled plant, export, run."""

from __future__ import annotations

import shutil
import subprocess

import control as ct
import numpy as np
import pytest

import hinf_lmi
from hinf_lmi.discrete import closed_loop_discrete, discrete_generalized_plant
from hinf_lmi.discrete_norm import hinf_norm_discrete
from hinf_lmi.export import discretize_controller, export_c, simulate_discrete, write_export
from hinf_lmi.reduce import reduce

CC = shutil.which("cc") or shutil.which("gcc")
RATE_HZ = 1000.0
#: Discretising the controller (Tustin) and the plant (ZOH) at 1 kHz, 3 decades above the loop bandwidth,
#: changes the achieved γ by less than this (measured 1e-8 relative; 5e-8 at 200 Hz).
SAMPLING_GAMMA_RTOL = 1e-6
#: C (double) against the Python recursion (see tests/test_export.py).
DOUBLE_RTOL = 1e-9


@pytest.mark.skipif(CC is None, reason="no C compiler on PATH")
def test_design_reduce_discretise_export(paper_problem, tmp_path):
    G, W1, W2, W3 = paper_problem
    d = hinf_lmi.mixsyn(G, W1, W2, W3)
    r = reduce(d, 2, G=G, W1=W1, W2=W2, W3=W3)
    assert r.status == "ok"
    Kd = discretize_controller(r.K_red, RATE_HZ)
    Ts = 1.0 / RATE_HZ
    gp = discrete_generalized_plant(ct.c2d(G, Ts, "zoh"), ct.c2d(W1, Ts, "tustin"), W2, ct.c2d(W3, Ts, "tustin"))
    g_sampled = hinf_norm_discrete(closed_loop_discrete(gp.P, Kd, gp.nmeas, gp.ncon))[0]
    print(f"continuous γ {d.gamma:.6f}, reduced (2 states) {r.gamma:.6f}, sampled at 1 kHz {g_sampled:.6f}")
    assert g_sampled == pytest.approx(r.gamma, rel=SAMPLING_GAMMA_RTOL)
    files = export_c(Kd, name="ehss_force", input_unit="N (force error r − F)", output_unit="V (valve command)")
    write_export(files, tmp_path)
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "ehss_force.h"\nint main(void){ehss_force_state_t s; int k;'
        ' ehss_force_init(&s); for(k=0;k<1000;++k) printf("%.17g\\n", ehss_force_step(&s, 1.0)); return 0;}\n')
    exe = tmp_path / "prog"
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Werror", "-o", str(exe), str(tmp_path / "main.c"),
                    str(tmp_path / "ehss_force.c")], check=True, capture_output=True)
    u = np.array(subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split(), dtype=float)
    ref = simulate_discrete(Kd, np.ones(1000))
    assert np.max(np.abs(u - ref)) <= DOUBLE_RTOL * np.max(np.abs(ref))
