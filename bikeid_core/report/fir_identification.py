"""FIR identification chapter: the settings beside the thesis's, the tables, prose numbers and record.

The checks themselves (known truth, solvers, VAF variants, the numbers of the thesis's seven
observations) are :mod:`bikeid_core.ident.fir_checks`; the estimator is
:mod:`bikeid_core.ident.fir`. Here they are formatted: the observations as evidence and
verdict (:func:`observations_table`), the linear-scaling table, the prose numbers and the
chapter's results record.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.ident import fir
from bikeid_core.ident.fir_checks import SolverComparison
from bikeid_core.ident.metrics import relative_difference

__all__ = ["settings_table", "preprocessing_table", "observations_table", "scaling_table", "run_summary",
           "chapter_results",
           "known_truth_numbers", "solver_numbers", "run105_numbers"]


def settings_table() -> pd.DataFrame:
    """Settings of the FIR estimate: the thesis text, the companion code and this book.

    Returns
    -------
    pandas.DataFrame
        Index ``item``; columns ``thesis text (section 4-2-1)``, ``companion code (RiderID)``,
        ``this book``.

    Examples
    --------
    >>> settings_table().shape
    (9, 3)
    """
    return pd.DataFrame([
        ("model", "causal, k = 1..m (eq 4-30)", "non-causal, k = −256..768", "as the code"),
        ("length", "m = 768 samples (3.84 s)", "1025 lags; window 0 beyond lag 704", "as the code"),
        ("pre-processing", "not described",
         "cut 100 samples before the last |w| > 50 N; remove output means; remove a linear w drift "
         "through the means of the first 1024 / last 1025 samples", "as the code"),
        ("solution", "(FᵀF)⁻¹Fᵀy, eq 4-36", "dense F, normal equations",
         "exact FᵀF from FFT correlations + edge terms, Cholesky"),
        ("scaling", "—", "divided by the sample period", "as the code"),
        ("smoothing", "8th order Butterworth, 10 Hz",
         "butter(4, wn) + filtfilt; wn = 0.1 (10 Hz), a later commit wn = 0.05 (5 Hz)",
         "4th order, 10 Hz, forward-backward"),
        ("window", "—", "0 at lags ≤ 0, half-cosine 448→704, 0 beyond", "as the code"),
        ("simulation", "Ĝ(q)w", "causal part, conv(..., 'same')/Fs", "causal part"),
        ("VAF", "eq 4-23 (sums of squares)", "100(1 − cov(y−ŷ)/cov(y))", "eq 4-23; the code's variant shown too"),
    ], columns=["item", "thesis text (section 4-2-1)", "companion code (RiderID)", "this book"]).set_index("item")


def preprocessing_table(pre: dict, runs: dict) -> pd.DataFrame:
    """What the pre-processing kept and removed, per run.

    Parameters
    ----------
    pre : dict of int to Preprocessed
        Pre-processed runs (:func:`bikeid_core.data.preprocess.preprocess`).
    runs : dict of int to Run
        The raw runs (for the raw length).

    Returns
    -------
    pandas.DataFrame
        Index ``run``; columns ``v (m/s)``, ``raw samples``, ``kept from``, ``kept to``,
        ``n after pre-processing``, removed means (rad) and force drift line ends (N);
        an empty frame if ``pre`` is empty.

    Examples
    --------
    >>> preprocessing_table({}, {}).empty
    True
    """
    rows = [{"run": rid, "v (m/s)": p.mean_speed, "raw samples": runs[rid].n_samples,
             "kept from": p.i_start, "kept to": p.i_stop, "n after pre-processing": p.n_samples,
             "roll mean (rad)": p.roll_mean, "steer mean (rad)": p.steer_mean,
             "w drift start (N)": p.drift[0], "w drift end (N)": p.drift[1]} for rid, p in pre.items()]
    return pd.DataFrame(rows).set_index("run") if rows else pd.DataFrame()


def observations_table(n: dict) -> pd.DataFrame:
    """The seven observations of thesis section 4-2-1 on Figs 4-2..4-5, each with its numbers.

    Parameters
    ----------
    n : dict
        :func:`bikeid_core.ident.fir_checks.observation_numbers`.

    Returns
    -------
    pandas.DataFrame
        Index ``observation`` (sorted, "1. ..." to "7. ..."), columns ``evidence``
        (text with the numbers) and ``verdict``.

    Examples
    --------
    >>> from bikeid_core.ident.fir_checks import observation_numbers
    >>> lags = np.arange(-20, 101); g = np.where(lags >= 0, np.exp(-lags / 20.0), 0.0)[:, None] * [1, 1]
    >>> m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    >>> t = observations_table(observation_numbers({}, {}, m, g[lags >= 0], 200.0))
    >>> t.shape, t["verdict"].iloc[0]
    ((4, 2), 'confirmed')
    """
    obs = [("1. the high-frequency noise is an artefact of the deconvolution",
            f"energy above 10 Hz: true h {100 * n['hf_truth']:.2f} %, raw FIR of the noise-free simulation "
            f"{100 * n['hf_noise_free_raw']:.0f} %, raw FIR of run 105 {100 * n['hf_105_raw']:.0f} %",
            "confirmed")]
    r = n["run105"]
    if r is not None:
        floor, ratio, snr = r["noise_floor"], r["lobe_ratio"], r["snr"]
        lobe_txt = ", ".join(f"{k + 1}: {t:.2f} s, {a:+.4f} ({q:.1f}×)"
                             for k, ((t, a), q) in enumerate(zip(r["lobes_steer"], ratio)))
        obs.append(("2. the 4th and 5th peaks are unlikely and may be noise",
                    f"steer lobes of run 105 (time, amplitude rad/(N s), × noise floor {floor[1]:.4f}): "
                    + lobe_txt,
                    ("supported: lobes 4 and 5 are within 3× the noise floor" if ratio[3] < 3 and ratio[4] < 3
                     else "not supported: lobes 4 and 5 stand above 3× the noise floor")
                    if len(ratio) >= 5 else "fewer than 5 lobes"))
        obs.append(("4. the steer response has a better signal-to-noise ratio than the roll response",
                    f"run 105: peak/noise floor roll {snr[0]:.1f}, steer {snr[1]:.1f}; "
                    f"VAF roll {r['vaf_roll']:.1f} %, steer {r['vaf_steer']:.1f} %",
                    "supported by the peak/noise ratio" if snr[1] > snr[0] else "not supported for run 105"))
        big = [max(lob, key=lambda q: abs(q[1])) for lob in (r["lobes_roll"], r["lobes_steer"])]
        obs.append(("5. roll and steer responses have a similar shape but different amplitude and timing",
                    f"run 105: correlation of the normalised responses {r['correlation']:.2f}; largest lobe "
                    f"roll {abs(big[0][1]):.4f} at {big[0][0]:.2f} s, "
                    f"steer {abs(big[1][1]):.4f} at {big[1][0]:.2f} s",
                    "similar (oscillation of the same period), shifted and scaled"
                    if abs(r["correlation"]) > 0.3 else "shapes differ"))
    by_speed, snr_steer = n["by_speed"], n["steer_snr"]
    obs.append(("3. the signal-to-noise ratio at 2.1 m/s is very low",
                "steer peak/noise floor: " + ", ".join(f"run {rid} ({v:.1f} m/s) {snr_steer[rid]:.1f}"
                                                       for v, rid in by_speed)
                if 280 in snr_steer else "run 280 not available",
                (("confirmed: lowest of the runs" if snr_steer[280] == min(snr_steer.values())
                  else "not confirmed") if 280 in snr_steer and len(by_speed) >= 2 else "not checked")))
    if len(by_speed) >= 2:
        amp_txt = ", ".join(f"{v:.1f} m/s: {a:.4f}" for (v, _), a in zip(by_speed, n["steer_peak"]))
        damp_txt = ", ".join(f"{v:.1f} m/s: {t_s:.2f} s" for (v, _), t_s in zip(by_speed, n["settling_time"]))
        amp_verdict, damp_verdict = ("confirmed" if np.all(np.diff(n[k]) < 0) else "not monotonic"
                                     for k in ("steer_peak", "settling_time"))
    else:
        amp_txt = damp_txt = "needs at least two runs; found " + ", ".join(str(rid) for _, rid in by_speed)
        amp_verdict = damp_verdict = "not checked"
    obs.append(("6. the amplitude decreases as the speed increases",
                "largest steer lobe, rad/(N s): " + amp_txt, amp_verdict))
    obs.append(("7. the response damps out more quickly as the speed increases",
                "last time above 10 % of the peak: " + damp_txt, damp_verdict))
    return pd.DataFrame(obs, columns=["observation", "evidence", "verdict"]).sort_values(
        "observation").set_index("observation")


def run_summary(res: fir.RunFIR, pre, scaling: dict, vaf_table=None) -> dict:
    """The headline numbers of one identified run, as written to the results JSON.

    Parameters
    ----------
    res : RunFIR
        Identification (:func:`bikeid_core.ident.fir.identify_run`).
    pre : bikeid_core.data.preprocess.Preprocessed
        The pre-processed run (``n_samples``, ``mean_speed`` m/s).
    scaling : dict
        :func:`bikeid_core.ident.pulses.steer_scaling` of the run.
    vaf_table : pandas.DataFrame, optional
        :func:`bikeid_core.ident.fir_checks.vaf_variants` of the run (for the companion code's VAF
        definition).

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
        "noise_floor": fir.noise_floor(m),
        "remnant_rms": [float(np.std(res.remnant_roll)), float(np.std(res.remnant_steer))],
        "scaling": {k: scaling[k] for k in ("slope", "intercept", "intercept_se", "r2", "impulse", "peak")},
    }
    return out


