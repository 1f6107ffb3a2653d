"""Goodness of fit of a model output: the VAF, the remnant and the remnant's spectrum.

Thesis eq 4-23 (variance accounted for, :func:`vaf`), eq 4-37 (remnant ``v = y - y_hat``,
:func:`remnant`) and section 5-8 (the remnant's power spectrum as the noise model,
:func:`remnant_spectrum`). The functions take plain arrays, so they serve the FIR estimate
(:mod:`bikeid_core.ident.fir`) and the parametric fit (:mod:`bikeid_core.ident.output_error`)
alike.
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate

__all__ = ["vaf", "remnant", "remnant_spectrum", "daniell_cross_spectrum", "daniell_smooth",
           "relative_difference"]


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


def remnant(y, y_hat) -> np.ndarray:
    """Remnant ``v = y - y_hat``: the part of the measured output a model does not explain (eq 4-37).

    With ``y_hat`` the FIR model response (:func:`bikeid_core.ident.fir.simulate_fir`) this
    is the thesis's remnant; :class:`bikeid_core.ident.fir.RunFIR` carries it for a run as
    ``remnant_roll`` / ``remnant_steer``.

    Parameters
    ----------
    y : array_like, shape (n,) or (n, n_out)
        Measured output (e.g. rad).
    y_hat : array_like, same shape as ``y``
        Model output (same unit).

    Returns
    -------
    ndarray, shape like ``y``
        ``y - y_hat`` (unit of ``y``).

    Raises
    ------
    ValueError
        When the shapes differ or an entry is not finite.

    References
    ----------
    Thesis eq 4-37.

    Examples
    --------
    >>> remnant(np.array([1.5, 2.0]), np.array([1.0, 2.0]))
    array([0.5, 0. ])
    """
    y = validate.finite_array("y", y)
    y_hat = validate.finite_array("y_hat", y_hat)
    if y.shape != y_hat.shape:
        raise ValueError(f"y has shape {y.shape}, y_hat has shape {y_hat.shape}")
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


def daniell_cross_spectrum(e, fs: float, width_hz: float, norm: float | None = None) -> np.ndarray:
    """Daniell-smoothed cross-periodogram of two signals on their DFT grid, ``(F, 2, 2)``.

    ``P(f_k) = X(f_k) X(f_k)^H / norm`` with ``X = rfft(e)`` (``norm`` = N by default, or the
    taper's ``sum h^2`` for a tapered record), averaged over ``max(1, round(width_hz N / fs))``
    neighbouring bins (a moving average, reflected at 0 and Nyquist as ``P(-f) = conj P(f)``,
    so the result stays Hermitian). The per-bin convention ``E[X X^H] / N`` (rad^2 for angles):
    ``(fs / 2)`` times the one-sided density. The one estimator of the residual cross-spectrum
    the direct method's spectral sandwich (:func:`bikeid_core.ident.direct.intervals`) and the
    Whittle method (:mod:`bikeid_core.ident.whittle`) use.

    Parameters
    ----------
    e : array_like, shape (N, 2)
        The two signals (e.g. roll and steer residual, rad), already tapered if wanted.
    fs : float
        Sample rate (Hz).
    width_hz : float
        Width of the smoothing window (Hz), > 0.
    norm : float, optional
        Normalisation of the periodogram (default N).

    Returns
    -------
    ndarray, complex, shape (N // 2 + 1, 2, 2)
        ``P[k, i, j]`` estimates ``E[X_i X_j^*] / N`` at ``f_k = k fs / N``.

    Examples
    --------
    >>> e = np.random.default_rng(0).standard_normal((20000, 2))
    >>> P = daniell_cross_spectrum(e, 200.0, 2.0)
    >>> P.shape, round(float(P[1000, 0, 0].real), 1), bool(abs(P[1000, 0, 1]) < 0.2)
    ((10001, 2, 2), 1.0, True)
    """
    e = validate.finite_array("e", e, ndim=2)
    if e.shape[1] != 2:
        raise ValueError(f"e must have two columns, got shape {e.shape}")
    fs = validate.positive("fs", fs, unit="Hz")
    width_hz = validate.positive("width_hz", width_hz, unit="Hz")
    N = e.shape[0]
    norm = float(N) if norm is None else validate.positive("norm", norm)
    Ef = np.fft.rfft(e, axis=0)                                          # (F, 2)
    P = Ef[:, :, None] * Ef[:, None, :].conj() / norm
    return daniell_smooth(P, max(1, int(round(width_hz * N / fs))))


def daniell_smooth(P, m: int) -> np.ndarray:
    """Moving average of a per-bin 2 x 2 spectrum over ``m`` neighbouring DFT bins (Daniell).

    The one-sided grid is reflected at 0 and at its last bin as ``P(-f) = conj P(f)``, so the
    smoothed spectrum stays Hermitian (the smoothing of :func:`daniell_cross_spectrum`).

    Parameters
    ----------
    P : array_like, complex, shape (F, 2, 2)
        Per-bin (cross-)periodogram on the ``rfft`` grid.
    m : int
        Window length (bins), >= 1.

    Returns
    -------
    ndarray, complex, shape (F, 2, 2)

    Examples
    --------
    >>> P = np.zeros((9, 2, 2), complex); P[4] = np.eye(2) * 3
    >>> daniell_smooth(P, 3)[3:6, 0, 0].real.tolist()
    [1.0, 1.0, 1.0]
    """
    P = np.asarray(P, dtype=complex)
    m = validate.integer("m", m, lo=1)
    T = P.transpose(1, 2, 0)                                             # (2, 2, F)
    kernel = np.ones(m) / m
    pad = m
    Pp = np.concatenate([T[..., 1:pad + 1][..., ::-1].conj(), T, T[..., -pad - 1:-1][..., ::-1].conj()], axis=-1)
    Ps = np.apply_along_axis(lambda r: np.convolve(r, kernel, mode="same"), -1, Pp.reshape(4, -1))
    return np.ascontiguousarray(Ps.reshape(2, 2, -1)[..., pad:pad + T.shape[-1]].transpose(2, 0, 1))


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
