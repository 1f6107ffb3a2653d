"""Figure helpers for the perturbator chapter (no computation here).

Every function takes precomputed arrays or result objects of
:mod:`bikeid_core.mechanics.perturbators` and returns the matplotlib axes it drew on.
"""
from __future__ import annotations

import numpy as np

__all__ = ["motion", "force_power", "zero_gain_map", "crest_comparison"]


def motion(t, x, x_label: str, thesis_max: float | None = None, ax=None, label: str = "ours",
           t_max: float | None = None):
    """Perturbator coordinate against time (Figs 6-4, 6-7, 6-10).

    Parameters
    ----------
    t : array_like, shape (N,)
        Time [s].
    x : array_like, shape (N,)
        Perturbator coordinate (unit in ``x_label``).
    x_label : str
        Y-axis label with unit.
    thesis_max : float, optional
        Thesis peak value, drawn as dashed lines at +/- ``thesis_max``.
    ax : Axes, optional
        Axes to draw on; created when omitted.
    label : str
        Legend label of the curve.
    t_max : float, optional
        Right end of the time axis [s] (default: the whole record).

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = motion(np.arange(4.0), np.zeros(4), "u [m]", thesis_max=0.1)
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 2.6))
    ax.plot(t, x, lw=0.8, label=label)
    if thesis_max is not None:
        for s in (1, -1):
            ax.axhline(s * thesis_max, color="k", ls="--", lw=0.8, label="thesis max" if s == 1 else None)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(x_label)
    ax.set_xlim(t[0], t[-1] if t_max is None else t_max)
    _legend_above(ax)
    return ax


def force_power(t, f_x, P_x, f_label: str, thesis_max: tuple | None = None, axes=None,
                P_label: str = "power $P_x$ [W]", t_max: float | None = None):
    """Actuator force/torque and power against time (Figs 6-5, 6-8, 6-11).

    Parameters
    ----------
    t : array_like, shape (N,)
        Time [s].
    f_x, P_x : array_like, shape (N,)
        Force or torque (unit in ``f_label``) and power [W].
    f_label : str
        Y-axis label of the force panel with unit.
    thesis_max : (float, float), optional
        Thesis peak force and power, drawn as dashed lines.
    axes : sequence of two Axes, optional
        Created when omitted.
    P_label : str
        Y-axis label of the power panel.
    t_max : float, optional
        Right end of the time axis [s] (default: the whole record).

    Returns
    -------
    tuple of two Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> a = force_power(np.arange(4.0), np.zeros(4), np.zeros(4), "f [N]", (1.0, 1.0))
    >>> len(a)
    2
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 4.2))
    for ax, y, lab, k in ((axes[0], f_x, f_label, 0), (axes[1], P_x, P_label, 1)):
        ax.plot(t, y, lw=0.8, label="ours")
        if thesis_max is not None:
            for s in (1, -1):
                ax.axhline(s * thesis_max[k], color="k", ls="--", lw=0.8, label="thesis max" if s == 1 else None)
        ax.set_ylabel(lab)
    _legend_above(axes[0])
    axes[1].set_xlabel("time $t$ [s]")
    axes[1].set_xlim(t[0], t[-1] if t_max is None else t_max)
    return axes[0], axes[1]


def zero_gain_map(zm, ax=None, f_max: float = 6.0):
    """Zero-gain frequency of the swing over ``(r, h)`` with the two constraints (Fig 6-3).

    Parameters
    ----------
    zm : ZeroGainMap
        From :func:`bikeid_core.mechanics.perturbators.zero_gain_map`.
    ax : Axes, optional
        Created when omitted.
    f_max : float
        Upper end of the colour scale [Hz].

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from bikeid_core.mechanics.perturbators import zero_gain_map as zgm
    >>> ax = zero_gain_map(zgm(n=21))
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 5.0))
    r, h = zm.r[0], zm.h[:, 0]
    levels = np.linspace(0.0, f_max, 25)
    cs = ax.contourf(zm.r, zm.h, np.clip(zm.f0, 0, f_max), levels=levels, cmap="viridis")
    plt.colorbar(cs, ax=ax, label="zero-gain frequency $\\omega_0/2\\pi$ [Hz]")
    ax.contour(zm.r, zm.h, zm.f0, levels=list(zm.band), colors="w", linewidths=1.2, linestyles=["--", "-"])
    ax.plot(r, np.sqrt(2) * r, "k-", lw=1, label="$2r = \\sqrt{2}h$ (zero-gain constraint)")
    ax.plot(r, r, "k:", lw=1, label="$r = h$ (geometrical constraint)")
    ax.set_xlim(0, r[-1])
    ax.set_ylim(0, h[-1])
    ax.set_xlabel("swing arm $r$ [m]")
    ax.set_ylabel("hinge height $h$ [m]")
    ax.legend(loc="lower right", fontsize=8)
    return ax


def crest_comparison(t, x_before, x_after, x_label: str, ax=None, t_max: float | None = None):
    """Displacement of the signal crested on ``w`` and on the displacement (section 7-6).

    Parameters
    ----------
    t : array_like, shape (N,)
        Time [s].
    x_before, x_after : array_like, shape (N,)
        Displacement for the ``w``-crested and the displacement-crested signal.
    x_label : str
        Y-axis label with unit.
    ax : Axes, optional
        Created when omitted.
    t_max : float, optional
        Right end of the time axis [s] (default: the whole record).

    Returns
    -------
    Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = crest_comparison(np.arange(3.0), np.zeros(3), np.ones(3), "u [m]")
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 2.8))
    ax.plot(t, x_before, lw=0.8, label="crested on $w$")
    ax.plot(t, x_after, lw=0.8, label="crested on $u$")
    for y, c in ((np.max(np.abs(x_before)), "C0"), (np.max(np.abs(x_after)), "C1")):
        ax.axhline(y, color=c, ls="--", lw=0.8)
        ax.axhline(-y, color=c, ls="--", lw=0.8)
    ax.set_xlabel("time $t$ [s]")
    ax.set_ylabel(x_label)
    ax.set_xlim(t[0], t[-1] if t_max is None else t_max)
    _legend_above(ax)
    return ax


# --------------------------------------------------------------------------- private


def _legend_above(ax):
    """Legend in one row above the axes, clear of the data."""
    ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize=8, borderaxespad=0.2)
