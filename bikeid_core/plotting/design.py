"""Figure helpers for the experiment-design chapter and Appendix B (no computation).

Each helper draws given arrays on given (or new) axes and returns the axes.
"""
from __future__ import annotations

import numpy as np

__all__ = [
    "GAIN_LABELS",
    "plot_sensitivities",
    "plot_input_spectrum",
    "plot_time_signal",
    "plot_simulation",
    "plot_bode_lines",
    "plot_signal_gallery",
    "plot_monte_carlo",
    "plot_noise_model",
]

#: LaTeX labels of the eight gains.
GAIN_LABELS = {
    "k_phi_p": r"$k_{\phi p}$", "k_phi_i": r"$k_{\phi i}$", "k_phi_d": r"$k_{\phi d}$",
    "k_phi_dd": r"$k_{\phi dd}$", "k_delta_p": r"$k_{\delta p}$", "k_delta_i": r"$k_{\delta i}$",
    "k_delta_d": r"$k_{\delta d}$", "k_delta_dd": r"$k_{\delta dd}$",
}


def _ax(ax):
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots()
    return ax


def plot_sensitivities(f_hz, dG2, names, band=(0.2, 4.0), lines_hz=None, title="", ax=None,
                       dynamic_range=None):
    """Squared sensitivities ``|dG/dtheta|^2`` versus frequency (Figs 5-2 to 5-4).

    Parameters
    ----------
    f_hz : ndarray, shape (n,)
        Frequencies (Hz).
    dG2 : ndarray, shape (p, n)
        Squared (normalised) sensitivities.
    names : sequence of str
        Gain names (rows of ``dG2``).
    band : (float, float)
        Band to shade (Hz), eq 5-9.
    lines_hz : ndarray, optional
        Excited frequencies to mark.
    title : str
        Axes title.
    ax : matplotlib.axes.Axes, optional
    dynamic_range : float, optional
        If given, the lower y limit is ``dynamic_range * max(dG2)`` (e.g. 1e-6: six decades).

    Returns
    -------
    matplotlib.axes.Axes

    Examples
    --------
    >>> ax = plot_sensitivities(np.array([1.0, 2.0]), np.array([[1.0, 4.0]]), ["k_phi_p"], dynamic_range=1e-2)
    >>> float(ax.get_ylim()[0])
    0.04
    """
    ax = _ax(ax)
    for row, name in zip(dG2, names):
        ax.loglog(f_hz, row, label=GAIN_LABELS.get(name, name))
    ax.axvspan(*band, color="0.85", zorder=0, label=f"{band[0]}–{band[1]} Hz")
    if lines_hz is not None:
        for f in lines_hz:
            ax.axvline(f, color="0.5", lw=0.5, ls=":")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"$|\theta\,\partial G_\delta/\partial\theta|^2$ (rad$^2$/(N m)$^2$)")
    ax.set_title(title)
    ax.legend(fontsize=8, ncol=2)
    if dynamic_range is not None:
        ax.set_ylim(np.max(dG2) * dynamic_range, None)
    return ax


def plot_input_spectrum(f_lines, power, f_max=6.0, ax=None):
    """Auto spectrum of the multisine at its lines (Fig 5-5).

    Parameters
    ----------
    f_lines : ndarray, shape (m,)
        Excited frequencies (Hz).
    power : ndarray, shape (m,)
        Power per line (e.g. one-sided ``a^2 / 2``, (N m)^2).
    f_max : float
        Upper axis limit (Hz).
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _ax(ax)
    ax.stem(f_lines, power, basefmt=" ")
    ax.set_xlim(0, f_max)
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"power per line, $a_k^2/2$ ((N m)$^2$)")
    return ax


def plot_time_signal(t, w, limit=None, ylabel="w (N m)", ax=None):
    """A time signal with optional ``±limit`` lines (Fig 5-6).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time (s).
    w : ndarray, shape (N,)
        Signal.
    limit : float, optional
        Draw horizontal lines at ``±limit``.
    ylabel : str
        Axis label with unit.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _ax(ax)
    ax.plot(t, w, lw=0.6)
    if limit is not None:
        ax.axhline(limit, color="C3", lw=0.8, ls="--")
        ax.axhline(-limit, color="C3", lw=0.8, ls="--")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(ylabel)
    return ax


