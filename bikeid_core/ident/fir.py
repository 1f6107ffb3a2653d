"""Nonparametric identification: least-squares FIR estimate, smoothing, remnant, VAF.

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
  (:func:`simulate_fir`), remnant ``v = y - y_hat`` (eq 4-37, :func:`remnant`) and VAF
  (eq 4-23, :func:`vaf`).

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
    "vaf",
    "remnant",
    "remnant_spectrum",
    "identify_run",
    "noise_floor",
    "lobes",
    "hf_fraction",
    "detect_pulses",
    "linear_scaling",
    "pulse_statistics",
]

#: Lag range of the companion code, samples (first, last).
LAGS = (-256, 768)
#: Half-cosine taper of the FIR window, lags (start, end) in samples.
TAPER = (448, 704)
#: Low-pass cutoff of the zero-phase smoothing (Hz); thesis section 4-2-1.
CUTOFF_HZ = 10.0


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
        return remnant_spectrum(v, self.fs, nperseg=nperseg)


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


def vaf(y, y_hat, remove_mean: bool = False):
    """Variance accounted for, percent: ``100 (1 - sum|y - y_hat|^2 / sum|y|^2)``.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, n_out)
        Measured output.
    y_hat : array_like, same shape
        Model output.
    remove_mean : bool, default False
        ``False``: eq 4-23 as printed (sums of squares). ``True``: the companion code's
        ``vaf.m``, ``100 (1 - var(y - y_hat) / var(y))``.

    Returns
    -------
    float or ndarray, shape (n_out,)

    References
    ----------
    Thesis eq 4-23; RiderID ``vaf.m``.

    >>> vaf(np.array([1.0, -1.0, 2.0]), np.array([1.0, -1.0, 1.0]))
    83.33333333333334
    """
    y = np.asarray(y, dtype=float)
    y_hat = np.asarray(y_hat, dtype=float)
    if y.shape != y_hat.shape:
        raise ValueError(f"y has shape {y.shape}, y_hat has shape {y_hat.shape}")
    e = y - y_hat
    if remove_mean:
        e = e - e.mean(axis=0)
        y = y - y.mean(axis=0)
    den = np.sum(y * y, axis=0)
    if np.any(den == 0):
        raise ValueError("vaf is undefined for an all-zero output")
    out = 100.0 * (1.0 - np.sum(e * e, axis=0) / den)
    return float(out) if np.ndim(out) == 0 else out


def remnant(model: FIRModel, w, y) -> np.ndarray:
    """Remnant ``v = y - G_hat(q) w`` (eq 4-37) with the causal smoothed model.

    Parameters
    ----------
    model : FIRModel
        Estimated model.
    w : array_like, shape (n,)
        Input (N).
    y : array_like, shape (n,) or (n, n_out)
        Measured output.

    Returns
    -------
    ndarray, shape like ``y``

    >>> m = FIRModel(lags=np.arange(0, 2), fs=1.0, g_raw=np.array([1.0, 0.0]))
    >>> remnant(m, np.array([1.0, 2.0]), np.array([1.5, 2.0]))
    array([0.5, 0. ])
    """
    y = np.asarray(y, dtype=float)
    y_hat = simulate_fir(model, w)
    if y.shape != y_hat.shape:
        raise ValueError(f"y has shape {y.shape}, the model output {y_hat.shape}")
    return y - y_hat


def remnant_spectrum(v, fs: float, nperseg: int = 2048):
    """One-sided Welch PSD of remnant(s) (Hann window, 50 % overlap, mean removed).

    Parameters
    ----------
    v : array_like, shape (n,) or (n, n_out)
        Remnant (output unit, e.g. rad).
    fs : float
        Sample rate (Hz).
    nperseg : int, default 2048
        Segment length (samples); clipped to n.

    Returns
    -------
    f : ndarray, shape (n_f,)
        Frequencies (Hz).
    psd : ndarray, shape (n_f,) or (n_f, n_out)
        PSD (unit^2/Hz); its integral over f is the variance of v.

    References
    ----------
    Thesis eq 4-17 and section 5-8 (remnant as the noise model).

    >>> f, p = remnant_spectrum(np.random.default_rng(1).standard_normal(4096), 200.0, 512)
    >>> f.shape, round(float(np.sum(p) * (f[1] - f[0])), 1)
    ((257,), 1.0)
    """
    from scipy import signal

    v = validate.finite_array("v", v)
    fs = validate.positive("fs", fs, unit="Hz")
    f, p = signal.welch(v, fs=fs, nperseg=min(nperseg, v.shape[0]), axis=0,
                        detrend="constant")
    return f, p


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
    v = vaf(y, y_hat)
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
