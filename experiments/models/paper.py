"""The seed paper's plant and weights, defined once: the Eq. 11 plant :func:`paper_plant`, the published
weights :func:`paper_weights` (Sec. 4.4) and the tuned ones :func:`tuned_weights`.

* :func:`paper_weights` -- the weights printed in the paper's Sec. 4.4:
  ``W1 = (0.09 s + 1)/(s + 0.2)``, ``W2 = 0.1``, ``W3 = 2.522/(s + 0.23)``.  With them the optimal gamma is
  about 4.975 and the loop gain never reaches 0.006 (no crossover).
* :func:`tuned_weights` -- "the design the paper meant": weights found by
  ``weights.tune.tune(paper_plant(), TuneSpec(), seed=0)`` (default :class:`weights.tune.SearchSpace`,
  64 Latin-hypercube candidates) on the paper's Eq. 11 plant ``G = 0.0119/(s^2 + 563.33 s + 1.809)``, stored
  as ``makeweight`` arguments (rounded to 4 significant digits) so that no search is needed to use them.
  Measured with ``hinf_lmi.mixsyn(..., method="lmi")``: gamma = 0.808, GM = 39.5 dB, PM = 87.6 deg,
  bandwidth = 17.9 rad/s, overshoot 0 %, ``|S(0)| = 8.7e-5``, peak ``|KS| = 8.4e5``
  (``tests/test_tune.py`` re-checks these against the spec).
"""

from __future__ import annotations

import math

import control

from weights.makeweight import makeweight

__all__ = ["PAPER_DEN", "PAPER_NUM", "TUNED_PARAMS", "paper_plant", "paper_plant_tf", "paper_poles", "paper_weights",
           "tuned_params", "tuned_weights"]

#: Numerator of the paper's Eq. 11, F(s)/u.
PAPER_NUM: tuple[float, ...] = (0.0119,)
#: Denominator of the paper's Eq. 11, F(s)/u = 0.0119 / (s^2 + 563.33 s + 1.809).
PAPER_DEN: tuple[float, ...] = (1.0, 563.33, 1.809)

#: makeweight arguments found by ``tune(paper_plant(), TuneSpec(), seed=0)`` (see the module docstring):
#: ``W1 = makeweight(w1_dc, w1_crossover, w1_hf)``, ``W2 = w2``,
#: ``W3 = makeweight(w3_dc, w3_ratio * w1_crossover, w3_hf)``.
TUNED_PARAMS: dict = {
    "w1_dc": 8092.0,
    "w1_crossover": 14.52,
    "w1_hf": 0.5456,
    "w3_dc": 0.3904,
    "w3_ratio": 8.511,
    "w3_hf": 47.83,
    "w2": 6.523e-07,
    "order": 1,
}


def tuned_params() -> dict:
    """A copy of :data:`TUNED_PARAMS` (the makeweight arguments of :func:`tuned_weights`)."""
    return dict(TUNED_PARAMS)


def tuned_weights() -> dict[str, control.TransferFunction]:
    """The tuned weights ``{"W1", "W2", "W3"}`` for the paper plant (Eq. 11) meeting the default TuneSpec.

    They come from ``tune(paper_plant(), TuneSpec(), seed=0)``: gamma <= 1, GM >= 6 dB, PM >= 45 deg,
    ``|S(0)| <= 0.01``, overshoot <= 5 %, peak ``|KS| <= 1e6``.

    Returns
    -------
    dict of control.TransferFunction
        W1 (low-pass on S), W2 (constant on KS), W3 (high-pass on T).
    """
    p = TUNED_PARAMS
    order = int(p["order"])
    return {
        "W1": makeweight(p["w1_dc"], p["w1_crossover"], p["w1_hf"], order=order),
        "W2": control.tf([p["w2"]], [1.0]),
        "W3": makeweight(p["w3_dc"], p["w3_ratio"] * p["w1_crossover"], p["w3_hf"], order=order),
    }


def paper_plant() -> control.TransferFunction:
    """The paper's Eq. 11, F(s)/u = 0.0119 / (s^2 + 563.33 s + 1.809)."""
    return control.tf(list(PAPER_NUM), list(PAPER_DEN), inputs=["u"], outputs=["F"],
                      name="paper_eq11")


def paper_poles() -> tuple[float, float]:
    """Return the two real poles of the paper's Eq. 11, (fast, slow), both negative [rad/s].

    They are the roots of :math:`s^2 + 563.33 s + 1.809`, computed in the numerically stable way
    (the large root from the quadratic formula, the small one from Vieta's product).
    """
    _, b, c = PAPER_DEN
    fast = -(b + math.sqrt(b * b - 4.0 * c)) / 2.0
    slow = c / fast
    return fast, slow


def paper_plant_tf() -> control.TransferFunction:
    """The paper's Eq. 11 plant, :func:`paper_plant` (the name the weight tuning uses)."""
    return paper_plant()


def paper_weights() -> dict[str, control.TransferFunction]:
    """The published weights of the paper's Sec. 4.4: W1 = (0.09s+1)/(s+0.2), W2 = 0.1, W3 = 2.522/(s+0.23)."""
    return {
        "W1": control.tf([0.09, 1.0], [1.0, 0.2]),
        "W2": control.tf([0.1], [1.0]),
        "W3": control.tf([2.522], [1.0, 0.23]),
    }
