"""Force pulses of a record: detection, statistics and the linear-scaling check.

The perturbation of the experiments is a train of short lateral pull-force pulses
(thesis section 3-2). :func:`detect_pulses` finds them (thresholds on ``|w|``),
:func:`pulse_statistics` gives their number, length, size and spacing, and
:func:`linear_scaling` checks that the first peak of the response grows linearly with the
pulse's impulse (thesis section 4-3-3, Figs 4-16 and 4-17).
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate

__all__ = ["detect_pulses", "linear_scaling", "steer_scaling", "pulse_statistics"]


def detect_pulses(w, fs: float, threshold: float = 50.0, min_gap: float = 1.0,
                  edge_threshold: float = 5.0):
    """Find force pulses and their extent.

    A pulse is a run of samples with ``|w| > threshold``; runs closer than ``min_gap``
    are merged. Its extent is widened to where ``|w|`` first drops below
    ``edge_threshold`` on either side.

    Parameters
    ----------
    w : array_like, shape (n,)
        Force (N).
    fs : float
        Sample rate (Hz).
    threshold : float, default 50.0
        Detection threshold (N).
    min_gap : float, default 1.0
        Minimum separation of distinct pulses (s).
    edge_threshold : float, default 5.0
        Level that delimits a pulse (N).

    Returns
    -------
    ndarray of int, shape (n_pulses, 2)
        ``[start, stop)`` sample indices.

    >>> w = np.zeros(1000); w[100:110] = -80.0; w[600:620] = 70.0
    >>> detect_pulses(w, fs=100.0).tolist()
    [[100, 110], [600, 620]]
    """
    w = validate.finite_array("w", w, ndim=1)
    fs = validate.positive("fs", fs, unit="Hz")
    above = np.flatnonzero(np.abs(w) > threshold)
    if above.size == 0:
        return np.zeros((0, 2), dtype=int)
    breaks = np.flatnonzero(np.diff(above) > min_gap * fs)
    starts = np.r_[above[0], above[breaks + 1]]
    ends = np.r_[above[breaks], above[-1]]
    low = np.abs(w) < edge_threshold
    out = []
    for s, e in zip(starts, ends):
        left = np.flatnonzero(low[:s])
        right = np.flatnonzero(low[e + 1:])
        out.append([int(left[-1] + 1) if left.size else 0,
                    int(e + 1 + right[0]) if right.size else w.size])
    return np.asarray(out, dtype=int)


def linear_scaling(w, y, fs: float, window: float = 1.0, lobe_fraction: float = 0.5,
                   **pulse_kw) -> dict:
    """Linear-scaling check (thesis section 4-3-3, Figs 4-16 and 4-17).

    Per pulse: the net impulse ``J = integral w dt`` over the pulse (trapezoidal rule)
    and the first peak of the output response. The response of each pulse is
    ``y(t) - y(onset)`` over ``window`` seconds from the onset. The sign of the first
    lobe is taken from the ensemble mean of the responses divided by their impulse (the
    first extremum whose magnitude exceeds ``lobe_fraction`` of the mean's maximum); the
    first peak of a pulse is then its extremum with sign ``sign(J) * lobe_sign`` in the
    window. A straight line ``peak = a J + b`` is fitted by least squares; a linear
    system has ``b = 0``.

    Parameters
    ----------
    w : array_like, shape (n,)
        Force (N).
    y : array_like, shape (n,)
        Output, e.g. steer angle (rad).
    fs : float
        Sample rate (Hz).
    window : float, default 1.0
        Response window after the onset (s).
    lobe_fraction : float, default 0.5
        Threshold that defines the first lobe of the mean response.
    **pulse_kw
        Passed to :func:`detect_pulses`.

    Returns
    -------
    dict
        ``pulses`` (n_p, 2) sample ranges, ``impulse`` (N s), ``peak`` (rad),
        ``peak_index`` (samples), ``lobe_sign``, ``slope`` (rad/(N s)) and its
        ``slope_se``, ``intercept`` (rad) and its ``intercept_se``, ``r2``.

    Raises
    ------
    ValueError
        If fewer than 3 pulses are found.

    >>> fs = 100.0; w = np.zeros(5000)
    >>> for k, a in enumerate([60, 90, 120, 150]): w[500 + 1000 * k:510 + 1000 * k] = a
    >>> y = np.convolve(w, np.sin(np.arange(100) / 15.0) / fs)[:5000]
    >>> r = linear_scaling(w, y, fs)
    >>> abs(r["intercept"]) < 1e-9, r["lobe_sign"]
    (True, 1.0)
    """
    w = validate.finite_array("w", w, ndim=1)
    y = validate.finite_array("y", y, shape=(w.size,))
    fs = validate.positive("fs", fs, unit="Hz")
    pulses = detect_pulses(w, fs, **pulse_kw)
    if len(pulses) < 3:
        raise ValueError(f"need at least 3 pulses for the scaling check, found {len(pulses)}")
    n_win = int(round(window * fs))
    impulse = np.array([np.trapezoid(w[s:e], dx=1.0 / fs) for s, e in pulses])
    segs = np.zeros((len(pulses), n_win))
    for i, (s, _) in enumerate(pulses):
        seg = y[s: s + n_win] - y[s]
        segs[i, : seg.size] = seg
        segs[i, seg.size:] = seg[-1] if seg.size else 0.0
    mean = np.mean(segs / impulse[:, None], axis=0)
    big = np.flatnonzero(np.abs(mean) >= lobe_fraction * np.max(np.abs(mean)))
    lobe_sign = float(np.sign(mean[big[0]]))
    peak, peak_index = [], []
    for i, (s, _) in enumerate(pulses):
        signed = segs[i] * np.sign(impulse[i]) * lobe_sign
        k = int(np.argmax(signed))
        peak.append(segs[i, k])
        peak_index.append(s + k)
    peak = np.asarray(peak)
    X = np.column_stack([impulse, np.ones_like(impulse)])
    coef, *_ = np.linalg.lstsq(X, peak, rcond=None)
    resid = peak - X @ coef
    dof = max(len(peak) - 2, 1)
    cov = float(resid @ resid) / dof * np.linalg.inv(X.T @ X)
    ss_tot = float(np.sum((peak - peak.mean()) ** 2))
    return {"pulses": pulses, "impulse": impulse, "peak": peak,
            "peak_index": np.asarray(peak_index), "lobe_sign": lobe_sign,
            "slope": float(coef[0]), "slope_se": float(np.sqrt(cov[0, 0])),
            "intercept": float(coef[1]), "intercept_se": float(np.sqrt(cov[1, 1])),
            "r2": float(1.0 - float(resid @ resid) / ss_tot) if ss_tot > 0 else 1.0}


def steer_scaling(pre, **kw) -> dict:
    """:func:`linear_scaling` of the steer angle of a pre-processed run.

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
        The run (``w`` N, ``steer`` rad, ``fs`` Hz).
    **kw
        Passed to :func:`linear_scaling`.

    Returns
    -------
    dict
        :func:`linear_scaling`.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> w = np.zeros(3000); w[500:540] = 100.0; w[1200:1240] = 200.0; w[2000:2040] = 150.0
    >>> y = np.convolve(w, np.exp(-np.arange(200) / 40.0))[:3000] * 1e-4
    >>> round(steer_scaling(SimpleNamespace(w=w, steer=y, fs=200.0))["r2"], 6)
    1.0
    """
    return linear_scaling(pre.w, pre.steer, pre.fs, **kw)


def pulse_statistics(w, fs: float, t=None, **pulse_kw) -> dict:
    """Number, length, size and spacing of the force pulses of a record.

    Parameters
    ----------
    w : array_like, shape (n,)
        Force (N).
    fs : float
        Sample rate (Hz).
    t : array_like, shape (n,), optional
        Sample times (s); default ``k / fs``.
    **pulse_kw
        Passed to :func:`detect_pulses`.

    Returns
    -------
    dict
        ``pulses`` (n_p, 2) sample ranges, ``onset`` (s), ``width`` (s), ``peak`` (largest
        ``|w|`` per pulse, N) and ``spacing`` (onset differences, s), arrays.

    Examples
    --------
    >>> w = np.zeros(1000); w[100:110] = -80.0; w[600:620] = 70.0
    >>> s = pulse_statistics(w, 100.0)
    >>> s["width"].tolist(), s["peak"].tolist(), s["spacing"].tolist()
    ([0.1, 0.2], [80.0, 70.0], [5.0])
    """
    w = validate.finite_array("w", w, ndim=1)
    pulses = detect_pulses(w, fs, **pulse_kw)
    onset = pulses[:, 0] / fs if t is None else np.asarray(t)[pulses[:, 0]]
    return {"pulses": pulses, "onset": onset, "width": (pulses[:, 1] - pulses[:, 0]) / fs,
            "peak": np.array([np.abs(w[a:b]).max() for a, b in pulses]), "spacing": np.diff(onset)}
