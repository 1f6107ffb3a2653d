"""Figure helpers for the experimental-data and FIR chapters (arrays in, axes out).

No computation here: the callers pass signals computed by :mod:`bikeid_core.data.loader` and
:mod:`bikeid_core.ident.fir`.
"""
from __future__ import annotations

import numpy as np

__all__ = ["run_signals", "impulse_responses", "decomposition", "scaling", "impulse_responses_by_run",
           "remnant_psd", "pulse_detail"]


def run_signals(t, roll, steer, w, axes=None, title=None):
    """Roll angle, steer angle and pull force against time (thesis Fig 3-3).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time (s).
    roll, steer : ndarray, shape (n,)
        Roll and steer angle (rad).
    w : ndarray, shape (n,)
        Pull force (N).
    axes : sequence of 3 matplotlib Axes, optional
    title : str, optional

    Returns
    -------
    ndarray of matplotlib Axes, shape (3,)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = run_signals(np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(3))
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, sharex=True, figsize=(7.0, 5.5))
    axes = np.asarray(axes)
    for ax, x, label in zip(axes, (roll, steer, w),
                            (r"roll $\phi$ (rad)", r"steer $\delta$ (rad)", r"force $w$ (N)")):
        ax.plot(t, x, lw=0.8, color="k")
        ax.set_ylabel(label)
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    return axes


def impulse_responses(tau, g_raw, g, labels=(r"$g_\phi$", r"$g_\delta$"), truth=None,
                      axes=None, title=None):
    """Raw and smoothed FIR coefficients against lag (thesis Figs 4-2..4-5).

    Parameters
    ----------
    tau : ndarray, shape (M,)
        Lags (s).
    g_raw, g : ndarray, shape (M, 2)
        Raw and smoothed/windowed coefficients (rad/(N s)); ``g_raw`` may be None.
    labels : tuple of str
        Output names.
    truth : tuple (tau_true, h_true), optional
        A known impulse response to overlay, ``h_true`` shape (n, 2).
    axes : sequence of 2 matplotlib Axes, optional
    title : str, optional

    Returns
    -------
    ndarray of matplotlib Axes, shape (2,)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = impulse_responses(np.arange(3.0), np.zeros((3, 2)), np.zeros((3, 2)))
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.0))
    axes = np.asarray(axes)
    for i, ax in enumerate(axes):
        if g_raw is not None:
            ax.plot(tau, g_raw[:, i], color="0.7", lw=0.7, label="raw")
        ax.plot(tau, g[:, i], color="k", lw=1.4, label="smoothed, windowed")
        if truth is not None:
            ax.plot(truth[0], truth[1][:, i], "--", color="C3", lw=1.2, label="true")
        ax.set_ylabel(f"{labels[i]} (rad/(N s))")
        ax.axvline(0.0, color="0.5", lw=0.6)
    axes[0].legend(loc="upper right")
    axes[-1].set_xlabel(r"lag $\tau$ (s)")
    if title:
        axes[0].set_title(title)
    return axes


