"""Figures of the speed-dependence chapter (no computation: arrays in, axes out)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_gains_vs_speed", "plot_closed_loop_vs_speed", "plot_lqr_weights"]

_LABELS = {"k_phi_p": (r"$k_{\phi p}$", "N m/rad"), "k_phi_d": (r"$k_{\phi d}$", "N m s/rad"),
           "k_delta_i": (r"$k_{\delta i}$", "N m/(rad s)"), "k_delta_d": (r"$k_{\delta d}$", "N m s/rad")}


def plot_gains_vs_speed(v, gains: dict, v_fit=None, fits: dict | None = None, extra: dict | None = None,
                        axes=None):
    """Each gain against speed: published runs, fitted model, extra points (thesis, run 105).

    Parameters
    ----------
    v : array_like, shape (n,)
        Run speeds (m/s).
    gains : dict
        Gain name -> array (n,) of published gains.
    v_fit : array_like, shape (m,), optional
        Speeds of the fitted curves (m/s).
    fits : dict, optional
        Gain name -> (curve (m,), lower (m,), upper (m,)) or (curve, None, None).
    extra : dict, optional
        Label -> {"v": speeds, gain name: values} for additional markers.
    axes : array of Axes, optional
        Four axes.

    Returns
    -------
    ndarray of matplotlib Axes, shape (2, 2)
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 2, figsize=(8.0, 6.0), sharex=True)
    axes = np.asarray(axes)
    markers = ["s", "D", "^", "v"]
    for ax, name in zip(axes.ravel(), gains):
        ax.plot(v, gains[name], "o", color="C0", label="Schwab et al. (2013)")
        if fits and name in fits:
            curve, lo, hi = fits[name]
            ax.plot(v_fit, curve, "-", color="C0", lw=1.2, label="fitted model")
            if lo is not None:
                ax.fill_between(v_fit, lo, hi, color="C0", alpha=0.15, lw=0)
        for i, (label, pts) in enumerate((extra or {}).items()):
            if name in pts:
                ax.plot(pts["v"], pts[name], markers[i % 4], color=f"C{i + 1}", label=label)
        sym, unit = _LABELS.get(name, (name, ""))
        ax.set_ylabel(f"{sym} ({unit})")
    for ax in axes[-1]:
        ax.set_xlabel("forward speed v (m/s)")
    axes.ravel()[0].legend(fontsize=8)
    return axes


def plot_closed_loop_vs_speed(v_runs, poles: list, delay_margin, v_open, eig_open, axes=None):
    """Real parts of the closed-loop poles and delay margin against speed.

    Parameters
    ----------
    v_runs : array_like, shape (n,)
        Run speeds (m/s).
    poles : list of ndarray
        Closed-loop poles of each run (1/s).
    delay_margin : array_like, shape (n,)
        Delay margins (s).
    v_open : array_like, shape (m,)
        Speeds of the open-loop eigenvalues (m/s).
    eig_open : ndarray, shape (m, 4)
        Open-loop eigenvalues (1/s).
    axes : sequence of two Axes, optional

    Returns
    -------
    tuple of matplotlib Axes
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(1, 2, figsize=(9.0, 3.8))
    ax0, ax1 = axes
    eig_open = np.asarray(eig_open)
    for j in range(eig_open.shape[1]):
        ax0.plot(v_open, eig_open[:, j].real, "-", color="0.6", lw=1, label="bicycle without rider" if j == 0 else None)
    for i, (vk, p) in enumerate(zip(v_runs, poles)):
        p = np.asarray(p)
        keep = p.real > -15.0
        ax0.plot(np.full(keep.sum(), vk), p.real[keep], ".", color="C0", label="closed loop (runs)" if i == 0 else None)
    ax0.axhline(0.0, color="k", lw=0.8)
    ax0.set_xlabel("forward speed v (m/s)")
    ax0.set_ylabel("real part of eigenvalue (1/s)")
    ax0.set_ylim(-15.0, 8.0)
    ax0.legend(fontsize=8)
    ax1.plot(v_runs, 1e3 * np.asarray(delay_margin), "o", color="C1")
    ax1.set_xlabel("forward speed v (m/s)")
    ax1.set_ylabel("delay margin (ms)")
    return ax0, ax1


def plot_lqr_weights(v, log10_q: dict, determined: dict, ax=None):
    """Fitted LQR weights (log10 q per state) against speed; open markers: not determined.

    Parameters
    ----------
    v : array_like, shape (n,)
        Run speeds (m/s).
    log10_q : dict
        State name -> array (n,) of log10 weights.
    determined : dict
        State name -> array (n,) of bool.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(7.0, 4.0))
    v = np.asarray(v)
    for i, (name, q) in enumerate(log10_q.items()):
        q, d = np.asarray(q), np.asarray(determined[name], dtype=bool)
        ax.plot(v[d], q[d], "o", color=f"C{i}", label=f"$q$ {name}")
        ax.plot(v[~d], q[~d], "o", mfc="none", color=f"C{i}")
    ax.set_xlabel("forward speed v (m/s)")
    ax.set_ylabel(r"$\log_{10} q$ (relative to $r$ = 1 (N m)$^{-2}$)")
    ax.legend(fontsize=8, ncol=3)
    return ax
