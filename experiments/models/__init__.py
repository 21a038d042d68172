"""Models of the case study: the EHSS of the seed paper's Eq. 6 (:mod:`~experiments.models.ehss`), the paper's
Eq. 11 plant and its published and tuned weights (:mod:`~experiments.models.paper`) and the loop-shaped PID
(:mod:`~experiments.models.pid`)."""
