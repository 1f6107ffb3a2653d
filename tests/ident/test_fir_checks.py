"""Tests of bikeid_core.ident.fir_checks: known-truth recovery, solvers, VAF variants, observations."""
import numpy as np
import pytest

from bikeid_core.ident import fir, fir_checks, metrics
from bikeid_core.thesis import printed
from bikeid_core.unavailable import Unavailable


def test_known_truth_table_on_simulated_pulse_run():
    """The study of the FIR chapter: thesis matrices, reduced Table 4-1 gains at 3.2 m/s."""
    from bikeid_core.ident import synthetic
    from bikeid_core.models import loop
    from bikeid_core.models import rider
    from bikeid_core.models import whipple

    gains = rider.RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    G = loop.closed_loop(whipple.thesis_model(), 3.2, rider.RiderModel(gains), printed.H_FW_EQ_3_1)
    sim = synthetic.simulated_pulse_run(G, seed=20110224)
    t, models = fir_checks.known_truth_table(sim.w, {"noise-free": sim.y_true, "noisy": sim.y_noisy},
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
    t, _ = fir_checks.known_truth_table(w, {"clean": y}, h, fs, lag_slice=slice(1, 250))
    assert (t["rel. error raw (%)"] < 1e-6).all()


def test_compare_solvers_agrees_with_dense_and_rejects_bad_excerpt(pulses):
    rng = np.random.default_rng(4)
    n = 1500
    w = pulses(n + 1300, rng, spacing=400, first=200)[:n] + rng.standard_normal(n)
    y = np.column_stack([np.convolve(w, np.exp(-np.arange(100) / 20.0))[:n],
                         np.convolve(w, np.sin(np.arange(100) / 9.0))[:n]]) * 1e-3
    c = fir_checks.compare_solvers(w, y, 200.0, n_dense=1200, repeat=1, lags=(-64, 192))
    assert c.table.shape == (3, 3) and c.n_dense == 1200 and c.n_samples == n
    assert c.table.iloc[0, 2] < 1e-8  # exact == dense
    assert set(c.seconds) == {"exact", "toeplitz", "dense"}
    np.testing.assert_allclose(c.exact.g_raw, fir.estimate_fir(w, y, 200.0, lags=(-64, 192)).g_raw)
    with pytest.raises(ValueError, match="n_dense"):
        fir_checks.compare_solvers(w, y, 200.0, n_dense=n + 1)


def test_vaf_variants(synthetic_fir_run):
    pre, res = synthetic_fir_run
    vt = fir_checks.vaf_variants(pre, res)
    assert vt.shape == (6, 2)
    assert vt.loc["as the companion code (10 Hz)", "VAF steer (%)"] == pytest.approx(res.vaf_steer)
    assert (vt["VAF steer (%)"] > 90).all()
    stacked = fir_checks.vaf_variants_by_run({7: pre}, {7: res})
    assert stacked.index.names == ["run", "variant"] and stacked.loc[7].equals(vt)
    assert fir_checks.vaf_variants_by_run({}, {}).empty


def test_relative_difference():
    assert metrics.relative_difference([1.0, 1.0], [1.0, 0.0]) == pytest.approx(1.0)


def test_benchmark_record_adds_force_noise_to_the_simulation_without_run_105():
    from types import SimpleNamespace

    sim = SimpleNamespace(w=np.zeros(100), y_noisy=np.ones((100, 2)))
    w, y, source = fir_checks.benchmark_record(Unavailable([105]), sim)
    assert source.startswith("simulated") and np.std(w) > 0.5 and y.shape == (100, 2)
    pre = SimpleNamespace(w=np.arange(3.0), y=np.ones((3, 2)))
    assert fir_checks.benchmark_record(pre, sim)[2] == "run 105"


def test_settling_time_is_the_last_time_above_a_tenth_of_the_peak():
    g = np.r_[0.0, 1.0, -0.5, 0.2, 0.05, 0.11, 0.0]
    assert fir_checks.settling_time(g, np.arange(7), 2.0) == 2.5
    assert fir_checks.settling_time(g, np.arange(7), 2.0, fraction=0.3) == 1.0


def test_observation_numbers_without_runs():
    lags = np.arange(-50, 301)
    g = np.where(lags >= 0, np.exp(-np.clip(lags, 0, None) / 30.0), 0.0)[:, None] * np.array([1.0, 1.0])
    m = fir.FIRModel(lags=lags, fs=200.0, g_raw=g, cutoff_hz=10.0, order=4)
    n = fir_checks.observation_numbers({}, {}, m, g[lags >= 0], 200.0)
    assert n["run105"] is None and np.isnan(n["hf_105_raw"]) and n["by_speed"] == [] and n["steer_snr"] == {}
    assert n["hf_noise_free_raw"] == pytest.approx(n["hf_truth"])   # the same coefficients
