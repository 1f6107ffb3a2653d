"""Does the model fit the rider? Adequacy checks of one direct identification.

A fit can explain much of the measured variance (a high VAF) and still be the wrong model:
a wrong neuromuscular frequency, an unmodelled delay, swapped channels or a rider who changes
during the run. The checks below test what a correct model implies, each with a statistic, a
threshold calibrated on matched synthetic runs (the identified model with run 105's torque
remnant, :mod:`bikeid_core.design.adequacy`), and a verdict ``passed``:

``halves`` (flag ``not_stationary``)
    The run is cut at the quiet moment before the pulse closest to its middle
    (:func:`split_point`) and the gains are fitted to each part separately
    (``direct.fit_gains``, from the whole run's optimum). Under a correct, stationary model the
    two estimates differ by sampling error only: ``z_i = (g_i^(1) - g_i^(2)) / sqrt(s_i^(1)^2 +
    s_i^(2)^2)`` with the direct method's recommended (spectral sandwich) standard errors of each
    part. Statistic: ``max_i |z_i|``; threshold :data:`HALVES_MAX_Z`.
``rider_parameters`` (flag ``model_inadequate``)
    A specification test of the rider's fixed parameters (eq 2-17's neuromuscular frequency,
    no delay): one Gauss-Newton step from the fit towards freeing ``f_c`` and ``tau_d``
    (``ident.rider_parameters.one_step``, the score direction) compared with its sandwich
    covariance. Statistic: the Wald form ``d^T P^{-1} d`` of the step (chi-square with 2 degrees
    of freedom under a correct model with white residuals; the threshold is calibrated);
    threshold :data:`RIDER_MAX_WALD`. Only for a fit whose rider parameters are fixed.
``estimator_contrast`` (flag ``model_inadequate``)
    Under a correct model the direct (output-error) fit and the efficient Whittle fit
    (:mod:`bikeid_core.ident.whittle`, begun at the direct optimum) are both consistent and
    differ by sampling error only; the efficient one's covariance is the smaller, so the
    difference has covariance ``P_direct - P_whittle`` (Hausman 1978). Statistic: the largest
    ``|z_i| = |g_i^d - g_i^w| / sqrt(|P_d,ii - P_w,ii|)`` over the gains (the absolute value
    guards against a non-positive estimated difference); threshold :data:`CONTRAST_MAX_Z`.
``input_residual_roll``, ``input_residual_steer`` (flag ``input_residual_correlation``)
    The residual of a correct output-error model is independent of the external input (the
    experimenter's pull force). The sample cross-correlation ``r_k`` of the pull force and
    each channel's residual at lags ``k = 0, 0.05, ..., 2.5 s`` (input leading) is compared
    with its standard deviation under independence, which for two autocorrelated series is
    Bartlett's formula ``var(r_k) = (1/N) sum_j rho_uu(j) rho_ee(j)`` (Bartlett 1946; Ljung
    1999, section 16.6, eq 16.66; Box, Jenkins & Reinsel, section 11.1.3) -- the residual is
    strongly coloured, so the white-noise band ``1.96 / sqrt(N)`` would be far too narrow.
    Statistic: ``max_k |r_k| / sd(r_k)``; threshold :data:`CROSS_MAX_Z`.

:func:`run_checks` computes them all for a direct fit and returns
``{name: {"statistic", "threshold", "passed", ...}}``, the entries of ``quality.checks``;
:func:`bikeid_core.ident.quality.assess` turns a failed check into a flag
(``quality.CHECK_FLAGS``).

References
----------
Bartlett (1946), On the theoretical specification and sampling properties of autocorrelated
time-series, JRSS Suppl. 8, 27-41. Ljung (1999), System Identification: Theory for the User,
2nd ed., section 16.6 (model validation: residual analysis). Box, Jenkins, Reinsel & Ljung
(2015), Time Series Analysis, section 11.1.3 (cross-correlation of two series).

Examples
--------
>>> rng = np.random.default_rng(0)
>>> u = np.zeros(4000); u[500:560] = -200.0; u[2500:2560] = -180.0
>>> e = np.convolve(rng.standard_normal(4000), np.ones(40) / 40, mode="same")
>>> c = cross_correlation_check(u, e, 200.0)
>>> c["passed"], len(c["lags_s"])
(True, 51)
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import direct, rider_parameters, whittle
from bikeid_core.ident.metrics import vaf
from bikeid_core.ident.pulses import detect_pulses
from bikeid_core.models.rider import GAIN_NAMES

__all__ = ["CHECKS", "HALVES_MAX_Z", "CROSS_MAX_Z", "CROSS_LAG_S", "CROSS_STEP_S",
           "BARTLETT_MAX_LAG_S", "QUIET_BEFORE_PULSE_S", "MIN_PULSES_PER_PART", "NEGLIGIBLE_RESIDUAL", "RIDER_MAX_WALD", "CONTRAST_MAX_Z", "contrast_check", "cross_correlation",
           "bartlett_sd", "cross_correlation_check", "split_point", "halves_check", "rider_check", "CANDIDATES", "structure_table", "model_residual",
           "run_checks"]

#: The checks of :func:`run_checks`, in order.
CHECKS = ("halves", "rider_parameters", "estimator_contrast", "input_residual_roll", "input_residual_steer")
#: Threshold of the halves check, ``max |z|`` over the gains: the 97.5 % quantile (2.31) of 60
#: matched synthetic runs (``design.adequacy.check_study(60, seed=0)``, direct method, four
#: gains, one seeded start; median 1.24, 95 % quantile 2.21, largest 2.92), rounded up to 0.1.
HALVES_MAX_Z = 2.4
#: Threshold of the input-residual check, ``max |r_k| / sd(r_k)`` over the 51 lags: the 97.5 %
#: quantile of the same 60 runs (roll 3.05, steer 3.34; 95 % quantiles 2.68 and 2.90), rounded up
#: to 0.1. The largest values (8.5, 9.5) came from one run whose fit ended in a degenerate local
#: optimum (k_delta_i = 0): a wrong model the check rightly rejects.
CROSS_MAX_Z = 3.4
#: Threshold of the rider-parameter score test, its Wald statistic: the 97.5 % quantile of chi-square
#: with 2 degrees of freedom (7.38); on 40 matched runs (seeds 0-39) the 95 % and 97.5 % quantiles
#: were 6.05 and 6.66 (chi-square: 5.99, 7.38).
RIDER_MAX_WALD = 7.4
#: Threshold of the estimator contrast, ``max |z|`` over the gains: the 97.5 % quantile (2.26) of
#: 40 matched synthetic runs (seeds 0-39; median 0.87, 95 % quantile 2.14, largest 2.31), rounded
#: up to 0.1.
CONTRAST_MAX_Z = 2.3
#: Largest lag (s) of the input-residual cross-correlation (about the loop's settling time).
CROSS_LAG_S = 2.5
#: Spacing (s) of the lags tested.
CROSS_STEP_S = 0.05
#: Lags (s) of the autocorrelations summed in Bartlett's formula.
BARTLETT_MAX_LAG_S = 10.0
#: The run is cut this long (s) before the pulse that starts its second part.
QUIET_BEFORE_PULSE_S = 0.5
#: Fewest pull-force pulses in each part of the halves check.
MIN_PULSES_PER_PART = 2
#: A residual whose RMS is below this fraction of the measured angle's is rounding noise (a
#: noise-free run fitted exactly): the checks then pass without testing it.
NEGLIGIBLE_RESIDUAL = 1e-6


def cross_correlation(u, e, lags) -> np.ndarray:
    """Sample cross-correlation coefficient ``r_k = sum_t u_t e_{t+k} / (N s_u s_e)`` (means removed).

    Parameters
    ----------
    u, e : array_like, shape (N,)
        Input and residual.
    lags : array_like of int
        Lags ``k`` (samples), ``0 <= k < N``; positive: the input leads.

    Returns
    -------
    ndarray, shape (len(lags),)

    Examples
    --------
    >>> u = np.sin(np.arange(100) / 5.0)
    >>> round(float(cross_correlation(u, u, [0])[0]), 6)
    1.0
    """
    u, e = _centred(u), _centred(e)
    N = u.size
    if e.size != N:
        raise ValueError(f"u and e must have the same length, got {u.size} and {e.size}")
    lags = np.asarray(lags, dtype=int)
    if np.any(lags < 0) or np.any(lags >= N):
        raise ValueError(f"lags must lie in [0, {N}), got {lags.min()}..{lags.max()}")
    su, se = math.sqrt(float(u @ u) / N), math.sqrt(float(e @ e) / N)
    if su == 0 or se == 0:
        return np.zeros(lags.size) if su == se == 0 else np.full(lags.size, np.nan)
    return np.array([float(u[:N - k] @ e[k:]) for k in lags]) / (N * su * se)


def bartlett_sd(u, e, max_lag: int) -> float:
    """Standard deviation of a sample cross-correlation of two independent autocorrelated series.

    Bartlett's formula: ``var(r_k) = (1/N) sum_{|j| <= max_lag} rho_uu(j) rho_ee(j)`` with the
    sample autocorrelations of both series (exact for a fixed input ``u`` and a stationary
    residual ``e``, up to edge effects and the truncation at ``max_lag``).

    Parameters
    ----------
    u, e : array_like, shape (N,)
        The two series.
    max_lag : int
        Largest lag (samples) of the sum.

    Returns
    -------
    float
        ``sd(r_k)`` (-); ``1 / sqrt(N)`` when either series is white.

    References
    ----------
    Bartlett (1946); Ljung (1999), section 16.6.

    Examples
    --------
    >>> rng = np.random.default_rng(1)
    >>> u, e = rng.standard_normal(10000), rng.standard_normal(10000)
    >>> round(bartlett_sd(u, e, 0) * 100, 3)
    1.0
    """
    u, e = _centred(u), _centred(e)
    N = u.size
    max_lag = validate.integer("max_lag", max_lag, 0, N - 1)
    ru, re = _autocorrelation(u, max_lag), _autocorrelation(e, max_lag)
    s = ru[0] * re[0] + 2.0 * float(ru[1:] @ re[1:])
    return math.sqrt(max(s, 0.0) / N)


def cross_correlation_check(u, e, fs: float, *, lag_s: float = CROSS_LAG_S, step_s: float = CROSS_STEP_S,
                            threshold: float = CROSS_MAX_Z) -> dict:
    """Input-residual cross-correlation of one channel against its Bartlett band.

    Parameters
    ----------
    u : array_like, shape (N,)
        Input: the pre-processed pull force (N).
    e : array_like, shape (N,)
        Residual of one channel (rad).
    fs : float
        Sample rate (Hz).
    lag_s, step_s : float, optional
        Largest lag and lag spacing (s).
    threshold : float, optional
        Largest allowed ``max_k |r_k| / sd``.

    Returns
    -------
    dict
        ``statistic`` (``max |r_k| / sd``), ``threshold``, ``passed``, ``lags_s`` (s), ``r``
        (the correlations), ``sd`` (Bartlett's standard deviation), ``band95`` (``1.96 sd``),
        ``n_outside95`` (lags outside the 95 % band).
    """
    fs = validate.positive("fs", fs, unit="Hz")
    step = max(1, int(round(validate.positive("step_s", step_s, "s") * fs)))
    last = int(round(validate.positive("lag_s", lag_s, "s") * fs))
    lags = np.arange(0, last + 1, step)
    r = cross_correlation(u, e, lags)
    sd = bartlett_sd(u, e, min(int(round(BARTLETT_MAX_LAG_S * fs)), np.size(u) - 1))
    z = np.abs(r) / sd if sd > 0 else np.full(r.size, np.inf)
    stat = float(np.max(z)) if np.all(np.isfinite(z)) else math.inf
    return {"statistic": stat, "threshold": float(threshold), "passed": bool(stat <= threshold),
            "lags_s": (lags / fs).tolist(), "r": r.tolist(), "sd": float(sd), "band95": float(1.96 * sd),
            "n_outside95": int(np.sum(z > 1.96))}


def split_point(w, fs: float, *, quiet_s: float = QUIET_BEFORE_PULSE_S,
                min_pulses: int = MIN_PULSES_PER_PART) -> int | None:
    """Where to cut a run in two parts: ``quiet_s`` before the pulse whose onset is closest to the middle.

    Parameters
    ----------
    w : array_like, shape (N,)
        Pull force (N).
    fs : float
        Sample rate (Hz).
    quiet_s : float, optional
        Time before the pulse (s).
    min_pulses : int, optional
        Fewest pulses in each part.

    Returns
    -------
    int or None
        The first sample of the second part; None when the run has fewer than
        ``2 min_pulses`` pulses.

    Examples
    --------
    >>> w = np.zeros(4000); w[[500, 1500, 2500, 3500]] = -100.0
    >>> split_point(w, 100.0)
    2450
    """
    pulses = detect_pulses(w, fs)
    if len(pulses) < 2 * min_pulses:
        return None
    starts = pulses[min_pulses:len(pulses) - min_pulses + 1, 0]
    best = int(starts[np.argmin(np.abs(starts - np.size(w) / 2))])
    return max(1, best - int(round(quiet_s * fs)))


def model_residual(problem, gains) -> np.ndarray:
    """Unweighted two-channel residual ``measured - model`` (rad) of a direct problem, shape (N, 2).

    Parameters
    ----------
    problem : bikeid_core.ident.direct.DirectProblem
        The criterion (measured angles, pull force, model set-up).
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, shape (N, 2)
        Roll and steer residual; NaN when the loop is unstable.
    """
    try:
        return problem.measured - direct.simulate_angles(problem, gains)
    except ValueError:
        return np.full((problem.n_samples, 2), np.nan)


def halves_check(problem, fit, *, threshold: float = HALVES_MAX_Z) -> dict:
    """Consistency of the gains fitted to the two parts of the run (see the module docstring).

    Parameters
    ----------
    problem : bikeid_core.ident.direct.DirectProblem
        The whole run's criterion.
    fit : FitResult
        The direct fit of the whole run.
    threshold : float, optional
        Largest allowed ``max |z|``.

    Returns
    -------
    dict
        ``statistic``, ``threshold``, ``passed`` (None when the run has too few pulses to cut),
        ``split_s`` (s), ``gains`` (per part: gain -> value), ``stderr`` (per part), ``z``
        (gain -> z).
    """
    cut = split_point(problem.w, problem.fs)
    out = {"statistic": None, "threshold": float(threshold), "passed": None}
    if cut is None:
        out["note"] = f"fewer than {2 * MIN_PULSES_PER_PART} pulses: not computed"
        return out
    fixed = {n: g for n, g in zip(GAIN_NAMES, fit.gains) if n not in fit.free and g != 0.0}
    parts = []
    for seg in (slice(0, cut), slice(cut, problem.n_samples)):
        roll, steer = problem.roll[seg], problem.steer[seg]
        p = problem.with_(w=problem.w[seg], roll=roll - roll.mean(), steer=steer - steer.mean(),
                          noise_std=None)
        try:
            f = direct.fit_gains(p, fit.gains, fit.free, fixed=fixed)
            se = direct.intervals(p, f, direct.RECOMMENDED_INTERVAL)["stderr"] if f.stable else None
        except ValueError:
            f, se = None, None
        if f is None or not f.stable or se is None:
            out.update(statistic=math.inf, passed=False, split_s=cut / problem.fs,
                       note="a part found no stable model")
            return out
        parts.append((dict(zip(f.free, map(float, f.theta))), se))
    z = {n: (parts[0][0][n] - parts[1][0][n]) / math.hypot(parts[0][1][n], parts[1][1][n])
         for n in fit.free}
    stat = float(max(abs(v) for v in z.values()))
    out.update(statistic=stat, passed=bool(stat <= threshold), split_s=cut / problem.fs,
               gains=[p[0] for p in parts], stderr=[dict(p[1]) for p in parts], z=z)
    return out


def rider_check(problem, fit, *, threshold: float = RIDER_MAX_WALD) -> dict:
    """The score test of the rider's fixed neuromuscular frequency and delay (module docstring).

    Parameters
    ----------
    problem : DirectProblem
        The criterion of the fit.
    fit : FitResult
        The direct fit, rider parameters fixed.
    threshold : float, optional
        Largest allowed Wald statistic.

    Returns
    -------
    dict
        ``statistic`` (Wald), ``threshold``, ``passed``, ``step`` (Hz, s), ``stderr``, ``z``.
    """
    try:
        s = rider_parameters.one_step(problem, fit)
    except (ValueError, np.linalg.LinAlgError) as exc:
        return {"statistic": None, "threshold": float(threshold), "passed": None, "note": f"not computed: {exc}"}
    stat = s["wald"]
    return {"statistic": stat, "threshold": float(threshold), "passed": bool(stat <= threshold),
            "step": s["step"], "stderr": s["stderr"], "z": s["z"]}


def contrast_check(problem, fit, *, threshold: float = CONTRAST_MAX_Z) -> dict:
    """The Hausman-type contrast of the direct and the Whittle fit (module docstring).

    Parameters
    ----------
    problem : DirectProblem
        The criterion of the direct fit.
    fit : FitResult
        The direct fit.
    threshold : float, optional
        Largest allowed ``max |z|``.

    Returns
    -------
    dict
        ``statistic``, ``threshold``, ``passed`` (None when the Whittle fit is not possible,
        e.g. too little quiet time for its taper), ``whittle`` (gain -> value), ``z``.

    References
    ----------
    Hausman (1978), Specification tests in econometrics, Econometrica 46, 1251-1271.
    """
    out = {"statistic": None, "threshold": float(threshold), "passed": None}
    fields = {f.name: getattr(problem, f.name) for f in dataclasses.fields(direct.DirectProblem)}
    try:
        wp = whittle.WhittleProblem(**fields)
        fw = whittle.fit_from_prefit(wp, fit)
        Pw = whittle.intervals(wp.with_(noise_spectrum=fw.noise_spectrum), fw)["covariance"]
        Pd = direct.intervals(problem, fit, direct.RECOMMENDED_INTERVAL)["covariance"]
    except (ValueError, np.linalg.LinAlgError) as exc:
        out["note"] = f"not computed: {exc}"
        return out
    if not fw.stable:
        out["note"] = "not computed: the Whittle fit is unstable"
        return out
    d = fit.theta - fw.theta
    v = np.abs(np.diag(Pd) - np.diag(Pw))
    z = d / np.sqrt(np.where(v > 0, v, np.inf))
    stat = float(np.max(np.abs(z)))
    out.update(statistic=stat, passed=bool(stat <= threshold), whittle=dict(zip(fw.free, map(float, fw.theta))),
               z=dict(zip(fit.free, map(float, z))))
    return out


def run_checks(problem, fit, *, halves: bool = True, rider: bool = True, contrast: bool = True) -> dict:
    """All adequacy checks of a direct fit: ``{name: {"statistic", "threshold", "passed", ...}}``.

    Parameters
    ----------
    problem : bikeid_core.ident.direct.DirectProblem
        The criterion of the fit.
    fit : FitResult
        The direct fit (stable).
    halves : bool, optional
        Include the halves check (two more fits).
    rider : bool, optional
        Include the rider-parameter score test (False for a fit whose f_c or tau_d is free).
    contrast : bool, optional
        Include the estimator contrast (one Whittle fit from the optimum).

    Returns
    -------
    dict
        Keyed by :data:`CHECKS`. When the residual of both channels is below
        :data:`NEGLIGIBLE_RESIDUAL` of the measured angles (an exact fit of a noise-free run),
        every check passes with statistic 0 and a ``note``.
    """
    E = model_residual(problem, fit.gains)
    rms = np.sqrt(np.mean(E**2, axis=0))
    if np.all(rms <= NEGLIGIBLE_RESIDUAL * np.sqrt(np.mean(problem.measured**2, axis=0))):
        note = "residual negligible (a noise-free run fitted exactly): nothing to test"
        thresholds = {"halves": HALVES_MAX_Z, "rider_parameters": RIDER_MAX_WALD,
                      "estimator_contrast": CONTRAST_MAX_Z}
        return {n: {"statistic": 0.0, "threshold": thresholds.get(n, CROSS_MAX_Z),
                    "passed": True, "note": note}
                for n in CHECKS if (halves or n != "halves") and (rider or n != "rider_parameters")
                and (contrast or n != "estimator_contrast")}
    out = {}
    if halves:
        out["halves"] = halves_check(problem, fit)
    if rider:
        out["rider_parameters"] = rider_check(problem, fit)
    if contrast:
        out["estimator_contrast"] = contrast_check(problem, fit)
    for c, name in enumerate(("input_residual_roll", "input_residual_steer")):
        if np.all(np.isfinite(E[:, c])):
            out[name] = cross_correlation_check(problem.w, E[:, c], problem.fs)
        else:
            out[name] = {"statistic": math.inf, "threshold": CROSS_MAX_Z, "passed": False,
                         "note": "unstable model"}
    return out


# --------------------------------------------------------------------------- private


def _centred(x) -> np.ndarray:
    x = validate.finite_array("series", x, ndim=1)
    return np.asarray(x, dtype=float) - float(np.mean(x))


def _autocorrelation(x, max_lag) -> np.ndarray:
    """Biased sample autocorrelation rho(0..max_lag) of a centred series (FFT)."""
    N = x.size
    nfft = 1 << int(np.ceil(np.log2(2 * N)))
    X = np.fft.rfft(x, nfft)
    c = np.fft.irfft(X * X.conj(), nfft)[:max_lag + 1]
    return c / c[0] if c[0] > 0 else np.zeros(max_lag + 1)


# ------------------------------------------------------------------ competing rider structures

#: The candidate structures of :func:`structure_table`: name -> free rider parameters.
CANDIDATES = {"fixed rider (eq 2-17, no delay)": (), "f_c free": ("f_c",), "tau_d free": ("tau_d",),
              "f_c and tau_d free": ("f_c", "tau_d")}


def structure_table(problem, fit, candidates=None) -> dict:
    """Candidate rider structures fitted to one run: parameters, AIC, BIC, cross-validated VAF.

    Each candidate frees some rider parameters beside the fit's gains
    (:func:`bikeid_core.ident.rider_parameters.fit`, from ``fit``'s optimum). With the residual
    covariance ``Sigma = E^T E / N`` of the two channels (rad^2) and ``k`` free parameters:
    ``AIC = N ln det Sigma + 2 k``, ``BIC = N ln det Sigma + k ln N`` (Gaussian white residuals;
    the residual of a real run is coloured, so N overstates the information and both criteria
    favour extra parameters too readily -- the cross-validation is the stricter judge). The
    cross-validated VAF: the run is cut at :func:`split_point`; each part's fit predicts the
    other part (from rest, its means removed), and the VAF (%) of both channels of both
    predictions are averaged.

    Parameters
    ----------
    problem : DirectProblem
        The run's criterion (rider parameters fixed).
    fit : FitResult
        The direct fit with fixed rider parameters.
    candidates : dict, optional
        Name -> free rider parameters (default :data:`CANDIDATES`).

    Returns
    -------
    dict
        Per candidate: ``k``, ``free`` (names), ``values`` (name -> value), ``ci95``,
        ``vaf_roll``, ``vaf_steer`` (%), ``aic``, ``bic``, ``cv_vaf`` (%, None when the run cannot
        be cut); and ``selected_aic``, ``selected_bic``, ``selected_cv`` (the candidate with the
        lowest AIC / BIC, the highest cross-validated VAF).
    """
    candidates = CANDIDATES if candidates is None else dict(candidates)
    N = problem.n_samples
    cut = split_point(problem.w, problem.fs)
    parts = None if cut is None else [slice(0, cut), slice(cut, N)]
    out = {}
    for name, extras in candidates.items():
        p, f, ext = _fit_candidate(problem, fit, extras)
        E = model_residual(p, f.gains)
        S = E.T @ E / N
        k = len(fit.free) + len(extras)
        logdet = float(np.log(np.linalg.det(S)))
        values = dict(zip(fit.free, map(float, fit.theta))) if ext is None else ext.values
        ci = (direct.intervals(p, f, direct.RECOMMENDED_INTERVAL) if ext is None
              else rider_parameters.intervals(ext))["ci95"]
        row = {"k": k, "free": list(values), "values": values, "ci95": {n: list(v) for n, v in ci.items()},
               "vaf_roll": float(f.vaf_roll), "vaf_steer": float(f.vaf_measured),
               "aic": N * logdet + 2 * k, "bic": N * logdet + k * math.log(N), "cv_vaf": None}
        if parts is not None:
            row["cv_vaf"] = _cross_validated_vaf(problem, f.gains, p, fit.free, extras, parts)
        out[name] = row
    names = list(candidates)
    cv = [out[n]["cv_vaf"] for n in names]
    return {"candidates": out, "selected_aic": min(names, key=lambda n: out[n]["aic"]),
            "selected_bic": min(names, key=lambda n: out[n]["bic"]),
            "selected_cv": None if any(c is None for c in cv) else names[int(np.argmax(cv))],
            "split_s": None if cut is None else cut / problem.fs}


def _fit_candidate(problem, fit, extras):
    if not extras:
        return problem, fit, None
    ext = rider_parameters.fit(problem, fit.gains, fit.free, extras)
    return ext.problem, ext.fit, ext


def _part(problem, seg):
    roll, steer = problem.roll[seg], problem.steer[seg]
    return problem.with_(w=problem.w[seg], roll=roll - roll.mean(), steer=steer - steer.mean(),
                         noise_std=None)


def _cross_validated_vaf(problem, gains, p_fit, free, extras, parts) -> float | None:
    """Mean VAF (%) of each part's fit predicting the other part, both channels."""
    fits = []
    for seg in parts:
        pp = _part(problem, seg)
        try:
            if extras:
                values = {n: (p_fit.omega_c / (2 * math.pi) if n == "f_c" else p_fit.tau_d) for n in extras}
                e = rider_parameters.fit(pp, gains, free, extras, start=values)
                fits.append((e.values, e.fit.gains))
            else:
                f = direct.fit_gains(pp, gains, free)
                fits.append(({}, f.gains))
        except ValueError:
            return None
    scores = []
    for (values, g), seg in zip(fits[::-1], parts):
        target = _part(problem, seg)
        pt = rider_parameters.problem_with(target, values) if values else target
        if values and "tau_d" not in values and p_fit.delay != "none":
            pt = pt.with_(delay=p_fit.delay, tau_d=p_fit.tau_d, pade_order=p_fit.pade_order)
        E = model_residual(pt, g)
        if not np.all(np.isfinite(E)):
            return None
        scores += [float(vaf(target.roll, target.roll - E[:, 0])), float(vaf(target.steer, target.steer - E[:, 1]))]
    return float(np.mean(scores))
