"""What a fitted rider model says beyond its gains (thesis sections 4-2-2, 4-3-2).

* the modelling-choice variants of the criterion (:data:`CHOICE_NAMES`,
  :func:`modelling_choices`, :func:`fit_modelling_choices`);
* stability of a gain row (:func:`row_stable`) and the delay checks of section 4-2-2
  (:func:`delay_analysis`);
* the torque contributions of Fig 4-15 (:func:`contribution_analysis`) and the heading
  approximation of eq 4-44..4-46 (:func:`heading_integral_error`);
* how far fits are from known or reference gains (:func:`recovery_errors`, :func:`gain_deviation`);
* the normalised covariances of a reduction sequence (:func:`normalised_covariances`) and the
  standard errors three ways (:func:`standard_error_table`, :func:`standard_error_summary`);
* all of these for the delay-free fits of one chain (:func:`analyse_chain`, a
  :class:`ChainAnalysis`): what chapter 4 of the thesis reads from run 105;
* the selected reduced model of a criterion in short (:func:`identify_selected`), the reduction of
  several loaded runs (:func:`identify_runs`) and the four-gain fits whose
  covariances appendix D compares (:func:`covariance_fits`).

References
----------
de Lange (2011), thesis eq 2-17, 2-24, 3-1, 4-24, 4-42..4-46, Figs 4-11, 4-12, 4-15.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.signal

from bikeid_core.ident import chain
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem  # noqa: F401 (examples)
from bikeid_core.ident.output_error import (loop_poles, delay_margin, fit_gains, gain_contributions,  # noqa: F401
                                            impulse_response, simulate_steer)
from bikeid_core.thesis import printed
from bikeid_core.unavailable import is_missing
from bikeid_core.ident.problem import GAIN_INDEX, FitProblem, FitResult, check_gains, problem_from_run
from bikeid_core.ident.uncertainty import (covariance_jacobian, noise_variance, normalised_covariance,
                                           standard_errors)
from bikeid_core.models import external, rider, whipple
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

__all__ = ["CHOICE_NAMES", "modelling_choices", "fit_modelling_choices", "row_stable", "delay_analysis",
           "contribution_analysis", "heading_integral_error", "normalised_covariances", "standard_error_table",
           "standard_error_summary", "recovery_errors", "gain_deviation", "ChainAnalysis", "analyse_chain",
           "identify_selected", "identify_runs", "SIMULATED", "RUN_105", "covariance_fits"]

#: Names of the modelling-choice variants of :func:`fit_modelling_choices` (the first is the
#: choice the book uses).
CHOICE_NAMES = ("H_fw eq 3-1, ζ = 1/√2, FOH (used)", "H_fw virtual power (eq 2-24)",
                "ζ = √2 (printed eq 2-17)", "zero-order hold")


def modelling_choices(problem: FitProblem, H_fw_alternative) -> dict:
    """The modelling-choice variants of the chapter-4 criterion, keyed by :data:`CHOICE_NAMES`.

    Three choices the thesis text leaves open: ``H_fw`` (eq 3-1 or eq 2-24), ``zeta``
    (``1/sqrt 2`` of the code or ``sqrt 2`` printed in eq 2-17) and the hold (first- or
    zero-order). The first variant is ``problem`` itself.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used (eq 3-1, ``rider.ZETA``, first-order hold).
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m), e.g. ``external.lateral_force_map(run.parameters)``.

    Returns
    -------
    dict of str -> FitProblem

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(100, starts=(10,)))
    >>> v = modelling_choices(p, [0.9, 0.02])
    >>> v[CHOICE_NAMES[0]] is p, v[CHOICE_NAMES[3]].hold
    (True, 'zoh')
    """
    return {CHOICE_NAMES[0]: problem,
            CHOICE_NAMES[1]: problem.with_(H_fw=np.asarray(H_fw_alternative, dtype=float)),
            CHOICE_NAMES[2]: problem.with_(zeta=printed.NEUROMUSCULAR_EQ_2_17["zeta"]),
            CHOICE_NAMES[3]: problem.with_(hold="zoh")}


def fit_modelling_choices(problem: FitProblem, full: FitResult, H_fw_alternative) -> dict:
    """Full eight-gain fits of every variant of :func:`modelling_choices`.

    Each variant is warm-started from ``full`` (the optimum of ``problem``, which is
    returned unchanged for the first variant) by ``chain.warm_start``; when that start fails
    or ends unstable, from the seed-0 random start.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used.
    full : FitResult
        Its full eight-gain optimum.
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m).

    Returns
    -------
    dict of str -> FitResult
        Keyed by :data:`CHOICE_NAMES`.

    Examples
    --------
    >>> fits = fit_modelling_choices(problem, full, H_vp)   # doctest: +SKIP
    """
    return {name: full if pv is problem else chain.warm_start(pv, full, seeds=(0,))
            for name, pv in modelling_choices(problem, H_fw_alternative).items()}


def row_stable(problem: FitProblem, row_gains: dict, delay: str = "none") -> bool:
    """Whether a printed gain row (``None`` = removed) gives a stable closed loop.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (bicycle, speed, ``H_fw``, rider lag); its delay is replaced.
    row_gains : dict of str -> float or None
        A row of gains, e.g. of ``thesis.printed.TABLE_4_1``.
    delay : {"none", "pade", "exact"}, optional
        Delay model to test with.

    Returns
    -------
    bool

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(100, starts=(10,)))
    >>> row_stable(p, dict(zip(GAIN_NAMES, KNOWN_TRUTH_GAINS)))
    True
    """
    g = np.array([0.0 if row_gains[n] is None else row_gains[n] for n in GAIN_NAMES])
    return bool(loop_poles(problem.with_(delay=delay), g).real.max() < 0)


def delay_analysis(problem: FitProblem, full: FitResult, selected: FitResult, exact_full: FitResult,
                   tau_tiny: float = 1e-6, tau_preview: float = rider.TAU_D_PRINTED) -> dict:
    """Was the time delay destabilising? The three computations of section 4-2-2, checked.

    1. delay margins (:func:`delay_margin`) of the delay-free full and selected fits;
    2. the largest real part of the closed-loop poles with the full delay-free gains and a
       Pade delay of ``tau_tiny`` s, and of the exact-delay full fit (``fs ln z``);
    3. the poles of the Pade approximation of the *inverse* delay ``e^{+tau s}`` (a
       preview), i.e. the zeros of Pade(``e^{-tau s}``) (eq 4-42).

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    full, selected : FitResult
        Delay-free full (eight-gain) and selected fits.
    exact_full : FitResult
        Full fit with the exact (sample) delay.
    tau_tiny : float, optional
        The "tiny" delay of section 4-2-2 (s).
    tau_preview : float, optional
        Delay of the preview check (s); eq 2-18's 0.03 s.

    Returns
    -------
    dict
        ``delay_margin_full``, ``delay_margin_selected`` (dicts of :func:`delay_margin`),
        ``max_re_tiny``, ``max_re_exact``, ``max_re_preview`` (1/s), ``vaf_exact`` (%),
        and ``table`` (pandas.DataFrame, one column ``value``; margins in ms).

    Examples
    --------
    >>> d = delay_analysis(problem, full, r_sel, seqs["exact_delay"][0])   # doctest: +SKIP
    """
    dm_full = delay_margin(problem, full.gains)
    dm_sel = delay_margin(problem, selected.gains)
    pole_exact = loop_poles(problem.with_(delay="exact"), exact_full.gains)
    tiny = loop_poles(problem.with_(delay="pade", tau_d=tau_tiny), full.gains)
    preview_poles = np.roots(rider.pade_delay(tau_preview).num[0][0])   # poles of 1/Pade(e^{-tau s})
    out = {"delay_margin_full": dm_full, "delay_margin_selected": dm_sel,
           "max_re_tiny": float(tiny.real.max()), "max_re_exact": float(pole_exact.real.max()),
           "vaf_exact": float(exact_full.vaf_fir), "max_re_preview": float(preview_poles.real.max())}
    out["table"] = pd.DataFrame({
        "value": [dm_full["delay_margin_s"] * 1e3, dm_sel["delay_margin_s"] * 1e3,
                  tiny.real.max(), pole_exact.real.max(), exact_full.vaf_fir,
                  preview_poles.real.max()],
    }, index=["delay margin, 8-gain τ=0 fit (ms)", "delay margin, selected 4-gain τ=0 fit (ms)",
              "max Re λ, 8-gain τ=0 gains with τ_d = 1e-6 s (Padé) (1/s)",
              "max Re λ, exact 6-sample delay, its own fit (1/s, via fs ln z)",
              "VAF of the exact-delay 8-gain fit (%)",
              "max Re of poles of Padé(e^{+0.03 s}) (1/s)"])
    return out


def contribution_analysis(problem: FitProblem, gains, duration: float = 3.0, early: float = 0.1) -> dict:
    """Impulse response and per-gain steer-torque contributions (Fig 4-15).

    Parameters
    ----------
    problem : FitProblem
        Model set-up (delay "none" or "pade").
    gains : array_like, shape (8,)
        Rider gains.
    duration : float, optional
        Length of the response (s).
    early : float, optional
        Window (s) over which the largest ``|contribution|`` of each gain is taken.

    Returns
    -------
    dict
        ``t`` (s, shape (n,)), ``roll``, ``steer`` (rad/(N s), shape (n,)),
        ``contributions`` (dict of N m/(N s) arrays, :func:`gain_contributions` with a
        zero-order hold, plus ``"total"``), ``peak_roll_t`` (s, time of the first local
        maximum of ``|roll|``, NaN if none) and ``early_max`` (dict: largest ``|contribution|`` of
        each gain within ``early`` s).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(100, starts=(10,)))
    >>> c = contribution_analysis(p, KNOWN_TRUTH_GAINS, duration=1.0)
    >>> c["roll"].shape, sorted(c["early_max"])
    ((200,), ['k_delta_d', 'k_delta_i', 'k_phi_d', 'k_phi_p'])
    """
    n_c = int(duration * problem.fs)
    w_imp = np.zeros(n_c)
    w_imp[0] = problem.fs
    contrib = gain_contributions(problem.with_(hold="zoh"), gains, w_imp)
    y_imp = impulse_response(problem, gains, n_c)
    t_c = np.arange(n_c) / problem.fs
    peaks = scipy.signal.argrelextrema(np.abs(y_imp[:, 0]), np.greater)[0]
    n_early = int(early * problem.fs)
    return {"t": t_c, "roll": y_imp[:, 0], "steer": y_imp[:, 1], "contributions": contrib,
            "peak_roll_t": t_c[peaks[0]] if peaks.size else np.nan,
            "early_max": {k: float(np.abs(v[:n_early]).max()) for k, v in contrib.items() if k != "total"}}


def heading_integral_error(problem: FitProblem, gains, par: dict, duration: float = 8.0) -> float:
    """Relative RMS error of the heading approximation ``psi ~ (v/w) cos(lam) int delta dt``.

    Eq 4-44..4-46: the steer integral acts on a quantity proportional to the heading.
    The heading ``psi`` of eq 2-3 (``whipple.heading_and_path``) of the impulse response
    is compared with the approximation, which neglects the ``c delta_dot`` term.

    Parameters
    ----------
    problem : FitProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.
    par : dict
        Bicycle parameters with ``w`` (m), ``c`` (m), ``lam`` (rad).
    duration : float, optional
        Length of the impulse response (s).

    Returns
    -------
    float
        ``rms(psi - psi_approx) / rms(psi)`` (-).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(100, starts=(10,)))
    >>> bool(heading_integral_error(p, KNOWN_TRUTH_GAINS, benchmark_parameters(), 2.0) < 0.5)
    True
    """
    imp = impulse_response(problem, gains, int(duration * problem.fs))
    t_i = np.arange(imp.shape[0]) / problem.fs
    psi, _, _ = whipple.heading_and_path(t_i, imp[:, 1], problem.v, par["w"], par["c"], par["lam"])
    psi_int = problem.v / par["w"] * np.cos(par["lam"]) * np.cumsum(imp[:, 1]) / problem.fs
    return float(np.sqrt(np.mean((psi - psi_int) ** 2)) / np.sqrt(np.mean(psi ** 2)))


def normalised_covariances(sequence) -> tuple[list, list, list]:
    """Normalised Jacobian covariances (eq 4-43, 4-24) of the stable steps of a sequence.

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence.

    Returns
    -------
    matrices : list of ndarray, shape (p_i, p_i)
        Dimensionless normalised covariances.
    names : list of tuple of str
        Free gains of each step.
    titles : list of str
        ``"step i: p gains, VAF x %"`` (for ``plotting.fit.plot_covariances``).

    Examples
    --------
    >>> p = synthetic_problem(w=hann_pulses(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> mats, names, titles = normalised_covariances([r])
    >>> mats[0].shape, titles[0][:15]
    ((4, 4), 'step 0: 4 gains')
    """
    mats, names, titles = [], [], []
    for i, s in enumerate(sequence):
        if not s.stable:
            continue
        P = covariance_jacobian(s.residual, s.jacobian)
        mats.append(normalised_covariance(P, s.theta))
        names.append(s.free)
        titles.append(f"step {i}: {len(s.free)} gains, VAF {s.vaf_fir:.2f} %")
    return mats, names, titles


def standard_error_table(problem: FitProblem, fits: dict, bootstrap: dict) -> "pd.DataFrame":
    """Standard errors of the gains three ways: Jacobian (thesis), Jacobian with the
    remnant's noise level, and the remnant block bootstrap.

    Parameters
    ----------
    problem : FitProblem
        The criterion (its ``measured`` steer angle gives the remnant noise level).
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.

    Returns
    -------
    pandas.DataFrame
        Index (fit, gain); columns ``gain``, ``SE Jacobian (thesis)`` (eq 4-24 / D-20 with
        the factor 1/N restored), ``SE Jacobian, remnant λ`` (the same, scaled to the noise
        variance of ``measured - model``), ``SE bootstrap (std)``, ``SE bootstrap
        (robust)`` and ``robust / thesis``; gain units.

    Examples
    --------
    >>> se = standard_error_table(problem, {"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    rows = {}
    for label, res in fits.items():
        P = covariance_jacobian(res.residual, res.jacobian)
        lam_meas = noise_variance(problem.measured - simulate_steer(problem, res.gains))
        se_j = dict(zip(res.free, standard_errors(P)))
        se_m = dict(zip(res.free, standard_errors(P) * np.sqrt(lam_meas / noise_variance(res.residual))))
        b = bootstrap[label]
        for n in res.free:
            i = GAIN_INDEX[n]
            rows[(label, n)] = {"gain": res.gains[i], "SE Jacobian (thesis)": se_j[n],
                                "SE Jacobian, remnant λ": se_m[n],
                                "SE bootstrap (std)": b["std"][i], "SE bootstrap (robust)": b["robust_std"][i]}
    table = pd.DataFrame(rows).T
    table["robust / thesis"] = table["SE bootstrap (robust)"] / table["SE Jacobian (thesis)"]
    return table


def standard_error_summary(fits: dict, bootstrap: dict, block_length: int = 400) -> dict:
    """JSON-ready standard errors: Jacobian and bootstrap, per fit, for the free gains.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    bootstrap : dict
        Output of :func:`block_bootstrap` with the same keys.
    block_length : int, optional
        The bootstrap's block length (samples), recorded.

    Returns
    -------
    dict
        ``{name: {"free", "jacobian", "bootstrap_std", "bootstrap_robust", "n_runaway"}}``
        plus ``n_boot`` (of the first fit) and ``block_length``.

    Examples
    --------
    >>> std = standard_error_summary({"full": full}, chapter["bootstrap"])   # doctest: +SKIP
    """
    out = {}
    for name, res in fits.items():
        idx = [GAIN_INDEX[n] for n in res.free]
        b = bootstrap[name]
        out[name] = {"free": list(res.free),
                     "jacobian": standard_errors(covariance_jacobian(res.residual, res.jacobian)),
                     "bootstrap_std": b["std"][idx], "bootstrap_robust": b["robust_std"][idx],
                     "n_runaway": b["n_runaway"]}
    out["n_boot"] = bootstrap[next(iter(fits))]["n_boot"]
    out["block_length"] = block_length
    return out


def recovery_errors(result: FitResult, true_gains) -> pd.DataFrame:
    """Fitted versus known gains (a known-truth problem), with the errors in Jacobian standard errors.

    Parameters
    ----------
    result : FitResult
        The fit (its free gains are tabulated).
    true_gains : array_like, shape (8,)
        The known answer, ``GAIN_NAMES`` order.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``true``, ``fitted``, ``rel. error (%)`` and
        ``error / Jacobian SE`` (error over the standard error of eq 4-24 / D-20,
        :func:`bikeid_core.ident.uncertainty.covariance_jacobian`).

    Examples
    --------
    >>> p = synthetic_problem(w=hann_pulses(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> list(recovery_errors(r, KNOWN_TRUTH_GAINS).columns)
    ['true', 'fitted', 'rel. error (%)', 'error / Jacobian SE']
    """
    true_gains = check_gains(true_gains)
    idx = [GAIN_INDEX[n] for n in result.free]
    P = covariance_jacobian(result.residual, result.jacobian)
    return pd.DataFrame({"true": true_gains[idx], "fitted": result.gains[idx],
                         "rel. error (%)": 100 * (result.gains[idx] / true_gains[idx] - 1),
                         "error / Jacobian SE": (result.gains[idx] - true_gains[idx]) / standard_errors(P)},
                        index=result.free)


def gain_deviation(fits: dict, reference) -> pd.Series:
    """Largest relative gain deviation (%) of each fit from a reference gain vector.

    Parameters
    ----------
    fits : dict of str -> FitResult
        Full eight-gain fits.
    reference : dict or array_like, shape (8,)
        Reference gains (no zeros), by name or in ``GAIN_NAMES`` order, e.g. Table 4-1's full model.

    Returns
    -------
    pandas.Series
        ``max_i |k_i / k_ref,i - 1| * 100`` per fit, named ``"max |gain deviation| (%)"``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 100.0, 100.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0,
    ...               "none")
    >>> float(gain_deviation({"a": r}, np.full(8, 2.0))["a"])
    50.0
    """
    if isinstance(reference, dict):
        reference = [reference[n] for n in GAIN_NAMES]
    ref = np.array(reference, dtype=float)
    return pd.Series({name: float(np.max(np.abs(r.gains / ref - 1)) * 100) for name, r in fits.items()},
                     name="max |gain deviation| (%)")


@dataclass(frozen=True, eq=False)
class ChainAnalysis:
    """What the delay-free fits of one chain say (thesis sections 4-2-2, 4-3-2): :func:`analyse_chain`.

    Attributes
    ----------
    problem : FitProblem
        The delay-free criterion.
    chain : ident.chain.ChainFit
        The chain's fits (``delay="exact"``, ``reduce="all"``: the three sequences of Table 4-1).
    bootstrap : dict
        ``chain.bootstrap`` of ``{"full": ..., "selected": ...}``.
    H_fw_alternative : ndarray, shape (2,)
        The eq 2-24 force map of the run's geometry (m), the alternative of the variants.
    variants : dict of str -> FitResult
        :func:`fit_modelling_choices`.
    delays : dict
        :func:`delay_analysis`.
    eigenvalues : ndarray, complex
        Closed-loop eigenvalues of the selected model (1/s), sorted by real part, then
        imaginary part (``numpy.lexsort``).
    contributions : dict
        :func:`contribution_analysis` of the selected model.
    heading_error : float
        :func:`heading_integral_error` of the selected model (-).
    signs_conserved : bool
        Whether every stable step of the delay-free sequence keeps the full model's gain signs.
    se_table : pandas.DataFrame
        :func:`standard_error_table` of the full and selected fits.
    """

    problem: FitProblem
    chain: "chain.ChainFit"
    bootstrap: dict
    H_fw_alternative: np.ndarray
    variants: dict
    delays: dict
    eigenvalues: np.ndarray
    contributions: dict
    heading_error: float
    signs_conserved: bool
    se_table: pd.DataFrame

    @property
    def full(self) -> FitResult:
        """The delay-free full (all free gains) fit."""
        return self.chain.fits["none"]

    @property
    def selected(self) -> FitResult:
        """The selected delay-free reduced fit."""
        return self.chain.selected_fit("none")


def analyse_chain(problem: FitProblem, fitted, bootstrap: dict, par: dict, *, tau_tiny: float = 1e-6,
                  tau_preview: float = rider.TAU_D_PRINTED) -> ChainAnalysis:
    """Every analysis of this module for the delay-free full and selected fits of a chain.

    Parameters
    ----------
    problem : FitProblem
        The delay-free criterion the chain fitted.
    fitted : ident.chain.ChainFit
        ``chain.fit_chain(problem, delay="exact", reduce="all")`` (the exact-delay sequence is
        used by :func:`delay_analysis`).
    bootstrap : dict
        ``chain.bootstrap(problem, {"full": ..., "selected": ...})``.
    par : dict
        The run's bicycle parameters (``external.lateral_force_map``; ``w``, ``c``, ``lam``).
    tau_tiny, tau_preview : float, optional
        Delays (s) of :func:`delay_analysis`.

    Returns
    -------
    ChainAnalysis

    Examples
    --------
    >>> fitted = chain.fit_chain(problem, delay="exact", reduce="all")   # doctest: +SKIP
    >>> a = analyse_chain(problem, fitted, chain.bootstrap(problem, {"full": fitted.fits["none"],
    ...                   "selected": fitted.selected_fit("none")}), run.parameters)   # doctest: +SKIP
    >>> a.selected.free                                                  # doctest: +SKIP
    ('k_phi_p', 'k_phi_d', 'k_delta_i', 'k_delta_d')
    """
    full, sel = fitted.fits["none"], fitted.selected_fit("none")
    H_alt = external.lateral_force_map(par)
    variants = fit_modelling_choices(problem, full, H_alt)
    delays = delay_analysis(problem, full, sel, fitted.sequences["exact"][0], tau_tiny=tau_tiny,
                            tau_preview=tau_preview)
    lam = loop_poles(problem, sel.gains)
    contrib = contribution_analysis(problem, sel.gains, duration=3.0, early=0.1)
    heading = heading_integral_error(problem, sel.gains, par)
    signs = all(np.all(np.sign(s.gains[s.gains != 0]) == np.sign(full.gains[s.gains != 0]))
                for s in fitted.sequences["none"] if s.stable)
    se = standard_error_table(problem, {"full": full, "selected": sel}, bootstrap)
    return ChainAnalysis(problem=problem, chain=fitted, bootstrap=bootstrap, H_fw_alternative=H_alt,
                         variants=variants, delays=delays, eigenvalues=lam[np.lexsort((lam.imag, lam.real))],
                         contributions=contrib, heading_error=heading, signs_conserved=bool(signs),
                         se_table=se)


def identify_selected(problem: FitProblem, method: str = "two-stage") -> dict:
    """The selected reduced model of :func:`bikeid_core.ident.chain.identify_reduced`, in short.

    Parameters
    ----------
    problem : FitProblem
        The delay-free criterion, e.g. ``ident.problem.problem_from_run(105)``.
    method : str, optional
        Identification method (``ident.methods.METHODS``).

    Returns
    -------
    dict
        ``gains`` (free gain name -> value, gain units), ``free`` (list of names), ``vaf``
        (%, against the FIR response) and ``speed`` (the problem's speed, m/s).

    Examples
    --------
    >>> s = identify_selected(problem_from_run(105))     # doctest: +SKIP
    >>> s["free"]                                         # doctest: +SKIP
    ['k_phi_p', 'k_phi_d', 'k_delta_i', 'k_delta_d']
    """
    seq, sel = chain.identify_reduced(problem, method=method)
    r = seq[sel]
    return {"gains": {n: float(r.gains[GAIN_NAMES.index(n)]) for n in r.free}, "free": list(r.free),
            "vaf": float(r.vaf_fir), "speed": float(problem.v)}


def identify_runs(runs: dict, seeds=(0, 1, 2), method: str = "two-stage") -> dict:
    """Delay-free reduction (:func:`bikeid_core.ident.chain.identify_reduced`) of each loaded run.

    Parameters
    ----------
    runs : dict of int -> Run
        Loaded runs by run id (measured or simulated).
    seeds : sequence of int, optional
        Seeds of the random starts of the full fit.
    method : str, optional
        Identification method (``ident.methods.METHODS``).

    Returns
    -------
    dict of int -> (list of FitResult, int)
        Per run id, the reduction sequence and the index of the selected step.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import simulate_run
    >>> g = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> seq, selected = identify_runs({0: simulate_run(3.0, g, duration=20.0)})[0]   # doctest: +SKIP
    """
    return {rid: chain.identify_reduced(problem_from_run(run), seeds=seeds, method=method)
            for rid, run in runs.items()}


#: Keys of :func:`covariance_fits`: the simulated run with the correct model structure, and run 105.
SIMULATED = "simulated, correct model"
RUN_105 = "run 105, selected model"


def covariance_fits(run105=None, seeds=(0, 1, 2), free=FOUR_GAINS, n_candidates: int = 1500) -> dict:
    """The four-gain fits whose Jacobian and Hessian covariances appendix D compares.

    A simulated run (:func:`bikeid_core.ident.synthetic.synthetic_problem` with the known truth)
    in which the model structure is correct and the noise white (5 % of the response RMS,
    seed 1) and, when given, run 105 with the thesis's selected delay-free model; each the best
    of seeded random starts (:func:`bikeid_core.ident.chain.best_of_starts`).

    Parameters
    ----------
    run105 : Run, optional
        The loaded run 105; ``None`` or a missing run's stand-in fits the simulated run only.
    seeds : sequence of int, optional
        Seeds of the random starts.
    free : sequence of str, optional
        The free gains (default the four of :data:`~bikeid_core.models.rider.FOUR_GAINS`).
    n_candidates : int, optional
        Random candidates per start (``output_error.initial_gains``).

    Returns
    -------
    dict
        ``problems`` and ``fits`` (FitProblem and FitResult), keyed :data:`SIMULATED` and
        :data:`RUN_105`.

    Examples
    --------
    >>> c = covariance_fits(seeds=(0,), n_candidates=200)
    >>> list(c["fits"]), c["fits"][SIMULATED].free == FOUR_GAINS
    (['simulated, correct model'], True)
    """
    problems = {SIMULATED: synthetic_problem(KNOWN_TRUTH_GAINS, noise="white", noise_level=0.05, noise_seed=1)}
    if run105 is not None and not is_missing(run105):
        problems[RUN_105] = problem_from_run(run105)
    fits = {name: chain.best_of_starts(prob, seeds, free, n_candidates=n_candidates)[0]
            for name, prob in problems.items()}
    return {"problems": problems, "fits": fits}
