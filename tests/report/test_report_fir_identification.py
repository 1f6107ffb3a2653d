"""Tests of bikeid_core.report.fir_identification: run summary, observations table, scaling table,
missing-data stand-ins (the checks themselves: tests/ident/test_fir_checks.py)."""
import dataclasses

import numpy as np

from bikeid_core.data import preprocess
from bikeid_core.data.loader import Run
from bikeid_core.ident import fir, fir_checks
from bikeid_core.ident.pulses import linear_scaling, steer_scaling
from bikeid_core.report import fir_identification as rep
from bikeid_core.plotting import fir as fplot
from bikeid_core.report.missing import Runs, Unavailable


def test_fast_fir_is_fast():
    """Two outputs, 11747 samples, 1025 lags: well under the 20 ms target on an idle
    core; the bound here is loose for shared CI machines (the dense solve takes seconds)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("bench", Path(__file__).resolve().parents[2] / "scripts" / "bench.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = bench.time_fir(repeat=3, dense=False)
    assert out["toeplitz"] < 0.1 and out["exact"] < 0.2


def test_run_summary(synthetic_fir_run):
    pre, res = synthetic_fir_run
    vt = fir_checks.vaf_variants(pre, res)
    sc = linear_scaling(pre.w, pre.steer, pre.fs)
    s = rep.run_summary(res, pre, sc, vt)
    assert s["vaf_cov_steer"] == vt.loc["companion code's VAF definition (cov)", "VAF steer (%)"]
    assert s["n_samples"] == pre.n_samples and s["lags"] == [-256, 768]
    np.testing.assert_array_equal(s["g_steer"], res.model.g_causal[:, 1])
    assert "vaf_cov_roll" not in rep.run_summary(res, pre, sc)


def test_observations_table_without_runs():
    lags = np.arange(-50, 301)
    g = np.where(lags >= 0, np.exp(-np.clip(lags, 0, None) / 30.0), 0.0)[:, None] * np.array([1.0, 1.0])
    m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    t = rep.observations_table(fir_checks.observation_numbers({}, {}, m, g[lags >= 0], 200.0))
    assert list(t.index.str[:2]) == ["1.", "3.", "6.", "7."]
    assert t.loc[t.index[1], "evidence"] == "run 280 not available"
    assert (t["verdict"].iloc[1:] == "not checked").all()


def test_observations_table_with_runs(synthetic_fir_run):
    """Run 105 and a slower run 280 (the same record with a scaled, slower response): every observation."""
    pre, res = synthetic_fir_run
    m = res.model
    slow = fir.FIRModel(lags=m.lags, fs=m.fs, g_raw=3.0 * m.g_raw, cutoff_hz=m.cutoff_hz, order=m.order)
    r280 = dataclasses.replace(res, model=slow)
    n = fir_checks.observation_numbers({105: res, 280: r280}, {105: 3.2, 280: 2.1}, m, m.g_causal, m.fs)
    t = rep.observations_table(n)
    assert list(t.index.str[:2]) == ["1.", "2.", "3.", "4.", "5.", "6.", "7."]
    assert t.loc[t.index[5], "verdict"] == "confirmed"            # the slower run has the larger peak
    assert "run 280 (2.1 m/s)" in t.loc[t.index[2], "evidence"]
    assert t.loc[t.index[4], "verdict"].startswith("similar") == (abs(n["run105"]["correlation"]) > 0.3)


def test_missing_run_passes_through_the_helpers():
    pre = Runs({}, [105])
    u = pre[105]
    assert isinstance(u, Unavailable) and u.missing == (105,)
    assert pre.map(steer_scaling)[105].missing == (105,)
    assert fplot.fir_models(u.model.tau, u.model.g_raw, u.model.g) is u and fplot.pulse(u.t, u.w, u.steer, u) is u
    assert fplot.remnant_spectra(u.remnant_spectrum()) is u
    assert Runs({105: 1}, [])[105] == 1


def test_scaling_table():
    assert rep.scaling_table({}).empty


def test_preprocessing_table():
    w = np.zeros(5000)
    w[2000:2030] = -150.0
    run = Run.from_arrays(w)
    pre = preprocess.preprocess(run)
    t = rep.preprocessing_table({0: pre}, {0: run})
    assert t.loc[0, "raw samples"] == 5000 and t.loc[0, "n after pre-processing"] == pre.n_samples
    assert rep.preprocessing_table({}, {}).empty
