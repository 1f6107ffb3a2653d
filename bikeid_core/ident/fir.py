"""Nonparametric identification: the least-squares FIR estimate, its smoothing and window.

Thesis section 4-2-1 (eq 4-28..4-37) and what its companion code (RiderID,
``firestimation.m``, ``markovparm2.m``, ``nonparametricmod.m``) actually did:

* a *non-causal* FIR model with lags ``-256 .. 768`` samples (-1.28 s .. 3.84 s at
  200 Hz), estimated by least squares with the input taken as zero outside the record,
  rows ``t = 0 .. n-1`` (:func:`estimate_fir`), and divided by the sample period so that
  ``g`` approximates the continuous impulse response (rad/(N s));
* zero-phase smoothing with a 4th-order Butterworth low-pass (10 Hz) run forward and
  backward (the thesis's "8th order"), times a window that is 0 for lags <= 0, 1 for
  positive lags, a half-cosine taper from lag 448 to 704 and 0 beyond
  (:func:`smooth_and_window`);
* simulation with the causal part only, ``y_hat(t) = sum_{k>=0} g(k) w(t-k) / fs``
  (:func:`simulate_fir`); the remnant ``v = y - y_hat`` (eq 4-37) and the VAF (eq 4-23)
  are in :mod:`bikeid_core.ident.metrics`, the force pulses in :mod:`bikeid_core.ident.pulses`.

Fast solution. The normal matrix ``F^T F`` of the regression is Toeplitz up to edge terms
(its entries are the autocorrelation of ``w`` minus the products that fall outside the
record). :func:`normal_matrix` builds it *exactly* from FFT correlations plus O(M^2)
edge corrections, never forming the ``n x M`` regression matrix; the ``"exact"`` method
solves it by Cholesky and equals dense least squares. The ``"toeplitz"`` method keeps the
pure autocorrelation (exactly Toeplitz: the least-squares problem in which the output is
also taken as zero outside the record) and solves it by Levinson recursion.

:func:`identify_run` runs the whole chain on a pre-processed run and returns the
signals other chapters use (force, measured and FIR-simulated outputs, remnant).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import metrics

__all__ = [
    "LAGS",
    "TAPER",
    "CUTOFF_HZ",
    "FIRModel",
    "RunFIR",
    "estimate_fir",
    "normal_matrix",
    "cross_correlation",
    "fir_window",
    "smooth_and_window",
    "simulate_fir",
    "identify_run",
    "noise_floor",
    "lobes",
    "hf_fraction",
    "DECAY_LEVEL",
    "FIRWindow",
    "WindowTruncation",
    "decay_time",
    "window_of_length",
    "window_for_poles",
    "window_truncation",
    "ADAPT_ROUNDS",
    "ADAPT_REL_CHANGE",
    "AdaptedWindow",
    "adapt_window",
]

#: Lag range of the companion code, samples (first, last).
LAGS = (-256, 768)
#: Half-cosine taper of the FIR window, lags (start, end) in samples.
TAPER = (448, 704)
#: Low-pass cutoff of the zero-phase smoothing (Hz); thesis section 4-2-1.
CUTOFF_HZ = 10.0
#: Amplitude, relative to its start, at which a mode counts as decayed (:func:`decay_time`).
DECAY_LEVEL = 0.01
#: Most refits of :func:`adapt_window` after the first fit (one round leaves k_phi_p 11 % low at 2.2 m/s).
ADAPT_ROUNDS = 4
#: :func:`adapt_window` stops when the proposed last lag is within this fraction of the current one.
ADAPT_REL_CHANGE = 0.05


@dataclass(frozen=True)
class FIRModel:
    """A (possibly multi-output) FIR model ``y(t) = sum_k g(k) w(t - k) / fs``.

    Attributes
    ----------
    lags : ndarray of int, shape (M,)
        Lags k in samples (negative lags are the non-causal part).
    fs : float
        Sample rate (Hz).
    g_raw : ndarray, shape (M,) or (M, n_out)
        Least-squares coefficients divided by the sample period (output unit per N s).
    g : ndarray, shape like ``g_raw``, or None
        Smoothed and windowed coefficients (``None`` when not smoothed).
    window : ndarray, shape (M,) or None
        Window applied after smoothing.
    cutoff_hz : float or None
        Smoothing cutoff (Hz).
    order : int or None
        Butterworth order of one pass (the forward-backward filter has twice the order).
    method : str
        ``"exact"``, ``"toeplitz"`` or ``"dense"``.
    """

    lags: np.ndarray
    fs: float
    g_raw: np.ndarray
    g: np.ndarray | None = None
    window: np.ndarray | None = None
    cutoff_hz: float | None = None
    order: int | None = None
    method: str = "exact"

    @property
    def tau(self) -> np.ndarray:
        """Lags in seconds, shape (M,)."""
        return self.lags / self.fs

    @property
    def causal_lags(self) -> np.ndarray:
        """Lags >= 0 (samples), shape (M_c,)."""
        return self.lags[self.lags >= 0]

    @property
    def g_causal(self) -> np.ndarray:
        """Causal part (lags >= 0) of the smoothed coefficients (or of ``g_raw``)."""
        g = self.g if self.g is not None else self.g_raw
        return g[self.lags >= 0]


@dataclass(frozen=True)
class RunFIR:
    """FIR identification of one pre-processed run (both outputs).

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    fs : float
        Sample rate (Hz).
    t : ndarray, shape (n,)
        Time (s).
    w : ndarray, shape (n,)
        Pre-processed pull force (N).
    roll, steer : ndarray, shape (n,)
        Measured roll and steer angle, means removed (rad).
    model : FIRModel
        Two-output model, outputs ``[roll, steer]``.
    roll_fir, steer_fir : ndarray, shape (n,)
        FIR model response ``G_hat(q) w`` (causal, smoothed; rad).
    vaf_roll, vaf_steer : float
        VAF of the FIR response against the measured angles (percent, eq 4-23).
    """

    run_id: int
    fs: float
    t: np.ndarray
    w: np.ndarray
    roll: np.ndarray
    steer: np.ndarray
    model: FIRModel
    roll_fir: np.ndarray
    steer_fir: np.ndarray
    vaf_roll: float
    vaf_steer: float

    @property
    def remnant_roll(self) -> np.ndarray:
        """Roll remnant ``v_phi = phi - G_phi w`` (rad), eq 4-37."""
        return self.roll - self.roll_fir

    @property
    def remnant_steer(self) -> np.ndarray:
        """Steer remnant ``v_delta = delta - G_delta w`` (rad), eq 4-37."""
        return self.steer - self.steer_fir

    def remnant_spectrum(self, nperseg: int = 2048):
        """Welch one-sided PSDs of the two remnants.

        Parameters
        ----------
        nperseg : int, default 2048
            Welch segment length (samples).

        Returns
        -------
        f : ndarray, shape (n_f,)
            Frequencies (Hz).
        psd : ndarray, shape (n_f, 2)
            PSD of ``[v_phi, v_delta]`` (rad^2/Hz).
        """
        v = np.column_stack([self.remnant_roll, self.remnant_steer])
        return metrics.remnant_spectrum(v, self.fs, nperseg=nperseg)


def estimate_fir(w, y, fs: float, lags=LAGS, method: str = "exact", smooth: bool = True,
                 cutoff_hz: float = CUTOFF_HZ, order: int = 4, taper=TAPER) -> FIRModel:
    """Least-squares FIR estimate from input ``w`` to output(s) ``y`` (eq 4-31..4-36).

    Solves ``min_x || y - F x ||^2`` with ``F[t, j] = w(t - lags[j])`` for
    ``t = 0 .. n-1`` and ``w = 0`` outside the record, i.e. ``x = (F^T F)^{-1} F^T y``
    (eq 4-36), and returns ``g_raw = x * fs``.

    Parameters
    ----------
    w : array_like, shape (n,)
        Input, the pull force (N).
    y : array_like, shape (n,) or (n, n_out)
        Output(s), e.g. roll and steer angle (rad).
    fs : float
        Sample rate (Hz).
    lags : tuple of int, default (-256, 768)
        First and last lag (samples), inclusive.
    method : {"exact", "toeplitz", "dense"}, default "exact"
        ``"exact"``: the normal matrix of the regression built from FFT correlations
        with edge corrections, Cholesky solve (equals dense least squares);
        ``"toeplitz"``: the pure autocorrelation (output also zero outside the record),
        Levinson solve; ``"dense"``: forms ``F`` and calls :func:`numpy.linalg.lstsq`
        (reference only: slow and memory hungry for long records).
    smooth : bool, default True
        Also compute the smoothed, windowed ``g`` (:func:`smooth_and_window`).
    cutoff_hz : float, default 10.0
        Smoothing cutoff (Hz).
    order : int, default 4
        Butterworth order of one pass.
    taper : tuple of int, default (448, 704)
        Window taper lags (samples).

    Returns
    -------
    FIRModel

    Raises
    ------
    ValueError
        On mismatched lengths, non-finite input, a lag range not shorter than the
        record, an unknown method, or a singular normal matrix (e.g. ``w`` all zero).

    References
    ----------
    Thesis eq 4-31..4-36; RiderID ``markovparm2.m`` and ``firestimation.m``;
    Ljung (1987), section 6.1.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> w = rng.standard_normal(2000)
    >>> g_true = np.exp(-np.arange(50) / 10.0)
    >>> y = np.convolve(w, g_true)[:2000] / 200.0
    >>> m = estimate_fir(w, y, fs=200.0, lags=(-5, 60), smooth=False)
    >>> bool(np.allclose(m.g_raw[5:55], g_true, atol=1e-9))
    True
    """
    w, y, squeeze = _check_inputs(w, y)
    m1, m2 = _check_lags(lags, w.size)
    fs = validate.positive("fs", fs, unit="Hz")
    validate.choice("method", method, ("exact", "toeplitz", "dense"))
    if method == "dense":
        x = _dense_solve(w, y, m1, m2)
    elif method in ("exact", "toeplitz"):
        x = _fast_solve(w, y, m1, m2, exact=(method == "exact"))
    else:
        raise ValueError(f"unknown method {method!r}; use 'exact', 'toeplitz' or 'dense'")
    g_raw = x * fs
    if squeeze:
        g_raw = g_raw[:, 0]
    lag_arr = np.arange(m1, m2 + 1)
    if not smooth:
        return FIRModel(lags=lag_arr, fs=fs, g_raw=g_raw, method=method)
    g = smooth_and_window(g_raw, lag_arr, fs, cutoff_hz=cutoff_hz, order=order,
                          taper=taper)
    return FIRModel(lags=lag_arr, fs=fs, g_raw=g_raw, g=g,
                    window=fir_window(lag_arr, taper), cutoff_hz=float(cutoff_hz),
                    order=int(order), method=method)


def normal_matrix(w, lags=LAGS, exact: bool = True) -> np.ndarray:
    """The normal matrix ``F^T F`` of the FIR regression, shape (M, M).

    ``(F^T F)[p, q] = sum_{t=0}^{n-1} w(t - l_p) w(t - l_q)`` with ``w = 0`` outside
    the record. With ``exact=False`` the sum runs over all t (the autocorrelation
    ``R_w(l_p - l_q)``, exactly Toeplitz); with ``exact=True`` the products outside
    ``0 <= t < n`` are subtracted (head terms for negative lags, tail terms for
    positive lags), computed from cumulative sums in O(M^2 + n log n).

    Parameters
    ----------
    w : array_like, shape (n,)
        Input (N).
    lags : tuple of int, default (-256, 768)
        First and last lag (samples).
    exact : bool, default True
        Include the edge corrections.

    Returns
    -------
    ndarray, shape (M, M)
        Symmetric.

    Examples
    --------
    >>> w = np.array([1.0, 2.0, -1.0, 0.5, 3.0])
    >>> F = np.column_stack([np.r_[np.zeros(k), w[:5 - k]] if k >= 0 else
    ...                      np.r_[w[-k:], np.zeros(-k)] for k in range(-1, 3)])
    >>> bool(np.allclose(normal_matrix(w, (-1, 2)), F.T @ F))
    True
    """
    w = np.asarray(w, dtype=float).ravel()
    m1, m2 = _check_lags(lags, w.size)
    W, nfft = _spectrum(w, m2 - m1 + 1, max(m2, -m1))
    A = _upper_normal(w, W, nfft, m1, m2, exact)
    return np.triu(A) + np.triu(A, 1).T


def cross_correlation(y, w, lags=LAGS) -> np.ndarray:
    """``F^T y``: ``c[p] = sum_{t=0}^{n-1} y(t) w(t - l_p)`` by FFT.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, n_out)
        Output(s).
    w : array_like, shape (n,)
        Input.
    lags : tuple of int, default (-256, 768)
        First and last lag (samples).

    Returns
    -------
    ndarray, shape (M,) or (M, n_out)

    >>> cross_correlation(np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]), (0, 1))
    array([0., 1.])
    """
    w, y2, squeeze = _check_inputs(w, y)
    m1, m2 = _check_lags(lags, w.size)
    W, nfft = _spectrum(w, m2 - m1 + 1, max(m2, -m1))
    c = _cross(y2, W, nfft, m1, m2)
    return c[:, 0] if squeeze else c


def fir_window(lags, taper=TAPER) -> np.ndarray:
    """Window of the companion code: 0 for lags <= 0, 1 for positive lags, a half-cosine
    taper from ``taper[0]`` (1) to ``taper[1]`` (0), and 0 beyond.

    Parameters
    ----------
    lags : array_like of int, shape (M,)
        Lags (samples).
    taper : tuple of int, default (448, 704)
        Start and end lag of the taper (samples).

    Returns
    -------
    ndarray, shape (M,)

    References
    ----------
    RiderID ``firestimation.m`` (``shift = 2^6``, taper over ``-m1`` samples).

    >>> fir_window(np.array([-1, 0, 1, 448, 576, 704, 768])).round(3)
    array([0. , 0. , 1. , 1. , 0.5, 0. , 0. ])
    """
    lags = np.asarray(lags)
    a, b = taper
    if not b > a:
        raise ValueError(f"taper end {b} must exceed taper start {a}")
    win = (lags > 0).astype(float)
    inside = (lags >= a) & (lags <= b)
    win[inside] = 0.5 * (1.0 + np.cos(np.pi * (lags[inside] - a) / (b - a)))
    win[lags >= b] = 0.0
    return win


def smooth_and_window(g_raw, lags, fs: float, cutoff_hz: float = CUTOFF_HZ,
                      order: int = 4, taper=TAPER, apply_window: bool = True) -> np.ndarray:
    """Zero-phase low-pass smoothing of FIR coefficients, then the window.

    A Butterworth filter of order ``order`` at ``cutoff_hz`` is applied forward and
    backward (:func:`scipy.signal.filtfilt`, odd padding of ``3 * order`` samples as
    MATLAB's ``filtfilt``): zero phase, twice the order (the thesis's "8th order"), and
    -6 dB at the cutoff. The result is multiplied by :func:`fir_window`.

    Parameters
    ----------
    g_raw : array_like, shape (M,) or (M, n_out)
        Raw coefficients.
    lags : array_like of int, shape (M,)
        Lags (samples).
    fs : float
        Sample rate (Hz).
    cutoff_hz : float, default 10.0
        Cutoff of one pass (Hz).
    order : int, default 4
        Order of one pass.
    taper : tuple of int, default (448, 704)
        Window taper lags (samples).
    apply_window : bool, default True
        Multiply by the window (``False``: smoothing only, e.g. to inspect the
        non-causal part).

    Returns
    -------
    ndarray, shape like ``g_raw``

    References
    ----------
    Thesis section 4-2-1; RiderID ``firestimation.m``.

    >>> g = smooth_and_window(np.ones(101), np.arange(-10, 91), 200.0, taper=(40, 80))
    >>> float(g[10]), round(float(g[30]), 6), float(g[-1])
    (0.0, 1.0, 0.0)
    """
    from scipy import signal

    g_raw = validate.finite_array("g_raw", g_raw)
    lags = np.asarray(lags)
    fs = validate.positive("fs", fs, unit="Hz")
    if g_raw.shape[0] != lags.size:
        raise ValueError(f"g_raw has {g_raw.shape[0]} rows but there are {lags.size} lags")
    nyq = fs / 2.0
    if not 0 < cutoff_hz < nyq:
        raise ValueError(f"cutoff_hz must be in (0, {nyq}) Hz, got {cutoff_hz}")
    b, a = signal.butter(order, cutoff_hz / nyq)
    g = signal.filtfilt(b, a, g_raw, axis=0, padtype="odd",
                        padlen=3 * (max(len(a), len(b)) - 1))
    if not apply_window:
        return g
    win = fir_window(lags, taper)
    return g * (win[:, None] if g.ndim == 2 else win)


def simulate_fir(model: FIRModel, w, smoothed: bool = True) -> np.ndarray:
    """FIR response to ``w`` with the causal part: ``y(t) = sum_{k>=0} g(k) w(t-k) / fs``.

    Parameters
    ----------
    model : FIRModel
        Estimated model.
    w : array_like, shape (n,)
        Input (N), zero before the first sample.
    smoothed : bool, default True
        Use the smoothed, windowed ``g`` (as the companion code); else ``g_raw``.

    Returns
    -------
    ndarray, shape (n,) or (n, n_out)

    References
    ----------
    RiderID ``nonparametricmod.m`` (``conv(..., 'same') / Fs`` of the causal part).

    >>> m = FIRModel(lags=np.arange(-1, 3), fs=2.0, g_raw=np.array([9.0, 2.0, 4.0, 0.0]))
    >>> y = simulate_fir(m, np.array([1.0, 0.0, 0.0]), smoothed=False)
    >>> bool(np.allclose(y, [1.0, 2.0, 0.0]))
    True
    """
    from scipy import signal

    w = validate.finite_array("w", w, ndim=1)
    g = model.g if (smoothed and model.g is not None) else model.g_raw
    gc = g[model.lags >= 0]
    k0 = int(model.causal_lags[0]) if model.causal_lags.size else 0
    if gc.size == 0:
        return np.zeros((w.size,) + g.shape[1:])
    n = w.size
    if gc.ndim == 1:
        y = signal.oaconvolve(w, gc)[: n]
    else:
        y = signal.oaconvolve(w[:, None], gc, axes=0)[: n]
    if k0:  # first causal lag > 0: shift
        y = np.concatenate([np.zeros((k0,) + y.shape[1:]), y[: n - k0]])
    return y / model.fs


def identify_run(pre, lags=LAGS, method: str = "exact", cutoff_hz: float = CUTOFF_HZ,
                 order: int = 4, taper=TAPER) -> RunFIR:
    """FIR identification of a pre-processed run, outputs roll and steer angle.

    This is the documented entry point for the other chapters: ``.w`` (N), ``.roll``,
    ``.steer`` (rad, means removed), ``.roll_fir``, ``.steer_fir`` (the FIR model
    response driven by ``.w``), ``.remnant_roll``, ``.remnant_steer`` and
    ``.remnant_spectrum()``.

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
        Output of :func:`bikeid_core.data.preprocess.preprocess` (any object with ``run_id``,
        ``fs``, ``t``, ``w``, ``roll``, ``steer``).
    lags, method, cutoff_hz, order, taper
        See :func:`estimate_fir`.

    Returns
    -------
    RunFIR

    Examples
    --------
    >>> from bikeid_core.data.loader import load_run
    >>> from bikeid_core.data.preprocess import preprocess
    >>> res = fir.identify_run(preprocess(load_run(105)))  # doctest: +SKIP
    >>> res.w.shape, res.steer_fir.shape                  # doctest: +SKIP
    ((11747,), (11747,))
    """
    y = np.column_stack([pre.roll, pre.steer])
    model = estimate_fir(pre.w, y, pre.fs, lags=lags, method=method, cutoff_hz=cutoff_hz,
                         order=order, taper=taper)
    y_hat = simulate_fir(model, pre.w)
    v = metrics.vaf(y, y_hat)
    return RunFIR(run_id=int(pre.run_id), fs=float(pre.fs), t=np.asarray(pre.t),
                  w=np.asarray(pre.w), roll=np.asarray(pre.roll),
                  steer=np.asarray(pre.steer), model=model, roll_fir=y_hat[:, 0],
                  steer_fir=y_hat[:, 1], vaf_roll=float(v[0]), vaf_steer=float(v[1]))


def noise_floor(model: FIRModel, lag_range=(-256, -20)) -> np.ndarray:
    """Noise level of an FIR estimate from its non-causal part.

    A causal system has ``g = 0`` at negative lags, so the smoothed (unwindowed)
    coefficients there show the estimation noise. Returns their RMS.

    Parameters
    ----------
    model : FIRModel
        Estimate with ``cutoff_hz``/``order`` set (as from :func:`estimate_fir`).
    lag_range : tuple of int, default (-256, -20)
        Negative lags used (samples); keep clear of lag 0 where smoothing spreads the
        causal response.

    Returns
    -------
    ndarray, shape (n_out,) or float
        RMS of the smoothed coefficients over ``lag_range`` (unit of ``g``).

    >>> lags = np.arange(-100, 101); g = np.where(lags < 0, 0.01, 1.0)
    >>> m = FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    >>> round(float(noise_floor(m, (-90, -30))), 3)
    0.01
    """
    g = smooth_and_window(model.g_raw, model.lags, model.fs,
                          cutoff_hz=model.cutoff_hz or CUTOFF_HZ, order=model.order or 4,
                          apply_window=False)
    sel = (model.lags >= lag_range[0]) & (model.lags <= lag_range[1])
    if not sel.any():
        raise ValueError(f"no lags in {lag_range}")
    out = np.sqrt(np.mean(g[sel] ** 2, axis=0))
    return float(out) if np.ndim(out) == 0 else out


def lobes(g, lags, fs: float, min_fraction: float = 0.05) -> list:
    """Lobes of an impulse response: its extrema between sign changes.

    Parameters
    ----------
    g : array_like, shape (M,)
        Coefficients (one output).
    lags : array_like of int, shape (M,)
        Lags (samples).
    fs : float
        Sample rate (Hz).
    min_fraction : float, default 0.05
        Lobes smaller than this fraction of the largest are dropped.

    Returns
    -------
    list of (float, float)
        ``(time (s), amplitude)`` of each lobe, in time order.

    >>> t = np.arange(0, 400); g = np.sin(2 * np.pi * t / 100.0) * np.exp(-t / 150.0)
    >>> [round(a, 2) for _, a in lobes(g, t, 100.0)]
    [0.85, -0.61, 0.44, -0.31, 0.22, -0.16, 0.12, -0.08]
    """
    g = validate.finite_array("g", g, ndim=1)
    lags = np.asarray(lags)
    fs = validate.positive("fs", fs, unit="Hz")
    sign = np.sign(g)
    nz = np.flatnonzero(sign != 0)
    if nz.size == 0:
        return []
    edges = nz[np.flatnonzero(np.diff(sign[nz]) != 0) + 1]
    bounds = np.r_[nz[0], edges, nz[-1] + 1]
    out = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        k = a + int(np.argmax(np.abs(g[a:b])))
        out.append((float(lags[k] / fs), float(g[k])))
    big = max(abs(v) for _, v in out)
    return [(t, v) for t, v in out if abs(v) >= min_fraction * big]


def hf_fraction(g, fs: float, f_cut: float = CUTOFF_HZ) -> np.ndarray:
    """Fraction of the energy of coefficients above ``f_cut`` (Parseval, zero-padded FFT).

    Parameters
    ----------
    g : array_like, shape (M,) or (M, n_out)
        Coefficients.
    fs : float
        Sample rate (Hz).
    f_cut : float, default 10.0
        Frequency (Hz).

    Returns
    -------
    float or ndarray, shape (n_out,)

    >>> round(float(hf_fraction(np.r_[1.0, np.zeros(99)], 200.0, 50.0)), 2)
    0.5
    """
    g = validate.finite_array("g", g)
    fs = validate.positive("fs", fs, unit="Hz")
    G = np.fft.rfft(g, n=4 * g.shape[0], axis=0)
    f = np.fft.rfftfreq(4 * g.shape[0], 1.0 / fs)
    e = np.abs(G) ** 2
    e[1:-1] *= 2
    out = e[f > f_cut].sum(axis=0) / e.sum(axis=0)
    return float(out) if np.ndim(out) == 0 else out


@dataclass(frozen=True)
class FIRWindow:
    """Lag range and taper of an FIR window, as :func:`estimate_fir` takes them.

    Attributes
    ----------
    lags : tuple of int
        First and last lag (samples), the ``lags`` argument of :func:`estimate_fir`.
    taper : tuple of int
        Start and end lag of the half-cosine taper (samples), the ``taper`` argument.
    fs : float
        Sample rate (Hz).
    decay_time : float
        Time the slowest mode of the loop needs to decay to :data:`DECAY_LEVEL` (s).
    capped : bool
        Whether the window was shortened to ``max_fraction`` of the record (then it ends
        before the loop has decayed).
    """

    lags: tuple
    taper: tuple
    fs: float
    decay_time: float
    capped: bool

    @property
    def length(self) -> float:
        """Last lag in seconds."""
        return self.lags[1] / self.fs


@dataclass(frozen=True)
class WindowTruncation:
    """How much of a loop's impulse response an FIR window cuts off (:func:`window_truncation`).

    Attributes
    ----------
    energy_beyond : float
        Fraction of the energy of the slowest mode's envelope ``exp(sigma t)``, t >= 0,
        that the window (its taper included) removes; 1 for a loop that does not decay.
    decay_time : float
        Time the slowest mode needs to decay to :data:`DECAY_LEVEL` (s); inf when it does
        not decay.
    window_end : float
        End of the taper, where the window reaches 0 (s).
    slower_than_window : bool
        ``decay_time > window_end``: the loop is still ringing where the window stops.
    """

    energy_beyond: float
    decay_time: float
    window_end: float
    slower_than_window: bool


def decay_time(poles, level: float = DECAY_LEVEL) -> float:
    """Time for the slowest mode of a loop to decay to ``level`` of its amplitude.

    A mode ``exp(p t)`` has the envelope ``exp(Re(p) t)``; the slowest one (largest
    ``Re(p)``, ``sigma``) reaches ``level`` at ``t = ln(1 / level) / (-sigma)``.

    Parameters
    ----------
    poles : array_like of complex, shape (n,)
        Continuous-time closed-loop poles (1/s), e.g. from
        :func:`bikeid_core.ident.output_error.loop_poles`.
    level : float, default 0.01
        Remaining amplitude fraction, in (0, 1).

    Returns
    -------
    float
        Decay time (s); ``inf`` when a pole has a non-negative real part.

    Examples
    --------
    >>> round(decay_time([-0.26 + 4.6j, -0.26 - 4.6j, -20.0]), 2)
    17.71
    >>> decay_time([0.1, -3.0])
    inf
    """
    p = np.asarray(poles, dtype=complex).ravel()
    if p.size == 0 or not np.all(np.isfinite(p)):
        raise ValueError("poles must be a non-empty array of finite numbers (1/s)")
    level = validate.real("level", level, 0.0, 1.0, lo_open=True, hi_open=True)
    sigma = float(np.max(p.real))
    return float("inf") if sigma >= 0 else float(np.log(1.0 / level) / -sigma)


def window_of_length(length: float, fs: float, first_lag: int = LAGS[0],
                     taper_samples: int = TAPER[1] - TAPER[0],
                     tail_samples: int = LAGS[1] - TAPER[1]) -> FIRWindow:
    """An FIR window of the thesis's shape whose last lag is ``length`` seconds.

    The thesis's window (:data:`LAGS`, :data:`TAPER`) is the one of length 3.84 s: a
    256-sample half-cosine taper ending 64 samples before the last lag, lags from -256.

    Parameters
    ----------
    length : float
        Last lag (s), > 0.
    fs : float
        Sample rate (Hz).
    first_lag : int, default -256
        First (non-causal) lag (samples), <= 0.
    taper_samples : int, default 256
        Length of the half-cosine taper (samples), >= 1.
    tail_samples : int, default 64
        Zero lags after the taper (samples), >= 0.

    Returns
    -------
    FIRWindow
        With ``decay_time`` NaN (no loop behind it) and ``capped`` False.

    Raises
    ------
    ValueError
        When the window is too short to hold the taper and one positive lag.

    Examples
    --------
    >>> w = window_of_length(3.84, 200.0)
    >>> w.lags == LAGS, w.taper == TAPER
    (True, True)
    """
    fs = validate.positive("fs", fs, unit="Hz")
    length = validate.positive("length", length, unit="s")
    first_lag = validate.integer("first_lag", first_lag, hi=0)
    taper_samples = validate.integer("taper_samples", taper_samples, lo=1)
    tail_samples = validate.integer("tail_samples", tail_samples, lo=0)
    last = int(round(length * fs))
    end = last - tail_samples
    if end <= taper_samples:
        raise ValueError(f"an FIR window of {length} s at {fs} Hz cannot hold a {taper_samples}-sample "
                         f"taper and {tail_samples} zero lags after it")
    return FIRWindow(lags=(first_lag, last), taper=(end - taper_samples, end), fs=fs,
                     decay_time=float("nan"), capped=False)


def window_for_poles(poles, fs: float, n_samples: int | None = None, level: float = DECAY_LEVEL,
                     max_fraction: float = 0.25, first_lag: int = LAGS[0],
                     taper_samples: int = TAPER[1] - TAPER[0],
                     tail_samples: int = LAGS[1] - TAPER[1]) -> FIRWindow:
    """The FIR window that follows a loop's decay: the taper ends where the slowest mode is at 1 %.

    The thesis's window (:data:`LAGS`, :data:`TAPER`) keeps lags to 3.84 s whatever the loop;
    this one ends its half-cosine taper at :func:`decay_time` of the identified loop, with the
    thesis's taper length (256 samples) and the thesis's 64 samples of zeros after it, and the
    same non-causal lags. The last lag is capped at ``max_fraction`` of the record (a long
    window costs variance: each extra lag is one more coefficient from the same data) and is
    never shorter than the taper plus one positive lag.

    Parameters
    ----------
    poles : array_like of complex, shape (n,)
        Continuous-time closed-loop poles (1/s), e.g. of a first two-stage fit with the
        thesis's window.
    fs : float
        Sample rate (Hz).
    n_samples : int, optional
        Record length (samples) for the cap; no cap when omitted.
    level : float, default 0.01
        Decay level of :func:`decay_time`.
    max_fraction : float, default 0.25
        Largest last lag as a fraction of ``n_samples``, in (0, 1).
    first_lag : int, default -256
        First (non-causal) lag (samples), <= 0.
    taper_samples : int, default 256
        Length of the half-cosine taper (samples), >= 1.
    tail_samples : int, default 64
        Zero lags after the taper (samples), >= 0.

    Returns
    -------
    FIRWindow

    Raises
    ------
    ValueError
        When the loop does not decay (a pole with non-negative real part): no window
        follows it.

    Examples
    --------
    >>> win = window_for_poles([-0.26 + 4.6j, -0.26 - 4.6j], 200.0)
    >>> win.taper, win.lags, round(win.decay_time, 2)
    ((3287, 3543), (-256, 3607), 17.71)
    >>> window_for_poles([-0.26 + 4.6j, -0.26 - 4.6j], 200.0, n_samples=12000).lags
    (-256, 3000)
    """
    fs = validate.positive("fs", fs, unit="Hz")
    t_decay = decay_time(poles, level)
    if not np.isfinite(t_decay):
        raise ValueError("the loop does not decay (a pole has a non-negative real part): "
                         "no FIR window follows it")
    first_lag = validate.integer("first_lag", first_lag, hi=0)
    taper_samples = validate.integer("taper_samples", taper_samples, lo=1)
    tail_samples = validate.integer("tail_samples", tail_samples, lo=0)
    end = max(int(np.ceil(t_decay * fs)), taper_samples + 1)
    last = end + tail_samples
    capped = False
    if n_samples is not None:
        n_samples = validate.integer("n_samples", n_samples, lo=1)
        max_fraction = validate.real("max_fraction", max_fraction, 0.0, 1.0, lo_open=True, hi_open=True)
        cap = int(max_fraction * n_samples)
        if last > cap:
            last, capped = cap, True
            end = last - tail_samples
            if end <= taper_samples:
                raise ValueError(f"a record of {n_samples} samples is too short for an FIR window "
                                 f"with a {taper_samples}-sample taper")
    return FIRWindow(lags=(first_lag, last), taper=(end - taper_samples, end), fs=fs,
                     decay_time=t_decay, capped=capped)


def window_truncation(poles, lags=LAGS, fs: float = 200.0, taper=TAPER,
                      level: float = DECAY_LEVEL) -> WindowTruncation:
    """How much of a loop's impulse response an FIR window leaves out.

    The impulse response of a stable loop decays like its slowest mode,
    ``|h(t)| <~ exp(sigma t)`` with ``sigma = max Re(p)``. The returned fraction is the
    share of that envelope's energy the window removes,
    ``1 - int win(t)^2 exp(2 sigma t) dt / int exp(2 sigma t) dt`` over ``t >= 0``
    (:func:`fir_window`, taper included). Faster modes lose less, so this bounds the
    truncation of the whole response from above when the slowest mode dominates the tail.
    At 2.2 m/s with the thesis's window (``sigma`` about -0.26 1/s) it is about 0.24.

    Parameters
    ----------
    poles : array_like of complex, shape (n,)
        Continuous-time closed-loop poles (1/s).
    lags : tuple of int, default (-256, 768)
        First and last lag of the FIR model (samples).
    fs : float, default 200.0
        Sample rate (Hz).
    taper : tuple of int, default (448, 704)
        Taper of the window (samples), must end within ``lags``.
    level : float, default 0.01
        Decay level of :func:`decay_time`.

    Returns
    -------
    WindowTruncation

    Examples
    --------
    >>> tr = window_truncation([-0.26 + 4.6j, -0.26 - 4.6j], fs=200.0)
    >>> round(tr.energy_beyond, 3), tr.window_end, tr.slower_than_window
    (0.245, 3.52, True)
    >>> window_truncation([-3.0], fs=200.0).slower_than_window
    False
    """
    fs = validate.positive("fs", fs, unit="Hz")
    m1, m2 = int(lags[0]), int(lags[1])
    a, b = int(taper[0]), int(taper[1])
    if not (0 < a < b <= m2):
        raise ValueError(f"taper {taper} must satisfy 0 < start < end <= last lag {m2}")
    t_decay = decay_time(poles, level)
    sigma = float(np.max(np.asarray(poles, dtype=complex).real))
    window_end = b / fs
    if sigma >= 0:
        return WindowTruncation(1.0, float("inf"), window_end, True)
    # the window is 1 on (0, a), the taper on [a, b] and 0 beyond: integrate exactly on
    # (0, a) and numerically (trapezoidal on the lag grid) over the taper
    rate = -2.0 * sigma
    total = 1.0 / rate
    kept = (1.0 - np.exp(-rate * a / fs)) / rate
    k = np.arange(a, b + 1)
    win = fir_window(k, (a, b))
    kept += np.trapezoid(win ** 2 * np.exp(-rate * k / fs), dx=1.0 / fs)
    return WindowTruncation(energy_beyond=float(max(0.0, 1.0 - kept / total)),
                            decay_time=t_decay, window_end=window_end,
                            slower_than_window=bool(t_decay > window_end))


@dataclass(frozen=True)
class AdaptedWindow:
    """The outcome of :func:`adapt_window`: the last window, its fit, and every window tried.

    Attributes
    ----------
    window : FIRWindow
        The window of the last fit.
    result : object
        What the ``fit`` callable returned with it.
    poles : ndarray of complex
        Poles of the loop fitted with it (1/s).
    windows : tuple of FIRWindow
        Every window fitted with, the first one included.
    poles_by_window : tuple of ndarray
        Poles of the fit with each of ``windows``; ``windows[i + 1]`` follows ``poles_by_window[i]``.
    converged : bool
        Whether the rounds stopped because the window stopped changing (else ``rounds`` ran out).
    """

    window: FIRWindow
    result: object
    poles: np.ndarray
    windows: tuple
    poles_by_window: tuple
    converged: bool


def adapt_window(fit, fs: float, n_samples: int, first=None, rounds: int = ADAPT_ROUNDS,
                 rel_change: float = ADAPT_REL_CHANGE, level: float = DECAY_LEVEL,
                 max_fraction: float = 0.25) -> AdaptedWindow:
    """Fit, move the FIR window to the fitted loop's decay, refit, until the window stops changing.

    The automatic window of the two-stage method: ``fit`` is called with the thesis's window
    (or ``first``); each round then proposes :func:`window_for_poles` of the fitted loop's
    poles (the taper ends where the slowest mode has decayed to ``level``, the last lag capped
    at ``max_fraction`` of the record; a loop that does not decay gets that longest window) and
    stops when the proposed last lag differs from the current one by at most ``rel_change`` of
    it, ``|m_new - m| <= rel_change * m``; otherwise it refits with the proposal. At most
    ``rounds`` refits are made.

    Parameters
    ----------
    fit : callable
        ``fit(window, previous) -> (result, poles)``: identify with the :class:`FIRWindow`
        ``window`` (``previous`` is the result of the fit before, ``None`` for the first one,
        e.g. to start from its gains) and return any result and the fitted loop's
        continuous-time poles (1/s).
    fs : float
        Sample rate (Hz).
    n_samples : int
        Record length (samples), for the cap.
    first : FIRWindow, optional
        First window; default the thesis's (:data:`LAGS`, :data:`TAPER`).
    rounds : int, default :data:`ADAPT_ROUNDS`
        Most refits after the first fit (>= 0).
    rel_change : float, default :data:`ADAPT_REL_CHANGE`
        Stopping tolerance on the relative change of the last lag (>= 0; 0 stops only when
        the window repeats).
    level : float, default 0.01
        Decay level of :func:`window_for_poles`.
    max_fraction : float, default 0.25
        Cap of the last lag as a fraction of ``n_samples``.

    Returns
    -------
    AdaptedWindow

    Examples
    --------
    >>> def fit(window, previous):   # a loop whose decay does not depend on the window
    ...     return window.length, np.array([-1.0 + 2.0j, -1.0 - 2.0j])
    >>> a = adapt_window(fit, 200.0, 12000)
    >>> [w.lags[1] for w in a.windows], a.converged, a.result
    ([768, 986], True, 4.93)
    """
    fs = validate.positive("fs", fs, unit="Hz")
    n_samples = validate.integer("n_samples", n_samples, lo=1)
    rounds = validate.integer("rounds", rounds, lo=0)
    rel_change = validate.real("rel_change", rel_change, 0.0, 1.0)
    window = (FIRWindow(lags=LAGS, taper=TAPER, fs=fs, decay_time=float("nan"), capped=False)
              if first is None else first)
    result, poles = fit(window, None)
    windows, poles_by_window, converged = [window], [np.asarray(poles)], False
    for _ in range(rounds):
        try:
            new = window_for_poles(poles, fs, n_samples, level=level, max_fraction=max_fraction)
        except ValueError:   # no decay to follow: the longest window
            new = window_for_poles([-1e-12], fs, n_samples, level=level, max_fraction=max_fraction)
        if abs(new.lags[1] - window.lags[1]) <= rel_change * window.lags[1]:
            converged = True
            break
        window = new
        result, poles = fit(window, result)
        windows.append(window)
        poles_by_window.append(np.asarray(poles))
    return AdaptedWindow(window=window, result=result, poles=np.asarray(poles), windows=tuple(windows),
                         poles_by_window=tuple(poles_by_window), converged=converged)


# --------------------------------------------------------------------------- private


def _check_inputs(w, y):
    """``w`` as a finite 1-D array, ``y`` as a finite (n, n_out) array, and whether y was 1-D."""
    w = validate.finite_array("w", w, ndim=1)
    y = validate.finite_array("y", y)
    squeeze = y.ndim == 1
    if squeeze:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != w.size:
        raise ValueError(f"y must have shape ({w.size},) or ({w.size}, n_out) (one row per sample of w), "
                         f"got {y.shape}")
    return w, y, squeeze


def _check_lags(lags, n):
    m1, m2 = (int(lags[0]), int(lags[1]))
    if m2 < m1:
        raise ValueError(f"lags must be (first, last) with first <= last, got {lags}")
    if m2 - m1 + 1 >= n or max(abs(m1), abs(m2)) >= n:
        raise ValueError(f"lags {lags} need a record longer than {n} samples")
    return m1, m2


def _spectrum(w, M, max_abs_lag):
    from scipy import fft

    nfft = fft.next_fast_len(w.size + max(M, max_abs_lag) + 1, real=True)
    return fft.rfft(w, nfft), nfft


def _cross(y, W, nfft, m1, m2):
    """c[p, i] = sum_t y(t, i) w(t - l_p) for l_p = m1..m2 (circular lag index)."""
    from scipy import fft

    Y = fft.rfft(y, nfft, axis=0)
    r = fft.irfft(Y * np.conj(W)[:, None], nfft, axis=0)  # r[l] = sum_t y(t) w(t - l)
    idx = np.arange(m1, m2 + 1) % nfft
    return r[idx]


def _upper_normal(w, W, nfft, m1, m2, exact):
    """Normal matrix, upper triangle valid (lower triangle unspecified).

    With ``A[p, p + k] = R_k - head_k(p) - tail_k(p)`` (``R`` the autocorrelation), the
    entries are written straight into a strided view ``V[p, k] = A[p, p + k]`` of the
    output buffer; head and tail are cumulative sums of lagged products of the first
    ``-m1`` and last ``m2`` samples of ``w``.
    """
    from numpy.lib.stride_tricks import as_strided, sliding_window_view
    from scipy import fft

    n = w.size
    M = m2 - m1 + 1
    R = fft.irfft(W * np.conj(W), nfft)[:M]  # R[k] = sum_s w(s) w(s - k)
    buf = np.empty(M * (M + 1) + M)
    V = as_strided(buf, shape=(M, M), strides=((M + 1) * 8, 8))  # V[p, k] = A[p, p+k]
    V[...] = R[None, :]
    if exact:
        wrev = np.concatenate([w[::-1], np.zeros(M)])  # wrev[i] = w(n - 1 - i)
        if m2 >= 1:  # lag l >= 1 misses s in [n - l, n): subtract sum_s w(s) w(s - k)
            c0 = max(m1, 1) - 1
            Z = wrev[:m2, None] * sliding_window_view(wrev, M)[:m2]  # Z[c, k], s = n-1-c
            np.cumsum(Z, axis=0, out=Z)
            V[M - (m2 - c0):, :] -= Z[c0:]
        if m1 <= -1:  # lag l <= -1 misses s in [0, -l): subtract sum_s w(s) w(s - k)
            L = -m1
            K = min(L, M)  # w(s - k) = 0 for k > s, and s < L
            Z = w[:L, None] * sliding_window_view(wrev, K)[n - L: n][::-1]  # Z[s, k]
            H = np.cumsum(Z, axis=0)  # H[d, k] = sum_{s <= d}
            P = min(L, M)
            V[:P, :K] -= H[L - P: L][::-1]
    return buf[: M * M].reshape(M, M)


def _fast_solve(w, y, m1, m2, exact):
    from scipy import linalg

    M = m2 - m1 + 1
    W, nfft = _spectrum(w, M, max(m2, -m1))
    c = _cross(y, W, nfft, m1, m2)
    if not exact:
        from scipy import fft

        R = fft.irfft(W * np.conj(W), nfft)[:M]
        if not R[0] > 0:
            raise ValueError("w is identically zero: the FIR model is not identifiable")
        return linalg.solve_toeplitz(R, c, check_finite=False)
    A = _upper_normal(w, W, nfft, m1, m2, exact=True)
    try:
        factor = linalg.cho_factor(A, lower=False, overwrite_a=True, check_finite=False)
    except linalg.LinAlgError as exc:
        raise ValueError("the normal matrix F^T F is singular: the input does not excite "
                         "the model (w zero or too short for the lag range)") from exc
    return linalg.cho_solve(factor, c, check_finite=False)


def _dense_solve(w, y, m1, m2):
    F = _regression_matrix(w, m1, m2)
    if not np.any(F):
        raise ValueError("w is identically zero: the FIR model is not identifiable")
    x, *_ = np.linalg.lstsq(F, y, rcond=None)
    return x


def _regression_matrix(w, m1, m2):
    """Dense F[t, j] = w(t - l_j), t = 0..n-1 (zero outside the record)."""
    from numpy.lib.stride_tricks import sliding_window_view

    n = w.size
    M = m2 - m1 + 1
    # row t needs w(t - m2) .. w(t - m1): pad m2 zeros before and -m1 zeros after
    pad_before, pad_after = max(m2, 0), max(-m1, 0)
    wp = np.concatenate([np.zeros(pad_before), w, np.zeros(pad_after)])
    # w(t - l) = wp[t - l + pad_before]; l = m1..m2 -> indices decreasing in l
    win = sliding_window_view(wp, M)  # win[i] = wp[i : i + M]
    # for row t: l = m2 -> wp[t - m2 + pb], l = m1 -> wp[t - m1 + pb]
    start = -m2 + pad_before
    return np.ascontiguousarray(win[start: start + n, ::-1])
