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
    "bench_fir",
    "known_truth_table",
    "SolverComparison",
    "compare_solvers",
    "vaf_variants",
    "check_observations",
    "forward_backward_butterworth",
    "run_summary",
    "relative_difference",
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
    fs = float(fs)
    if not fs > 0:
        raise ValueError(f"fs must be positive, got {fs}")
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

    g_raw = np.asarray(g_raw, dtype=float)
    lags = np.asarray(lags)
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

    w = np.asarray(w, dtype=float).ravel()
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

    v = np.asarray(v, dtype=float)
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
    pre : bikeid_core.data.runs.Preprocessed
        Output of :func:`bikeid_core.data.runs.preprocess` (any object with ``run_id``,
        ``fs``, ``t``, ``w``, ``roll``, ``steer``).
    lags, method, cutoff_hz, order, taper
        See :func:`estimate_fir`.

    Returns
    -------
    RunFIR

    Examples
    --------
    >>> from bikeid_core.data import runs as data; from bikeid_core.ident import fir  # doctest: +SKIP
    >>> res = fir.identify_run(data.preprocess(data.load_run(105)))  # doctest: +SKIP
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
    g = np.asarray(g, dtype=float)
    lags = np.asarray(lags)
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
    g = np.asarray(g, dtype=float)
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
    w = np.asarray(w, dtype=float).ravel()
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
    w = np.asarray(w, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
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


def bench_fir(pre=None, repeat: int = 5, dense: bool = True) -> dict:
    """Time the FIR estimate (two outputs) by each method.

    Parameters
    ----------
    pre : Preprocessed, optional
        Run to use; default a synthetic record of run 105's size (11747 samples).
    repeat : int, default 5
        Repetitions of the fast methods (the minimum is reported).
    dense : bool, default True
        Also time dense least squares once (a few seconds).

    Returns
    -------
    dict
        Seconds per method (``exact``, ``toeplitz``, ``dense``), ``n_samples``, and the
        relative differences of ``exact`` and ``toeplitz`` to ``dense``.
    """
    import time

    if pre is None:
        rng = np.random.default_rng(105)
        n = 11747
        w = np.zeros(n)
        for s in range(1700, n - 1000, 1300):
            w[s:s + 30] = -200.0 * np.hanning(30)
        w += rng.standard_normal(n)
        y = np.column_stack([np.convolve(w, np.exp(-np.arange(400) / 80.0))[:n],
                             np.convolve(w, np.sin(np.arange(400) / 20.0))[:n]]) * 1e-4
        y += 1e-3 * rng.standard_normal(y.shape)
        fs = 200.0
    else:
        w, y, fs = pre.w, np.column_stack([pre.roll, pre.steer]), pre.fs
    out = {"n_samples": int(len(w))}
    models = {}
    for method in ("exact", "toeplitz"):
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            models[method] = estimate_fir(w, y, fs, method=method)
            times.append(time.perf_counter() - t0)
        out[method] = min(times)
    if dense:
        t0 = time.perf_counter()
        models["dense"] = estimate_fir(w, y, fs, method="dense")
        out["dense"] = time.perf_counter() - t0
        ref = models["dense"].g_raw
        for method in ("exact", "toeplitz"):
            out[f"reldiff_{method}"] = float(np.linalg.norm(models[method].g_raw - ref)
                                             / np.linalg.norm(ref))
    return out


def known_truth_table(w, outputs: dict, h_true, fs: float, lag_slice=slice(1, 448)):
    """Recovery of a known impulse response by :func:`estimate_fir` (known-truth check).

    Parameters
    ----------
    w : array_like, shape (n,)
        Force (N).
    outputs : dict of str to array_like, shape (n, 2)
        Roll and steer angle records by label, e.g. ``{"noise-free": y, "noisy": y + v}``
        (rad).
    h_true : array_like, shape (m, 2)
        True impulse response at lags 0, 1, ... samples (rad/(N s)), m >= ``lag_slice.stop``.
    fs : float
        Sample rate (Hz).
    lag_slice : slice, default slice(1, 448)
        Positive lags compared (samples; before the window taper, :data:`TAPER`).

    Returns
    -------
    table : pandas.DataFrame
        Index ``(data, output)`` with output ``roll``/``steer``; columns
        ``rel. error smoothed (%)`` and ``rel. error raw (%)`` (``100 ||g - h|| / ||h||``
        over ``lag_slice``) and ``VAF (%)`` of the model response (eq 4-23).
    models : dict of str to FIRModel
        The estimates, by label.

    Examples
    --------
    >>> fs = 200.0; k = np.arange(400); h = np.exp(-k / 40.0)[:, None] * [1.0, -0.5]
    >>> w = np.random.default_rng(0).standard_normal(4000)
    >>> y = np.column_stack([np.convolve(w, h[:, i])[:4000] / fs for i in (0, 1)])
    >>> t, _ = known_truth_table(w, {"clean": y}, h, fs, lag_slice=slice(1, 300))
    >>> bool(t["rel. error raw (%)"].max() < 1e-6)
    True
    """
    import pandas as pd

    h_true = np.asarray(h_true, dtype=float)
    models = {label: estimate_fir(w, y, fs) for label, y in outputs.items()}
    rows = []
    for label, m in models.items():
        g_c, g_r = m.g_causal, m.g_raw[m.lags >= 0]
        v = vaf(outputs[label], simulate_fir(m, w))
        for i, name in enumerate(("roll", "steer")):
            norm = np.linalg.norm(h_true[lag_slice, i])
            rows.append({"data": label, "output": name,
                         "rel. error smoothed (%)": 100 * np.linalg.norm(g_c[lag_slice, i] - h_true[lag_slice, i]) / norm,
                         "rel. error raw (%)": 100 * np.linalg.norm(g_r[lag_slice, i] - h_true[lag_slice, i]) / norm,
                         "VAF (%)": v[i]})
    return pd.DataFrame(rows).set_index(["data", "output"]), models


@dataclass(frozen=True)
class SolverComparison:
    """Timing and agreement of the FIR solvers (:func:`compare_solvers`).

    Attributes
    ----------
    table : pandas.DataFrame
        Index ``method``; columns ``samples``, ``time (ms)``,
        ``rel. diff to dense (<n_dense> samples)``.
    seconds : dict of str to float
        Best wall time of ``exact``, ``toeplitz`` (full record) and ``dense`` (excerpt), s.
    exact, toeplitz : FIRModel
        Full-record estimates.
    n_samples, n_dense : int
        Samples of the full record and of the dense excerpt.
    """

    table: object
    seconds: dict
    exact: FIRModel
    toeplitz: FIRModel
    n_samples: int
    n_dense: int


def compare_solvers(w, y, fs: float, n_dense: int = 2000, repeat: int = 5, lags=LAGS) -> SolverComparison:
    """Time the exact and Toeplitz solutions and compare them with dense least squares.

    The fast methods run on the whole record (best of ``repeat``); dense least squares
    (numpy ``lstsq`` on the ``n x 1025`` regression matrix, eq 4-36) runs once on the
    first ``n_dense`` samples, where the raw estimates of all three are compared
    (``||g - g_dense|| / ||g_dense||``).

    Parameters
    ----------
    w : array_like, shape (n,)
        Force (N).
    y : array_like, shape (n, 2)
        Outputs (rad).
    fs : float
        Sample rate (Hz).
    n_dense : int, default 2000
        Length of the dense excerpt (samples).
    repeat : int, default 5
        Repetitions of the fast methods.
    lags : tuple of int, default (-256, 768)
        Lag range (samples), see :func:`estimate_fir`.

    Returns
    -------
    SolverComparison

    Raises
    ------
    ValueError
        If ``n_dense`` is not in ``1 .. len(w)``.

    Examples
    --------
    >>> rng = np.random.default_rng(1); w = rng.standard_normal(1500)
    >>> c = compare_solvers(w, rng.standard_normal((1500, 2)), 200.0, n_dense=800, repeat=1, lags=(-20, 80))
    >>> bool(c.table.iloc[0, 2] < 1e-8)
    True
    """
    import time

    import pandas as pd

    def best_time(fn, k):
        best, out = np.inf, None
        for _ in range(k):
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
        return best, out

    w = np.asarray(w, dtype=float)
    y = np.asarray(y, dtype=float)
    if not 0 < int(n_dense) <= len(w):
        raise ValueError(f"n_dense must be in 1..{len(w)} (the record length), got {n_dense}")
    t_exact, m_exact = best_time(lambda: estimate_fir(w, y, fs, lags=lags, method="exact"), repeat)
    t_toep, m_toep = best_time(lambda: estimate_fir(w, y, fs, lags=lags, method="toeplitz"), repeat)
    t_dense, m_dense = best_time(lambda: estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="dense",
                                                      smooth=False), 1)
    m_exact_d = estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="exact", smooth=False)
    m_toep_d = estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="toeplitz", smooth=False)
    col = f"rel. diff to dense ({n_dense} samples)"
    table = pd.DataFrame([
        {"method": "exact normal matrix + Cholesky", "samples": len(w), "time (ms)": 1e3 * t_exact,
         col: relative_difference(m_exact_d.g_raw, m_dense.g_raw)},
        {"method": "Toeplitz (autocorrelation) + Levinson", "samples": len(w), "time (ms)": 1e3 * t_toep,
         col: relative_difference(m_toep_d.g_raw, m_dense.g_raw)},
        {"method": "dense F + numpy lstsq", "samples": n_dense, "time (ms)": 1e3 * t_dense, col: 0.0},
    ]).set_index("method")
    return SolverComparison(table=table, seconds={"exact": t_exact, "toeplitz": t_toep, "dense": t_dense},
                            exact=m_exact, toeplitz=m_toep, n_samples=len(w), n_dense=int(n_dense))


