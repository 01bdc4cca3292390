"""Parameter studies on Dask: grids, samples, optimisation and fits over many runs.

``ropeway study STUDY`` (``studies.command``) loads a study (``studies.spec``),
expands its points (``studies.design``), runs them on a Dask cluster
(``studies.engine``: local or ``--address``), stores every finished run's row
at once (``studies.store``: resumable), and writes runs.csv, study.json and
study.html (``studies.report``). The metrics are validation.metrics's.
"""