def decomposition(t, y, y_fir, w, label=r"\delta", axes=None, title=None):
    """Output decomposition ``y = G w + v`` (thesis Fig 4-6).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time (s).
    y, y_fir : ndarray, shape (n,)
        Measured output and FIR model response (rad); the remnant is their difference.
    w : ndarray, shape (n,)
        Force (N).
    label : str
        LaTeX name of the output.
    axes : sequence of 4 matplotlib Axes, optional
    title : str, optional

    Returns
    -------
    ndarray of matplotlib Axes, shape (4,)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = decomposition(np.arange(3.0), np.zeros(3), np.zeros(3), np.zeros(3))
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(4, 1, sharex=True, figsize=(7.0, 7.0))
    axes = np.asarray(axes)
    series = ((y, f"${label}(t)$ (rad)"), (y_fir, rf"$\hat G_{label}(q)w$ (rad)"),
              (np.asarray(y) - np.asarray(y_fir), f"$v_{label}(t)$ (rad)"), (w, "$w$ (N)"))
    for ax, (x, lab) in zip(axes, series):
        ax.plot(t, x, lw=0.7, color="k")
        ax.set_ylabel(lab)
    lim = max(np.max(np.abs(y)), 1e-12) * 1.05
    for ax in axes[:3]:
        ax.set_ylim(-lim, lim)
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    return axes


def scaling(impulse, peak, slope, intercept, ax=None, label="run", color="k"):
    """First steer peak against net impulse, with the trend line (thesis Fig 4-17).

    Parameters
    ----------
    impulse : ndarray, shape (n_p,)
        Net impulse per pulse (N s).
    peak : ndarray, shape (n_p,)
        First output peak per pulse (rad).
    slope, intercept : float
        Trend line ``peak = slope * impulse + intercept`` (rad/(N s), rad).
    ax : matplotlib Axes, optional
    label : str
        Legend label of the points.
    color : str
        Colour.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = scaling(np.array([-1.0, -2.0]), np.array([-0.1, -0.2]), 0.1, 0.0)
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4.0))
    impulse = np.asarray(impulse)
    ax.plot(impulse, peak, "o", color=color, label=label)
    lo = min(0.0, impulse.min()) * 1.1
    hi = max(0.0, impulse.max()) * 1.1
    jj = np.linspace(lo, hi, 50)
    ax.plot(jj, slope * jj + intercept, "-", color=color, lw=0.8,
            label=f"trend: {slope:.4f} J {intercept:+.3f}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel(r"net impulse $J=\int w\,dt$ (N s)")
    ax.set_ylabel(r"first steer peak (rad)")
    ax.legend()
    return ax


def impulse_responses_by_run(curves: dict, axes=None, empty_title="no run available"):
    """Smoothed FIR models of several runs on one pair of axes (thesis Figs 4-2, 4-4, 4-5).

    Parameters
    ----------
    curves : dict of str to (ndarray, ndarray)
        ``{label: (tau, g)}`` with lags ``tau`` shape (M,) (s) and coefficients ``g``
        shape (M, 2) (roll, steer; rad/(N s)).
    axes : sequence of 2 matplotlib Axes, optional
    empty_title : str
        Title shown when ``curves`` is empty.

    Returns
    -------
    ndarray of matplotlib Axes, shape (2,)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = impulse_responses_by_run({"run 1": (np.arange(3.0), np.zeros((3, 2)))})
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 5.0))
    axes = np.asarray(axes)
    for label, (tau, g) in curves.items():
        for i in (0, 1):
            axes[i].plot(tau, g[:, i], label=label)
    if not curves:
        axes[0].set_title(empty_title)
    else:
        axes[0].legend()
    axes[0].set_ylabel(r"$g_\phi$ (rad/(N s))")
    axes[1].set_ylabel(r"$g_\delta$ (rad/(N s))")
    axes[1].set_xlabel(r"lag $\tau$ (s)")
    return axes


def remnant_psd(f=None, psd=None, ax=None, empty_title="run 105 not available"):
    """Power spectral densities of the roll and steer remnant (log-log).

    Parameters
    ----------
    f : ndarray, shape (n_f,), optional
        Frequencies (Hz); the first (0 Hz) is not drawn. None draws empty axes.
    psd : ndarray, shape (n_f, 2), optional
        PSD of ``[v_phi, v_delta]`` (rad^2/Hz).
    ax : matplotlib Axes, optional
    empty_title : str
        Title when no data is given.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> ax = remnant_psd(np.arange(4.0), np.ones((4, 2)))
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    if f is not None:
        ax.loglog(f[1:], psd[1:, 0], label=r"$v_\phi$")
        ax.loglog(f[1:], psd[1:, 1], label=r"$v_\delta$")
        ax.legend()
    else:
        ax.set_title(empty_title)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"PSD (rad$^2$/Hz)")
    return ax


def pulse_detail(t=None, w=None, steer=None, pulse=None, peak_index=None, impulse=None, peak=None,
                 before=100, after=300, axes=None, empty_title="run 105 not available"):
    """One pulse: force with its integrated area and the steer angle with its first peak (Fig 4-16).

    Parameters
    ----------
    t, w, steer : ndarray, shape (n,), optional
        Time (s), force (N), steer angle (rad); None draws empty axes.
    pulse : tuple of int
        Sample range ``(start, stop)`` of the pulse (shaded).
    peak_index : int
        Sample of the first steer peak (marked).
    impulse, peak : float
        Net impulse (N s) and first peak (rad), for the title.
    before, after : int
        Samples drawn before and after the pulse onset.
    axes : sequence of 2 matplotlib Axes, optional
    empty_title : str
        Title when no data is given.

    Returns
    -------
    ndarray of matplotlib Axes, shape (2,)

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> t = np.arange(500) / 200.0; w = np.where((t > 1) & (t < 1.1), -200.0, 0.0)
    >>> ax = pulse_detail(t, w, np.zeros(500), (200, 220), 250, -20.0, -0.1)
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7.0, 4.5))
    axes = np.asarray(axes)
    if t is not None:
        a, b = pulse
        seg = slice(max(a - before, 0), a + after)
        axes[0].plot(t[seg], w[seg], "k", lw=0.8)
        axes[0].fill_between(t[a:b], w[a:b], color="0.7")
        axes[1].plot(t[seg], steer[seg], "k", lw=0.8)
        axes[1].plot(t[peak_index], steer[peak_index], "o", color="C3")
        axes[0].set_title(f"J = {impulse:.1f} N s, first peak {peak:+.3f} rad")
    else:
        axes[0].set_title(empty_title)
    axes[0].set_ylabel("$w$ (N)")
    axes[1].set_ylabel(r"$\delta$ (rad)")
    axes[1].set_xlabel("time (s)")
    return axes