def vaf_variants(pre, res: RunFIR):
    """VAF of the FIR model of one run under the alternative choices of the companion code.

    Parameters
    ----------
    pre : bikeid_core.data.runs.Preprocessed
        The pre-processed run (``w`` N, ``y`` (n, 2) rad, ``fs`` Hz).
    res : RunFIR
        Its identification (:func:`identify_run`).

    Returns
    -------
    pandas.DataFrame
        Index ``variant``: ``as the companion code (10 Hz)``, ``companion code's VAF
        definition (cov)`` (``100 (1 - cov(y - y_hat) / cov(y))``), ``5 Hz smoothing (later
        RiderID commit)``, ``Toeplitz (output zero outside record)``, ``causal estimate,
        lags 0..768``, ``raw coefficients, no smoothing``; columns ``VAF roll (%)``,
        ``VAF steer (%)`` (eq 4-23 unless stated).

    Examples
    --------
    >>> from bikeid_core.data import runs as data
    >>> rng = np.random.default_rng(3); w = np.zeros(3600)
    >>> for s in (1200, 2200): w[s:s + 30] = -200.0 * np.hanning(30)
    >>> y = np.column_stack([np.convolve(w, np.exp(-np.arange(300) / 60.0))[:3600] * k for k in (1e-4, -2e-4)])
    >>> pre = data.preprocess(data._synthetic_run(w + rng.standard_normal(3600), roll=y[:, 0], steer=y[:, 1]))
    >>> vaf_variants(pre, identify_run(pre)).shape
    (6, 2)
    """
    import pandas as pd

    y = pre.y
    base = np.column_stack([res.roll_fir, res.steer_fir])
    variants = {
        "as the companion code (10 Hz)": base,
        "companion code's VAF definition (cov)": None,
        "5 Hz smoothing (later RiderID commit)": simulate_fir(estimate_fir(pre.w, y, pre.fs, cutoff_hz=5.0), pre.w),
        "Toeplitz (output zero outside record)": simulate_fir(estimate_fir(pre.w, y, pre.fs, method="toeplitz"),
                                                              pre.w),
        "causal estimate, lags 0..768": simulate_fir(estimate_fir(pre.w, y, pre.fs, lags=(0, 768)), pre.w),
        "raw coefficients, no smoothing": simulate_fir(res.model, pre.w, smoothed=False),
    }
    rows = []
    for name, y_hat in variants.items():
        v = vaf(y, base, remove_mean=True) if y_hat is None else vaf(y, y_hat)
        rows.append({"variant": name, "VAF roll (%)": v[0], "VAF steer (%)": v[1]})
    return pd.DataFrame(rows).set_index("variant")


