"""bikeid_core: the equations and algorithms behind the bikeid book.

Rider control identification in bicycling (Schwab, de Lange, Happee & Moore, Proc. IMechE
Part K, 2013; de Lange's MSc thesis, TU Delft 2011), re-derived and checked. The distribution
is ``bikeid`` (``pip install bikeid``: the package, the ``bikeid`` command and run 105 as
package data); the import package is ``bikeid_core``.

The front door: the names a user needs, each imported when first used (``import bikeid_core``
itself imports no scipy):

=====================  ===================================================================
``load_run``           a measured run by number (run 105 ships with the package) or file
                       (:func:`bikeid_core.data.loader.load_run`)
``load_any``           a run from a ``.mat`` export or a described ``.csv``/``.parquet``
                       table (:func:`bikeid_core.data.table.load_any`)
``identify``           the rider's gains of one run, with intervals and a quality verdict
                       (:func:`bikeid_core.ident.pipeline.identify`)
``Identification``     what ``identify`` returns (:class:`bikeid_core.ident.pipeline.Identification`)
``identify_many``      a table of gains of many runs, in parallel
                       (:func:`bikeid_core.ident.batch.identify_many`)
``simulate``           a synthetic run with known gains (:func:`bikeid_core.ident.synthetic.simulate_run`)
``protocol_study``     how well the methods recover known gains with a protocol (``bikeid
                       validate``; :func:`bikeid_core.design.validation.protocol_study`)
``RiderGains``         the eight feedback gains (:class:`bikeid_core.models.rider.RiderGains`)
``RiderModel``         the rider: gains, neuromuscular lag, delay (:class:`bikeid_core.models.rider.RiderModel`)
``WhippleModel``       the bicycle (:class:`bikeid_core.models.whipple.WhippleModel`;
                       ``WhippleModel.from_parameters`` takes the 26 benchmark parameters)
``read_bicycle_file``  a BicycleParameters ``<Name>Benchmark.txt`` file: parameters and
                       uncertainties (:func:`bikeid_core.data.bicycle_file.read_benchmark_file`)
``closed_loop``        the bicycle-rider loop as a python-control system
                       (:func:`bikeid_core.models.loop.closed_loop`)
=====================  ===================================================================

Everything else lives in the subpackages, bottom-up: ``models`` (bicycle, rider, loop),
``data`` (runs and their files), ``ident`` (identification), ``design`` (experiment design
and the method studies), ``mechanics`` (the perturbators), ``errata`` (the thesis's errata,
checked), ``plotting`` and ``report`` (the book's figures and chapters), ``cli`` (the command).

Examples
--------
Identify a synthetic run with known gains (noise-free, 30 s, the four-gain structure given):

>>> import bikeid_core as bk
>>> true = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
>>> run = bk.simulate(3.0, true, bicycle="benchmark", remnant_scale=0.0, duration=30.0)
>>> res = bk.identify(run, model=tuple(true), n_boot=0, n_starts=1)
>>> {k: round(v, 2) for k, v in res.gains.items()}
{'k_phi_p': 10.0, 'k_phi_d': 25.0, 'k_delta_i': 10.0, 'k_delta_d': -6.0}
>>> res.method, res.stable
('direct', True)
"""
from __future__ import annotations

__version__ = "0.1.0"

#: The front door: public name -> (module, name in that module). The modules are imported on
#: first use (PEP 562); nothing inside the package imports these names from here.
FRONT_DOOR = {
    "load_run": ("bikeid_core.data.loader", "load_run"),
    "load_any": ("bikeid_core.data.table", "load_any"),
    "identify": ("bikeid_core.ident.pipeline", "identify"),
    "Identification": ("bikeid_core.ident.pipeline", "Identification"),
    "identify_many": ("bikeid_core.ident.batch", "identify_many"),
    "simulate": ("bikeid_core.ident.synthetic", "simulate_run"),
    "protocol_study": ("bikeid_core.design.validation", "protocol_study"),
    "RiderGains": ("bikeid_core.models.rider", "RiderGains"),
    "RiderModel": ("bikeid_core.models.rider", "RiderModel"),
    "WhippleModel": ("bikeid_core.models.whipple", "WhippleModel"),
    "read_bicycle_file": ("bikeid_core.data.bicycle_file", "read_benchmark_file"),
    "closed_loop": ("bikeid_core.models.loop", "closed_loop"),
}

__all__ = ["__version__", *FRONT_DOOR]


def __getattr__(name: str):
    """The front door's names, imported on first use (PEP 562)."""
    try:
        module, attr = FRONT_DOOR[name]
    except KeyError:
        raise AttributeError(f"module 'bikeid_core' has no attribute {name!r}") from None
    import importlib

    value = getattr(importlib.import_module(module), attr)
    globals()[name] = value  # the next access is an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(FRONT_DOOR))
