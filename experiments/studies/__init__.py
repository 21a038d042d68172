"""Studies of the case study: bulk modulus × leakage (:mod:`~experiments.studies.bulk_leakage`), the reproduction
of the seed paper (:mod:`~experiments.studies.reproduction`, written by
:mod:`~experiments.studies.reproduction_report`) and LMI versus Riccati (:mod:`~experiments.studies.lmi_vs_riccati`)."""