def scaling_table(scal: dict) -> pd.DataFrame:
    """One row per run of the linear-scaling check (thesis section 4-3-3).

    Parameters
    ----------
    scal : dict of int to dict
        :func:`bikeid_core.ident.pulses.steer_scaling` by run.

    Returns
    -------
    pandas.DataFrame
        Index ``run``; columns ``pulses``, ``impulse range (N s)``, ``slope (rad/(N s))``,
        ``slope s.e.``, ``intercept (rad)``, ``intercept s.e.``, ``R²``; empty without runs.

    Examples
    --------
    >>> scaling_table({}).empty
    True
    """
    rows = [{"run": rid, "pulses": len(s["impulse"]),
             "impulse range (N s)": f"{s['impulse'].min():.1f} … {s['impulse'].max():.1f}",
             "slope (rad/(N s))": s["slope"], "slope s.e.": s["slope_se"],
             "intercept (rad)": s["intercept"], "intercept s.e.": s["intercept_se"], "R²": s["r2"]}
            for rid, s in scal.items()]
    return pd.DataFrame(rows).set_index("run") if rows else pd.DataFrame()


def chapter_results(*, ident: dict, pre: dict, missing, known_table: pd.DataFrame, sim,
                    solvers: SolverComparison, scal: dict, vaf: pd.DataFrame, errata: list) -> dict:
    """JSON-ready headline numbers of the FIR-identification chapter.

    Parameters
    ----------
    ident : dict of int to RunFIR
        Identified runs.
    pre : dict of int to Preprocessed
        The pre-processed runs.
    missing : list of int
        Runs not found.
    known_table : pandas.DataFrame
        :func:`bikeid_core.ident.fir_checks.known_truth_table`.
    sim : bikeid_core.models.loop.SimulatedRun
        The known-truth simulation (its ``seed``).
    solvers : SolverComparison
        :func:`bikeid_core.ident.fir_checks.compare_solvers`.
    scal : dict of int to dict
        :func:`bikeid_core.ident.pulses.steer_scaling` by run.
    vaf : pandas.DataFrame
        :func:`bikeid_core.ident.fir_checks.vaf_variants_by_run`.
    errata : list of dict
        ``errata.for_chapter("fir_identification")``.

    Returns
    -------
    dict
        ``runs_found``, ``runs_missing``, ``known_truth``, ``timing_ms``, ``rel_diff_to_dense``,
        ``errata`` and one :func:`run_summary` per run id (as str).
    """
    sec, timing = solvers.seconds, solvers.table
    out = {"runs_found": sorted(ident), "runs_missing": list(missing),
           "known_truth": {
               "rel_error_smoothed_percent": {f"{d}_{o}": float(v) for (d, o), v in
                                              known_table["rel. error smoothed (%)"].items()},
               "vaf_percent": {f"{d}_{o}": float(v) for (d, o), v in known_table["VAF (%)"].items()},
               "seed": sim.seed},
           "timing_ms": {"exact": 1e3 * sec["exact"], "toeplitz": 1e3 * sec["toeplitz"],
                         "dense_2000_samples": 1e3 * sec["dense"]},
           "rel_diff_to_dense": {"exact": timing.iloc[0, 2], "toeplitz": timing.iloc[1, 2]},
           "errata": errata}
    for rid, res in ident.items():
        out[str(rid)] = run_summary(res, pre[rid], scal[rid], vaf.loc[rid])
    return out