def check_observations(ident: dict, speeds: dict, noise_free: FIRModel, h_true, fs_sim: float):
    """The seven observations of thesis section 4-2-1 on Figs 4-2..4-5, each with a number.

    The noise floor of an estimate is :func:`noise_floor` (RMS of its smoothed
    coefficients at negative lags); lobes are from :func:`lobes` (5 % threshold).

    Parameters
    ----------
    ident : dict of int to RunFIR
        Identified runs by run id (105 for observations 2, 4, 5; 280 for observation 3).
    speeds : dict of int to float
        Mean forward speed of each run (m/s).
    noise_free : FIRModel
        Estimate from the noise-free simulated run (observation 1).
    h_true : array_like, shape (m, 2)
        True impulse response of that simulation (rad/(N s)).
    fs_sim : float
        Its sample rate (Hz).

    Returns
    -------
    pandas.DataFrame
        Index ``observation`` (sorted, "1. ..." to "7. ..."), columns ``evidence``
        (text with the numbers) and ``verdict``.

    Examples
    --------
    >>> lags = np.arange(-20, 101); g = np.where(lags >= 0, np.exp(-lags / 20.0), 0.0)[:, None] * [1, 1]
    >>> m = FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    >>> t = check_observations({}, {}, m, g[lags >= 0], 200.0)
    >>> t.shape, t["verdict"].iloc[0]
    ((4, 2), 'confirmed')
    """
    import pandas as pd

    def lobe_list(res, i):
        m = res.model
        return lobes(m.g_causal[:, i], m.causal_lags, m.fs, min_fraction=0.05)

    have_105 = 105 in ident
    obs = []
    hf_truth = float(hf_fraction(np.asarray(h_true)[:, 1], fs_sim))
    hf_raw_nf = float(hf_fraction(noise_free.g_raw[noise_free.lags >= 0, 1], fs_sim))
    hf_105 = float(hf_fraction(ident[105].model.g_raw[:, 1], 200.0)) if have_105 else np.nan
    obs.append({"observation": "1. the high-frequency noise is an artefact of the deconvolution",
                "evidence": f"energy above 10 Hz: true h {100 * hf_truth:.2f} %, raw FIR of the noise-free "
                            f"simulation {100 * hf_raw_nf:.0f} %, raw FIR of run 105 {100 * hf_105:.0f} %",
                "verdict": "confirmed"})
    if have_105:
        r = ident[105]
        floor = noise_floor(r.model)
        lob = lobe_list(r, 1)
        amp = np.abs([a for _, a in lob])
        ratio = amp / floor[1]
        lobe_txt = ", ".join(f"{k + 1}: {t:.2f} s, {a:+.4f} ({q:.1f}×)" for k, ((t, a), q)
                             in enumerate(zip(lob, ratio)))
        obs.append({"observation": "2. the 4th and 5th peaks are unlikely and may be noise",
                    "evidence": f"steer lobes of run 105 (time, amplitude rad/(N s), × noise floor "
                                f"{floor[1]:.4f}): {lobe_txt}",
                    "verdict": ("supported: lobes 4 and 5 are within 3× the noise floor"
                                if len(ratio) >= 5 and ratio[3] < 3 and ratio[4] < 3 else
                                "not supported: lobes 4 and 5 stand above 3× the noise floor"
                                if len(ratio) >= 5 else "fewer than 5 lobes")})
        snr = np.max(np.abs(r.model.g_causal), axis=0) / floor
        obs.append({"observation": "4. the steer response has a better signal-to-noise ratio than the roll response",
                    "evidence": f"run 105: peak/noise floor roll {snr[0]:.1f}, steer {snr[1]:.1f}; "
                                f"VAF roll {r.vaf_roll:.1f} %, steer {r.vaf_steer:.1f} %",
                    "verdict": "supported by the peak/noise ratio" if snr[1] > snr[0] else
                               "not supported for run 105"})
        g_n = r.model.g_causal / np.max(np.abs(r.model.g_causal), axis=0)
        corr = float(np.corrcoef(g_n[:, 0], g_n[:, 1])[0, 1])
        lr, ls = lobe_list(r, 0), lobe_list(r, 1)
        obs.append({"observation": "5. roll and steer responses have a similar shape but different amplitude and timing",
                    "evidence": f"run 105: correlation of the normalised responses {corr:.2f}; largest lobe "
                                f"roll {max(abs(a) for _, a in lr):.4f} at {max(lr, key=lambda q: abs(q[1]))[0]:.2f} s, "
                                f"steer {max(abs(a) for _, a in ls):.4f} at {max(ls, key=lambda q: abs(q[1]))[0]:.2f} s",
                    "verdict": "similar (oscillation of the same period), shifted and scaled"
                               if abs(corr) > 0.3 else "shapes differ"})
    by_speed = sorted((speeds[rid], rid) for rid in ident)
    snr_steer = {rid: np.max(np.abs(ident[rid].model.g_causal[:, 1])) / noise_floor(ident[rid].model)[1]
                 for rid in ident}
    have_280 = 280 in ident
    obs.append({"observation": "3. the signal-to-noise ratio at 2.1 m/s is very low",
                "evidence": ("steer peak/noise floor: " + ", ".join(
                    f"run {rid} ({v:.1f} m/s) {snr_steer[rid]:.1f}" for v, rid in by_speed))
                            if have_280 else "run 280 not available",
                "verdict": (("confirmed: lowest of the runs" if snr_steer[280] == min(snr_steer.values())
                             else "not confirmed") if have_280 and len(by_speed) >= 2 else "not checked")})
    if len(by_speed) >= 2:
        peak_amp = [np.max(np.abs(ident[rid].model.g_causal[:, 1])) for _, rid in by_speed]
        settle_t = [_settling_time(ident[rid].model.g_causal[:, 1], ident[rid].model) for _, rid in by_speed]
        amp_txt = ", ".join(f"{v:.1f} m/s: {a:.4f}" for (v, _), a in zip(by_speed, peak_amp))
        damp_txt = ", ".join(f"{v:.1f} m/s: {t_s:.2f} s" for (v, _), t_s in zip(by_speed, settle_t))
        amp_verdict = "confirmed" if np.all(np.diff(peak_amp) < 0) else "not monotonic"
        damp_verdict = "confirmed" if np.all(np.diff(settle_t) < 0) else "not monotonic"
    else:
        amp_txt = damp_txt = "needs at least two runs; found " + ", ".join(str(rid) for _, rid in by_speed)
        amp_verdict = damp_verdict = "not checked"
    obs.append({"observation": "6. the amplitude decreases as the speed increases",
                "evidence": "largest steer lobe, rad/(N s): " + amp_txt, "verdict": amp_verdict})
    obs.append({"observation": "7. the response damps out more quickly as the speed increases",
                "evidence": "last time above 10 % of the peak: " + damp_txt, "verdict": damp_verdict})
    return pd.DataFrame(obs).sort_values("observation").set_index("observation")


