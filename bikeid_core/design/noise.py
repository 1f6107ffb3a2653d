"""Output-noise (remnant) models of the experiment-design chapter.

A :class:`NoiseModel` is the one-sided power spectral density of the roll and steer noise on a
frequency grid; chapter 5 takes it from the FIR remnant of run 105 (eq 4-37,
:func:`noise_model_from_run`), checks it against eq 5-2 with Welch averaging
(:func:`noise_model_from_signals`), and uses white noise where no run is at hand
(:func:`white_noise_model`). Convention: ``E|V_k|^2 = N f_s S_v(f_k) / 2`` for one period of
``N`` samples (:meth:`NoiseModel.line_variance`).

References
----------
de Lange (2011), MSc thesis TU Delft, eqs 4-37, 5-2 and section 5-8.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from bikeid_core import validate
from bikeid_core.ident import fir

__all__ = [
    "noise_curves",
    "NoiseModel",
    "noise_model_from_signals",
    "noise_model_from_spectra",
    "white_noise_model",
    "noise_model_from_run",
]


@dataclass(frozen=True)
class NoiseModel:
    """Output noise (remnant) model: one-sided PSD of [phi, delta] on a frequency grid.

    Attributes
    ----------
    f : ndarray, shape (n,)
        Frequencies (Hz), increasing, ``f[0] > 0``.
    S : ndarray, shape (n, 2)
        One-sided PSD of the roll and steer noise (rad^2/Hz).
    source : str
        Description of where the spectrum comes from.
    """

    f: np.ndarray
    S: np.ndarray
    source: str

    def psd(self, f_hz, output: int = 1) -> np.ndarray:
        """Log-log interpolated PSD (rad^2/Hz) at ``f_hz``; constant beyond the grid ends.

        Parameters
        ----------
        f_hz : array_like
            Frequencies (Hz), > 0.
        output : int
            0 = roll, 1 = steer.
        """
        f = np.asarray(f_hz, dtype=float)
        logS = np.interp(np.log(np.clip(f, self.f[0], self.f[-1])), np.log(self.f), np.log(self.S[:, output]))
        return np.exp(logS)

    def line_variance(self, lines, N: int, fs: float, output: int = 1) -> np.ndarray:
        """Expected ``|V_k|^2 = N f_s S_v(k f_s / N) / 2`` at DFT lines ``k`` (rad^2).

        Parameters
        ----------
        lines : array_like of int
            DFT lines (>= 1).
        N : int
            Samples per period.
        fs : float
            Sampling frequency (Hz).
        output : int
            0 = roll, 1 = steer.
        """
        k = np.asarray(lines)
        return 0.5 * N * fs * self.psd(k * fs / N, output)


def noise_model_from_signals(w, y, fs: float, nperseg: int = 2048, source: str = "") -> NoiseModel:
    """Remnant PSD of ``y = [phi, delta]`` not linearly explained by ``w`` (eq 5-2, Welch-averaged).

    ``S_v = S_yy - |S_yw|^2 / S_ww`` with Welch estimates (Hann window,
    ``nperseg`` samples, 50 % overlap): the output power that is not coherent
    with the input, i.e. eq 5-2 with the averaging that makes it non-trivial.
    Asymptotically this is the spectrum of the remnant of a two-sided FIR model.

    Parameters
    ----------
    w : array_like, shape (n,)
        Input (any unit).
    y : array_like, shape (n, 2)
        Roll and steer angle (rad).
    fs : float
        Sampling frequency (Hz).
    nperseg : int
        Welch segment length (samples).
    source : str
        Description stored on the result.

    Returns
    -------
    NoiseModel
        On the Welch grid without the DC line.

    References
    ----------
    Thesis eq 5-2, section 4-2-1 (remnant).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> w = rng.standard_normal(20000)
    >>> y = np.column_stack([0.5 * w + 0.1 * rng.standard_normal(20000), 0.2 * rng.standard_normal(20000)])
    >>> nm = noise_model_from_signals(w, y, 100.0, nperseg=256)
    >>> np.round(np.median(nm.S, axis=0) * 50, 2)   # white: S = 2 sigma^2 / fs
    array([0.01, 0.04])
    """
    w = validate.finite_array("w", w, ndim=1)
    y = validate.finite_array("y", y)
    fs = validate.positive("fs", fs, unit="Hz")
    if y.ndim != 2 or y.shape[1] != 2 or y.shape[0] != w.size:
        raise ValueError(f"y must have shape (len(w), 2) = ({w.size}, 2), got {y.shape}")
    if w.size < nperseg:
        raise ValueError(f"need at least nperseg = {nperseg} samples, got {w.size}")
    kw = dict(fs=fs, nperseg=nperseg, window="hann", detrend="constant")
    f, Sww = signal.welch(w, **kw)
    S = []
    for j in range(2):
        _, Syy = signal.welch(y[:, j], **kw)
        _, Syw = signal.csd(y[:, j], w, **kw)
        S.append(np.maximum(Syy - np.abs(Syw) ** 2 / Sww, 1e-3 * Syy))
    S = np.column_stack(S)
    return NoiseModel(f=f[1:], S=S[1:], source=source or "Welch remnant (eq 5-2)")


def noise_model_from_spectra(f, S, source: str) -> NoiseModel:
    """Wrap a given one-sided PSD (rad^2/Hz) of [phi, delta] as a :class:`NoiseModel`.

    Parameters
    ----------
    f : array_like, shape (n,)
        Frequencies (Hz), increasing; non-positive entries are dropped.
    S : array_like, shape (n, 2)
        One-sided PSD (rad^2/Hz), positive.
    source : str
        Description.

    Returns
    -------
    NoiseModel

    Examples
    --------
    >>> noise_model_from_spectra([0.0, 1.0, 2.0], np.ones((3, 2)), "x").f.tolist()
    [1.0, 2.0]
    """
    f = validate.finite_array("f", f, ndim=1)
    S = validate.finite_array("S", S)
    if S.shape != (f.size, 2):
        raise ValueError(f"S must have shape (len(f), 2) = ({f.size}, 2), got {S.shape}")
    keep = f > 0
    if keep.sum() < 2 or np.any(np.diff(f[keep]) <= 0) or np.any(S[keep] <= 0):
        raise ValueError("need >= 2 positive, increasing frequencies and a positive PSD")
    return NoiseModel(f=f[keep], S=S[keep], source=source)


def white_noise_model(sigma_phi: float, sigma_delta: float, fs: float = 200.0) -> NoiseModel:
    """White output noise with the given standard deviations (rad): ``S = 2 sigma^2 / fs``.

    Parameters
    ----------
    sigma_phi, sigma_delta : float
        Noise standard deviations (rad).
    fs : float
        Sampling frequency (Hz).

    Returns
    -------
    NoiseModel

    Examples
    --------
    >>> white_noise_model(0.01, 0.02).line_variance([5], 1000, 200.0, output=1).round(6)
    array([0.4])
    """
    sigma_phi = validate.positive("sigma_phi", sigma_phi, unit="rad")
    sigma_delta = validate.positive("sigma_delta", sigma_delta, unit="rad")
    fs = validate.positive("fs", fs, unit="Hz")
    f = np.array([1e-3, fs / 2])
    S = np.tile([2 * sigma_phi**2 / fs, 2 * sigma_delta**2 / fs], (2, 1))
    return NoiseModel(f=f, S=S, source=f"white noise, sigma = ({sigma_phi}, {sigma_delta}) rad")


def noise_model_from_run(pre, nperseg: int = 2048, identified=None) -> NoiseModel:
    """Noise model of chapter 5: Welch PSD of the FIR remnant of a measured run (section 4-2-1).

    Uses ``bikeid_core.ident.fir.identify_run(pre).remnant_spectrum()`` (eq 4-37 remnant).

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
        Pre-processed run (run 105 in the thesis).
    nperseg : int
        Welch segment length (samples).
    identified : bikeid_core.ident.fir.RunFIR, optional
        Re-use an FIR identification of ``pre``.

    Returns
    -------
    NoiseModel
    """
    res = fir.identify_run(pre) if identified is None else identified
    f, S = res.remnant_spectrum(nperseg=nperseg)
    return noise_model_from_spectra(f, S, source=f"FIR remnant of run {pre.run_id} (Welch, {nperseg} samples)")


def noise_curves(noise: NoiseModel, pre=None, nperseg: int = 2048):
    """The noise model's roll and steer remnant PSDs, and eq 5-2 (Welch) on the measured run.

    The cross-check (eq 5-2 with Welch averaging on the measured run) is added when ``pre``
    is given.

    Parameters
    ----------
    noise : NoiseModel
        The output noise model (its ``f`` in Hz).
    pre : Preprocessed, optional
        The measured run (``w`` N, ``y`` (n, 2) rad, ``fs`` Hz).
    nperseg : int, default 2048
        Welch segment length (samples).

    Returns
    -------
    curves : list of ndarray, shape (n_f,)
        PSDs on ``noise.f`` (rad^2/Hz).
    labels : list of str
    """
    curves, labels = [noise.psd(noise.f, 0), noise.psd(noise.f, 1)], ["roll remnant", "steer remnant"]
    if pre is not None:
        cross = noise_model_from_signals(pre.w, pre.y, pre.fs, nperseg=nperseg)
        curves.append(cross.psd(noise.f, 1))
        labels.append("steer, eq 5-2 (Welch)")
    return curves, labels
