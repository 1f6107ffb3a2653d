"""Sensitivities, Fisher information, standard errors and D-optimal input design (chapter 5).

The closed-loop steer response to the roll torque and its derivatives with respect to the free
gains come from :mod:`bikeid_core.models.symbolic` (:func:`line_sensitivities`). For one period of
a periodic input the Fisher information of the gains is
``F = 2 sum_k Re(dG_k^H dG_k) |W_k|^2 / E|V_k|^2`` (sum over the excited lines,
:func:`fisher_information`). Eq 5-5 as printed, ``(1/N) [sum ...]^-1`` with periodogram spectra,
is this covariance divided by ``N`` (:func:`sem` with ``convention="thesis"``).
:func:`d_optimal_power` and :func:`compare_designs` look for a better input under the same peak.

References
----------
de Lange (2011), MSc thesis TU Delft, sections 5-1, 5-5, 5-7; Ljung (1987), ch. 9 and 13;
Pintelon & Schoukens (2012), ch. 2 and 5.
"""
from __future__ import annotations

import time

import numpy as np

from bikeid_core.design.noise import NoiseModel
from bikeid_core.design.reduced import H_FW_ROLL, ReducedModel, reduced_models
from bikeid_core.design.signals import DEFAULT_SEED, Multisine, design_multisine
from bikeid_core.models import loop, symbolic
from bikeid_core.models.whipple import thesis_model

__all__ = [
    "time_sensitivities",
    "sensitivity_checks",
    "squared_sensitivities",
    "information_by_speed",
    "line_sensitivities",
    "check_sensitivities",
    "fisher_information",
    "sem",
    "band_fractions",
    "band_summary",
    "sensitivity_curves",
    "d_optimal_power",
    "design_information",
    "compare_designs",
]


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
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.models.whipple import thesis_model
    >>> m = reduced_models()[3.2]
    >>> G, dG = line_sensitivities(thesis_model(), m, [1.0, 2.0])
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
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.models.whipple import thesis_model
    >>> r = check_sensitivities(thesis_model(), reduced_models()[3.2], [0.5, 2.0])
    >>> bool(r["G"] < 1e-10 and max(r[k] for k in r if k != "G") < 1e-6)
    True
    """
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


def band_summary(sens: dict, band=(0.2, 4.0)) -> dict:
    """Does eq 5-9 hold: are all sensitivity peaks inside ``band``, and how much lies inside it.

    Parameters
    ----------
    sens : dict of float -> dict
        :func:`sensitivity_curves` (its ``band`` entries, :func:`band_fractions`).
    band : (float, float), optional
        The band (Hz) the peak frequencies are checked against.

    Returns
    -------
    dict
        ``all_peaks_in_band`` (bool: every gain of every model peaks inside ``band``),
        ``min_share_in_band`` (the smallest ``fraction`` of any gain), ``f_low`` and ``f_high``
        (Hz: the lowest ``f_low`` and the highest ``f_high`` of all gains).

    Examples
    --------
    >>> b = {"f_peak": np.array([1.0, 2.0]), "fraction": np.array([0.9, 0.95]),
    ...      "f_low": np.array([0.3, 0.5]), "f_high": np.array([3.0, 5.0])}
    >>> band_summary({3.2: {"band": b}})
    {'all_peaks_in_band': True, 'min_share_in_band': 0.9, 'f_low': 0.3, 'f_high': 5.0}
    """
    b = [s["band"] for s in sens.values()]
    peaks = np.concatenate([x["f_peak"] for x in b])
    return {"all_peaks_in_band": bool(np.all((peaks >= band[0]) & (peaks <= band[1]))),
            "min_share_in_band": float(min(x["fraction"].min() for x in b)),
            "f_low": float(min(x["f_low"].min() for x in b)),
            "f_high": float(max(x["f_high"].max() for x in b))}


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
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.models.whipple import thesis_model
    >>> s = sensitivity_curves(thesis_model(), reduced_models(), np.linspace(0.1, 10, 50))
    >>> s[3.2]["dG"].shape
    (4, 50)
    """
    out = {}
    for v, m in models.items():
        G, dGn = line_sensitivities(bike, m, f_hz, normalized=True)
        out[v] = {"G": G, "dG": dGn, "band": band_fractions(f_hz, dGn, band)}
    return out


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
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.design.noise import white_noise_model
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> d = design_information(thesis_model(), reduced_models()[3.2], ms, white_noise_model(1e-3, 1e-3, 25.0))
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


def time_sensitivities(n_lines: int = 2**14) -> float:
    """Time the symbolic derivation plus evaluation of the three reduced models.

    Clears the sympy caches, derives ``G_delta`` and ``dG_delta/dtheta`` for the
    free gains of each reduced model and evaluates them on ``n_lines``
    frequencies (0.01--20 Hz).

    Parameters
    ----------
    n_lines : int
        Frequency lines.

    Returns
    -------
    float
        Wall time (s).

    Examples
    --------
    >>> time_sensitivities(n_lines=64) < 10.0
    True
    """
    symbolic.derive_closed_loop.cache_clear()
    symbolic._closed_loop_parts.cache_clear()
    t0 = time.perf_counter()
    bike = thesis_model()
    f = np.linspace(0.01, 20.0, int(n_lines))
    for m in reduced_models().values():
        line_sensitivities(bike, m, f)
    return time.perf_counter() - t0



def sensitivity_checks(bike, models: dict, f_hz) -> dict:
    """:func:`check_sensitivities` of every model, keyed ``"<v> m/s"``.

    Parameters
    ----------
    bike : WhippleModel
    models : dict of float -> ReducedModel
    f_hz : array_like
        Check frequencies (Hz).

    Returns
    -------
    dict of str to dict
    """
    return {f"{v} m/s": check_sensitivities(bike, m, f_hz) for v, m in models.items()}



def squared_sensitivities(sens: dict) -> dict:
    """``|theta dG/dtheta|^2`` per model from :func:`sensitivity_curves`.

    Parameters
    ----------
    sens : dict of float -> dict

    Returns
    -------
    dict of float -> ndarray, shape (p, n)
        rad^2/(N m)^2.
    """
    return {v: np.abs(s["dG"]) ** 2 for v, s in sens.items()}



def information_by_speed(bike, models: dict, ms: Multisine, noise: NoiseModel) -> dict:
    """:func:`design_information` of every model.

    Parameters
    ----------
    bike : WhippleModel
    models : dict of float -> ReducedModel
    ms : Multisine
    noise : NoiseModel

    Returns
    -------
    dict of float -> dict
    """
    return {v: design_information(bike, m, ms, noise) for v, m in models.items()}