def plot_simulation(t, phi, delta, w, phi_det=None, delta_det=None, axes=None):
    """Roll, steer and input of a simulated experiment (Fig 5-7).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time (s).
    phi, delta : ndarray, shape (N,)
        Simulated roll and steer angle with noise (rad).
    w : ndarray, shape (N,)
        Input (N m).
    phi_det, delta_det : ndarray, optional
        Noise-free parts (rad).
    axes : sequence of 3 matplotlib.axes.Axes, optional

    Returns
    -------
    ndarray of matplotlib.axes.Axes, shape (3,)
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6))
    for ax, y, y0, lab in zip(axes[:2], (phi, delta), (phi_det, delta_det), (r"$\phi$ (rad)", r"$\delta$ (rad)")):
        ax.plot(t, y, lw=0.5, label="with noise")
        if y0 is not None:
            ax.plot(t, y0, lw=0.8, label="noise-free")
        ax.set_ylabel(lab)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[2].plot(t, w, lw=0.5, color="C2")
    axes[2].set_ylabel("w (N m)")
    axes[2].set_xlabel("time (s)")
    return np.asarray(axes)


def plot_bode_lines(f_grid, G_grid, f_lines, G_hat, ylabel="G", axes=None):
    """Bode plot of the true response and the estimate at the excited lines (Figs 5-8, 5-9).

    Parameters
    ----------
    f_grid : ndarray, shape (n,)
        Dense frequency grid (Hz).
    G_grid : ndarray, shape (n,), complex
        True response on the grid.
    f_lines : ndarray, shape (m,)
        Excited frequencies (Hz).
    G_hat : ndarray, shape (m,), complex
        Estimate at the lines.
    ylabel : str
        Magnitude label with unit.
    axes : sequence of 2 matplotlib.axes.Axes, optional

    Returns
    -------
    ndarray of matplotlib.axes.Axes, shape (2,)
    """
    import matplotlib.pyplot as plt

    if axes is None:
        _, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    axes[0].loglog(f_grid, np.abs(G_grid), label=r"true $G_0$")
    axes[0].loglog(f_lines, np.abs(G_hat), "o", label=r"estimate $\hat G_N$ (eq 5-1)")
    axes[0].set_ylabel(ylabel)
    axes[0].legend(fontsize=8)
    axes[1].semilogx(f_grid, np.degrees(np.unwrap(np.angle(G_grid))))
    ph_grid = np.degrees(np.unwrap(np.angle(G_grid)))
    ph_hat = np.degrees(np.angle(G_hat))
    # put the estimated phase on the same branch as the true curve
    ref = np.interp(f_lines, f_grid, ph_grid)
    ph_hat = ph_hat + 360.0 * np.round((ref - ph_hat) / 360.0)
    axes[1].semilogx(f_lines, ph_hat, "o")
    axes[1].set_ylabel("phase (deg)")
    axes[1].set_xlabel("frequency (Hz)")
    return np.asarray(axes)


def plot_signal_gallery(t, signals_dict, t_max=20.0, axes=None):
    """The four Appendix B signals over the first ``t_max`` seconds (Fig B-1).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Time (s).
    signals_dict : dict[str, ndarray]
        Name -> unit-rms signal.
    t_max : float
        Shown time span (s).
    axes : sequence of matplotlib.axes.Axes, optional

    Returns
    -------
    ndarray of matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    n = len(signals_dict)
    if axes is None:
        _, axes = plt.subplots(n, 1, sharex=True, figsize=(7, 1.6 * n + 1))
    sel = t <= t_max
    for ax, (name, x) in zip(axes, signals_dict.items()):
        ax.plot(t[sel], x[sel], lw=0.6)
        ax.set_ylabel("u (rms = 1)")
        ax.set_title(name, fontsize=9, loc="left")
    axes[-1].set_xlabel("time (s)")
    return np.asarray(axes)


def plot_monte_carlo(errors, predicted_sem, names, axes=None):
    """Histograms of Monte Carlo estimation errors against the predicted normal density.

    Parameters
    ----------
    errors : ndarray, shape (n_runs, p)
        ``theta_hat - theta_0`` (gain units).
    predicted_sem : ndarray, shape (p,)
        Predicted standard errors (gain units).
    names : sequence of str
        Gain names.
    axes : sequence of p matplotlib.axes.Axes, optional

    Returns
    -------
    ndarray of matplotlib.axes.Axes
    """
    import matplotlib.pyplot as plt

    p = len(names)
    if axes is None:
        _, axes = plt.subplots(1, p, figsize=(2.2 * p, 2.6))
    axes = np.atleast_1d(axes)
    for j, (ax, name) in enumerate(zip(axes, names)):
        s = predicted_sem[j]
        ax.hist(errors[:, j], bins=20, density=True, alpha=0.6)
        x = np.linspace(-4 * s, 4 * s, 200)
        ax.plot(x, np.exp(-0.5 * (x / s) ** 2) / (s * np.sqrt(2 * np.pi)), "C3", lw=1)
        ax.set_xlabel(GAIN_LABELS.get(name, name) + " error")
        ax.set_yticks([])
    axes[0].set_ylabel("density")
    return axes


def plot_noise_model(f_hz, S, labels, band=(0.2, 4.0), lines_hz=None, ax=None):
    """Noise (remnant) PSDs versus frequency.

    Parameters
    ----------
    f_hz : ndarray, shape (n,)
        Frequencies (Hz).
    S : sequence of ndarray, each shape (n,)
        One-sided PSDs (rad^2/Hz).
    labels : sequence of str
        Legend entries.
    band : (float, float)
        Band to shade (Hz).
    lines_hz : ndarray, optional
        Excited frequencies to mark.
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    ax = _ax(ax)
    for Si, lab in zip(S, labels):
        ax.loglog(f_hz, Si, label=lab)
    ax.axvspan(*band, color="0.9", zorder=0)
    if lines_hz is not None:
        for f in lines_hz:
            ax.axvline(f, color="0.5", lw=0.5, ls=":")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(r"PSD (rad$^2$/Hz)")
    ax.legend(fontsize=8)
    return ax
