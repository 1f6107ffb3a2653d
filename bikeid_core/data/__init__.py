"""Measured runs: one module per job.

* :mod:`bikeid_core.data.registry` -- which runs exist, where they are looked up, checksums;
* :mod:`bikeid_core.data.loader` -- loading and validation of BicycleDataProcessor exports
  (:class:`~bikeid_core.data.loader.Run`, ``load_file``, ``load_run``, ``load_runs``);
* :mod:`bikeid_core.data.preprocess` -- the RiderID pre-processing
  (:class:`~bikeid_core.data.preprocess.Preprocessed`, ``preprocess``);
* :mod:`bikeid_core.data.fetch` -- ``python -m bikeid_core.data.fetch`` (``make data``).
"""
