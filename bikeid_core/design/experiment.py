"""Experiment design: Fisher information, expected accuracy and the simulation study.

Thesis chapter 5 designs a frequency-domain identification experiment for the
rider gains: a crested ten-sine roll-torque perturbation (``bikeid_core.design.signals``),
the parameter sensitivities of the closed-loop steer response
(``bikeid_core.models.symbolic``), the covariance of the frequency-domain estimate
(eq 5-5), and a simulation study (section 5-8) with the nonparametric estimate
at the excited lines (eq 5-1), a noise estimate from the other lines (eq 5-2)
and a weighted frequency-domain fit (eq 5-3).

Conventions (one period of ``N`` samples of a periodic steady state):

* DFT ``X_k = sum_n x_n exp(-2 pi i k n / N)`` (``numpy.fft.rfft``);
* the noise model is a one-sided power spectral density ``S_v(f)`` (rad^2/Hz),
  so that ``E|V_k|^2 = N f_s S_v(f_k) / 2``;
* the frequency-domain estimate ``G_hat_k = Y_k / W_k`` then has the complex
  variance ``E|V_k|^2 / |W_k|^2`` and the Fisher information of the gains is
  ``F = 2 sum_k Re(dG_k^H dG_k) |W_k|^2 / E|V_k|^2`` (sum over excited lines);
  :func:`fisher_information`. Eq 5-5 as printed, ``(1/N) [sum ...]^-1`` with
  periodogram spectra, is this covariance divided by ``N`` (see
  :func:`sem` with ``convention="thesis"``).

References
----------
de Lange (2011), MSc thesis TU Delft, chapter 5; Ljung (1987), ch. 9 and 13;
Pintelon & Schoukens (2012), ch. 2 and 5.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize, signal

from bikeid_core.models import symbolic
from bikeid_core.models import whipple as _whipple
from bikeid_core.models.rider import GAIN_NAMES, TABLE_4_1, RiderGains, RiderModel
from bikeid_core.design.signals import Multisine, design_multisine
from bikeid_core.models.whipple import WhippleModel

__all__ = [
    "H_FW_ROLL",
    "THESIS_MATRICES",
    "THESIS_TABLE_4_1",
    "THESIS_TABLE_5_1",
    "THESIS_TABLE_5_2",
    "ReducedModel",
    "NoiseModel",
    "thesis_bicycle",
    "reduced_models",
    "noise_model_from_spectra",
    "noise_model_from_signals",
    "white_noise_model",
    "line_sensitivities",
    "check_sensitivities",
    "fisher_information",
    "sem",
    "band_fractions",
    "simulate_periodic",
    "estimate_frf",
    "noise_from_nonexcited",
    "fit_frequency_domain",
    "SimulationResult",
    "simulation_study",
    "monte_carlo",
    "d_optimal_power",
    "design_information",
    "compare_designs",
    "noise_model_from_run",
    "ChapterInputs",
    "chapter_inputs",
    "bench",
    "EQ_5_10_PRINTED",
    "by_gain",
    "gains_table",
    "sensitivity_curves",
    "band_table",
    "frequency_table",
    "sem_table",
    "line_noise_table",
    "table_5_2",
    "thesis_error_ratio",
    "monte_carlo_table",
    "offdiagonal_table",
    "design_table",
    "chapter_results",
]

#: Pure roll torque perturbation, eq 5-8: f_e = [1, 0]^T w with w in N m.
H_FW_ROLL = np.array([1.0, 0.0])

#: Bicycle + passive rider matrices printed in thesis section 3-1-2 (run 105's bicycle and rider).
THESIS_MATRICES = _whipple.THESIS_MATRICES

#: Selected reduced models of thesis Table 4-1 (tau_d = 0), as printed, by speed (m/s):
#: the rows Table 4-1 marks as selected (their free gains match Table 5-1's columns).
THESIS_TABLE_4_1 = {
    TABLE_4_1[run]["v"]: {k: g for k, g in TABLE_4_1[run]["tau0"][TABLE_4_1[run]["selected"]["tau0"]][0].items()
                          if g is not None}
    for run in (105, 282, 285)
}

#: Thesis Table 5-1: normalised SEM per gain of the three reduced models (as printed).
THESIS_TABLE_5_1 = {
    3.2: {"k_phi_p": 58.10e-6, "k_phi_d": 6.64e-6, "k_delta_i": 35.59e-6, "k_delta_d": 9.55e-6},
    4.3: {"k_phi_p": 182.32e-6, "k_phi_d": 42.81e-6, "k_phi_dd": 157.33e-6, "k_delta_p": 88.23e-6,
          "k_delta_i": 67.09e-6, "k_delta_d": 79.85e-6},
    7.4: {"k_phi_p": 173.69e-6, "k_phi_d": 15.51e-6, "k_delta_i": 87.07e-6, "k_delta_d": 20.43e-6},
}

#: Thesis Table 5-2: true and estimated gains of the 3.2 m/s simulation study (as printed).
THESIS_TABLE_5_2 = {
    "true": {"k_phi_p": 36.7135, "k_phi_d": 32.9633, "k_delta_i": 89.2661, "k_delta_d": -3.2486},
    "estimated": {"k_phi_p": 36.6692, "k_phi_d": 32.5039, "k_delta_i": 86.7232, "k_delta_d": -3.2466},
    "relative_error": {"k_phi_p": 0.0012, "k_phi_d": 0.0139, "k_delta_i": 0.0285, "k_delta_d": 0.0006},
}


@dataclass(frozen=True)
class ReducedModel:
    """A reduced rider model at one speed.

    Attributes
    ----------
    v : float
        Forward speed (m/s).
    rider : RiderModel
        Rider (gains, lag, delay).
    free : tuple of str
        The non-zero (identified) gains, in :data:`GAIN_NAMES` order.
    label : str
        Short description for tables and figures.
    source : str
        Where the gains come from (e.g. ``"thesis Table 4-1"``).
    """

    v: float
    rider: RiderModel
    free: tuple
    label: str
    source: str

    @property
    def theta(self) -> np.ndarray:
        """Free gains as an array, shape (len(free),)."""
        return np.array([getattr(self.rider.gains, k) for k in self.free])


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


def thesis_bicycle(g: float = 9.81) -> WhippleModel:
    """Run 105's bicycle + rider from the matrices printed in thesis section 3-1-2.

    Parameters
    ----------
    g : float
        Gravity (m/s^2).

    Returns
    -------
    WhippleModel

    Examples
    --------
    >>> thesis_bicycle().M[0, 0]
    np.float64(131.5085)
    """
    return WhippleModel(THESIS_MATRICES["M"], THESIS_MATRICES["C1"], THESIS_MATRICES["K0"],
                        THESIS_MATRICES["K2"], g=g)


def reduced_models(gains_32: dict | None = None, source_32: str | None = None, v_32: float = 3.2) -> dict:
    """The three reduced models of chapter 5 (3.2, 4.3 and 7.4 m/s).

    Parameters
    ----------
    gains_32 : dict, optional
        Gains of our own reduced 3.2 m/s model (e.g. from ``bikeid_core.ident.reduction``);
        default: the thesis's Table 4-1 four-gain row.
    source_32 : str, optional
        Label of ``gains_32``.
    v_32 : float
        Speed (m/s) of the 3.2 m/s model (e.g. the run's measured mean speed).

    Returns
    -------
    dict[float, ReducedModel]
        Keyed by speed (m/s). Neuromuscular lag with ``rider.OMEGA_C`` and
        ``rider.ZETA``, no delay (Table 4-1's tau_d = 0 rows).

    Examples
    --------
    >>> m = reduced_models()
    >>> m[3.2].free
    ('k_phi_p', 'k_phi_d', 'k_delta_i', 'k_delta_d')
    """
    out = {}
    for v, row in THESIS_TABLE_4_1.items():
        src, short = "thesis Table 4-1 (published gains)", "thesis Table 4-1"
        v_model = v
        if v == 3.2 and gains_32 is not None:
            row, src, short, v_model = gains_32, source_32 or "our fit", "ours", float(v_32)
        bad = [k for k in row if k not in GAIN_NAMES]
        if bad:
            raise ValueError(f"unknown gain names {bad}; expected names from {GAIN_NAMES}")
        gains = RiderGains(**{k: float(x) for k, x in row.items()})
        free = tuple(k for k in GAIN_NAMES if getattr(gains, k) != 0.0)
        label = f"v = {v_model:.2f} m/s, {len(free)} gains ({short})"
        out[v] = ReducedModel(v=v_model, rider=RiderModel(gains), free=free, label=label, source=src)
    return out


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
    w = np.asarray(w, dtype=float)
    y = np.asarray(y, dtype=float)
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
    f = np.asarray(f, dtype=float)
    S = np.asarray(S, dtype=float)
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
    f = np.array([1e-3, fs / 2])
    S = np.tile([2 * sigma_phi**2 / fs, 2 * sigma_delta**2 / fs], (2, 1))
    return NoiseModel(f=f, S=S, source=f"white noise, sigma = ({sigma_phi}, {sigma_delta}) rad")


def line_sensitivities(bike, model: ReducedModel, f_hz, H_fw=H_FW_ROLL, output: str = "delta",
                       normalized: bool = False):
    """``G`` and ``dG/dtheta`` of a reduced model at frequencies ``f_hz`` (thin wrapper).

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        Rider model; its free gains are differentiated.
    f_hz : array_like, shape (n,)
        Frequencies (Hz), > 0.
    H_fw : array_like, shape (2,)
        Input map (eq 5-8 roll torque by default, w in N m).
    output : {"delta", "phi"}
        Closed-loop output.
    normalized : bool
        Return ``theta dG/dtheta``.

    Returns
    -------
    G : ndarray, shape (n,), complex
    dG : ndarray, shape (len(model.free), n), complex

    Examples
    --------
    >>> m = reduced_models()[3.2]
    >>> G, dG = line_sensitivities(thesis_bicycle(), m, [1.0, 2.0])
    >>> dG.shape
    (4, 2)
    """
    G, dG, _ = symbolic.closed_loop_sensitivities(
        bike, model.v, model.rider, f_hz, free=model.free, H_fw=H_fw, output=output, normalized=normalized)
    return G, dG


def check_sensitivities(bike, model: ReducedModel, f_hz, H_fw=H_FW_ROLL, rel_step: float = 1e-6) -> dict:
    """Compare the symbolic ``G_delta`` and ``dG_delta/dtheta`` with the numeric closed loop.

    The reference is ``bikeid_core.models.loop.closed_loop_frequency_response`` (eq 2-34
    evaluated numerically) and its central differences in each free gain.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        Rider model.
    f_hz : array_like, shape (n,)
        Frequencies (Hz), > 0.
    H_fw : array_like, shape (2,)
        Input map.
    rel_step : float
        Relative finite-difference step.

    Returns
    -------
    dict
        ``G`` (max relative difference of G over the grid) and, per free gain,
        the max of ``|dG_sym - dG_fd| / max |dG_fd|``.

    Examples
    --------
    >>> r = check_sensitivities(thesis_bicycle(), reduced_models()[3.2], [0.5, 2.0])
    >>> bool(r["G"] < 1e-10 and max(r[k] for k in r if k != "G") < 1e-6)
    True
    """
    from bikeid_core.models import loop

    f = np.asarray(f_hz, dtype=float)
    omega = 2 * np.pi * f
    G, dG = line_sensitivities(bike, model, f, H_fw=H_fw)

    def G_num(gains):
        return loop.closed_loop_frequency_response(bike, model.v, model.rider.replace(gains=gains), H_fw, omega)[:, 1]

    out = {"G": float(np.max(np.abs(G / G_num(model.rider.gains) - 1)))}
    for j, name in enumerate(model.free):
        k0 = getattr(model.rider.gains, name)
        h = rel_step * max(1.0, abs(k0))
        fd = (G_num(model.rider.gains.replace(**{name: k0 + h}))
              - G_num(model.rider.gains.replace(**{name: k0 - h}))) / (2 * h)
        out[name] = float(np.max(np.abs(dG[j] - fd)) / np.max(np.abs(fd)))
    return out


def fisher_information(dG, W_lines, var_V) -> np.ndarray:
    """Fisher information of the gains from one period at the excited lines.

    ``F = 2 sum_k Re(conj(dG_k) dG_k^T) |W_k|^2 / E|V_k|^2``: each excited
    line gives a complex estimate ``Y_k / W_k`` with circular Gaussian error
    of variance ``E|V_k|^2 / |W_k|^2`` (real and imaginary parts each half).

    Parameters
    ----------
    dG : array_like, shape (p, n), complex
        Sensitivities at the excited lines (rad/N m per gain unit).
    W_lines : array_like, shape (n,), complex
        Input DFT at the lines (N m).
    var_V : array_like, shape (n,)
        Expected noise DFT power ``E|V_k|^2`` at the lines (rad^2).

    Returns
    -------
    ndarray, shape (p, p)
        In 1 / gain units squared.

    References
    ----------
    Thesis eq 5-5 (corrected normalisation, see module docstring); Ljung (1987) eq 9.53.

    Examples
    --------
    >>> fisher_information([[1.0 + 0j]], [2.0], [1.0])
    array([[8.]])
    """
    dG = np.atleast_2d(np.asarray(dG, dtype=complex))
    wgt = np.abs(np.asarray(W_lines)) ** 2 / np.asarray(var_V, dtype=float)
    if wgt.shape != (dG.shape[1],):
        raise ValueError(f"W_lines and var_V need {dG.shape[1]} entries (one per line), got {wgt.shape}")
    return 2.0 * np.real((np.conj(dG) * wgt) @ dG.T)


def sem(F, theta=None, N: int | None = None, convention: str = "correct") -> dict:
    """Standard errors from a Fisher information matrix.

    Parameters
    ----------
    F : array_like, shape (p, p)
        Fisher information (:func:`fisher_information`).
    theta : array_like, shape (p,), optional
        Parameter values, to normalise (``SEM / |theta|``).
    N : int, optional
        Samples per period; needed for ``convention="thesis"``.
    convention : {"correct", "thesis"}
        ``"thesis"`` applies eq 5-5 as printed, ``(1/N) [sum ...]^-1`` with
        periodogram spectra, i.e. divides the covariance by ``N``.

    Returns
    -------
    dict
        ``cov`` (p, p); ``sem`` (p,) = sqrt(diag(cov)) (marginal, includes the
        off-diagonal coupling); ``sem_conditional`` (p,) = 1/sqrt(diag(F))
        (what one gets by ignoring the off-diagonal information; never larger);
        ``corr`` (p, p); and ``sem_normalized`` if ``theta`` is given.

    Examples
    --------
    >>> r = sem(np.array([[4.0, 0.0], [0.0, 1.0]]), theta=[1.0, 2.0])
    >>> r["sem"].tolist(), r["sem_normalized"].tolist()
    ([0.5, 1.0], [0.5, 0.5])
    """
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[0] != F.shape[1]:
        raise ValueError(f"F must be square, got shape {F.shape}")
    cov = np.linalg.inv(F)
    cond = 1.0 / np.sqrt(np.diag(F))
    if convention == "thesis":
        if N is None:
            raise ValueError("convention='thesis' needs N (samples per period)")
        cov = cov / N
        cond = cond / np.sqrt(N)
    elif convention != "correct":
        raise ValueError(f"convention must be 'correct' or 'thesis', got {convention!r}")
    s = np.sqrt(np.diag(cov))
    out = {"cov": cov, "sem": s, "sem_conditional": cond, "corr": cov / np.outer(s, s)}
    if theta is not None:
        out["sem_normalized"] = s / np.abs(np.asarray(theta, dtype=float))
    return out


def band_fractions(f_hz, dG, band=(0.2, 4.0), level: float = 0.01) -> dict:
    """Where the squared sensitivities live: share inside ``band`` and peak frequency.

    Parameters
    ----------
    f_hz : array_like, shape (n,)
        Frequency grid (Hz), increasing.
    dG : array_like, shape (p, n)
        Sensitivities (normalised or not; shares are per gain).
    band : (float, float)
        Band (Hz), eq 5-9.
    level : float
        Relative level (of the peak of ``|dG|^2``) that defines ``f_low``, ``f_high``.

    Returns
    -------
    dict
        ``fraction`` (p,): ``int_band |dG|^2 df / int |dG|^2 df`` over the grid;
        ``f_peak`` (p,): frequency of the maximum of ``|dG|^2`` (Hz);
        ``f_low``, ``f_high`` (p,): lowest and highest grid frequency where
        ``|dG|^2 >= level * max |dG|^2`` (Hz).

    Examples
    --------
    >>> f = np.linspace(0.01, 10, 1000)
    >>> r = band_fractions(f, [np.exp(-((f - 1) ** 2))], band=(0.2, 4.0))
    >>> round(float(r["f_peak"][0]), 1), bool(r["fraction"][0] > 0.9)
    (1.0, True)
    """
    f = np.asarray(f_hz, dtype=float)
    P = np.abs(np.atleast_2d(dG)) ** 2
    inside = (f >= band[0]) & (f <= band[1])
    total = np.trapezoid(P, f, axis=1)
    part = np.trapezoid(np.where(inside, P, 0.0), f, axis=1)
    above = P >= level * P.max(axis=1, keepdims=True)
    f_low = np.array([f[row].min() for row in above])
    f_high = np.array([f[row].max() for row in above])
    return {"fraction": part / total, "f_peak": f[np.argmax(P, axis=1)], "f_low": f_low, "f_high": f_high}


def simulate_periodic(G_lines, ms: Multisine, noise: NoiseModel | None = None, rng=None,
                      time_domain: bool = True):
    """Periodic steady-state response to one period of a multisine, plus noise (via the FFT).

    The input is the continuous multisine (a finite sum of cosines on the DFT
    grid). For a stable loop, after the transient has died out, the response is
    exactly ``Y_k = G(j 2 pi k / T) W_k`` at the excited lines and zero
    elsewhere, so one period is obtained without time stepping. Noise is drawn
    in the frequency domain as independent circular complex Gaussian DFT
    coefficients with ``E|V_k|^2 = N f_s S_v(f_k) / 2`` on every line
    0 < k < N/2 (a period of stationary Gaussian noise with PSD ``S_v``).

    Parameters
    ----------
    G_lines : array_like, shape (n_out, n_lines), complex
        Closed-loop response at ``ms.lines`` for each output (rad/N m), output
        order ``[phi, delta]`` (or just the outputs wanted; noise uses output index).
    ms : Multisine
        The input period.
    noise : NoiseModel, optional
        Output noise; None for the noise-free response.
    rng : numpy.random.Generator, optional
        Required when ``noise`` is given.
    time_domain : bool
        Also return the time signals (one inverse FFT per output).

    Returns
    -------
    Y : ndarray, shape (n_out, N // 2 + 1), complex
        DFT of the outputs.
    y : ndarray, shape (n_out, N) or None
        Output time signals (rad).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**10, fs=20.0, f_band=(0.2, 4.0), n_starts=1)
    >>> Y, y = simulate_periodic(np.ones((1, 10)), ms)
    >>> bool(np.allclose(y[0], ms.w))
    True
    """
    G_lines = np.atleast_2d(np.asarray(G_lines, dtype=complex))
    n_out = G_lines.shape[0]
    if G_lines.shape[1] != ms.lines.size:
        raise ValueError(f"G_lines needs {ms.lines.size} columns (one per excited line), got {G_lines.shape}")
    W = np.fft.rfft(ms.w)
    Y = np.zeros((n_out, W.size), dtype=complex)
    Y[:, ms.lines] = G_lines * W[ms.lines]
    if noise is not None:
        if rng is None:
            raise ValueError("rng (numpy.random.default_rng(seed)) is required to draw noise")
        k = np.arange(1, ms.N // 2)
        for j in range(n_out):
            var = noise.line_variance(k, ms.N, ms.fs, output=j if n_out == 2 else 1)
            Y[j, k] += np.sqrt(var / 2) * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
    y = np.fft.irfft(Y, n=ms.N, axis=1) if time_domain else None
    return Y, y


def estimate_frf(Y, W, lines) -> np.ndarray:
    """Nonparametric estimate at the excited lines, eq 5-1: ``G_hat = Phi_yw / Phi_w = Y_k / W_k``.

    Parameters
    ----------
    Y : array_like, shape (..., N // 2 + 1), complex
        Output DFT.
    W : array_like, shape (N // 2 + 1,), complex
        Input DFT.
    lines : array_like of int, shape (n,)
        Excited lines.

    Returns
    -------
    ndarray, shape (..., n), complex

    Examples
    --------
    >>> estimate_frf(np.array([0, 2j, 0]), np.array([0, 1.0, 0]), [1])
    array([0.+2.j])
    """
    Y = np.asarray(Y)
    W = np.asarray(W)
    return Y[..., lines] / W[lines]


def noise_from_nonexcited(Y, lines, n_neighbours: int = 8) -> np.ndarray:
    """Noise power ``E|V_k|^2`` at the excited lines from the non-excited neighbours (eq 5-2).

    At a non-excited line ``W_k = 0`` so eq 5-2 gives ``Phi_v = Phi_y``; the
    mean of ``|Y_j|^2`` over the ``n_neighbours`` nearest non-excited lines on
    each side is the estimate at an excited line (the thesis's "averaging and
    interpolation").

    Parameters
    ----------
    Y : array_like, shape (..., N // 2 + 1), complex
        Output DFT.
    lines : array_like of int, shape (n,)
        Excited lines.
    n_neighbours : int
        Non-excited lines used on each side.

    Returns
    -------
    ndarray, shape (..., n)
        Estimated ``E|V_k|^2`` (rad^2).

    Examples
    --------
    >>> Y = np.ones(64, complex); Y[10] = 100.0
    >>> noise_from_nonexcited(Y, [10], n_neighbours=2)
    array([1.])
    """
    Y = np.asarray(Y)
    lines = np.asarray(lines, dtype=int)
    n_bins = Y.shape[-1]
    excited = np.zeros(n_bins, bool)
    excited[lines] = True
    excited[0] = True  # DC carries the mean, not noise
    excited[-1] = True  # Nyquist line
    P = np.abs(Y) ** 2
    out = np.empty(Y.shape[:-1] + (lines.size,))
    for i, k in enumerate(lines):
        idx = []
        for step in (-1, 1):
            j, found = k + step, 0
            while 0 <= j < n_bins and found < n_neighbours:
                if not excited[j]:
                    idx.append(j)
                    found += 1
                j += step
        out[..., i] = P[..., idx].mean(axis=-1)
    return out


def fit_frequency_domain(G_hat, weights, bike, model: ReducedModel, f_lines, theta0=None,
                         H_fw=H_FW_ROLL, output: str = "delta"):
    """Weighted frequency-domain fit of the free gains, eq 5-3/5-4.

    Minimises ``sum_k weights_k |G_hat_k - G(j 2 pi f_k, theta)|^2`` with
    ``scipy.optimize.least_squares`` (trust region), the analytic Jacobian from
    :mod:`bikeid_core.models.symbolic`, and the gains scaled by ``theta0`` (eq 4-43).

    Parameters
    ----------
    G_hat : array_like, shape (n,), complex
        Nonparametric estimate at the lines.
    weights : array_like, shape (n,)
        ``|W_k|^2 / E|V_k|^2`` (eq 5-3's ``Phi_u / Phi_v``).
    bike : WhippleModel
        Bicycle (known a priori: the indirect approach, section 5-2).
    model : ReducedModel
        Structure (which gains are free) and the fixed lag/delay.
    f_lines : array_like, shape (n,)
        Line frequencies (Hz).
    theta0 : array_like, shape (p,), optional
        Start (default: the model's gains).
    H_fw : array_like, shape (2,)
        Input map.
    output : {"delta", "phi"}
        Output fitted (the thesis fits the steer angle).

    Returns
    -------
    dict
        ``theta`` (p,), ``cost`` (eq 5-3 sum), ``nfev``, ``success``, ``fisher`` (p, p)
        at the estimate with the given weights.

    Examples
    --------
    >>> m = reduced_models()[3.2]
    >>> bike = thesis_bicycle()
    >>> f = np.linspace(0.2, 4.0, 10)
    >>> G, _ = line_sensitivities(bike, m, f)
    >>> r = fit_frequency_domain(G, np.ones(10), bike, m, f, theta0=0.8 * m.theta)
    >>> bool(np.allclose(r["theta"], m.theta, rtol=1e-6))
    True
    """
    G_hat = np.asarray(G_hat, dtype=complex)
    f_lines = np.asarray(f_lines, dtype=float)
    sw = np.sqrt(np.asarray(weights, dtype=float))
    if not (G_hat.shape == sw.shape == f_lines.shape):
        raise ValueError(f"G_hat, weights and f_lines must have the same shape, got "
                         f"{G_hat.shape}, {sw.shape}, {f_lines.shape}")
    scale = model.theta.copy()
    x0 = np.ones_like(scale) if theta0 is None else np.asarray(theta0, dtype=float) / scale
    base = model.rider.gains.as_array()
    idx = [GAIN_NAMES.index(k) for k in model.free]
    cl = symbolic.derive_closed_loop(model.free, output)
    s = 2j * np.pi * f_lines
    mats = [np.asarray(getattr(bike, n), dtype=float).ravel() for n in ("M", "C1", "K0", "K2")]
    fixed_args = [float(model.v), float(bike.g), *np.concatenate(mats), float(H_fw[0]), float(H_fw[1]),
                  model.rider.omega_c, model.rider.zeta]
    G_tau = symbolic.delay_response(s, model.rider.tau_d, model.rider.delay, model.rider.pade_order)
    cache = {}

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            k = base.copy()
            k[idx] = x * scale
            out = cl.numeric(s, *fixed_args, G_tau, *k)
            G = np.broadcast_to(np.asarray(out[0], dtype=complex), s.shape)
            dG = np.array([np.broadcast_to(np.asarray(d, dtype=complex), s.shape) for d in out[1:]])
            cache.clear()
            cache[key] = (G, dG * scale[:, None])
        return cache[key]

    def res(x):
        e = sw * (G_hat - evaluate(x)[0])
        return np.concatenate([e.real, e.imag])

    def jac(x):
        J = -(sw * evaluate(x)[1]).T
        return np.concatenate([J.real, J.imag])

    sol = optimize.least_squares(res, x0, jac=jac, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                                 gtol=1e-12, max_nfev=200)
    theta = sol.x * scale
    dG = evaluate(sol.x)[1] / scale[:, None]
    F = 2.0 * np.real((np.conj(dG) * sw**2) @ dG.T)
    return {"theta": theta, "cost": float(2 * sol.cost), "nfev": int(sol.nfev), "success": bool(sol.success),
            "fisher": F}


@dataclass
class SimulationResult:
    """One simulated experiment and its identification (section 5-8).

    Attributes
    ----------
    ms : Multisine
        Input.
    y : ndarray, shape (2, N)
        Simulated roll and steer angle (rad), noise included.
    y_det : ndarray, shape (2, N)
        Noise-free part (rad).
    v_noise : ndarray, shape (2, N)
        Noise part (rad).
    G_true : ndarray, shape (2, n_lines), complex
        True closed loop at the lines (phi, delta).
    G_hat : ndarray, shape (2, n_lines), complex
        Estimate (eq 5-1).
    var_V_hat : ndarray, shape (2, n_lines)
        Noise power estimate at the lines (eq 5-2).
    theta_true, theta_hat : ndarray, shape (p,)
        True and estimated free gains.
    free : tuple of str
        Gain names.
    fit : dict
        Output of :func:`fit_frequency_domain`.
    """

    ms: Multisine
    y: np.ndarray
    y_det: np.ndarray
    v_noise: np.ndarray
    G_true: np.ndarray
    G_hat: np.ndarray
    var_V_hat: np.ndarray
    theta_true: np.ndarray
    theta_hat: np.ndarray
    free: tuple
    fit: dict = field(repr=False)

    @property
    def relative_error(self) -> np.ndarray:
        """``(theta_0 - theta_hat) / theta_0`` as in Table 5-2."""
        return (self.theta_true - self.theta_hat) / self.theta_true


def simulation_study(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, seed: int,
                     H_fw=H_FW_ROLL, n_neighbours: int = 8, start_factor: float = 0.8) -> SimulationResult:
    """Simulate the designed experiment once and identify the gains (section 5-8).

    Steps: periodic steady state of the closed loop driven by ``ms`` plus noise
    from ``noise`` (:func:`simulate_periodic`); ``G_hat = Y/W`` at the excited
    lines (eq 5-1); noise power from the non-excited lines (eq 5-2,
    :func:`noise_from_nonexcited`); weighted fit of the steer response
    (eq 5-3) from ``start_factor * theta_0``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        The "true" rider (also the identified structure).
    ms : Multisine
        Input (N m).
    noise : NoiseModel
        Output noise.
    seed : int
        Seed of ``numpy.random.default_rng`` for the noise.
    H_fw : array_like, shape (2,)
        Input map (eq 5-8).
    n_neighbours : int
        Non-excited lines per side for the noise estimate.
    start_factor : float
        The fit starts at ``start_factor * theta_0``.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> r = simulation_study(thesis_bicycle(), reduced_models()[3.2], ms, white_noise_model(1e-4, 1e-4, 25.0), 1)
    >>> bool(np.all(np.abs(r.relative_error) < 0.05))
    True
    """
    rng = np.random.default_rng(seed)
    f = ms.frequencies_hz
    G_phi, _ = line_sensitivities(bike, model, f, H_fw=H_fw, output="phi")
    G_delta, _ = line_sensitivities(bike, model, f, H_fw=H_fw, output="delta")
    G_true = np.vstack([G_phi, G_delta])
    Y0, y_det = simulate_periodic(G_true, ms)
    Yn, v_noise = simulate_periodic(np.zeros_like(G_true), ms, noise, rng)
    Y = Y0 + Yn
    W = np.fft.rfft(ms.w)
    G_hat = estimate_frf(Y, W, ms.lines)
    var_V_hat = noise_from_nonexcited(Y, ms.lines, n_neighbours)
    weights = np.abs(W[ms.lines]) ** 2 / var_V_hat[1]
    fit = fit_frequency_domain(G_hat[1], weights, bike, model, f, theta0=start_factor * model.theta, H_fw=H_fw)
    return SimulationResult(ms=ms, y=y_det + v_noise, y_det=y_det, v_noise=v_noise, G_true=G_true, G_hat=G_hat,
                            var_V_hat=var_V_hat, theta_true=model.theta, theta_hat=fit["theta"],
                            free=model.free, fit=fit)


def monte_carlo(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, n_runs: int = 200,
                master_seed: int = 5, H_fw=H_FW_ROLL, n_neighbours: int = 8) -> dict:
    """Repeat the simulation study over ``n_runs`` noise realisations (frequency domain only).

    Only the DFT lines needed (excited lines and their neighbours) are drawn,
    with the same distribution as :func:`simulate_periodic`; the seeds of the
    runs are spawned from ``numpy.random.SeedSequence(master_seed)``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        True rider and identified structure.
    ms : Multisine
        Input.
    noise : NoiseModel
        Output noise.
    n_runs : int
        Number of realisations (>= 2).
    master_seed : int
        Seed of the seed sequence.
    H_fw : array_like, shape (2,)
        Input map.
    n_neighbours : int
        Non-excited lines per side for the noise estimate.

    Returns
    -------
    dict
        ``theta_hat`` (n_runs, p); ``std`` (p,) empirical standard deviation;
        ``bias`` (p,); ``predicted_sem`` (p,) from the true noise model
        (:func:`fisher_information`); ``predicted_sem_thesis`` (p,) with eq 5-5
        as printed; ``sem_fit_mean`` (p,) mean of the per-run SEM from the
        estimated weights; ``cov_empirical`` (p, p); ``cov_predicted`` (p, p);
        ``converged`` (n_runs,) bool; ``elapsed`` (s).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> r = monte_carlo(thesis_bicycle(), reduced_models()[3.2], ms, white_noise_model(1e-3, 1e-3, 25.0), n_runs=5)
    >>> r["theta_hat"].shape
    (5, 4)
    """
    n_runs = int(n_runs)
    if n_runs < 2:
        raise ValueError(f"n_runs must be >= 2, got {n_runs}")
    t0 = time.perf_counter()
    f = ms.frequencies_hz
    G_true, dG = line_sensitivities(bike, model, f, H_fw=H_fw)
    W = np.fft.rfft(ms.w)
    Wl = W[ms.lines]
    # lines needed: excited lines and enough neighbours
    need = set(ms.lines.tolist())
    for k in ms.lines:
        need.update(range(max(1, k - 3 * n_neighbours), min(ms.N // 2, k + 3 * n_neighbours + 1)))
    need = np.array(sorted(need))
    var_need = noise.line_variance(need, ms.N, ms.fs, output=1)
    var_lines = noise.line_variance(ms.lines, ms.N, ms.fs, output=1)
    F_true = fisher_information(dG, Wl, var_lines)
    pred = sem(F_true, model.theta)
    pred_thesis = sem(F_true, model.theta, N=ms.N, convention="thesis")
    Y_full = np.zeros(ms.N // 2 + 1, dtype=complex)
    pos = np.searchsorted(need, ms.lines)
    seeds = np.random.SeedSequence(master_seed).spawn(n_runs)
    est, sems, ok = [], [], []
    for ss in seeds:
        rng = np.random.default_rng(ss)
        V = np.sqrt(var_need / 2) * (rng.standard_normal(need.size) + 1j * rng.standard_normal(need.size))
        Yn = V.copy()
        Yn[pos] += G_true * Wl
        Y_full[need] = Yn
        G_hat = Y_full[ms.lines] / Wl
        var_hat = noise_from_nonexcited(Y_full, ms.lines, n_neighbours)
        fit = fit_frequency_domain(G_hat, np.abs(Wl) ** 2 / var_hat, bike, model, f, H_fw=H_fw)
        est.append(fit["theta"])
        ok.append(fit["success"])
        try:
            sems.append(np.sqrt(np.diag(np.linalg.inv(fit["fisher"]))))
        except np.linalg.LinAlgError:
            sems.append(np.full(model.theta.size, np.nan))
        Y_full[need] = 0.0
    est = np.array(est)
    return {
        "theta_hat": est,
        "std": est.std(axis=0, ddof=1),
        "bias": est.mean(axis=0) - model.theta,
        "predicted_sem": pred["sem"],
        "predicted_sem_thesis": pred_thesis["sem"],
        "sem_fit_mean": np.nanmean(np.array(sems), axis=0),
        "cov_empirical": np.cov(est.T),
        "cov_predicted": pred["cov"],
        "converged": np.array(ok),
        "elapsed": time.perf_counter() - t0,
    }


def d_optimal_power(dG, var_V, n_iter: int = 2000, tol: float = 1e-9) -> np.ndarray:
    """D-optimal share of input power over candidate lines (multiplicative algorithm).

    Maximises ``log det F(p)`` with ``F(p) = sum_k p_k M_k``,
    ``M_k = 2 Re(conj(dG_k) dG_k^T) / E|V_k|^2`` (information per unit
    ``|W_k|^2``), over ``p_k >= 0, sum p_k = 1`` (a fixed total input power),
    by the update ``p_k <- p_k tr(F^-1 M_k) / n_par`` (Titterington 1976),
    which increases ``det F`` monotonically; stops when the Kiefer--Wolfowitz
    optimality gap ``max_k tr(F^-1 M_k) / n_par - 1`` is below ``tol``.

    Parameters
    ----------
    dG : array_like, shape (p, n), complex
        Sensitivities at the candidate lines.
    var_V : array_like, shape (n,)
        Noise power ``E|V_k|^2`` at the candidate lines.
    n_iter : int
        Maximum iterations.
    tol : float
        Optimality gap tolerance.

    Returns
    -------
    ndarray, shape (n,)
        Power shares (sum 1).

    References
    ----------
    Thesis section 5-1 (maximise det of the information matrix); Ljung (1987), ch. 13.

    Examples
    --------
    >>> dG = np.array([[1.0, 0.0, 0.1], [0.0, 1.0, 0.1]])  # the third line is weak
    >>> np.round(d_optimal_power(dG, np.ones(3)), 3)
    array([0.5, 0.5, 0. ])
    """
    dG = np.atleast_2d(np.asarray(dG, dtype=complex))
    p_dim, n = dG.shape
    Mk = 2.0 * np.real(np.conj(dG).T[:, :, None] * dG.T[:, None, :]) / np.asarray(var_V)[:, None, None]
    p = np.full(n, 1.0 / n)
    for _ in range(int(n_iter)):
        F = np.tensordot(p, Mk, axes=1)
        Finv = np.linalg.inv(F)
        d = np.einsum("ij,kji->k", Finv, Mk) / p_dim
        if d.max() - 1.0 < tol:
            break
        p = p * d
        p /= p.sum()
    p[p < 1e-6 * p.max()] = 0.0
    return p / p.sum()


def design_information(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, H_fw=H_FW_ROLL) -> dict:
    """Fisher information, SEM and log det of one input design for one model.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        Rider model (free gains).
    ms : Multisine
        Input design.
    noise : NoiseModel
        Steer-angle noise model.
    H_fw : array_like, shape (2,)
        Input map.

    Returns
    -------
    dict
        ``fisher`` (p, p); ``logdet``; ``sem`` and ``sem_normalized`` (p,) with the
        correct normalisation; ``sem_normalized_thesis`` (p,) with eq 5-5 as printed;
        ``sem_normalized_conditional`` (p,) (off-diagonal information ignored).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> d = design_information(thesis_bicycle(), reduced_models()[3.2], ms, white_noise_model(1e-3, 1e-3, 25.0))
    >>> d["fisher"].shape
    (4, 4)
    """
    _, dG = line_sensitivities(bike, model, ms.frequencies_hz, H_fw=H_fw)
    W = np.fft.rfft(ms.w)[ms.lines]
    F = fisher_information(dG, W, noise.line_variance(ms.lines, ms.N, ms.fs, output=1))
    ok = sem(F, model.theta)
    th = sem(F, model.theta, N=ms.N, convention="thesis")
    return {"fisher": F, "logdet": float(np.linalg.slogdet(F)[1]), "sem": ok["sem"],
            "sem_normalized": ok["sem_normalized"], "sem_normalized_thesis": th["sem_normalized"],
            "sem_normalized_conditional": ok["sem_conditional"] / np.abs(model.theta), "corr": ok["corr"]}


def compare_designs(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, candidate_band=(0.1, 8.0),
                    candidate_step: int = 8, mix=(0.25, 0.5, 0.75), seed: int | None = None,
                    H_fw=H_FW_ROLL) -> dict:
    """Equal-power ten-sine design versus D-optimal designs under the same peak ``max |w|``.

    Designs (all crest-factor optimised and scaled to the same peak as ``ms``):

    * ``"equal"``: ``ms`` itself (thesis section 5-5);
    * ``"d_opt_lines"``: D-optimal power over the same ten lines;
    * ``"mix_<alpha>"``: a share ``1 - alpha`` of the power equally over the ten
      lines and ``alpha`` D-optimally (keeps all ten sines, so the signal still
      looks random; the crest factor stays low);
    * ``"d_opt_free"``: D-optimal power over candidate lines every ``candidate_step``
      lines in ``candidate_band``.

    The D-optimal shares come from :func:`d_optimal_power` (a power, not a peak,
    constraint); the peak constraint is then met by crest-factor optimisation and
    scaling, so the comparison is at equal ``max |w|``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        Rider model the design is optimised for (locally optimal design).
    ms : Multisine
        Reference design (its fs, N, peak and seed are reused).
    noise : NoiseModel
        Steer noise model.
    candidate_band : (float, float)
        Band of candidate lines for ``"d_opt_free"`` (Hz).
    candidate_step : int
        Spacing of candidate lines (DFT lines).
    mix : sequence of float
        Shares ``alpha`` of the mixed designs.
    seed : int, optional
        Phase seed (default: the signals module's default).
    H_fw : array_like, shape (2,)
        Input map.

    Returns
    -------
    dict[str, dict]
        Per design: ``ms`` (Multisine), ``n_sines``, ``crest_factor``, ``logdet``,
        ``det_ratio`` (det F / det F_equal), ``efficiency`` (det ratio ** (1/p), the
        information gain per parameter), ``sem_factor`` (det ratio ** (1/(2p)), the
        geometric-mean reduction of the standard errors), ``sem_normalized`` (p,).
    """
    from bikeid_core.design.signals import DEFAULT_SEED

    seed = DEFAULT_SEED if seed is None else seed
    peak = float(np.max(np.abs(ms.w)))
    var10 = noise.line_variance(ms.lines, ms.N, ms.fs)
    _, dG10 = line_sensitivities(bike, model, ms.frequencies_hz, H_fw=H_fw)
    p10 = d_optimal_power(dG10, var10)
    k_c = np.arange(int(np.ceil(candidate_band[0] * ms.T)), int(candidate_band[1] * ms.T) + 1, candidate_step)
    _, dGc = line_sensitivities(bike, model, k_c / ms.T, H_fw=H_fw)
    pc = d_optimal_power(dGc, noise.line_variance(k_c, ms.N, ms.fs))

    def make(lines, power):
        keep = power > 0
        return design_multisine(fs=ms.fs, N=ms.N, max_abs=peak, seed=seed, lines=lines[keep],
                                amplitudes=np.sqrt(power[keep]))

    designs = {"equal": ms}
    for alpha in mix:
        designs[f"mix_{alpha:g}"] = make(ms.lines, (1 - alpha) / ms.lines.size + alpha * p10)
    designs["d_opt_lines"] = make(ms.lines, p10)
    designs["d_opt_free"] = make(k_c, pc)
    out = {}
    ref = None
    p_dim = model.theta.size
    for name, d in designs.items():
        info = design_information(bike, model, d, noise, H_fw=H_fw)
        ref = info["logdet"] if ref is None else ref
        out[name] = {"ms": d, "n_sines": int(d.lines.size), "crest_factor": d.crest_factor,
                     "frequencies_hz": d.frequencies_hz, "logdet": info["logdet"],
                     "det_ratio": float(np.exp(info["logdet"] - ref)),
                     "efficiency": float(np.exp((info["logdet"] - ref) / p_dim)),
                     "sem_factor": float(np.exp((info["logdet"] - ref) / (2 * p_dim))),
                     "sem_normalized": info["sem_normalized"]}
    return out


def noise_model_from_run(pre, nperseg: int = 2048, identified=None) -> NoiseModel:
    """Noise model of chapter 5: Welch PSD of the FIR remnant of a measured run (section 4-2-1).

    Uses ``bikeid_core.ident.fir.identify_run(pre).remnant_spectrum()`` (eq 4-37 remnant).

    Parameters
    ----------
    pre : bikeid_core.data.runs.Preprocessed
        Pre-processed run (run 105 in the thesis).
    nperseg : int
        Welch segment length (samples).
    identified : bikeid_core.ident.fir.RunFIR, optional
        Re-use an FIR identification of ``pre``.

    Returns
    -------
    NoiseModel
    """
    from bikeid_core.ident import fir

    res = fir.identify_run(pre) if identified is None else identified
    f, S = res.remnant_spectrum(nperseg=nperseg)
    return noise_model_from_spectra(f, S, source=f"FIR remnant of run {pre.run_id} (Welch, {nperseg} samples)")


@dataclass(frozen=True)
class ChapterInputs:
    """Everything chapter 5 takes from earlier chapters, with where it came from.

    Attributes
    ----------
    bike : WhippleModel
        Bicycle + rider.
    bike_source : str
        ``"run 105 parameters"`` or ``"thesis section 3-1-2 matrices"``.
    models : dict[float, ReducedModel]
        The three reduced models (:func:`reduced_models`).
    noise : NoiseModel
        Output noise model.
    data_available : bool
        Whether run 105 was found.
    message : str
        What was used instead, when something was missing (empty otherwise).
    """

    bike: WhippleModel
    bike_source: str
    models: dict
    noise: NoiseModel
    data_available: bool
    message: str


def chapter_inputs(run_id: int = 105, refit: str | None = "reduction") -> ChapterInputs:
    """Collect the bicycle, reduced models and noise model of chapter 5.

    With run ``run_id`` available: the bicycle from its parameters, the noise
    model from its FIR remnant (:func:`noise_model_from_run`) and our own
    3.2 m/s reduced model from ``bikeid_core.ident``:

    * ``refit="reduction"``: the parametric-fitting chapter's identification
      (:func:`bikeid_core.ident.reduction.identify_reduced`: seeded random starts, greedy
      reduction of section 4-2-2, the chapter's selection rule);
    * ``refit="structure"``: refit only the thesis's selected four-gain structure;
    * ``refit=None``: use the published gains.

    Without the data: the thesis's section 3-1-2 matrices, the published
    Table 4-1 gains and an illustrative white noise model, all labelled.
    ``BIKEID_REQUIRE_DATA=1`` turns the missing run into an error.

    Parameters
    ----------
    run_id : int
        Measured run (the thesis uses run 105).
    refit : {"reduction", "structure", None}
        How the 3.2 m/s gains are obtained (see above).

    Returns
    -------
    ChapterInputs
    """
    from bikeid_core import config
    from bikeid_core.data import runs as data

    if refit not in ("reduction", "structure", None):
        raise ValueError(f"refit must be 'reduction', 'structure' or None, got {refit!r}")
    try:
        run = data.load_run(run_id)
    except FileNotFoundError as exc:
        if config.require_data():
            raise
        msg = (f"run {run_id} not found ({exc}); using the thesis section 3-1-2 matrices, the published "
               "Table 4-1 gains and an ILLUSTRATIVE white noise model (sigma = 0.01 rad roll, 0.05 rad "
               "steer), not a measured one")
        return ChapterInputs(bike=thesis_bicycle(), bike_source="thesis section 3-1-2 matrices",
                             models=reduced_models(), noise=white_noise_model(0.01, 0.05),
                             data_available=False, message=msg)
    from bikeid_core.ident import fir

    bike = WhippleModel.from_parameters(run.parameters)
    pre = data.preprocess(run)
    identified = fir.identify_run(pre)
    noise = noise_model_from_run(pre, identified=identified)
    models = reduced_models()
    msg = ""
    if refit is not None:
        from bikeid_core.ident.output_error import fit_gains
        from bikeid_core.ident.problem import problem_from_fir
        from bikeid_core.ident.reduction import identify_reduced

        problem = problem_from_fir(identified, run.parameters, speed=pre.mean_speed)
        m = models[3.2]
        if refit == "reduction":
            seq, selected = identify_reduced(problem)
            res = seq[selected]
            source = (f"our identification of run {run_id} (seeded fits, greedy reduction, selected "
                      f"step {selected}: VAF {res.vaf_fir:.2f} %)")
        else:
            res = fit_gains(problem, m.theta, free=m.free)
            source = f"our refit to run {run_id} (thesis's selected structure, VAF {res.vaf_fir:.2f} %)"
        gains = {k: float(g) for k, g in zip(GAIN_NAMES, res.gains) if g != 0}
        models = reduced_models(gains, source_32=source, v_32=problem.v)
    return ChapterInputs(bike=bike, bike_source=f"run {run_id} parameters", models=models, noise=noise,
                         data_available=True, message=msg)


def bench(n_lines: int = 2**14, print_result: bool = True) -> float:
    """Time the symbolic derivation plus evaluation of the three reduced models.

    Clears the sympy caches, derives ``G_delta`` and ``dG_delta/dtheta`` for the
    free gains of each reduced model and evaluates them on ``n_lines``
    frequencies (0.01--20 Hz).

    Parameters
    ----------
    n_lines : int
        Frequency lines.
    print_result : bool
        Print a one-line summary.

    Returns
    -------
    float
        Wall time (s).

    Examples
    --------
    >>> bench(n_lines=64, print_result=False) < 10.0
    True
    """
    symbolic.derive_closed_loop.cache_clear()
    symbolic._closed_loop_parts.cache_clear()
    t0 = time.perf_counter()
    bike = thesis_bicycle()
    f = np.linspace(0.01, 20.0, int(n_lines))
    for m in reduced_models().values():
        line_sensitivities(bike, m, f)
    dt = time.perf_counter() - t0
    if print_result:
        print(f"bench_design: sympy derivation + evaluation of 3 models on {n_lines} lines: {dt:.3f} s")
    return dt


# ---------------------------------------------------------------------------
# chapter tables: ours beside the thesis's
# ---------------------------------------------------------------------------

#: Eq 5-10 as printed: the ten excited frequencies (Hz), a factor 10 too low.
EQ_5_10_PRINTED = np.array([0.020, 0.061, 0.103, 0.145, 0.186, 0.228, 0.270, 0.311, 0.353, 0.395])


def by_gain(names, values) -> dict:
    """``{name: float(value)}`` for JSON results.

    Examples
    --------
    >>> by_gain(("k_phi_p",), np.array([1.5]))
    {'k_phi_p': 1.5}
    """
    return {k: float(x) for k, x in zip(names, values)}


def gains_table(models: dict, thesis: dict | None = None) -> "pd.DataFrame":
    """The gains of the reduced models used, beside their Table 4-1 rows.

    Parameters
    ----------
    models : dict of float -> ReducedModel
        Models by speed (m/s), e.g. :func:`reduced_models` or ``chapter_inputs().models``.
    thesis : dict of float -> dict, optional
        Reference gains by speed; default :data:`THESIS_TABLE_4_1`.

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``used``, ``thesis Table 4-1``, ``difference``
        (gain units), built with :func:`bikeid_core.report.tables.side_by_side`.

    Examples
    --------
    >>> float(gains_table(reduced_models()).loc[("3.2 m/s", "k_phi_p"), "difference"])
    0.0
    """
    import pandas as pd

    from bikeid_core.report.tables import side_by_side

    thesis = THESIS_TABLE_4_1 if thesis is None else thesis
    parts = {f"{v} m/s": side_by_side(dict(zip(m.free, m.theta)), thesis[v],
                                      labels=("used", "thesis Table 4-1"), relative=False)
             for v, m in models.items()}
    return pd.concat(parts, names=["model", "gain"])


def sensitivity_curves(bike, models: dict, f_hz, band=(0.2, 4.0)) -> dict:
    """Normalised sensitivities of every model on a frequency grid, with their band shares.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    models : dict of float -> ReducedModel
        Models by speed (m/s).
    f_hz : array_like, shape (n,)
        Frequency grid (Hz).
    band : (float, float), optional
        Band of :func:`band_fractions` (Hz).

    Returns
    -------
    dict of float -> dict
        ``{v: {"G": (n,), "dG": (p, n) normalised, "band": band_fractions(...)}}``.

    Examples
    --------
    >>> s = sensitivity_curves(thesis_bicycle(), reduced_models(), np.linspace(0.1, 10, 50))
    >>> s[3.2]["dG"].shape
    (4, 50)
    """
    out = {}
    for v, m in models.items():
        G, dGn = line_sensitivities(bike, m, f_hz, normalized=True)
        out[v] = {"G": G, "dG": dGn, "band": band_fractions(f_hz, dGn, band)}
    return out


def band_table(sens: dict, models: dict) -> "pd.DataFrame":
    """Where the sensitivities lie (section 5-5-3, eq 5-9): one row per model and gain.

    Parameters
    ----------
    sens : dict
        Output of :func:`sensitivity_curves`.
    models : dict of float -> ReducedModel
        The same models.

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``peak (Hz)``, ``share in 0.2-4 Hz``,
        ``above 1 % of peak from (Hz)``, ``to (Hz)``.

    Examples
    --------
    >>> m = reduced_models()
    >>> band_table(sensitivity_curves(thesis_bicycle(), m, np.linspace(0.1, 10, 50)), m).shape
    (14, 4)
    """
    import pandas as pd

    rows = []
    for v, m in models.items():
        b = sens[v]["band"]
        for j, name in enumerate(m.free):
            rows.append({"model": f"{v} m/s", "gain": name, "peak (Hz)": b["f_peak"][j],
                         "share in 0.2-4 Hz": b["fraction"][j], "above 1 % of peak from (Hz)": b["f_low"][j],
                         "to (Hz)": b["f_high"][j]})
    return pd.DataFrame(rows).set_index(["model", "gain"])


def frequency_table(ms: Multisine, printed=EQ_5_10_PRINTED) -> "pd.DataFrame":
    """The excited frequencies beside eq 5-10 as printed and times ten.

    Parameters
    ----------
    ms : Multisine
        The design.
    printed : array_like, shape (n_sines,), optional
        Eq 5-10 as printed (Hz).

    Returns
    -------
    pandas.DataFrame
        Columns ``line k``, ``ours f = k/T (Hz)``, ``eq 5-10 printed (Hz)``,
        ``printed x 10 (Hz)``, ``ours - printed x 10 (Hz)``.

    Examples
    --------
    >>> frequency_table(design_multisine(N=2**12, fs=25.0, n_starts=1)).shape
    (10, 5)
    """
    import pandas as pd

    printed = np.asarray(printed, dtype=float)
    return pd.DataFrame({"line k": ms.lines, "ours f = k/T (Hz)": ms.frequencies_hz,
                         "eq 5-10 printed (Hz)": printed, "printed x 10 (Hz)": 10 * printed,
                         "ours - printed x 10 (Hz)": ms.frequencies_hz - 10 * printed})


def sem_table(info: dict, models: dict, thesis: dict | None = None) -> "pd.DataFrame":
    """Normalised SEM of every gain: ours, eq 5-5 as printed, and Table 5-1.

    Parameters
    ----------
    info : dict of float -> dict
        :func:`design_information` per speed.
    models : dict of float -> ReducedModel
        The models.
    thesis : dict of float -> dict, optional
        Default :data:`THESIS_TABLE_5_1`.

    Returns
    -------
    pandas.DataFrame
        Index (``model``, ``gain``); columns ``ours``, ``eq 5-5 as printed``,
        ``thesis Table 5-1`` (dimensionless) and ``printed formula / thesis``.

    Examples
    --------
    >>> info = {3.2: {"sem_normalized": np.ones(4), "sem_normalized_thesis": np.ones(4) / 2}}
    >>> sem_table(info, {3.2: reduced_models()[3.2]}).shape
    (4, 4)
    """
    import pandas as pd

    thesis = THESIS_TABLE_5_1 if thesis is None else thesis
    rows = []
    for v, m in models.items():
        for j, name in enumerate(m.free):
            rows.append({"model": f"{v} m/s", "gain": name, "ours": info[v]["sem_normalized"][j],
                         "eq 5-5 as printed": info[v]["sem_normalized_thesis"][j],
                         "thesis Table 5-1": thesis[v].get(name, np.nan),
                         "printed formula / thesis": info[v]["sem_normalized_thesis"][j] / thesis[v].get(name, np.nan)})
    return pd.DataFrame(rows).set_index(["model", "gain"])


def line_noise_table(sim: "SimulationResult", noise: NoiseModel) -> tuple[float, "pd.DataFrame"]:
    """Signal-to-noise per excited line and eq 5-2 evaluated at the excited lines.

    With one period and ``G_hat = Y/W``, eq 5-2 at the excited lines,
    ``(|Y_k|^2 - |G_hat_k|^2 |W_k|^2) / N``, is zero up to rounding; the noise must come
    from the non-excited lines (:func:`noise_from_nonexcited`).

    Parameters
    ----------
    sim : SimulationResult
        A simulated experiment (:func:`simulation_study`).
    noise : NoiseModel
        Its noise model.

    Returns
    -------
    eq52_rel : float
        Largest ``|eq 5-2|`` at the excited lines relative to the largest ``|Y_k|^2 / N``.
    table : pandas.DataFrame
        Per excited line: ``f (Hz)``, ``SNR |G W|^2 / E|V|^2``, ``E|V|^2 model (rad^2)``,
        ``estimate from neighbours (rad^2)``, ``eq 5-2 at the line (rad^2 per N)``.

    Examples
    --------
    >>> rel, t = line_noise_table(sim, noise)   # doctest: +SKIP
    """
    import pandas as pd

    ms = sim.ms
    W = np.fft.rfft(ms.w)
    Y = np.fft.rfft(sim.y, axis=1)
    eq52 = (np.abs(Y[1, ms.lines]) ** 2 - np.abs(sim.G_hat[1]) ** 2 * np.abs(W[ms.lines]) ** 2) / ms.N
    eq52_rel = float(np.max(np.abs(eq52)) / np.max(np.abs(Y[1, ms.lines]) ** 2 / ms.N))
    var_true = noise.line_variance(ms.lines, ms.N, ms.fs)
    table = pd.DataFrame({"f (Hz)": ms.frequencies_hz,
                          "SNR |G W|^2 / E|V|^2": np.abs(sim.G_true[1] * W[ms.lines]) ** 2 / var_true,
                          "E|V|^2 model (rad^2)": var_true, "estimate from neighbours (rad^2)": sim.var_V_hat[1],
                          "eq 5-2 at the line (rad^2 per N)": eq52})
    return eq52_rel, table


def table_5_2(sim: "SimulationResult", thesis: dict | None = None) -> "pd.DataFrame":
    """Table 5-2: true and estimated gains of the simulation study, ours and the thesis's.

    Parameters
    ----------
    sim : SimulationResult
        Output of :func:`simulation_study`.
    thesis : dict, optional
        Default :data:`THESIS_TABLE_5_2`.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``theta_0``, ``theta_hat``,
        ``(theta_0 - theta_hat)/theta_0`` and the thesis's three.

    Examples
    --------
    >>> table_5_2(sim).shape   # doctest: +SKIP
    (4, 6)
    """
    import pandas as pd

    t52 = THESIS_TABLE_5_2 if thesis is None else thesis
    return pd.DataFrame({
        "theta_0": sim.theta_true, "theta_hat": sim.theta_hat, "(theta_0 - theta_hat)/theta_0": sim.relative_error,
        "thesis theta_0": [t52["true"].get(k, np.nan) for k in sim.free],
        "thesis theta_hat": [t52["estimated"].get(k, np.nan) for k in sim.free],
        "thesis error": [t52["relative_error"].get(k, np.nan) for k in sim.free],
    }, index=list(sim.free))


def thesis_error_ratio(free, v: float = 3.2) -> list:
    """The thesis's own ``|Table 5-2 error|`` / Table 5-1 SEM, per gain (NaN where missing).

    Examples
    --------
    >>> [round(x) for x in thesis_error_ratio(("k_phi_p", "k_delta_d"))]
    [21, 63]
    """
    return [abs(THESIS_TABLE_5_2["relative_error"].get(k, np.nan)) / THESIS_TABLE_5_1[v].get(k, np.nan)
            for k in free]


def monte_carlo_table(mc: dict, model: ReducedModel, thesis_ratio=None) -> "pd.DataFrame":
    """Monte Carlo spread of the estimates beside the predicted SEMs (section 5-8).

    Parameters
    ----------
    mc : dict
        Output of :func:`monte_carlo`.
    model : ReducedModel
        The simulated model.
    thesis_ratio : sequence of float, optional
        The thesis's ``|error|`` / SEM ratios; default :func:`thesis_error_ratio`.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``theta_0``, ``MC std``, ``predicted SEM (eq
        fisher)``, ``MC std / SEM``, ``SEM, eq 5-5 as printed``, ``MC std / printed``,
        ``thesis: |Table 5-2 error| / Table 5-1`` (gain units, ratios dimensionless).

    Examples
    --------
    >>> monte_carlo_table(mc, m32)   # doctest: +SKIP
    """
    import pandas as pd

    thesis_ratio = thesis_error_ratio(model.free) if thesis_ratio is None else thesis_ratio
    return pd.DataFrame({
        "theta_0": model.theta, "MC std": mc["std"], "predicted SEM (eq fisher)": mc["predicted_sem"],
        "MC std / SEM": mc["std"] / mc["predicted_sem"], "SEM, eq 5-5 as printed": mc["predicted_sem_thesis"],
        "MC std / printed": mc["std"] / mc["predicted_sem_thesis"],
        "thesis: |Table 5-2 error| / Table 5-1": thesis_ratio,
    }, index=list(model.free))


def offdiagonal_table(info: dict, free) -> "pd.DataFrame":
    """Marginal SEM versus the SEM with the off-diagonal information ignored (section 5-7).

    Parameters
    ----------
    info : dict
        :func:`design_information` of one model.
    free : sequence of str
        Its free gains.

    Returns
    -------
    pandas.DataFrame
        Columns ``SEM (diag of F^-1)``, ``1/sqrt(F_ii) (off-diagonal ignored)``,
        ``largest |correlation| with another gain`` (normalised SEMs, dimensionless).

    Examples
    --------
    >>> info = {"sem_normalized": np.ones(2), "sem_normalized_conditional": np.ones(2) / 2, "corr": np.eye(2)}
    >>> offdiagonal_table(info, ("a", "b")).shape
    (2, 3)
    """
    import pandas as pd

    p = len(free)
    return pd.DataFrame({"SEM (diag of F^-1)": info["sem_normalized"],
                         "1/sqrt(F_ii) (off-diagonal ignored)": info["sem_normalized_conditional"],
                         "largest |correlation| with another gain": np.max(np.abs(info["corr"] - np.eye(p)), axis=1)},
                        index=list(free))


def design_table(designs: dict, free) -> "pd.DataFrame":
    """The input designs of :func:`compare_designs`, one row each.

    Parameters
    ----------
    designs : dict
        Output of :func:`compare_designs`.
    free : sequence of str
        Free gains of the model the designs are for.

    Returns
    -------
    pandas.DataFrame
        Columns ``sines``, ``crest factor``, ``det F / det F_equal``, ``efficiency
        det^(1/p)``, ``SEM factor det^(1/2p)``, ``SEM <gain>`` per gain and
        ``frequencies (Hz)``.

    Examples
    --------
    >>> d = {"equal": {"n_sines": 10, "crest_factor": 1.6, "det_ratio": 1.0, "efficiency": 1.0,
    ...      "sem_factor": 1.0, "sem_normalized": [0.01], "frequencies_hz": []}}
    >>> design_table(d, ("k_phi_p",)).loc["equal", "frequencies (Hz)"]
    'the ten lines'
    """
    import pandas as pd

    return pd.DataFrame({
        name: {"sines": d["n_sines"], "crest factor": d["crest_factor"], "det F / det F_equal": d["det_ratio"],
               "efficiency det^(1/p)": d["efficiency"], "SEM factor det^(1/2p)": d["sem_factor"],
               **{f"SEM {k}": s for k, s in zip(free, d["sem_normalized"])},
               "frequencies (Hz)": ", ".join(f"{f:.2f}" for f in d["frequencies_hz"]) if d["n_sines"] < 10 else "the ten lines"}
        for name, d in designs.items()}).T


def chapter_results(*, ms: Multisine, tb: dict, tb20: dict, models: dict, info: dict, sim: "SimulationResult",
                    sim_seed: int, mc: dict, mc_settings: dict, checks: dict, band_check: dict, designs: dict,
                    bench_s: float, ci: "ChapterInputs", errata: list) -> dict:
    """JSON-ready headline numbers of the experiment-design chapter.

    Parameters
    ----------
    ms : Multisine
        The designed input.
    tb, tb20 : dict
        :func:`bikeid_core.design.signals.table_b_1` at 200 Hz and in the 20 Hz setting.
    models : dict of float -> ReducedModel
        The reduced models by speed.
    info : dict of float -> dict
        :func:`design_information` per speed.
    sim : SimulationResult
        The 3.2 m/s simulation study; ``sim_seed`` its seed.
    sim_seed : int
        Seed of the simulation study.
    mc : dict
        :func:`monte_carlo` output.
    mc_settings : dict
        ``{"n_runs", "master_seed", "fraction_within_3_percent"}``.
    checks : dict
        :func:`check_sensitivities` per ``"<v> m/s"``.
    band_check : dict
        ``{"all_peaks_in_band", "min_share_in_band"}``.
    designs : dict
        :func:`compare_designs` output.
    bench_s : float
        :func:`bench` time (s).
    ci : ChapterInputs
        Sources of the bicycle and noise model.
    errata : list of dict
        The chapter's errata.

    Returns
    -------
    dict

    Examples
    --------
    >>> chapter_results(ms=ms, ...)   # doctest: +SKIP
    """
    from bikeid_core.design.signals import THESIS_TABLE_B_1

    m32 = models[3.2]
    return {
        "fs": ms.fs, "N": ms.N, "T": ms.T, "frequencies_hz": ms.frequencies_hz, "lines": ms.lines,
        "max_abs_w": float(np.abs(ms.w).max()), "crest_factor": ms.crest_factor, "rms_w": ms.rms,
        "table_b_1": tb["properties"],
        "table_b_1_20hz": tb20["properties"],
        "thesis_table_b_1": {k: {"spectral_density": d["spectral_density"], "crest_factor": d["crest_factor"]}
                             for k, d in THESIS_TABLE_B_1.items()},
        "sem_normalized": {str(v): by_gain(m.free, info[v]["sem_normalized"]) for v, m in models.items()},
        "sem_normalized_printed_eq_5_5": {str(v): by_gain(m.free, info[v]["sem_normalized_thesis"])
                                          for v, m in models.items()},
        "thesis_table_5_1": {str(v): d for v, d in THESIS_TABLE_5_1.items()},
        "simulation": {"true": by_gain(m32.free, sim.theta_true), "estimated": by_gain(m32.free, sim.theta_hat),
                       "relative_error": by_gain(m32.free, sim.relative_error), "seed": sim_seed},
        "monte_carlo": {"n_runs": mc_settings["n_runs"], "master_seed": mc_settings["master_seed"],
                        "std": by_gain(m32.free, mc["std"]),
                        "predicted_sem": by_gain(m32.free, mc["predicted_sem"]),
                        "predicted_sem_printed_eq_5_5": by_gain(m32.free, mc["predicted_sem_thesis"]),
                        "bias": by_gain(m32.free, mc["bias"]),
                        "fraction_within_3_percent": mc_settings["fraction_within_3_percent"],
                        "all_converged": bool(mc["converged"].all()), "elapsed_s": mc["elapsed"]},
        "sensitivity_check": {f"{v}": checks[f"{v} m/s"] for v in models},
        "band_check": band_check,
        "optimal_design": {name: {"n_sines": d["n_sines"], "crest_factor": d["crest_factor"],
                                  "det_ratio": d["det_ratio"], "efficiency": d["efficiency"],
                                  "sem_factor": d["sem_factor"],
                                  "sem_normalized": by_gain(m32.free, d["sem_normalized"]),
                                  "frequencies_hz": d["frequencies_hz"]} for name, d in designs.items()},
        "bench_design_s": bench_s,
        "models": {str(v): {"v": m.v, "source": m.source, "gains": by_gain(m.free, m.theta)}
                   for v, m in models.items()},
        "sources": {"bicycle": ci.bike_source, "noise": ci.noise.source, "data_available": ci.data_available},
        "errata": errata,
    }



if __name__ == "__main__":  # python -m bikeid_core.design.experiment
    bench()
