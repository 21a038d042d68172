"""hinf-lmi: verified mixed-sensitivity H∞ synthesis by LMI (cvxpy + Clarabel) with a Riccati cross-check.

Built for the seed paper "Mixed Sensitivity H∞ Controller Design for Force Tracking Control of an
Electro-Hydraulic Servo System" (its §4 problem ``‖[W1 S; W2 K S; W3 T]‖∞ ≤ γ``).
"""

from . import errors
from .loops import LoopFunctions, LoopMargins, loop_functions, margins
from .norms import hinf_norm, is_stable, spectral_abscissa
from .plant import GeneralizedPlant, generalized_plant
from .synthesis import HinfDesign, check_assumptions, closed_loop, hinfsyn, mixsyn

__all__ = [
    "errors",
    "GeneralizedPlant",
    "generalized_plant",
    "HinfDesign",
    "hinfsyn",
    "mixsyn",
    "check_assumptions",
    "closed_loop",
    "hinf_norm",
    "is_stable",
    "spectral_abscissa",
    "loop_functions",
    "margins",
    "LoopFunctions",
    "LoopMargins",
]
__version__ = "0.1.0"
