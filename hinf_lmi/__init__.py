"""hinf-lmi: verified mixed-sensitivity H∞ synthesis by LMI (cvxpy + Clarabel) with a Riccati cross-check.

Built for the seed paper "Mixed Sensitivity H∞ Controller Design for Force Tracking Control of an
Electro-Hydraulic Servo System" (its §4 problem ``‖[W1 S; W2 K S; W3 T]‖∞ ≤ γ``).

Layout: :mod:`~hinf_lmi.plant` (generalized plants), :mod:`~hinf_lmi.assumptions`, :mod:`~hinf_lmi.synthesis`
(``hinfsyn``/``mixsyn``: the pipeline), :mod:`~hinf_lmi.methods` (the registry of synthesis methods, one module
each), :mod:`~hinf_lmi.verify` (closed loop and verification), :mod:`~hinf_lmi.norms`, :mod:`~hinf_lmi.loops`,
:mod:`~hinf_lmi.tolerances` (shared thresholds) and :mod:`~hinf_lmi.errors`; beyond H∞ alone: pole regions
(:mod:`~hinf_lmi.regions`), the H2 norm (:mod:`~hinf_lmi.gramian`), H2 synthesis (:mod:`~hinf_lmi.h2`) and
multi-objective H2/H∞/region synthesis (:mod:`~hinf_lmi.multiobjective`); toward a real-time target: discrete-time
synthesis and norms (:mod:`~hinf_lmi.discrete`, :mod:`~hinf_lmi.discrete_norm`), controller order reduction
(:mod:`~hinf_lmi.reduce`) and C code export (:mod:`~hinf_lmi.export`); robust certificates and synthesis over a
polytope of plants (:mod:`~hinf_lmi.robust`).
"""

from . import errors, robust
from .assumptions import check_assumptions
from .discrete import (
    closed_loop_discrete,
    discrete_generalized_plant,
    hinfsyn_discrete,
    margins_discrete,
    mixsyn_discrete,
)
from .discrete_norm import hinf_norm_discrete
from .export import discretize_controller, export_c, write_export
from .gramian import h2norm
from .h2 import H2Design, h2syn
from .loops import LoopFunctions, LoopMargins, loop_functions, margins
from .methods import METHODS, get_method, method_names
from .multiobjective import MultiObjectiveDesign, h2hinfsyn, hinfsyn_region
from .norms import hinf_norm, is_stable, spectral_abscissa
from .plant import GeneralizedPlant, PlantBlocks, check_finite_tf, generalized_plant, split_plant
from .reduce import ReducedController, reduce, reduction_table
from .regions import PoleRegion
from .synthesis import design_gamma, hinfsyn, mixsyn
from .verify import HinfDesign, closed_loop

__all__ = [
    "errors",
    "robust",
    "GeneralizedPlant",
    "PlantBlocks",
    "generalized_plant",
    "split_plant",
    "check_finite_tf",
    "HinfDesign",
    "hinfsyn",
    "mixsyn",
    "design_gamma",
    "check_assumptions",
    "closed_loop",
    "hinf_norm",
    "is_stable",
    "spectral_abscissa",
    "loop_functions",
    "margins",
    "LoopFunctions",
    "LoopMargins",
    "METHODS",
    "get_method",
    "method_names",
    "PoleRegion",
    "h2norm",
    "h2syn",
    "H2Design",
    "h2hinfsyn",
    "hinfsyn_region",
    "MultiObjectiveDesign",
    "hinfsyn_discrete",
    "mixsyn_discrete",
    "margins_discrete",
    "closed_loop_discrete",
    "discrete_generalized_plant",
    "hinf_norm_discrete",
    "discretize_controller",
    "export_c",
    "write_export",
    "reduce",
    "reduction_table",
    "ReducedController",
]
__version__ = "0.1.0"
