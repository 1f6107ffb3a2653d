"""Figures of the page "The bicycle's share of the uncertainty".

Arrays in, figure out, no computation: the numbers come from
:mod:`bikeid_core.ident.bicycle_uncertainty` (through ``report.bicycle_uncertainty``). The
figures are :class:`matplotlib.figure.Figure` objects made with pyplot, so that a notebook shows
them as the chapters' other figures (the inline backend).
"""
from __future__ import annotations

import numpy as np

__all__ = ["elasticity_figure", "intervals_figure"]


def elasticity_figure(parameters, gains, elasticity, title: str = ""):
    """Elasticity of each gain to each parameter, grouped horizontal bars.

    Parameters
    ----------
    parameters : sequence of str, length n_par
        Parameter labels (rows).
    gains : sequence of str, length n_gain
        Gain labels (one bar colour each).
    elasticity : array_like, shape (n_par, n_gain)
        % change of the gain per % change of the parameter.
    title : str, optional
        Title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = elasticity_figure(["w", "c"], ["k1", "k2"], [[1.0, -2.0], [0.5, 0.1]])
    >>> len(fig.axes)
    1
    """
    import matplotlib.pyplot as plt   # deferred: pyplot is a heavy import

    E = np.asarray(elasticity, dtype=float)
    n_par, n_gain = E.shape
    fig = plt.figure(figsize=(6.4, 0.42 * n_par + 1.2), layout="constrained")
    ax = fig.subplots()
    h = 0.8 / n_gain
    y = np.arange(n_par)
    for i, g in enumerate(gains):
        ax.barh(y - 0.4 + h * (i + 0.5), E[:, i], height=h, color=f"C{i}", label=g)
    ax.set_yticks(y, list(parameters))
    ax.invert_yaxis()
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("elasticity (% change of the gain per % change of the parameter)")
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title, fontsize=10)
    return fig


def intervals_figure(gains, estimates, intervals: dict, points: dict | None = None):
    """95 % intervals of each gain in per cent of its estimate, several kinds side by side.

    Parameters
    ----------
    gains : sequence of str, length n
        Gain labels (rows).
    estimates : array_like, shape (n,)
        The estimates (the 0 % line).
    intervals : dict
        Label -> array_like shape (n, 2) of ``(low, high)`` in gain units.
    points : dict, optional
        Label -> array_like shape (n,) of other estimates (gain units), drawn as markers.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = intervals_figure(["k"], [10.0], {"ci95": [[9.0, 11.0]]}, {"other": [8.5]})
    >>> len(fig.axes)
    1
    """
    import matplotlib.pyplot as plt   # deferred: pyplot is a heavy import

    est = np.asarray(estimates, dtype=float)
    n = est.size
    fig = plt.figure(figsize=(6.4, 0.6 * n * max(1, len(intervals)) * 0.5 + 1.4), layout="constrained")
    ax = fig.subplots()
    k = len(intervals)
    y = np.arange(n)
    for j, (label, iv) in enumerate(intervals.items()):
        iv = np.asarray(iv, dtype=float)
        lo, hi = 100.0 * (iv[:, 0] / est - 1.0), 100.0 * (iv[:, 1] / est - 1.0)
        yy = y - 0.3 + 0.6 * (j + 0.5) / k
        ax.hlines(yy, np.minimum(lo, hi), np.maximum(lo, hi), color=f"C{j}", lw=3, label=label)
    for j, (label, val) in enumerate((points or {}).items()):
        v = 100.0 * (np.asarray(val, dtype=float) / est - 1.0)
        ax.plot(v, y, ls="none", marker="D^vs"[j % 4], color="k", mfc="none" if j else "k", label=label)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_yticks(y, list(gains))
    ax.invert_yaxis()
    ax.set_xlabel("per cent of the estimate with the stored parameters (%)")
    ax.legend(fontsize=8, loc="best")
    return fig