def known_truth_numbers(known_table: pd.DataFrame) -> dict:
    """Numbers quoted in the known-truth paragraph, formatted for glue.

    Parameters
    ----------
    known_table : pandas.DataFrame
        :func:`bikeid_core.ident.fir_checks.known_truth_table`.

    Returns
    -------
    dict of str to str
        ``kt_err_nf_max`` (%), ``kt_err_noisy_min``, ``kt_err_noisy_max`` (%), ``kt_raw_min``,
        ``kt_raw_max`` (raw error as a multiple of the response).
    """
    err, raw = known_table["rel. error smoothed (%)"], known_table["rel. error raw (%)"]
    return {"kt_err_nf_max": f"{err['noise-free'].max():.1f}", "kt_err_noisy_min": f"{err['noisy'].min():.0f}",
            "kt_err_noisy_max": f"{err['noisy'].max():.0f}", "kt_raw_min": f"{raw['noise-free'].min() / 100:.0f}",
            "kt_raw_max": f"{raw['noise-free'].max() / 100:.0f}"}


def solver_numbers(solvers: SolverComparison, source: str) -> dict:
    """Numbers quoted in the solver paragraph, formatted for glue.

    Parameters
    ----------
    solvers : SolverComparison
        :func:`bikeid_core.ident.fir_checks.compare_solvers`.
    source : str
        Which record was used (:func:`bikeid_core.ident.fir_checks.benchmark_record`).

    Returns
    -------
    dict of str to str
    """
    sec = solvers.seconds
    return {"bench_source": source, "solver_rel_dense": f"{solvers.table.iloc[0, 2]:.1e}",
            "solver_exact_ms": f"{1e3 * sec['exact']:.0f}", "solver_dense_s": f"{sec['dense']:.1f}",
            "solver_n_dense": str(solvers.n_dense), "solver_n_samples": str(solvers.n_samples),
            "solver_toeplitz_ms": f"{1e3 * sec['toeplitz']:.0f}",
            "toeplitz_raw_pct": f"{100 * relative_difference(solvers.toeplitz.g_raw, solvers.exact.g_raw):.2f}",
            "toeplitz_smooth_pct": f"{100 * relative_difference(solvers.toeplitz.g, solvers.exact.g):.3f}"}


