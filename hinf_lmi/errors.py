"""Typed exceptions of hinf-lmi.

Every error a user can provoke with bad input, or that a numerical method hits, has its own class here,
subclassing :class:`ValueError` (the input is wrong) or :class:`RuntimeError` (the computation failed).
Each message names the culprit and the fix.  The command line turns any :class:`HinfLmiError` into one
line on stderr and a non-zero exit.
"""

from __future__ import annotations


class HinfLmiError(Exception):
    """Base class of every error raised on purpose by hinf-lmi."""


class InputError(HinfLmiError, ValueError):
    """The input is malformed (wrong type, non-finite coefficients, inconsistent dimensions)."""


class DiscreteTimeError(InputError):
    """A discrete-time system was given where a continuous-time one is required."""


class UnstableWeightError(InputError):
    """A weight has a pole in the open right half-plane."""


class ImaginaryAxisPoleError(InputError):
    """A weight has a pole on the imaginary axis (e.g. integral action in W1)."""


class ImproperWeightError(InputError):
    """A weight (or the plant) is improper: more zeros than poles."""


class DimensionError(InputError):
    """Plant and weight dimensions are inconsistent."""


class RankConditionError(InputError):
    """D12 lacks full column rank or D21 lacks full row rank (singular H-infinity problem)."""


class StabilizabilityError(InputError):
    """(A, B2) is not stabilizable or (A, C2) is not detectable."""


class ImaginaryAxisZeroError(InputError):
    """P12 or P21 has an invariant zero on the imaginary axis."""


class UnsupportedProblemError(InputError):
    """A valid problem outside the chosen method's scope (the message names the method that handles it)."""


class InfeasibleError(HinfLmiError, RuntimeError):
    """The requested gamma (or any gamma within the search bracket) is infeasible."""


class SolverError(HinfLmiError, RuntimeError):
    """The conic solver failed or returned an inaccurate solution that could not be repaired."""


class VerificationError(HinfLmiError, RuntimeError):
    """A controller failed independent verification (closed-loop stability or achieved norm)."""


class ParameterError(InputError):
    """A physical parameter is nonphysical (non-positive, negative or NaN)."""


class SimulationError(HinfLmiError, RuntimeError):
    """A simulation diverged or left the physical range."""


class ConfigError(InputError):
    """A configuration file (TOML/JSON) has an unknown key or a bad value."""


class OutputError(HinfLmiError, RuntimeError):
    """A result could not be written (a full disk, no permission); what was already written is kept."""


__all__ = [
    "HinfLmiError",
    "InputError",
    "DiscreteTimeError",
    "UnstableWeightError",
    "ImaginaryAxisPoleError",
    "ImproperWeightError",
    "DimensionError",
    "RankConditionError",
    "StabilizabilityError",
    "ImaginaryAxisZeroError",
    "InfeasibleError",
    "SolverError",
    "VerificationError",
    "ParameterError",
    "SimulationError",
    "ConfigError",
    "OutputError",
]