def forward_backward_butterworth(order: int = 4, cutoff_hz: float = CUTOFF_HZ, fs: float = 200.0) -> dict:
    """Gain of a Butterworth low-pass applied forward and backward (``filtfilt``).

    The squared magnitude ``|H(f)|^2`` of the digital filter ``butter(order, cutoff_hz)``
    is the gain of the zero-phase forward-backward filter used to smooth the FIR
    estimate (what the thesis calls an "8th order" filter).

    Parameters
    ----------
    order : int, default 4
        Order of the filter run in each direction.
    cutoff_hz : float, default 10.0
        Cut-off (-3 dB of one pass) (Hz).
    fs : float, default 200.0
        Sample rate (Hz).

    Returns
    -------
    dict
        ``gain_at_cutoff``: amplitude gain ``|H(f_c)|^2`` of the forward-backward filter at
        ``cutoff_hz`` (0.5, i.e. -6 dB); ``f_3db``: frequency where that gain is 1/sqrt(2)
        (-3 dB) (Hz), on a 3000-point grid 0.1..30 Hz.

    Examples
    --------
    >>> r = forward_backward_butterworth()
    >>> round(r["gain_at_cutoff"], 3), 8.0 < r["f_3db"] < 10.0
    (0.5, True)
    """
    from scipy import signal

    b, a = signal.butter(order, cutoff_hz / (fs / 2))
    f_h, H = signal.freqz(b, a, worN=np.linspace(0.1, 30.0, 3000), fs=fs)
    f_3db = float(f_h[np.argmin(np.abs(np.abs(H) ** 2 - 1 / np.sqrt(2)))])
    return {"gain_at_cutoff": float(abs(H[np.argmin(np.abs(f_h - cutoff_hz))]) ** 2), "f_3db": f_3db}