def run105_numbers(runs: dict, pre: dict, ident: dict, vaf: pd.DataFrame, scal: dict) -> dict:
    """Numbers of run 105 quoted in the prose, formatted for glue (``n/a`` when run 105 is missing).

    Parameters
    ----------
    runs, pre, ident : dict
        Loaded, pre-processed and identified runs by run id.
    vaf : pandas.DataFrame
        :func:`bikeid_core.ident.fir_checks.vaf_variants_by_run`.
    scal : dict
        :func:`bikeid_core.ident.pulses.steer_scaling` by run.

    Returns
    -------
    dict of str to str
        Pre-processing (``p105_*``), VAF (``vaf105_*``), remnant (``rem105_*``) and scaling
        (``sc105_*``) numbers.
    """
    keys = ("p105_i_start", "p105_n", "p105_n_raw", "p105_drift0", "p105_drift1", "vaf105_roll", "vaf105_steer",
            "vaf105_spread", "rem105_share", "rem105_steer_rms", "rem105_roll_rms", "sc105_n", "sc105_imin",
            "sc105_imax", "sc105_b", "sc105_b_se", "sc105_b_ratio", "sc105_r2")
    if 105 not in ident:
        return dict.fromkeys(keys, "n/a")
    p, r, s, vt = pre[105], ident[105], scal[105], vaf.loc[105]
    return {"p105_i_start": str(p.i_start), "p105_n": str(p.n_samples), "p105_n_raw": str(runs[105].n_samples),
            "p105_drift0": f"{p.drift[0]:.2f}", "p105_drift1": f"{p.drift[1]:.2f}",
            "vaf105_roll": f"{r.vaf_roll:.1f}", "vaf105_steer": f"{r.vaf_steer:.1f}",
            "vaf105_spread": f"{(vt.max() - vt.min()).max():.1f}",
            "rem105_share": f"{100 * np.var(r.remnant_steer) / np.var(r.steer):.0f}",
            "rem105_steer_rms": f"{np.std(r.remnant_steer):.3f}", "rem105_roll_rms": f"{np.std(r.remnant_roll):.4f}",
            "sc105_n": str(len(s["impulse"])), "sc105_imin": f"{s['impulse'].min():.1f}",
            "sc105_imax": f"{s['impulse'].max():.1f}", "sc105_b": f"{s['intercept']:+.3f}",
            "sc105_b_se": f"{s['intercept_se']:.3f}", "sc105_b_ratio": f"{abs(s['intercept']) / s['intercept_se']:.1f}",
            "sc105_r2": f"{s['r2']:.2f}"}

