"""One way to handle a missing measured run per chapter.

A chapter asks once, in its first cell, for the runs it needs, and shows one note:

.. code-block:: python

    run105 = run_or_missing(105)                  # a run, or its Unavailable stand-in
    note(run105, "what the page shows without it")

or, for a chapter that uses every run it finds, ``runs = run_or_missing(None)`` (a :class:`Runs`:
the runs found by id, where a missing one reads as its stand-in) and ``note(runs, ...)``. Every
report helper that takes a run or a result built from one is decorated with :func:`needs_data`:
handed an :class:`~bikeid_core.unavailable.Unavailable`, it returns that stand-in instead of
computing, so the notebook needs no guard per cell. The stand-in shows as a short "needs run ..."
note, glues as ``n/a`` and is stored in ``results/<chapter>.json`` as ``{"missing_runs": [...]}``.
``tests/test_structure.py`` checks that the notebooks use this and nothing else.

Examples
--------
>>> runs = Runs({}, [105])
>>> runs[105]
n/a (needs run 105)
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bikeid_core import config
from bikeid_core.data import registry
from bikeid_core.data.loader import load_run, load_runs
from bikeid_core.unavailable import Unavailable, is_missing, needs_data  # noqa: F401 (re-exported for the chapters)

__all__ = ["Runs", "admonition", "how_to_get_runs",
           "where_runs_are_looked_up", "note", "run_or_missing"]


class Runs(dict):
    """The runs (or results computed from them) found, by run id; a missing run reads as its stand-in.

    Iterating, ``len`` and ``items()`` see only what was found; ``runs[rid]`` of a missing run
    gives its :class:`~bikeid_core.unavailable.Unavailable` (a run id that was never asked for
    is a ``KeyError``).

    Parameters
    ----------
    found : dict of int to object
        What was found, by run id.
    missing : iterable of int
        The run ids not found.

    Examples
    --------
    >>> runs = Runs({280: "run 280"}, [105])
    >>> runs[280], runs[105], runs.missing
    ('run 280', n/a (needs run 105), [105])
    >>> runs.map(str.upper)[280]
    'RUN 280'
    """

    def __init__(self, found: dict, missing=()):
        super().__init__(found)
        self.missing = [int(r) for r in missing]

    def __missing__(self, run_id):
        if run_id in self.missing:
            return Unavailable([run_id])
        raise KeyError(run_id)

    def map(self, func) -> "Runs":
        """``func`` applied to each run found, the missing runs kept missing.

        Parameters
        ----------
        func : callable
            One argument: a run (or what was computed from it).

        Returns
        -------
        Runs
        """
        return Runs({rid: func(x) for rid, x in self.items()}, self.missing)


def admonition(missing, consequence: str, data_dir=None, how_to_get: str = "") -> str:
    """HTML warning admonition naming the missing runs and how to get them.

    Rendered by ``IPython.display.HTML`` it is a real admonition in the book (the theme's
    ``admonition warning`` classes), never raw directive text.

    Parameters
    ----------
    missing : iterable of int
        Run ids that were not found.
    consequence : str
        One sentence: what the page shows without them.
    data_dir : str or Path, optional
        Folder searched (shown in the message).
    how_to_get : str
        HTML sentence saying how to obtain the runs.

    Returns
    -------
    str

    Examples
    --------
    >>> "Not found: 105." in admonition([105], "Sections are skipped.", "/nowhere")
    True
    """
    where = f" in <code>{data_dir}</code>" if data_dir is not None else ""
    runs = ", ".join(str(r) for r in missing)
    return ('<div class="admonition warning"><p class="admonition-title">Measured runs missing</p>'
            f"<p>Looked{where}. Not found: {runs}. {consequence} {how_to_get}</p></div>")


def how_to_get_runs() -> str:
    """HTML sentence saying how to obtain the measured runs.

    >>> "make data" in how_to_get_runs()
    True
    """
    return ("Run 105 ships with the repository (<code>data/00105.mat</code>) and the wheel; restore it with "
            "<code>git checkout -- data/00105.mat</code> or unset "
            "<code>BIKEID_DATA_DIR</code>). "
            "To add the other runs, run <code>make data</code> "
            "(<code>python -m bikeid_core.data.fetch</code>) or download them from "
            f"<a href='{registry.FIGSHARE_LANDING}'>figshare</a> and point "
            "<code>BIKEID_DATA_DIR</code> at their folder (see <code>data/README.md</code>).")


def where_runs_are_looked_up() -> str:
    """The folder(s) searched for runs, as the settings make them (for the book's notes).

    Named by the setting or relative to the repository (or the home folder), never by the
    absolute folder of the machine that built the page.

    >>> "BIKEID_DATA_DIR" in where_runs_are_looked_up() or "(run 105)" in where_runs_are_looked_up()
    True
    """
    if config.data_dir_setting() is not None:
        return "the folder named by BIKEID_DATA_DIR"
    if config.in_repository():
        root = config.repo_root()
        return (f"{config.run105_dir().relative_to(root).as_posix()} (run 105) and "
                f"{config.data_dir().relative_to(root).as_posix()}")
    cache = config.data_dir()
    home = Path.home()
    shown = f"~/{cache.relative_to(home).as_posix()}" if cache.is_relative_to(home) else str(cache)
    return f"the package's data (run 105) and {shown}"


def note(missing, consequence: str):
    """A chapter's one missing-data note, for the notebook to display.

    Parameters
    ----------
    missing : iterable of int, or Unavailable, or Runs, or any other object
        The run ids not found, or a stand-in or :class:`Runs` (their ``missing`` runs); anything
        else (a loaded run) means nothing is missing.
    consequence : str
        One sentence: what the page shows without them.

    Returns
    -------
    IPython.display.HTML or None
        A real admonition (never raw directive text), or None (displays as nothing).

    Examples
    --------
    >>> note([], "Skipped.") is None
    True
    >>> "Not found: 105." in note(Unavailable([105]), "Skipped.").data
    True
    """
    if isinstance(missing, (Unavailable, Runs)):
        missing = missing.missing
    elif not isinstance(missing, (list, tuple, set, frozenset)):
        missing = ()
    missing = sorted(int(r) for r in missing)
    if not missing:
        return None
    from IPython.display import HTML  # deferred on purpose: only a notebook displays the note

    return HTML(admonition(missing, consequence, where_runs_are_looked_up(), how_to_get_runs()))


def run_or_missing(run_id: int | None = 105, *, required: tuple = (105,)):
    """Load a chapter's measured run(s): what is found, and a stand-in for what is not.

    Parameters
    ----------
    run_id : int, iterable of int, or None
        One registry run id (then the run or its stand-in is returned); several, or ``None`` for
        every run of the registry (then a :class:`Runs`).
    required : tuple of int, default (105,)
        With several runs: those whose absence is an error when ``BIKEID_REQUIRE_DATA`` is set.

    Returns
    -------
    bikeid_core.data.loader.Run or Unavailable, or Runs

    Raises
    ------
    FileNotFoundError
        A required run is missing and ``BIKEID_REQUIRE_DATA`` is set (as in CI).

    Examples
    --------
    >>> run_or_missing([]).missing
    []
    """
    if run_id is None or not isinstance(run_id, (int, np.integer)):
        found, missing = load_runs(run_id, required=required)
        return Runs(found, missing)
    try:
        return load_run(run_id)
    except FileNotFoundError:
        if config.require_data():
            raise
        return Unavailable([run_id])