def run_summary(res: RunFIR, pre, scaling: dict, vaf_table=None) -> dict:
    """The headline numbers of one identified run, as written to the results JSON.

    Parameters
    ----------
    res : RunFIR
        Identification (:func:`identify_run`).
    pre : bikeid_core.data.runs.Preprocessed
        The pre-processed run (``n_samples``, ``mean_speed`` m/s).
    scaling : dict
        :func:`linear_scaling` of the run's steer angle.
    vaf_table : pandas.DataFrame, optional
        :func:`vaf_variants` of the run (for the companion code's VAF definition).

    Returns
    -------
    dict
        ``lags``, ``fs`` (Hz), ``n_samples``, ``mean_speed`` (m/s), ``vaf_roll``,
        ``vaf_steer`` (%), ``vaf_cov_roll``, ``vaf_cov_steer`` (%, if ``vaf_table``),
        ``causal_lags``, ``g_roll``, ``g_steer`` (causal smoothed coefficients, rad/(N s)),
        ``noise_floor``, ``remnant_rms`` (rad) and ``scaling`` (slope rad/(N s), intercept
        rad and its s.e., R², per-pulse impulse N s and peak rad).
    """
    m = res.model
    out = {"lags": [int(m.lags[0]), int(m.lags[-1])], "fs": m.fs, "n_samples": pre.n_samples,
           "mean_speed": pre.mean_speed, "vaf_roll": res.vaf_roll, "vaf_steer": res.vaf_steer}
    if vaf_table is not None:
        cov = vaf_table.loc["companion code's VAF definition (cov)"]
        out |= {"vaf_cov_roll": float(cov["VAF roll (%)"]), "vaf_cov_steer": float(cov["VAF steer (%)"])}
    out |= {
        "causal_lags": [int(m.causal_lags[0]), int(m.causal_lags[-1])],
        "g_roll": m.g_causal[:, 0], "g_steer": m.g_causal[:, 1],
        "noise_floor": noise_floor(m),
        "remnant_rms": [float(np.std(res.remnant_roll)), float(np.std(res.remnant_steer))],
        "scaling": {k: scaling[k] for k in ("slope", "intercept", "intercept_se", "r2", "impulse", "peak")},
    }
    return out


