"""Layout of the arrays shared by :mod:`experiments.simulation.closed_loop` and the compiled kernels of
:mod:`experiments.simulation.kernels`, declared once.

The kernels take one packed float vector ``P`` (one argument keeps calls cheap):

====================  ==================================================================================
``P[H_*]``            header: mode (:data:`MODE_NONLINEAR` or :data:`MODE_LINEAR`), plant order (nonlinear:
                      4 states for a mass load, 2 -- P_L, x_v -- for a rigid one), controller order in the
                      ODE (0 for a digital controller), controller feedthrough D_K, continuous (1) or
                      digital (0) controller
``P[OFF_PLANT:]``     the Eq. 6 coefficients in the order of
                      :data:`experiments.models.ehss.EQ6_COEFFICIENTS`
``P[OFF_REF:]``       the reference, ``REF_*`` entries (:meth:`Reference.kernel_vector`)
``P[OFF_DIST:]``      the disturbance, ``DIST_*`` entries
``P[OFF_SAT:]``       the valve-command saturation, ``SAT_*`` entries (for a digital controller this is also
                      the DAC / valve-driver range: the held command is clamped)
``P[OFF_DIO:]``       the digital controller's I/O, ``DIO_*`` entries: ADC quantisation of the force sample
                      and the computation delay in whole samples
``P[OFF_MAT:]``       then Ap (npl x npl, row major), Bu, Bl, Cp (npl each; linear plant only), Ak
                      (nk x nk), Bk, Ck (nk each)
====================  ==================================================================================

The recorded signals (``aux``, and the rows of ``out_aux``) are indexed by ``AUX_*``, the columns of the
per-sample record of a digital controller (``out_samples``) by ``SMP_*``, the integer counters
``stats`` by ``ST_*`` and the float statistics ``fstats`` by ``FST_*``; ``stats[ST_STATUS]`` holds a
``STATUS_*`` code.
"""

from __future__ import annotations

import numpy as np

from experiments.models.ehss import EQ6_COEFFICIENTS

# --- plant modes ---------------------------------------------------------------------------------
MODE_NONLINEAR = 0
MODE_LINEAR = 1

# --- header ------------------------------------------------------------------------------------------
H_MODE = 0
H_NPL = 1
H_NK = 2
H_DK = 3
H_CONT = 4
HEADER_LEN = 5

# --- Eq. 6 coefficients ------------------------------------------------------------------------------
OFF_PLANT = HEADER_LEN
PLANT_LEN = len(EQ6_COEFFICIENTS)

# --- reference: [kind, amplitude, period, offset, delay, lead] ------------------------------------------
OFF_REF = OFF_PLANT + PLANT_LEN
REF_KIND = 0
REF_AMPLITUDE = 1
REF_PERIOD = 2
REF_OFFSET = 3
REF_DELAY = 4
REF_LEAD = 5
REF_LEN = 6

#: Reference kinds (``P[OFF_REF + REF_KIND]``).
REF_CONST = 0
REF_STEP = 1
REF_SINE = 2
REF_SAWTOOTH = 3
REF_SQUARE = 4
REF_FILTERED_STEP = 5
REF_KINDS = {"step": REF_STEP, "sine": REF_SINE, "sawtooth": REF_SAWTOOTH, "square": REF_SQUARE,
             "filtered_step": REF_FILTERED_STEP}

# --- disturbance: [load force, load time, state gain, state time, load force on output (0/1)] ---------------
OFF_DIST = OFF_REF + REF_LEN
DIST_LOAD_FORCE = 0
DIST_LOAD_TIME = 1
DIST_STATE_GAIN = 2
DIST_STATE_TIME = 3
DIST_ON_OUTPUT = 4
DIST_LEN = 5

# --- saturation: [on, low, high] -----------------------------------------------------------------------
OFF_SAT = OFF_DIST + DIST_LEN
SAT_ON = 0
SAT_LOW = 1
SAT_HIGH = 2
SAT_LEN = 3

# --- digital I/O: [ADC on, ADC low, ADC high, ADC LSB, delay in samples] ------------------------------------
OFF_DIO = OFF_SAT + SAT_LEN
DIO_ADC_ON = 0
DIO_ADC_LOW = 1
DIO_ADC_HIGH = 2
DIO_ADC_LSB = 3
DIO_DELAY = 4
DIO_LEN = 5

# --- matrices --------------------------------------------------------------------------------------------
OFF_MAT = OFF_DIO + DIO_LEN

# --- recorded signals ------------------------------------------------------------------------------------
AUX_R = 0
AUX_F = 1
AUX_U = 2
AUX_D = 3
AUX_FLOW_CLAMPED = 4
AUX_INPUT_SATURATED = 5
AUX_LEN = 6

# --- per-sample record of a digital controller: [t_k, e_k, u_k computed, u applied (before saturation)] ------
SMP_T = 0
SMP_E = 1
SMP_U = 2
SMP_APPLIED = 3
SMP_LEN = 4

# --- integer counters ------------------------------------------------------------------------------------
ST_STEPS = 0
ST_REJECTED = 1
ST_RHS = 2
ST_JAC = 3
ST_LU = 4
ST_FLOW_CLAMPED = 5
ST_INPUT_SATURATED = 6
ST_STATUS = 7
ST_LEN = 8

# --- float statistics ------------------------------------------------------------------------------------
FST_FIRST_FLOW_CLAMP = 0
FST_MIN_STEP = 1
FST_MAX_STEP = 2
FST_FAIL_TIME = 3
FST_LEN = 4

# --- status codes ----------------------------------------------------------------------------------------
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_PRESSURE = 2
STATUS_STEP_TOO_SMALL = 3
STATUS_TOO_MANY_STEPS = 4
STATUS_DIVERGED = 5


def disturbance_vector(load_force: float, load_time: float, state_gain: float, state_time: float,
                       on_output: bool) -> np.ndarray:
    """The ``DIST_*`` entries of ``P``."""
    v = np.zeros(DIST_LEN)
    v[DIST_LOAD_FORCE] = load_force
    v[DIST_LOAD_TIME] = load_time
    v[DIST_STATE_GAIN] = state_gain
    v[DIST_STATE_TIME] = state_time
    v[DIST_ON_OUTPUT] = 1.0 if on_output else 0.0
    return v


def digital_io_vector(adc_bits: int | None = None, adc_low: float = 0.0, adc_high: float = 0.0,
                      delay_samples: int = 0) -> np.ndarray:
    """The ``DIO_*`` entries of ``P``: an ideal ADC without ``adc_bits``, else a ``2**adc_bits``-level mid-tread
    quantiser on ``[adc_low, adc_high]`` (LSB ``(adc_high − adc_low) / 2**adc_bits``); the command computed at
    sample k is applied from sample ``k + delay_samples``."""
    v = np.zeros(DIO_LEN)
    if adc_bits is not None:
        v[DIO_ADC_ON], v[DIO_ADC_LOW], v[DIO_ADC_HIGH] = 1.0, adc_low, adc_high
        v[DIO_ADC_LSB] = (adc_high - adc_low) / 2.0 ** adc_bits
    v[DIO_DELAY] = delay_samples
    return v


def saturation_vector(low: float | None = None, high: float | None = None) -> np.ndarray:
    """The ``SAT_*`` entries of ``P``: off without limits, else ``low <= u <= high``."""
    v = np.zeros(SAT_LEN)
    if low is None:
        v[SAT_LOW], v[SAT_HIGH] = -np.inf, np.inf
    else:
        v[SAT_ON], v[SAT_LOW], v[SAT_HIGH] = 1.0, low, high
    return v
