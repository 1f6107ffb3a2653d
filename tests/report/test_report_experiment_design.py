"""Tests of bikeid_core.report.experiment_design: chapter inputs, tables beside the thesis, benchmark."""
import numpy as np
import pytest

from bikeid_core.design import fisher, simulation
from bikeid_core.design import noise as noisemod
from bikeid_core.design.inputs import design_inputs
from bikeid_core.report import experiment_design as rep
from bikeid_core.report.missing import Unavailable, run_or_missing
from bikeid_core.thesis import printed
from bikeid_core.models import rider


def test_bench_under_ten_seconds():
    assert fisher.time_sensitivities(n_lines=2**14) < 10.0


def test_rider_constants_used(models):
    assert models[3.2].rider.omega_c == rider.OMEGA_C
    assert models[3.2].rider.zeta == rider.ZETA


def test_design_inputs_of_a_missing_run(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_DATA_DIR", str(tmp_path))
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)
    ci = design_inputs(run_or_missing(105))       # the stand-in: the labelled illustrative inputs
    assert not ci.data_available and "ILLUSTRATIVE" in ci.message
    assert ci.bike_source == "thesis section 3-1-2 matrices"
    monkeypatch.setenv("BIKEID_REQUIRE_DATA", "1")
    with pytest.raises(FileNotFoundError):
        run_or_missing(105)
    with pytest.raises(ValueError, match="refit"):
        design_inputs(Unavailable([105]), refit="all")


def test_gains_table_is_side_by_side(models):
    t = rep.gains_table(models)
    assert list(t.columns) == ["used", "thesis Table 4-1", "difference"]
    assert t.index.names == ["model", "gain"]
    # 4.3 and 7.4 m/s are the thesis's rows: zero difference
    assert np.all(t.loc["4.3 m/s", "difference"] == 0.0) and np.all(t.loc["7.4 m/s", "difference"] == 0.0)
    shifted = rep.gains_table({3.2: models[3.2]}, {3.2: {k: 0.0 for k in models[3.2].free}})
    np.testing.assert_allclose(shifted["difference"], models[3.2].theta)


def test_sensitivity_curves_and_band_table(bike, models):
    f = np.linspace(0.01, 20.0, 400)
    sens = fisher.sensitivity_curves(bike, models, f)
    t = rep.band_table(sens, models)
    assert len(t) == sum(len(m.free) for m in models.values())
    assert np.all((t["share in 0.2-4 Hz"] > 0.5) & (t["share in 0.2-4 Hz"] <= 1.0))
    assert np.all(t["above 1 % of peak from (Hz)"] <= t["peak (Hz)"])


def test_frequency_table_ratio(small_ms):
    t = rep.frequency_table(small_ms)
    np.testing.assert_allclose(t["printed x 10 (Hz)"], 10 * printed.EQ_5_10)
    np.testing.assert_allclose(t["ours - printed x 10 (Hz)"], small_ms.frequencies_hz - 10 * printed.EQ_5_10)


def test_sem_and_offdiagonal_tables(bike, models, small_ms):
    noise = noisemod.white_noise_model(1e-3, 1e-3, small_ms.fs)
    info = {v: fisher.design_information(bike, m, small_ms, noise) for v, m in models.items()}
    t = rep.sem_table(info, models)
    # eq 5-5 as printed is the correct SEM divided by sqrt(N)
    np.testing.assert_allclose(t["eq 5-5 as printed"] * np.sqrt(small_ms.N), t["ours"], rtol=1e-9)
    o = t.loc["3.2 m/s"]
    assert np.all(o["1/sqrt(F_ii) (off-diagonal ignored)"] <= o["ours"] * (1 + 1e-12))
    assert np.all((o["largest |correlation| with another gain"] >= 0) & (o["largest |correlation| with another gain"] < 1))
    corr = info[3.2]["corr"]
    assert o["largest |correlation| with another gain"].iloc[0] == np.max(np.abs(corr[0, 1:]))


def test_simulation_tables(bike, models, small_ms):
    noise = noisemod.white_noise_model(1e-4, 1e-4, small_ms.fs)
    sim = simulation.simulation_study(bike, models[3.2], small_ms, noise, seed=1)
    t = rep.table_5_2(sim)
    np.testing.assert_allclose(t["(theta_0 - theta_hat)/theta_0"], sim.relative_error)
    assert t.loc["k_phi_p", "thesis error"] == printed.TABLE_5_2[105]["relative_error"]["k_phi_p"]
    lines = rep.line_noise_table(sim, noise)
    assert len(lines) == 10 and np.all(lines["SNR |G W|^2 / E|V|^2"] > 0)
    np.testing.assert_array_equal(lines["estimate from neighbours (rad^2)"], sim.var_V_hat[1])


def test_thesis_error_ratio_and_design_tables(models):
    r = rep.thesis_error_ratio(models[3.2].free)
    assert r[0] == pytest.approx(printed.TABLE_5_2[105]["relative_error"]["k_phi_p"] / printed.TABLE_5_1[105]["k_phi_p"])
    mc = {"std": np.ones(4), "predicted_sem": 2 * np.ones(4), "predicted_sem_thesis": np.ones(4) / 100}
    t = rep.monte_carlo_table(mc, models[3.2])
    assert np.all(t["MC std / SEM"] == 0.5) and np.all(t["MC std / printed"] == 100.0)
    d = {"3 sines": {"n_sines": 3, "crest_factor": 1.5, "det_ratio": 2.0, "efficiency": 1.2, "sem_factor": 0.9,
                     "sem_normalized": [0.1, 0.2, 0.3, 0.4], "frequencies_hz": [0.5, 1.0, 2.0]}}
    dt = rep.design_table(d, models[3.2].free)
    assert dt.loc["3 sines", "frequencies (Hz)"] == "0.50, 1.00, 2.00"
    assert dt.loc["3 sines", "SEM k_delta_d"] == 0.4
