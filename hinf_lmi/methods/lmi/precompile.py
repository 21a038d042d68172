"""Compile the common LMI problems with cvxpy ahead of time, for shipping with the package.

cvxpy's canonicalisation of the γ-minimisation LMI (:mod:`hinf_lmi.methods.lmi`) takes 10–15 ms per problem structure,
more than everything else in a first design of the seed paper's problem (§4.4).  Like CVXPYgen, we therefore
compile once, ahead of time: this module runs cvxpy's DPP compilation of the LMI problems of both routes
(stable and unstable plants) for the single-input single-output mixed-sensitivity structures of
:func:`shipped_problems`, and writes the resulting affine maps (parameters → Clarabel's conic data) into
:data:`hinf_lmi.methods.lmi.compiled.PRECOMPILED_DIR`.  At run
time they are loaded instead of compiled; any other structure is compiled by cvxpy on first use and kept in
the user's disk cache.  ``tests/hinf_lmi/methods/test_precompiled.py`` checks every shipped map against a fresh compile.

Run ``python -m hinf_lmi.methods.lmi.precompile`` after changing a formulation (and bump ``FORMULATION_VERSION``).
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import unstable as U
from .compiled import PRECOMPILED_DIR, CompiledProblem
from .full_information import new_controller_problem, new_gamma_problem, new_gamma_problem_sf

__all__ = ["MAX_ORDER", "MAX_UNSTABLE", "main", "shipped_problems"]

#: Largest state dimension of a shipped structure (plant plus weights).
MAX_ORDER = 12


#: Largest number of right-half-plane poles (of the plant) of a shipped unstable-route structure.
MAX_UNSTABLE = 2


def shipped_problems() -> list[CompiledProblem]:
    """The compiled problems shipped with the package: one control input and one measurement, two or three
    performance outputs (W1 with W2, optionally W3), generalized-plant order 1 to :data:`MAX_ORDER`.

    For each structure: the γ problem and the controller LMI of the stable route, its state-feedback fallback,
    and, for 1 to :data:`MAX_UNSTABLE` unstable poles, the unstable route's γ problem, analysis problem and
    Θ-LMI (:mod:`hinf_lmi.methods.lmi.unstable`).
    """
    out = []
    for n in range(1, MAX_ORDER + 1):
        for nz in (2, 3):
            # the γ problem is posed on the nz − nu outputs left after D12 is rotated to [0; I]
            out.append(new_gamma_problem(n, nz - 1, 1, 1))   # fresh objects, not the cached ones
            out.append(new_controller_problem(n, nz, 1, 1))
            out.append(new_gamma_problem_sf(n, nz, 1, 1))
            for nun in range(1, min(n, MAX_UNSTABLE) + 1):
                dims = (n, nz - 1, 1, 1, nun, nz, 1)
                out.append(U.new_gamma_problem_u(*dims))
                out.append(U.new_analysis_problem(*dims))
                out.append(U.new_theta_problem(*U.theta_dims(*dims)))
    return out


def main(directory: Path = PRECOMPILED_DIR) -> None:
    """Compile every problem of :func:`shipped_problems` with cvxpy and write it into ``directory``."""
    stale = set(Path(directory).glob("*.npz"))
    for prob in shipped_problems():
        prob.param_prog = prob.compile_now()
        path = prob.write(Path(directory), mode=0o644)
        stale.discard(path)
        print(f"wrote {path.name}", file=sys.stderr)
    for path in stale:
        path.unlink()


if __name__ == "__main__":
    main()
