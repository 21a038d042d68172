"""Weight design for mixed-sensitivity H-infinity control.

* :func:`makeweight` -- monotonic weights with MATLAB ``makeweight`` semantics (Butterworth pattern for order > 1);
* :func:`magshape` -- stable, minimum-phase weight fitted to magnitude points (MAGSHAPE / ``fitmagfrd``) by a
  log-Chebyshev LP bisection and spectral factorisation;
* :func:`tune` -- automatic search of W1/W2/W3 for designs that meet margin and tracking specs (:class:`TuneSpec`);
* :func:`bisect_bandwidth`, :func:`scale_bandwidth` -- the largest bandwidth scale of a weight set that passes an
  (expensive) feasibility test, by bisection in log scale (the search of the robust weight tuning);
* :func:`plot_weights`, :func:`plot_sigma` -- weight magnitudes and the sigma(S), sigma(KS), sigma(T) check against
  gamma/|W1|, gamma/|W2|, gamma/|W3|.
"""

from .bandwidth import BandwidthSearch, ScaleTrial, bisect_bandwidth, scale_bandwidth
from .magshape import MagshapeResult, magshape
from .makeweight import makeweight
from .plots import plot_sigma, plot_weights
from .tune import SearchSpace, TuneInfeasibleError, TuneResult, TuneSpec, tune

__all__ = ["makeweight", "magshape", "MagshapeResult", "plot_weights", "plot_sigma", "tune", "TuneSpec",
           "SearchSpace", "TuneResult", "TuneInfeasibleError", "bisect_bandwidth", "scale_bandwidth", "BandwidthSearch",
           "ScaleTrial"]
