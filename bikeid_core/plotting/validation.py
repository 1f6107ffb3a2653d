"""Figures of the method study (``bikeid validate`` and the chapter "Which method to trust").

Arrays in, figure out, no computation: the numbers come from
:mod:`bikeid_core.design.validation`. The figures are :class:`matplotlib.figure.Figure` objects
made without pyplot (a command-line run needs no display).
"""
from __future__ import annotations

import numpy as np

__all__ = ["remnant_figure", "estimates_figure", "bias_figure", "coverage_figure", "window_figure", "bound_figure",
           "METHOD_STYLE"]

#: Colour and marker per method.
METHOD_STYLE = {"two-stage": {"color": "tab:orange", "marker": "s"},
                "direct": {"color": "tab:blue", "marker": "o"},
                "whittle": {"color": "tab:green", "marker": "D"}}


def _style(method, i):
    return METHOD_STYLE.get(method, {"color": f"C{i + 2}", "marker": "^"})


def remnant_figure(f, psd_a, psd_b, coh_a, coh_b, labels=("run 105", "synthetic"), f_max: float = 6.0):
    """Roll and steer remnant spectra and their coherence, two records side by side.

    Parameters
    ----------
    f : array_like, shape (n_f,)
        Frequency (Hz).
    psd_a, psd_b : array_like, shape (n_f, 2)
        Roll and steer remnant PSDs (rad^2/Hz) of the two records.
    coh_a, coh_b : array_like, shape (n_f,)
        Squared roll-steer coherence of the two records.
    labels : (str, str), optional
        Legend labels.
    f_max : float, optional
        Upper frequency shown (Hz).

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> f = np.linspace(0, 10, 11); p = np.ones((11, 2))
    >>> len(remnant_figure(f, p, p, np.ones(11), np.ones(11)).axes)
    3
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 3.4), layout="constrained")
    axes = fig.subplots(1, 3)
    f = np.asarray(f, dtype=float)
    sel = (f > 0) & (f <= f_max)
    for j, name in enumerate(("roll", "steer")):
        axes[j].semilogy(f[sel], np.asarray(psd_a)[sel, j], color="k", label=labels[0])
        axes[j].semilogy(f[sel], np.asarray(psd_b)[sel, j], color="tab:blue", ls="--", label=labels[1])
        axes[j].set_title(f"{name} remnant", fontsize=10)
        axes[j].set_xlabel("frequency (Hz)")
    axes[0].set_ylabel("PSD (rad$^2$/Hz)")
    axes[0].legend(fontsize=8)
    axes[2].plot(f[sel], np.asarray(coh_a)[sel], color="k")
    axes[2].plot(f[sel], np.asarray(coh_b)[sel], color="tab:blue", ls="--")
    axes[2].set_ylim(0, 1)
    axes[2].set_title("roll-steer coherence$^2$", fontsize=10)
    axes[2].set_xlabel("frequency (Hz)")
    return fig


def estimates_figure(gains, truth: dict, estimates: dict, intervals: dict, title: str = ""):
    """Each run's estimate and 95 % interval per gain and method, with the truth.

    Parameters
    ----------
    gains : sequence of str
        Gain names (one panel each).
    truth : dict
        Gain -> true value.
    estimates : dict
        Method -> gain -> array of estimates, shape (n_runs,) (NaN for a failed run).
    intervals : dict
        Method -> gain -> array of [low, high], shape (n_runs, 2) (NaN where none).
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = estimates_figure(["k"], {"k": 1.0}, {"m": {"k": np.array([1.1, 0.9])}},
    ...                        {"m": {"k": np.array([[1.0, 1.2], [0.8, 1.0]])}})
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    gains = list(gains)
    fig = Figure(figsize=(8.0, 2.0 + 1.6 * len(gains)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(gains), 1, sharex=True))
    methods = list(estimates)
    width = 0.6 / max(len(methods), 1)
    for ax, g in zip(axes, gains):
        for i, m in enumerate(methods):
            est = np.asarray(estimates[m][g], dtype=float)
            iv = np.asarray(intervals[m][g], dtype=float).reshape(-1, 2)
            x = np.arange(est.size) + (i - (len(methods) - 1) / 2) * width
            st = _style(m, i)
            ax.errorbar(x, est, yerr=np.abs(np.vstack([est - iv[:, 0], iv[:, 1] - est])), fmt=st["marker"],
                        color=st["color"], ms=4, capsize=2, lw=1, label=m)
        ax.axhline(truth[g], color="k", lw=1, ls="--", label="truth")
        ax.set_ylabel(g)
    axes[0].legend(loc="best", fontsize=8, ncol=len(methods) + 1)
    axes[-1].set_xlabel("synthetic run")
    if title:
        fig.suptitle(title)
    return fig


