"""Checks of results/experiment_design.json (written by notebooks/05_experiment_design.md)."""
import numpy as np
import pytest

from bikeid_core.thesis import printed
from bikeid_core.models.rider import FOUR_GAINS

CHAPTER = "experiment_design"


@pytest.fixture
def r(chapter_results):
    return chapter_results(CHAPTER)


def test_measurement_settings(r):
    assert r["fs"] == printed.SETTINGS_5_9["fs"] and r["N"] == printed.SETTINGS_5_9["N"]
    assert r["T"] == pytest.approx(printed.SETTINGS_5_9["T"])
    f = np.array(r["frequencies_hz"])
    assert f.size == 10 and f.min() >= 0.2 and f.max() <= 4.0
    assert np.allclose(np.diff(f), f[1] - f[0])


def test_input_signal(r):
    assert r["max_abs_w"] == pytest.approx(40.0, rel=1e-9)
    # clearly below the thesis's crested 2.39 (Table B-1)
    assert r["crest_factor"] < 2.0
    assert r["rms_w"] == pytest.approx(40.0 / r["crest_factor"], rel=1e-9)


def test_table_b_1(r):
    tb = r["table_b_1_20hz"]
    th = r["thesis_table_b_1"]
    # spectral densities of the 20 Hz setting reproduce the printed ones (definition check)
    for name in ("swept sine", "random-phase multisine", "crested multisine"):
        assert tb[name]["spectral_density"] == pytest.approx(th[name]["spectral_density"], rel=0.01)
    assert tb["white noise"]["spectral_density"] == pytest.approx(th["white noise"]["spectral_density"], rel=0.05)
    # swept sine crest factor ~ sqrt(2) as printed (1.4026), within 2 %
    assert tb["swept sine"]["crest_factor"] == pytest.approx(th["swept sine"]["crest_factor"], rel=0.02)
    for t in (r["table_b_1"], tb):
        assert t["crested multisine"]["crest_factor"] < t["random-phase multisine"]["crest_factor"]
        assert t["crested multisine"]["crest_factor"] < th["crested multisine"]["crest_factor"]


def test_sem_per_model(r):
    assert set(r["sem_normalized"]) == {"3.2", "4.3", "7.4"}
    for v, sems in r["sem_normalized"].items():
        assert set(sems) == set(r["thesis_table_5_1"][v])
        printed = r["sem_normalized_printed_eq_5_5"][v]
        for k, s in sems.items():
            assert s == pytest.approx(printed[k] * np.sqrt(r["N"]), rel=1e-9)
            # eq 5-5 as printed is within a factor 10 of Table 5-1 (same order of magnitude)
            assert 0.1 < printed[k] / r["thesis_table_5_1"][v][k] < 10


def test_simulation_within_3_percent(r):
    sim = r["simulation"]
    assert set(sim["true"]) == set(FOUR_GAINS)
    for k, e in sim["relative_error"].items():
        assert abs(e) < 0.03, k
        assert e == pytest.approx((sim["true"][k] - sim["estimated"][k]) / sim["true"][k])


def test_monte_carlo_matches_corrected_sem(r):
    mc = r["monte_carlo"]
    assert mc["n_runs"] >= 100 and mc["all_converged"]
    for k, s in mc["std"].items():
        # 200 runs: relative standard error of a std ~ 5 %; allow 25 %
        assert 0.75 < s / mc["predicted_sem"][k] < 1.25, k
        # and the printed eq 5-5 is off by sqrt(N)
        assert s / mc["predicted_sem_printed_eq_5_5"][k] == pytest.approx(
            np.sqrt(r["N"]) * s / mc["predicted_sem"][k], rel=1e-9)


def test_sensitivity_checks(r):
    for v, chk in r["sensitivity_check"].items():
        assert chk["G"] < 1e-9, v
        assert max(x for k, x in chk.items() if k != "G") < 1e-5, v


def test_band_and_bench(r):
    assert r["band_check"]["all_peaks_in_band"]
    assert r["band_check"]["min_share_in_band"] > 0.9
    assert r["bench_design_s"] < 10.0


def test_optimal_design_not_worse(r):
    od = r["optimal_design"]
    assert od["equal"]["det_ratio"] == pytest.approx(1.0)
    assert max(d["det_ratio"] for d in od.values()) > 1.0


def test_errata_entries(r):
    ids = {e["id"] for e in r["errata"]}
    for needed in ("eq-5-6-N-T-fs", "sec-5-9-delta-t", "eq-5-10-frequencies", "sec-5-5-4-torque-unit",
                   "eq-5-5-normalisation"):
        assert needed in ids
    for e in r["errata"]:
        assert set(e) >= {"id", "location", "printed", "used", "evidence"}
        assert all(isinstance(e[k], str) and e[k] for k in ("id", "location", "printed", "used", "evidence"))


def test_models_and_sources(r):
    # our 3.2 m/s reduced model has the four gains the thesis selected (Table 5-1's columns)
    assert set(r["models"]["3.2"]["gains"]) == set(r["thesis_table_5_1"]["3.2"])
    if r["sources"]["data_available"]:
        assert r["sources"]["bicycle"] == "run 105 parameters"
        assert "remnant" in r["sources"]["noise"]
