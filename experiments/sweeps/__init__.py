"""Parameter sweeps over the seed paper's Eq. 6 model: configuration (:mod:`~experiments.sweeps.config`), execution
on a process pool or Dask (:mod:`~experiments.sweeps.engine`), the SQLite store (:mod:`~experiments.sweeps.store`)
and the export of CSV, heatmaps and summary (:mod:`~experiments.sweeps.export`)."""
