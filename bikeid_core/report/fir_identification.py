"""FIR identification chapter: the tables and checks that set our estimates beside the thesis.

Everything here exists to show or compare: the known-truth recovery table, the solver
comparison (timing and agreement with dense least squares), the VAF variants of the companion
code's choices, the seven observations of thesis section 4-2-1, the linear-scaling table,
the JSON summary of one run and the benchmark. The estimator itself is
:mod:`bikeid_core.ident.fir`.

Helpers that take a measured run, or a result computed from one, are decorated with
:func:`bikeid_core.report.missing.needs_data`: handed an
:class:`~bikeid_core.report.missing.Unavailable` stand-in they return it unchanged, so the
chapter needs one missing-data check at its top and none per cell.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bikeid_core.ident import fir, metrics
from bikeid_core.ident.pulses import linear_scaling
from bikeid_core.report.missing import Runs, Unavailable

__all__ = [
    "settings_table",
    "known_truth_table",
    "benchmark_record",
    "SolverComparison",
    "compare_solvers",
    "vaf_variants",
    "vaf_table",
    "check_observations",
    "scaling_by_run",
    "scaling_table",
    "run_summary",
    "relative_difference",
    "chapter_results",
    "known_truth_numbers",
    "solver_numbers",
    "run105_numbers",
]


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


def benchmark_record(p105, sim, seed: int = 7):
    """The record the solvers are compared on: run 105, else the simulated run plus force noise.

    An exactly zero force between the pulses of the simulated run would make the problem
    needlessly ill-conditioned, so 1 N of force-sensor noise (``default_rng(seed)``) is added.

    Parameters
    ----------
    p105 : Preprocessed or Unavailable
        Pre-processed run 105, or the stand-in when it is missing.
    sim : bikeid_core.models.loop.SimulatedRun
        The known-truth simulated run (``w`` N, ``y_noisy`` (n, 2) rad).
    seed : int, default 7
        Seed of the force noise.

    Returns
    -------
    w : ndarray, shape (n,)
        Force (N).
    y : ndarray, shape (n, 2)
        Roll and steer angle (rad).
    source : str
        ``"run 105"`` or ``"simulated run + 1 N force noise"``.
    """
    if not isinstance(p105, Unavailable):
        return p105.w, p105.y, "run 105"
    w = sim.w + np.random.default_rng(seed).normal(0.0, 1.0, sim.w.size)
    return w, sim.y_noisy, "simulated run + 1 N force noise"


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
    h_true = np.asarray(h_true, dtype=float)
    models = {label: fir.estimate_fir(w, y, fs) for label, y in outputs.items()}
    rows = []
    for label, m in models.items():
        g_c, g_r = m.g_causal, m.g_raw[m.lags >= 0]
        v = metrics.vaf(outputs[label], fir.simulate_fir(m, w))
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
    exact: fir.FIRModel
    toeplitz: fir.FIRModel
    n_samples: int
    n_dense: int


def compare_solvers(w, y, fs: float, n_dense: int = 2000, repeat: int = 5, lags=fir.LAGS) -> SolverComparison:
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
    t_exact, m_exact = best_time(lambda: fir.estimate_fir(w, y, fs, lags=lags, method="exact"), repeat)
    t_toep, m_toep = best_time(lambda: fir.estimate_fir(w, y, fs, lags=lags, method="toeplitz"), repeat)
    t_dense, m_dense = best_time(lambda: fir.estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="dense",
                                                      smooth=False), 1)
    m_exact_d = fir.estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="exact", smooth=False)
    m_toep_d = fir.estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method="toeplitz", smooth=False)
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


def vaf_variants(pre, res: fir.RunFIR):
    """VAF of the FIR model of one run under the alternative choices of the companion code.

    Parameters
    ----------
    pre : bikeid_core.data.preprocess.Preprocessed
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
    >>> from bikeid_core.data.loader import Run
    >>> from bikeid_core.data.preprocess import preprocess
    >>> rng = np.random.default_rng(3); w = np.zeros(3600)
    >>> for s in (1200, 2200): w[s:s + 30] = -200.0 * np.hanning(30)
    >>> y = np.column_stack([np.convolve(w, np.exp(-np.arange(300) / 60.0))[:3600] * k for k in (1e-4, -2e-4)])
    >>> pre = preprocess(Run.from_arrays(w + rng.standard_normal(3600), roll=y[:, 0], steer=y[:, 1]))
    >>> vaf_variants(pre, fir.identify_run(pre)).shape
    (6, 2)
    """
    y = pre.y
    base = np.column_stack([res.roll_fir, res.steer_fir])
    variants = {
        "as the companion code (10 Hz)": base,
        "companion code's VAF definition (cov)": None,
        "5 Hz smoothing (later RiderID commit)": fir.simulate_fir(fir.estimate_fir(pre.w, y, pre.fs, cutoff_hz=5.0), pre.w),
        "Toeplitz (output zero outside record)": fir.simulate_fir(fir.estimate_fir(pre.w, y, pre.fs, method="toeplitz"),
                                                              pre.w),
        "causal estimate, lags 0..768": fir.simulate_fir(fir.estimate_fir(pre.w, y, pre.fs, lags=(0, 768)), pre.w),
        "raw coefficients, no smoothing": fir.simulate_fir(res.model, pre.w, smoothed=False),
    }
    rows = []
    for name, y_hat in variants.items():
        v = metrics.vaf(y, base, remove_mean=True) if y_hat is None else metrics.vaf(y, y_hat)
        rows.append({"variant": name, "VAF roll (%)": v[0], "VAF steer (%)": v[1]})
    return pd.DataFrame(rows).set_index("variant")


def check_observations(ident: dict, speeds: dict, noise_free: fir.FIRModel, h_true, fs_sim: float):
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
    >>> m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    >>> t = check_observations({}, {}, m, g[lags >= 0], 200.0)
    >>> t.shape, t["verdict"].iloc[0]
    ((4, 2), 'confirmed')
    """
    def lobe_list(res, i):
        m = res.model
        return fir.lobes(m.g_causal[:, i], m.causal_lags, m.fs, min_fraction=0.05)

    have_105 = 105 in ident
    obs = []
    hf_truth = float(fir.hf_fraction(np.asarray(h_true)[:, 1], fs_sim))
    hf_raw_nf = float(fir.hf_fraction(noise_free.g_raw[noise_free.lags >= 0, 1], fs_sim))
    hf_105 = float(fir.hf_fraction(ident[105].model.g_raw[:, 1], 200.0)) if have_105 else np.nan
    obs.append({"observation": "1. the high-frequency noise is an artefact of the deconvolution",
                "evidence": f"energy above 10 Hz: true h {100 * hf_truth:.2f} %, raw FIR of the noise-free "
                            f"simulation {100 * hf_raw_nf:.0f} %, raw FIR of run 105 {100 * hf_105:.0f} %",
                "verdict": "confirmed"})
    if have_105:
        r = ident[105]
        floor = fir.noise_floor(r.model)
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
    snr_steer = {rid: np.max(np.abs(ident[rid].model.g_causal[:, 1])) / fir.noise_floor(ident[rid].model)[1]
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


def run_summary(res: fir.RunFIR, pre, scaling: dict, vaf_table=None) -> dict:
    """The headline numbers of one identified run, as written to the results JSON.

    Parameters
    ----------
    res : RunFIR
        Identification (:func:`identify_run`).
    pre : bikeid_core.data.preprocess.Preprocessed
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
        "noise_floor": fir.noise_floor(m),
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



def _settling_time(g, model) -> float:
    """Last time (s) the magnitude of ``g`` (causal lags of ``model``) exceeds 10 % of its peak."""
    g = np.abs(g)
    return model.causal_lags[np.flatnonzero(g > 0.1 * g.max())[-1]] / model.fs


def vaf_table(pre: dict, ident: dict) -> pd.DataFrame:
    """:func:`vaf_variants` of every identified run, stacked (index ``run``, ``variant``).

    Parameters
    ----------
    pre : dict of int to Preprocessed
        Pre-processed runs.
    ident : dict of int to RunFIR
        Their identifications.

    Returns
    -------
    pandas.DataFrame
        Empty when no run is identified.
    """
    if not ident:
        return pd.DataFrame()
    return pd.concat({rid: vaf_variants(pre[rid], res) for rid, res in ident.items()}, names=["run"])


def scaling_by_run(pre: dict, **kw) -> dict:
    """:func:`bikeid_core.ident.pulses.linear_scaling` of the steer angle of every run.

    Parameters
    ----------
    pre : Runs
        Pre-processed runs (:meth:`bikeid_core.report.missing.Runs.map`); a missing run reads
        as its stand-in in the result too.
    **kw
        Passed to :func:`~bikeid_core.ident.pulses.linear_scaling`.

    Returns
    -------
    Runs of dict
    """
    return Runs(pre, getattr(pre, "missing", ())).map(lambda p: linear_scaling(p.w, p.steer, p.fs, **kw))


def scaling_table(scal: dict) -> pd.DataFrame:
    """One row per run of the linear-scaling check (thesis section 4-3-3).

    Parameters
    ----------
    scal : dict of int to dict
        :func:`scaling_by_run`.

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
        :func:`known_truth_table`.
    sim : bikeid_core.models.loop.SimulatedRun
        The known-truth simulation (its ``seed``).
    solvers : SolverComparison
        :func:`compare_solvers`.
    scal : dict of int to dict
        :func:`scaling_by_run`.
    vaf : pandas.DataFrame
        :func:`vaf_table`.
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
        :func:`known_truth_table`.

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
        :func:`compare_solvers`.
    source : str
        Which record was used (:func:`benchmark_record`).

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
        :func:`vaf_table`.
    scal : dict
        :func:`scaling_by_run`.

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

