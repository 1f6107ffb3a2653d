"""Figure helpers for the system-description chapter (no computation: arrays in, axes out)."""
from __future__ import annotations

import numpy as np

from bikeid_core.unavailable import needs_data

__all__ = ["eigenvalues_vs_speed", "closed_loop_responses", "steer_into_fall"]


@needs_data
def eigenvalues_vs_speed(v, ev, v_w=None, v_c=None, ax=None, title=None, ylim=None):
    """Real and imaginary parts of the eigenvalues against speed (thesis Fig 2-2).

    Handed the stand-in of a missing run (e.g. the eigenvalues of a bicycle that needs it),
    it returns the stand-in.

    Parameters
    ----------
    v : ndarray, shape (n_v,)
        Speeds (m/s).
    ev : ndarray, shape (n_v, n), complex
        Eigenvalues (1/s).
    v_w, v_c : float, optional
        Weave and capsize speeds (m/s), drawn as vertical lines.
    ax : matplotlib Axes, optional
    title : str, optional
    ylim : tuple of float, optional
        Limits of the eigenvalue axis (1/s).

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = eigenvalues_vs_speed(np.arange(3.0), np.ones((3, 4)) * (1 + 1j), ylim=(-2, 2))
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    v = np.asarray(v)
    ev = np.asarray(ev)
    vv = np.repeat(v[:, None], ev.shape[1], axis=1)
    ax.plot(vv.ravel(), ev.real.ravel(), ".", ms=2.5, color="C0", label="real part")
    osc = np.abs(ev.imag) > 1e-9
    ax.plot(vv[osc], np.abs(ev.imag[osc]), ".", ms=2.5, color="C1", label="|imaginary part|")
    for speed, name in ((v_w, "$v_w$"), (v_c, "$v_c$")):
        if speed is not None and v.min() <= speed <= v.max():
            ax.axvline(speed, color="0.4", lw=0.8, ls="--")
            ax.annotate(name, (speed, 1.0), xycoords=("data", "axes fraction"), ha="left", va="top")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("forward speed $v$ (m/s)")
    ax.set_ylabel(r"eigenvalue $\lambda$ (1/s)")
    ax.set_xlim(v.min(), v.max())
    if title:
        ax.set_title(title)
    if ylim is not None:
        ax.set_ylim(*ylim)
    ax.legend(loc="lower left", markerscale=4)
    return ax


def closed_loop_responses(t, responses: dict, axes=None, ylabels=None, legend_loc="lower right"):
    """Stacked time responses, one row per output (phi, delta, T_delta_u).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time (s).
    responses : dict[str, ndarray]
        Label -> array of shape (n, n_outputs).
    axes : sequence of matplotlib Axes, optional
        One per output.
    ylabels : sequence of str, optional
        Axis labels with units.
    legend_loc : str, optional
        Legend location in the first panel.

    Returns
    -------
    ndarray of matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> axes = closed_loop_responses(np.arange(3.0), {"a": np.zeros((3, 3))})
    """
    import matplotlib.pyplot as plt

    n_out = next(iter(responses.values())).shape[1]
    if axes is None:
        _, axes = plt.subplots(n_out, 1, sharex=True, figsize=(7.0, 1.9 * n_out + 0.6))
    axes = np.atleast_1d(axes)
    for label, y in responses.items():
        for j, ax in enumerate(axes):
            ax.plot(t, y[:, j], label=label)
    if ylabels is not None:
        for ax, lab in zip(axes, ylabels):
            ax.set_ylabel(lab)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(loc=legend_loc, fontsize="small")
    return axes


def steer_into_fall(t, a_steer, a_rate, x_p=None, y_p=None, axes=None):
    """Lateral acceleration of eq 2-6 split into steer-angle and steer-rate terms; optional path.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time (s).
    a_steer, a_rate : ndarray, shape (n,)
        The two terms of eq 2-6 (m/s^2).
    x_p, y_p : ndarray, shape (n,), optional
        Rear contact path (m), drawn in a second panel.
    axes : sequence of matplotlib Axes, optional

    Returns
    -------
    ndarray of matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> axes = steer_into_fall(np.arange(3.0), np.zeros(3), np.zeros(3))
    """
    import matplotlib.pyplot as plt

    n_panels = 1 if x_p is None else 2
    if axes is None:
        _, axes = plt.subplots(1, n_panels, figsize=(7.0, 3.0))
    axes = np.atleast_1d(axes)
    ax = axes[0]
    ax.plot(t, a_steer, label=r"$(v^2/w)\,\delta\cos\lambda$")
    ax.plot(t, a_rate, label=r"$(vc/w)\,\dot\delta\cos\lambda$")
    ax.plot(t, a_steer + a_rate, "k", lw=0.8, label="sum")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(r"$\ddot y_p'$ (m/s$^2$)")
    ax.legend(loc="upper right")
    if x_p is not None:
        axes[1].plot(x_p, 1e3 * np.asarray(y_p))
        axes[1].set_xlabel("$x_p$ (m)")
        axes[1].set_ylabel("$y_p$ (mm)")
    return axes
