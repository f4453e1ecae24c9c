"""What runs the pipeline many times: ``imubench batch`` (:mod:`~imubench.experiments.batch`, a grid of jobs on Dask)
and ``imubench tune`` (:mod:`~imubench.experiments.tune`, an estimator's parameters searched over recordings). They
enter the pipeline by its face (:mod:`imubench.pipeline`) and render through :mod:`imubench.report`."""
