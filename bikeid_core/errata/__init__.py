"""The errata registry of the thesis: one record per erratum, each computing its own evidence.

The mechanism (:class:`Erratum`, :class:`Evidence`, :func:`erratum`, :func:`check`, ...) is in
:mod:`bikeid_core.errata.registry`; the checks are registered by one module per chapter
of the book (``system_description``, ``fir_identification``, ...), imported here so that
:data:`ERRATA` holds every erratum in page order. A chapter asks for its own items with
:func:`for_chapter`.

Examples
--------
>>> check("eq-5-6-N-T-fs").confirmed
True
>>> ERRATA["eq-5-6-N-T-fs"].location
'eq 5-6'
"""
from bikeid_core.errata.registry import (ERRATA, Erratum, Evidence, check, check_all, erratum, for_chapter,
                                                key_numbers, status, to_records)
# registration order = order on the errata page
from bikeid_core.errata import (system_description, fir_identification, parametric_fitting,  # noqa: F401
                                       covariance, experiment_design, perturbators, conclusions,
                                       lunteren_stassen, double_pendulum, sensors)
from bikeid_core.errata import speed_dependence  # noqa: F401,E402

__all__ = ["Erratum", "Evidence", "ERRATA", "erratum", "check", "check_all", "for_chapter", "status", "to_records",
           "key_numbers"]
