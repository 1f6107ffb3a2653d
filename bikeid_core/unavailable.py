"""The stand-in for anything computed from a measured run that is missing.

An :class:`Unavailable` shows as a short "needs run ..." note, glues as ``n/a`` and is stored in
``results/<chapter>.json`` as ``{"missing_runs": [...]}``; a function decorated with
:func:`needs_data` returns it unchanged instead of computing. It sits at the bottom of the
package so that the report helpers and the plotting helpers can both pass it through; the
chapters use it through :mod:`bikeid_core.report.missing` (``run_or_missing``, ``note``,
``needs_data``).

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

__all__ = ["Unavailable", "is_missing", "needs_data"]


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

    Parameters
    ----------
    obj : object
        Any value.

    Examples
    --------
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