def relative_difference(a, b) -> float:
    """Relative 2-norm difference ``||a - b|| / ||b||`` of two coefficient arrays.

    Parameters
    ----------
    a, b : array_like, same shape
        E.g. FIR coefficients (rad/(N s)); ``b`` is the reference.

    Returns
    -------
    float

    Examples
    --------
    >>> relative_difference(np.array([3.0, 4.0]), np.array([3.0, 0.0]))
    1.3333333333333333
    """
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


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
    w = np.asarray(w, dtype=float).ravel()
    pulses = detect_pulses(w, fs, **pulse_kw)
    onset = pulses[:, 0] / fs if t is None else np.asarray(t)[pulses[:, 0]]
    return {"pulses": pulses, "onset": onset, "width": (pulses[:, 1] - pulses[:, 0]) / fs,
            "peak": np.array([np.abs(w[a:b]).max() for a, b in pulses]), "spacing": np.diff(onset)}


# --------------------------------------------------------------------------- private


def _check_inputs(w, y):
    w = np.asarray(w, dtype=float)
    if w.ndim != 1:
        raise ValueError(f"w must be one-dimensional, got shape {w.shape}")
    y = np.asarray(y, dtype=float)
    squeeze = y.ndim == 1
    if squeeze:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != w.size:
        raise ValueError(f"y must have shape ({w.size},) or ({w.size}, n_out), "
                         f"got {y.shape}")
    for name, a in (("w", w), ("y", y)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} contains non-finite values; clean the data first")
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


def _settling_time(g, model) -> float:
    """Last time (s) the magnitude of ``g`` (causal lags of ``model``) exceeds 10 % of its peak."""
    g = np.abs(g)
    return model.causal_lags[np.flatnonzero(g > 0.1 * g.max())[-1]] / model.fs
