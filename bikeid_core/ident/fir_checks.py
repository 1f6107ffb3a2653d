"""How good the FIR estimate is and how much each of its choices matters (thesis section 4-2-1).

The checks of the FIR chapter, on any record: the recovery of a known impulse response
(:func:`known_truth_table`), the fast solvers against dense least squares
(:func:`compare_solvers`, on :func:`benchmark_record`), the VAF under the companion code's
alternative choices (:func:`vaf_variants`, :func:`vaf_variants_by_run`) and the numbers behind
the thesis's seven observations on its Figs 4-2..4-5 (:func:`observation_numbers`). The
estimator is :mod:`bikeid_core.ident.fir`; the metrics :mod:`bikeid_core.ident.metrics`.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bikeid_core.ident import fir, metrics
from bikeid_core.unavailable import Unavailable

__all__ = ["benchmark_record", "known_truth_table", "SolverComparison", "compare_solvers", "vaf_variants",
           "vaf_variants_by_run", "settling_time", "observation_numbers"]


def benchmark_record(p105, sim, seed: int = 7):
    """The record the solvers are compared on: run 105, else the simulated run plus force noise.

    An exactly zero force between the pulses of the simulated run would make the problem
    needlessly ill-conditioned, so 1 N of force-sensor noise (``default_rng(seed)``) is added.

    Parameters
    ----------
    p105 : Preprocessed or Unavailable
        Pre-processed run 105, or the stand-in when it is missing.
    sim : bikeid_core.ident.synthetic.SimulatedPulseRun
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

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> sim = SimpleNamespace(w=np.zeros(9), y_noisy=np.ones((9, 2)))
    >>> w, y, source = benchmark_record(Unavailable([105]), sim)
    >>> source, w.shape
    ('simulated run + 1 N force noise', (9,))
    """
    if not isinstance(p105, Unavailable):
        return p105.w, p105.y, "run 105"
    w = sim.w + np.random.default_rng(seed).normal(0.0, 1.0, sim.w.size)
    return w, sim.y_noisy, "simulated run + 1 N force noise"


def known_truth_table(w, outputs: dict, h_true, fs: float, lag_slice=slice(1, 448)):
    """Recovery of a known impulse response by :func:`bikeid_core.ident.fir.estimate_fir`.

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
        Positive lags compared (samples; before the window taper, ``fir.TAPER``).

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
    h = np.asarray(h_true, dtype=float)[lag_slice]
    models = {label: fir.estimate_fir(w, y, fs) for label, y in outputs.items()}
    rows = []
    for label, m in models.items():
        g_c, g_r = m.g_causal[lag_slice], m.g_raw[m.lags >= 0][lag_slice]
        v = metrics.vaf(outputs[label], fir.simulate_fir(m, w))
        for i, name in enumerate(("roll", "steer")):
            rows.append({"data": label, "output": name,
                         "rel. error smoothed (%)": 100 * metrics.relative_difference(g_c[:, i], h[:, i]),
                         "rel. error raw (%)": 100 * metrics.relative_difference(g_r[:, i], h[:, i]),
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
        Lag range (samples), see :func:`bikeid_core.ident.fir.estimate_fir`.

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
    t_dense, m_dense = best_time(lambda: fir.estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags,
                                                          method="dense", smooth=False), 1)
    excerpt = {m: fir.estimate_fir(w[:n_dense], y[:n_dense], fs, lags=lags, method=m, smooth=False).g_raw
               for m in ("exact", "toeplitz")}
    col = f"rel. diff to dense ({n_dense} samples)"
    table = pd.DataFrame([
        {"method": "exact normal matrix + Cholesky", "samples": len(w), "time (ms)": 1e3 * t_exact,
         col: metrics.relative_difference(excerpt["exact"], m_dense.g_raw)},
        {"method": "Toeplitz (autocorrelation) + Levinson", "samples": len(w), "time (ms)": 1e3 * t_toep,
         col: metrics.relative_difference(excerpt["toeplitz"], m_dense.g_raw)},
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
        Its identification (:func:`bikeid_core.ident.fir.identify_run`).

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
    >>> h = np.exp(-np.arange(300) / 60.0)
    >>> y = np.column_stack([np.convolve(w, h)[:3600] * k for k in (1e-4, -2e-4)])
    >>> pre = preprocess(Run.from_arrays(w + rng.standard_normal(3600), roll=y[:, 0], steer=y[:, 1]))
    >>> vaf_variants(pre, fir.identify_run(pre)).shape
    (6, 2)
    """
    y, w, fs = pre.y, pre.w, pre.fs
    base = np.column_stack([res.roll_fir, res.steer_fir])

    def response(**kw):
        return fir.simulate_fir(fir.estimate_fir(w, y, fs, **kw), w)

    variants = {
        "as the companion code (10 Hz)": base,
        "companion code's VAF definition (cov)": None,
        "5 Hz smoothing (later RiderID commit)": response(cutoff_hz=5.0),
        "Toeplitz (output zero outside record)": response(method="toeplitz"),
        "causal estimate, lags 0..768": response(lags=(0, 768)),
        "raw coefficients, no smoothing": fir.simulate_fir(res.model, w, smoothed=False),
    }
    rows = []
    for name, y_hat in variants.items():
        v = metrics.vaf(y, base, remove_mean=True) if y_hat is None else metrics.vaf(y, y_hat)
        rows.append({"variant": name, "VAF roll (%)": v[0], "VAF steer (%)": v[1]})
    return pd.DataFrame(rows).set_index("variant")


def vaf_variants_by_run(pre: dict, ident: dict) -> pd.DataFrame:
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

    Examples
    --------
    >>> vaf_variants_by_run({}, {}).empty
    True
    """
    if not ident:
        return pd.DataFrame()
    return pd.concat({rid: vaf_variants(pre[rid], res) for rid, res in ident.items()}, names=["run"])


def settling_time(g, lags, fs: float, fraction: float = 0.1) -> float:
    """Last time the magnitude of an impulse response exceeds ``fraction`` of its peak.

    Parameters
    ----------
    g : array_like, shape (M,)
        Coefficients of one output (e.g. rad/(N s)).
    lags : array_like of int, shape (M,)
        Their lags (samples).
    fs : float
        Sample rate (Hz).
    fraction : float, default 0.1
        Threshold relative to the largest magnitude.

    Returns
    -------
    float
        Time (s).

    Examples
    --------
    >>> settling_time(np.exp(-np.arange(1000) / 100.0), np.arange(1000), 200.0)
    1.15
    """
    g = np.abs(np.asarray(g, dtype=float))
    return float(np.asarray(lags)[np.flatnonzero(g > fraction * g.max())[-1]] / fs)


def observation_numbers(ident: dict, speeds: dict, noise_free: fir.FIRModel, h_true, fs_sim: float) -> dict:
    """The numbers behind the seven observations of thesis section 4-2-1 on its Figs 4-2..4-5.

    The noise floor of an estimate is :func:`bikeid_core.ident.fir.noise_floor` (RMS of its
    smoothed coefficients at negative lags); lobes are :func:`bikeid_core.ident.fir.lobes`
    (5 % threshold) of the causal smoothed steer (and roll) response.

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
    dict
        ``hf_truth``, ``hf_noise_free_raw``, ``hf_105_raw``: fraction of the steer response's
        energy above 10 Hz (:func:`bikeid_core.ident.fir.hf_fraction`) of the true response,
        the raw noise-free estimate (causal lags) and the raw estimate of run 105 (all lags;
        NaN without run 105); ``run105``: ``None`` without run 105, else ``noise_floor``
        (roll, steer), ``lobes_roll``, ``lobes_steer`` (lists of (time s, amplitude)),
        ``lobe_ratio`` (steer lobe magnitudes / steer noise floor), ``snr`` (peak / noise
        floor, roll and steer), ``correlation`` (of the peak-normalised roll and steer
        responses), ``vaf_roll``, ``vaf_steer`` (%); ``by_speed``: (speed, run id) sorted by
        speed; ``steer_snr``: run id -> steer peak / noise floor; ``steer_peak``
        (rad/(N s)) and ``settling_time`` (s, :func:`settling_time`) of the steer response,
        in the order of ``by_speed``.

    Examples
    --------
    >>> lags = np.arange(-20, 101); g = np.where(lags >= 0, np.exp(-lags / 20.0), 0.0)[:, None] * [1, 1]
    >>> m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    >>> n = observation_numbers({}, {}, m, g[lags >= 0], 200.0)
    >>> n["run105"], n["by_speed"], round(n["hf_truth"], 3)
    (None, [], 0.098)
    """
    out = {"hf_truth": float(fir.hf_fraction(np.asarray(h_true)[:, 1], fs_sim)),
           "hf_noise_free_raw": float(fir.hf_fraction(noise_free.g_raw[noise_free.lags >= 0, 1], fs_sim)),
           "hf_105_raw": float(fir.hf_fraction(ident[105].model.g_raw[:, 1], ident[105].model.fs))
           if 105 in ident else np.nan,
           "run105": None}
    if 105 in ident:
        r = ident[105]
        m = r.model
        floor = fir.noise_floor(m)
        lob = [fir.lobes(m.g_causal[:, i], m.causal_lags, m.fs, min_fraction=0.05) for i in (0, 1)]
        g_n = m.g_causal / np.max(np.abs(m.g_causal), axis=0)
        out["run105"] = {"noise_floor": floor, "lobes_roll": lob[0], "lobes_steer": lob[1],
                         "lobe_ratio": np.abs([a for _, a in lob[1]]) / floor[1],
                         "snr": np.max(np.abs(m.g_causal), axis=0) / floor,
                         "correlation": float(np.corrcoef(g_n[:, 0], g_n[:, 1])[0, 1]),
                         "vaf_roll": r.vaf_roll, "vaf_steer": r.vaf_steer}
    by_speed = sorted((speeds[rid], rid) for rid in ident)
    out["by_speed"] = by_speed
    models = {rid: r.model for rid, r in ident.items()}
    out["steer_snr"] = {rid: np.max(np.abs(m.g_causal[:, 1])) / fir.noise_floor(m)[1]
                        for rid, m in models.items()}
    out["steer_peak"] = [np.max(np.abs(models[rid].g_causal[:, 1])) for _, rid in by_speed]
    out["settling_time"] = [settling_time(models[rid].g_causal[:, 1], models[rid].causal_lags, models[rid].fs)
                            for _, rid in by_speed]
    return out
