"""One way to handle a missing measured run per chapter.

A chapter asks once, at its top, for the runs it needs (:func:`chapter_runs`). When they are
all there it gets them; when one is missing it gets an :class:`Unavailable` stand-in for each,
and one admonition (:func:`admonition`) says which runs are missing and how to get them. Every
report helper that takes a run or a result built from one is decorated with :func:`needs_data`:
handed an :class:`Unavailable`, it returns that stand-in instead of computing, so the notebook
needs no guard per cell. An :class:`Unavailable` shows as a short "needs run ..." note, glues
as ``n/a`` and is stored in ``results/<chapter>.json`` as ``{"missing_runs": [...]}``.

Examples
--------
>>> u = Unavailable([105])
>>> f"{u.vaf:.1f} %"
'n/a %'
>>> @needs_data
... def double(x):
...     return 2 * x
>>> double(u) is u, double(2)
(True, 4)
"""
from __future__ import annotations

import functools

from bikeid_core import config
from bikeid_core.data import registry
from bikeid_core.data.loader import load_run

__all__ = ["Unavailable", "needs_data", "is_missing", "admonition", "how_to_get_runs", "where_runs_are_looked_up",
           "note", "run_or_missing"]


class Unavailable:
    """Stand-in for anything computed from measured runs that are missing.

    Attribute access, indexing and calls return the stand-in itself; iteration is empty;
    it is falsy; formatting gives ``n/a``.

    Parameters
    ----------
    missing : iterable of int
        The run ids that were not found.
    """

    __slots__ = ("missing",)

    def __init__(self, missing):
        object.__setattr__(self, "missing", tuple(int(r) for r in missing))

    def __getattr__(self, name):
        # private and special names are not results: IPython's display hooks
        # (_repr_mimebundle_, _ipython_display_ ...) must see that they are absent
        if name.startswith("_"):
            raise AttributeError(name)
        return self

    def __getitem__(self, key):
        return self

    def __call__(self, *args, **kwargs):
        return self

    def __iter__(self):
        return iter(())

    def __len__(self):
        return 0

    def __bool__(self):
        return False

    def __format__(self, spec):
        return "n/a"

    def __str__(self):
        return "n/a"

    def __repr__(self):
        return f"n/a (needs run {', '.join(str(r) for r in self.missing)})"

    def _repr_html_(self):
        runs = ", ".join(str(r) for r in self.missing)
        return f'<p class="bikeid-missing"><em>Not shown: needs run {runs}.</em></p>'

    def __results__(self):
        """What ``results.write_results`` stores for it."""
        return {"missing_runs": list(self.missing)}


def is_missing(obj) -> bool:
    """True when ``obj`` is an :class:`Unavailable` stand-in.

    >>> is_missing(Unavailable([105])), is_missing(3.0)
    (True, False)
    """
    return isinstance(obj, Unavailable)


def needs_data(func):
    """Decorator: return the first :class:`Unavailable` argument instead of calling ``func``.

    Parameters
    ----------
    func : callable
        A report helper whose arguments may be computed from measured runs.

    Returns
    -------
    callable
    """
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        for a in (*args, *kwargs.values()):
            if isinstance(a, Unavailable):
                return a
        return func(*args, **kwargs)

    return wrapper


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
    return ("Run 105 ships with the repository (<code>data/00105.mat</code>; restore it with "
            "<code>git checkout -- data/00105.mat</code> or unset <code>BIKEID_DATA_DIR</code>). "
            "To add the other runs, run <code>make data</code> "
            "(<code>python -m bikeid_core.data.fetch</code>) or download them from "
            f"<a href='{registry.FIGSHARE_LANDING}'>figshare</a> and point "
            "<code>BIKEID_DATA_DIR</code> at their folder (see <code>data/README.md</code>).")


def where_runs_are_looked_up() -> str:
    """The folder(s) searched for runs, as the settings make them (for messages).

    >>> isinstance(where_runs_are_looked_up(), str)
    True
    """
    setting = config.data_dir_setting()
    if setting is not None:
        return str(setting)
    return f"{config.shipped_data_dir()} (run 105) and {config.data_dir()}"


def note(missing, consequence: str):
    """A chapter's one missing-data note, for the notebook to display.

    Parameters
    ----------
    missing : iterable of int, or Unavailable, or any other object
        The run ids not found, or a stand-in (its ``missing`` runs); anything else (a loaded
        run) means nothing is missing.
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
    if isinstance(missing, Unavailable):
        missing = missing.missing
    elif not isinstance(missing, (list, tuple, set, frozenset)):
        missing = ()
    missing = sorted(int(r) for r in missing)
    if not missing:
        return None
    from IPython.display import HTML  # deferred on purpose: only a notebook displays the note

    return HTML(admonition(missing, consequence, where_runs_are_looked_up(), how_to_get_runs()))


def run_or_missing(run_id: int = 105):
    """Load a measured run for a chapter, or return its :class:`Unavailable` stand-in.

    Parameters
    ----------
    run_id : int
        Registry run id.

    Returns
    -------
    bikeid_core.data.loader.Run or Unavailable

    Raises
    ------
    FileNotFoundError
        The run is missing and ``BIKEID_REQUIRE_DATA`` is set (as in CI).
    """
    try:
        return load_run(run_id)
    except FileNotFoundError:
        if config.require_data():
            raise
        return Unavailable([run_id])