def bias_figure(gains, speeds, bias: dict, bias_se: dict, axes=None, title: str = ""):
    """Bias (percent of the truth) against speed per gain, one line per method, with error bars.

    Parameters
    ----------
    gains : sequence of str
        Gain names (one panel each).
    speeds : array_like, shape (n_v,)
        Speeds (m/s).
    bias, bias_se : dict
        Label (e.g. method and remnant kind) -> gain -> array, shape (n_v,) (percent; NaN
        where none). The error bars are +/- 2 standard errors. A label containing "output" is
        drawn dashed, one containing "noise-free" dotted.
    axes : sequence of matplotlib.axes.Axes, optional
        One per gain; default a new figure's.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = bias_figure(["k"], [2.2, 3.2], {"direct": {"k": [0.1, 0.2]}}, {"direct": {"k": [0.1, 0.1]}})
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    gains = list(gains)
    if axes is None:
        fig = Figure(figsize=(8.0, 5.5), layout="constrained")
        axes = fig.subplots(2, (len(gains) + 1) // 2, sharex=True).ravel() if len(gains) > 1 else [fig.subplots()]
    else:
        fig = axes[0].figure
    v = np.asarray(speeds, dtype=float)
    labels = list(bias)
    for ax, g in zip(axes, gains):
        for i, lab in enumerate(labels):
            m = lab.split(" ")[0]
            st = _style(m, i)
            ls = "--" if "output" in lab else (":" if "noise-free" in lab else "-")
            dx = (i - (len(labels) - 1) / 2) * 0.06
            ax.errorbar(v + dx, np.asarray(bias[lab][g], dtype=float),
                        yerr=2 * np.asarray(bias_se[lab][g], dtype=float), color=st["color"],
                        marker=st["marker"], ms=4, lw=1, ls=ls, capsize=2, label=lab)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(g, fontsize=10)
        ax.set_ylabel("bias (%)")
    for ax in list(axes)[-2:]:
        ax.set_xlabel("speed (m/s)")
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig


def coverage_figure(speeds, coverage: dict, band: dict, nominal: float = 0.95, ax=None, title: str = ""):
    """Coverage of the 95 % intervals against speed with its Clopper-Pearson band.

    Parameters
    ----------
    speeds : array_like, shape (n_v,)
        Speeds (m/s).
    coverage : dict
        Label -> array, shape (n_v,) (fractions).
    band : dict
        Label -> array of [low, high], shape (n_v, 2) (the Clopper-Pearson 95 % interval).
    nominal : float, optional
        Nominal coverage (drawn as a line).
    ax : matplotlib.axes.Axes, optional
        Default a new figure's.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = coverage_figure([2.2, 3.2], {"direct": [0.9, 1.0]}, {"direct": [[0.6, 1.0], [0.7, 1.0]]})
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    if ax is None:
        fig = Figure(figsize=(7.0, 3.8), layout="constrained")
        ax = fig.subplots()
    else:
        fig = ax.figure
    v = np.asarray(speeds, dtype=float)
    for i, lab in enumerate(coverage):
        st = _style(lab.split(" ")[0], i)
        ls = "--" if "output" in lab else "-"
        b = np.asarray(band[lab], dtype=float).reshape(-1, 2)
        ax.fill_between(v, b[:, 0], b[:, 1], color=st["color"], alpha=0.12 if ls == "-" else 0.06)
        ax.plot(v, np.asarray(coverage[lab], dtype=float), color=st["color"], marker=st["marker"], ls=ls, label=lab)
    ax.axhline(nominal, color="k", lw=0.8, ls=":")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("coverage of the truth")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return fig


