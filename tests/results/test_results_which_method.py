"""Checks of results/which_method.json written by notebooks/08_which_method.md (the method study).

These check that the study ran as the chapter says and is internally consistent; the targets of
the issue (bias, coverage, spread) are reported in the chapter as found, not asserted here."""
import numpy as np
import pytest

from bikeid_core.design import validation
from bikeid_core.models.rider import FOUR_GAINS

KINDS = ("torque", "output", "noise-free")
SPEEDS = ("2.2", "3.2", "4.3", "6.0", "7.4")


def test_every_method_kind_speed_and_gain(chapter_results):
    r = chapter_results("which_method")
    if "missing_runs" in r["study"]:
        pytest.skip("run 105 missing: the chapter is empty")
    n_runs = r["study_settings"]["n_runs_by_kind"]
    assert n_runs["torque"] >= 10 and n_runs["noise-free"] == 1     # the output kind may run fewer (its cost)
    assert set(r["study"]["torque"]["methods"]) == set(validation.available_methods())
    for kind in KINDS:
        for m in validation.available_methods():
            s = r["study"][kind]["methods"][m]
            assert tuple(s["by_speed"]) == SPEEDS
            for v in SPEEDS:
                e = s["by_speed"][v]
                assert set(e["gains"]) == set(FOUR_GAINS)
                assert e["n_runs"] + e["n_failed"] == n_runs[kind]
            lo, hi = s["pooled"]["all"]["coverage_ci95"]
            assert lo <= s["pooled"]["all"]["coverage"] <= hi


def test_noise_free_direct_is_exact_and_the_window_explains_the_two_stage_bias(chapter_results):
    r = chapter_results("which_method")
    if "missing_runs" in r["study"]:
        pytest.skip("run 105 missing: the chapter is empty")
    nf = r["study"]["noise-free"]["methods"]
    assert r["conclusion"]["noise_free_max_bias_pct"]["direct"] < 1e-3      # the model of the runs: exact
    # the fit to the true response is exact; the window-cut one is biased where the loop is slow
    c = r["cause"]
    for v in SPEEDS:
        assert max(abs(b) for b in c[v]["fit"]["true"].values()) < 1e-4
    assert c["2.2"]["energy"]["outside_steer"] > 10 * c["7.4"]["energy"]["outside_steer"]
    kdi = nf["two-stage"]["by_speed"]["2.2"]["gains"]["k_delta_i"]["bias_pct"]
    assert np.sign(c["2.2"]["fit"]["cut"]["k_delta_i"]) == np.sign(kdi)


def test_conclusion_numbers_are_the_study(chapter_results):
    r = chapter_results("which_method")
    if "missing_runs" in r["study"]:
        pytest.skip("run 105 missing: the chapter is empty")
    p = r["study"]["torque"]["methods"]["direct"]["pooled"]["all"]
    assert r["conclusion"]["pooled_coverage_torque"]["direct"][0] == p["coverage"]
    assert r["conclusion"]["targets_met"]["coverage"] == (0.90 <= p["coverage"] <= 0.98)
    assert r["settings"]["time_s"] > 0 and r["study_cpu_s"] > 0


def test_bound_efficiency_and_per_speed_coverage_are_the_study(chapter_results):
    """Each noisy run's bound is computed once and shared: every method's crb_sd_pct of a speed and
    gain is the same where no run failed; efficiency = (crb_sd_pct / rmse_pct)^2 (the same runs);
    the per-speed coverage pools the four gains of every run with its Clopper-Pearson band; the
    efficiency verdict is read from the torque study."""
    r = chapter_results("which_method")
    if "missing_runs" in r["study"]:
        pytest.skip("run 105 missing: the chapter is empty")
    assert r["settings"]["bound"] == r["study_settings"]["bound"] in validation.BOUND_KINDS
    n_runs = r["study_settings"]["n_runs_by_kind"]
    for kind in ("torque", "output"):
        M = r["study"][kind]["methods"]
        for v in SPEEDS:
            clean = [m for m in M if M[m]["by_speed"][v]["n_failed"] == 0]
            for g in FOUR_GAINS:
                es = {m: M[m]["by_speed"][v]["gains"][g] for m in M}
                for m, e in es.items():
                    assert e["crb_sd_pct"] > 0 and e["n_bound"] == e["n_runs"]
                    assert e["efficiency"] == pytest.approx((e["crb_sd_pct"] / e["rmse_pct"]) ** 2, rel=1e-9)
                for m in clean[1:]:
                    assert es[m]["crb_sd_pct"] == pytest.approx(es[clean[0]]["crb_sd_pct"], rel=1e-12)
            for m in M:
                c = M[m]["by_speed"][v]["coverage_all_gains"]
                lo, hi = c["coverage_ci95"]
                assert lo <= c["coverage"] <= hi and c["n"] == 4 * M[m]["by_speed"][v]["n_runs"] <= 4 * n_runs[kind]
    for kind in ("noise-free",):
        for m, s in r["study"][kind]["methods"].items():
            assert all(e["crb_sd_pct"] is None for b in s["by_speed"].values() for e in b["gains"].values())
    ev = r["efficiency"]["methods"]
    for m, e in ev.items():
        for v in SPEEDS:
            gains = r["study"]["torque"]["methods"][m]["by_speed"][v]["gains"]
            assert e["by_speed"][v]["min_efficiency"] == min(x["efficiency"] for x in gains.values())
            band = r["study"]["torque"]["methods"][m]["by_speed"][v]["coverage_all_gains"]["coverage_ci95"]
            assert e["by_speed"][v]["coverage_holds_95"] == (band[0] <= 0.95 <= band[1])
    assert all(b["max_mse_ratio"] == pytest.approx(1.0) for b in ev["direct"]["by_speed"].values())
