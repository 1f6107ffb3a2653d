"""Tests of bikeid_core.report.fir_identification: known-truth table, solver comparison, VAF
variants, run summary, observations, benchmark, missing-data stand-ins."""
import numpy as np
import pytest

from bikeid_core.ident import fir
from bikeid_core.ident import metrics
from bikeid_core.ident.pulses import linear_scaling
from bikeid_core.report import fir_identification as rep
from bikeid_core.plotting import fir as fplot
from bikeid_core.report.missing import Runs, Unavailable
from bikeid_core.thesis import printed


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


def test_known_truth_table_on_simulated_pulse_run():
    """The study of the FIR chapter: thesis matrices, reduced Table 4-1 gains at 3.2 m/s."""
    from bikeid_core.ident import synthetic
    from bikeid_core.models import loop
    from bikeid_core.models import rider
    from bikeid_core.models import whipple

    gains = rider.RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    G = loop.closed_loop(whipple.thesis_model(), 3.2, rider.RiderModel(gains), printed.H_FW_EQ_3_1)
    sim = synthetic.simulated_pulse_run(G, seed=20110224)
    t, models = rep.known_truth_table(sim.w, {"noise-free": sim.y_true, "noisy": sim.y_noisy},
                                      sim.h_true, sim.fs)
    assert list(t.index) == [("noise-free", "roll"), ("noise-free", "steer"), ("noisy", "roll"),
                             ("noisy", "steer")]
    assert (t.loc["noise-free", "rel. error smoothed (%)"] < 3.0).all()
    assert (t.loc["noisy", "rel. error smoothed (%)"] < 20.0).all()
    assert (t.loc["noise-free", "rel. error raw (%)"] > 100.0).all()  # ill-conditioned deconvolution
    assert (t.loc["noise-free", "VAF (%)"] > 99.0).all()
    np.testing.assert_allclose(t.loc[("noisy", "steer"), "VAF (%)"],
                               metrics.vaf(sim.y_noisy, fir.simulate_fir(models["noisy"], sim.w))[1])


def test_known_truth_table_exact_recovery_without_smoothing_error():
    fs, n = 200.0, 3000
    k = np.arange(300)
    h = np.exp(-k / 30.0)[:, None] * np.array([1.0, -0.5])
    w = np.random.default_rng(0).standard_normal(n)
    y = np.column_stack([np.convolve(w, h[:, i])[:n] / fs for i in (0, 1)])
    t, _ = rep.known_truth_table(w, {"clean": y}, h, fs, lag_slice=slice(1, 250))
    assert (t["rel. error raw (%)"] < 1e-6).all()


def test_compare_solvers_agrees_with_dense_and_rejects_bad_excerpt(pulses):
    rng = np.random.default_rng(4)
    n = 1500
    w = pulses(n + 1300, rng, spacing=400, first=200)[:n] + rng.standard_normal(n)
    y = np.column_stack([np.convolve(w, np.exp(-np.arange(100) / 20.0))[:n],
                         np.convolve(w, np.sin(np.arange(100) / 9.0))[:n]]) * 1e-3
    c = rep.compare_solvers(w, y, 200.0, n_dense=1200, repeat=1, lags=(-64, 192))
    assert c.table.shape == (3, 3) and c.n_dense == 1200 and c.n_samples == n
    assert c.table.iloc[0, 2] < 1e-8  # exact == dense
    assert set(c.seconds) == {"exact", "toeplitz", "dense"}
    np.testing.assert_allclose(c.exact.g_raw, fir.estimate_fir(w, y, 200.0, lags=(-64, 192)).g_raw)
    with pytest.raises(ValueError, match="n_dense"):
        rep.compare_solvers(w, y, 200.0, n_dense=n + 1)


def test_vaf_variants_and_run_summary(synthetic_fir_run):
    pre, res = synthetic_fir_run
    vt = rep.vaf_variants(pre, res)
    assert vt.shape == (6, 2)
    assert vt.loc["as the companion code (10 Hz)", "VAF steer (%)"] == pytest.approx(res.vaf_steer)
    assert (vt["VAF steer (%)"] > 90).all()
    sc = linear_scaling(pre.w, pre.steer, pre.fs)
    s = rep.run_summary(res, pre, sc, vt)
    assert s["vaf_cov_steer"] == vt.loc["companion code's VAF definition (cov)", "VAF steer (%)"]
    assert s["n_samples"] == pre.n_samples and s["lags"] == [-256, 768]
    np.testing.assert_array_equal(s["g_steer"], res.model.g_causal[:, 1])
    assert "vaf_cov_roll" not in rep.run_summary(res, pre, sc)


def test_check_observations_without_runs():
    lags = np.arange(-50, 301)
    g = np.where(lags >= 0, np.exp(-np.clip(lags, 0, None) / 30.0), 0.0)[:, None] * np.array([1.0, 1.0])
    m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    t = rep.check_observations({}, {}, m, g[lags >= 0], 200.0)
    assert list(t.index.str[:2]) == ["1.", "3.", "6.", "7."]
    assert t.loc[t.index[1], "evidence"] == "run 280 not available"
    assert (t["verdict"].iloc[1:] == "not checked").all()


def test_relative_difference():
    assert rep.relative_difference([1.0, 1.0], [1.0, 0.0]) == pytest.approx(1.0)


def test_missing_run_passes_through_the_helpers():
    pre = Runs({}, [105])
    u = pre[105]
    assert isinstance(u, Unavailable) and u.missing == (105,)
    assert rep.scaling_by_run(pre)[105].missing == (105,)
    assert fplot.fir_models(u.model.tau, u.model.g_raw, u.model.g) is u and fplot.pulse(u.t, u.w, u.steer, u) is u
    assert fplot.remnant_spectra(u.remnant_spectrum()) is u
    assert Runs({105: 1}, [])[105] == 1


def test_scaling_table_and_benchmark_record():
    from types import SimpleNamespace

    sim = SimpleNamespace(w=np.zeros(100), y_noisy=np.ones((100, 2)))
    w, y, source = rep.benchmark_record(Unavailable([105]), sim)
    assert source.startswith("simulated") and np.std(w) > 0.5 and y.shape == (100, 2)
    assert rep.scaling_table({}).empty