def window_figure(speeds, outside: dict, bias_true: dict, bias_cut: dict, bias_pipeline: dict, gains):
    """The FIR window's share of the true impulse response and the bias it causes, per speed.

    Parameters
    ----------
    speeds : array_like, shape (n_v,)
        Speeds (m/s).
    outside : dict
        ``"roll"``, ``"steer"`` -> array (n_v,): fraction of the true impulse response's energy
        outside the window.
    bias_true, bias_cut, bias_pipeline : dict
        Gain -> array (n_v,): bias (percent) of the parametric stage fitted to the true
        response, to the window-cut true response, and of the whole two-stage chain (noise-free).
    gains : sequence of str
        Gains shown.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = window_figure([2.2], {"roll": [0.2], "steer": [0.3]}, {"k": [0.0]}, {"k": [5.0]}, {"k": [6.0]}, ["k"])
    >>> len(fig.axes)
    2
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 3.8), layout="constrained")
    a, b = fig.subplots(1, 2)
    v = np.asarray(speeds, dtype=float)
    for key, mk in (("roll", "o"), ("steer", "s")):
        a.plot(v, 100 * np.asarray(outside[key], dtype=float), marker=mk, label=key)
    a.set_xlabel("speed (m/s)")
    a.set_ylabel("energy outside the FIR window (%)")
    a.legend(fontsize=8)
    for i, g in enumerate(gains):
        c = f"C{i}"
        b.plot(v, np.asarray(bias_pipeline[g], dtype=float), color=c, marker="o", lw=1.5, label=f"{g}: two-stage")
        b.plot(v, np.asarray(bias_cut[g], dtype=float), color=c, marker="x", ls="--", lw=1, label=f"{g}: cut response")
        b.plot(v, np.asarray(bias_true[g], dtype=float), color=c, ls=":", lw=1)
    b.axhline(0.0, color="k", lw=0.8)
    b.set_xlabel("speed (m/s)")
    b.set_ylabel("noise-free bias (%)")
    b.legend(fontsize=7, ncol=2)
    return fig


def bound_figure(gains, speeds, sd: dict, bound: dict, title: str = ""):
    """Each method's standard deviation against the Cramér–Rao bound per speed, one panel per gain.

    Parameters
    ----------
    gains : sequence of str
        Gain names (one panel each).
    speeds : array_like, shape (n_v,)
        Speeds (m/s).
    sd : dict
        Method -> gain -> array, shape (n_v,): the estimates' standard deviation (percent of the
        truth; NaN where none).
    bound : dict
        Gain -> array, shape (n_v,): the bound's standard deviation (percent of the truth), drawn
        as a black line.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> fig = bound_figure(["k"], [2.2, 3.2], {"direct": {"k": [3.0, 2.0]}}, {"k": [1.0, 1.0]})
    >>> len(fig.axes)
    1
    """
    from matplotlib.figure import Figure

    gains = list(gains)
    fig = Figure(figsize=(8.0, 5.5), layout="constrained")
    axes = fig.subplots(2, (len(gains) + 1) // 2, sharex=True).ravel() if len(gains) > 1 else [fig.subplots()]
    v = np.asarray(speeds, dtype=float)
    for ax, g in zip(axes, gains):
        ax.semilogy(v, np.asarray(bound[g], dtype=float), color="k", lw=2, label="Cramér–Rao bound")
        for i, m in enumerate(sd):
            st = _style(m, i)
            ax.semilogy(v, np.asarray(sd[m][g], dtype=float), color=st["color"], marker=st["marker"], ms=4, lw=1,
                        label=m)
        ax.set_title(g, fontsize=10)
        ax.set_ylabel("standard deviation (% of truth)")
    for ax in list(axes)[-2:]:
        ax.set_xlabel("speed (m/s)")
    axes[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    return fig
