"""Measured runs: one module per job.

* :mod:`bikeid_core.data.registry` -- which runs exist, where they are looked up, checksums;
* :mod:`bikeid_core.data.loader` -- loading and validation of BicycleDataProcessor exports
  (:class:`~bikeid_core.data.loader.Run`, ``load_file``, ``load_run``, ``load_runs``);
* :mod:`bikeid_core.data.preprocess` -- the RiderID pre-processing
  (:class:`~bikeid_core.data.preprocess.Preprocessed`, ``preprocess``);
* :mod:`bikeid_core.data.table` -- runs as ``.csv``/``.parquet`` tables with a TOML description;
* :mod:`bikeid_core.data.bicycle_file` -- BicycleParameters benchmark parameter files;
* :mod:`bikeid_core.data.published` -- the published gains of Schwab et al. (2013);
* :mod:`bikeid_core.data.fetch` -- ``python -m bikeid_core.data.fetch`` (``make data``);
* ``shipped/`` -- the package data: run 105 (CC-BY 3.0) and the 2013 gains.
"""
