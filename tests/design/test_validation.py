"""The method study (design.validation): summaries, coverage intervals, the study on the executor path,
and the cause of the two-stage bias (the FIR window)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from bikeid_core.data import loader, published
from bikeid_core.design import validation
from bikeid_core.models.rider import FOUR_GAINS

TRUE = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


def _row(g, lo, hi, seed=0, status="ok"):
    return {"speed_group": 3.2, "method": "m", "seed": seed, "status": status, "true_gains": {"k": 10.0},
            "gains": {"k": g} if status == "ok" else None, "ci95": {"k": [lo, hi]} if status == "ok" else None,
            "ci95_kind": "j", "error": None if status == "ok" else "ValueError: x", "time_s": 1.0}


def test_summarise_runs_numbers():
    rows = [_row(9.0, 8.5, 9.5, 0), _row(10.0, 9.0, 11.0, 1), _row(11.0, 10.5, 11.5, 2), _row(10.2, 9.0, 12.0, 3),
            _row(0, 0, 0, 4, status="failed")]
    s = validation.summarise_runs(rows)
    e = s["gains"]["k"]
    est = np.array([9.0, 10.0, 11.0, 10.2])
    assert e["bias_pct"] == pytest.approx(100 * (est.mean() - 10) / 10)
    assert e["spread_pct"] == pytest.approx(100 * est.std(ddof=1) / 10)
    assert e["rmse_pct"] == pytest.approx(100 * np.sqrt(np.mean((est - 10) ** 2)) / 10)
    assert e["bias_se_pct"] == pytest.approx(e["spread_pct"] / 2)
    assert e["coverage"] == 0.5 and e["n_runs"] == 4 and e["n_intervals"] == 4
    assert e["coverage_ci95"] == pytest.approx(list(validation.coverage_interval(2, 4)))
    assert e["median_halfwidth_pct"] == pytest.approx(100 * np.median([0.5, 1.0, 0.5, 1.5]) / 10)
    assert s["n_failed"] == 1 and s["failures"] == [{"seed": 4, "error": "ValueError: x"}]


def test_summarise_pools_coverage_over_speeds_and_gains():
    rows = [_row(10.0, 9.0, 11.0, i) for i in range(3)] + [dict(_row(10.0, 10.5, 11.0, i), speed_group=7.4)
                                                          for i in range(3)]
    s = validation.summarise({"runs": rows}, gains=("k",))["methods"]["m"]
    assert set(s["by_speed"]) == {"3.2", "7.4"}
    assert s["pooled"]["all"]["coverage"] == 0.5 and s["pooled"]["all"]["n"] == 6
    lo, hi = s["pooled"]["k"]["coverage_ci95"]
    assert lo < 0.5 < hi


def test_coverage_interval_clopper_pearson():
    assert validation.coverage_interval(0, 10)[0] == 0.0
    assert validation.coverage_interval(10, 10)[1] == 1.0
    lo, hi = validation.coverage_interval(19, 20)
    assert lo == pytest.approx(0.7513, abs=1e-4) and hi == pytest.approx(0.9987, abs=1e-4)
    with pytest.raises(ValueError, match="k must be <= n"):
        validation.coverage_interval(3, 2)


def test_per_speed_coverage_and_efficiency_against_the_bound():
    """Efficiency = mean bound variance / MSE over the identified runs that carry a bound; the
    per-speed coverage pools every gain's intervals with its Clopper-Pearson band."""
    rows = [_row(9.0, 8.5, 9.5, 0), _row(10.0, 9.0, 11.0, 1), _row(11.0, 10.5, 11.5, 2), _row(10.2, 9.0, 12.0, 3),
            _row(0, 0, 0, 4, status="failed")]
    for r, sd in zip(rows, (0.5, 0.7, 0.6, 0.8, 0.9)):
        r.update(crb_sd={"k": sd}, crb_kind="exact")
    s = validation.summarise_runs(rows)
    e = s["gains"]["k"]
    var = np.mean(np.array([0.5, 0.7, 0.6, 0.8]) ** 2)          # the failed run's bound is not counted
    mse = np.mean((np.array([9.0, 10.0, 11.0, 10.2]) - 10.0) ** 2)
    assert e["crb_sd_pct"] == pytest.approx(100 * np.sqrt(var) / 10) and e["n_bound"] == 4
    assert e["efficiency"] == pytest.approx(var / mse)
    assert s["coverage_all_gains"]["coverage"] == 0.5 and s["coverage_all_gains"]["n"] == 4
    assert s["coverage_all_gains"]["coverage_ci95"] == pytest.approx(list(validation.coverage_interval(2, 4)))
    assert s["crb_kinds"] == ["exact"]
    plain = validation.summarise_runs([_row(9.0, 8.5, 9.5, 0), _row(11.0, 10.5, 11.5, 1)])["gains"]["k"]
    assert plain["crb_sd_pct"] is None and plain["efficiency"] is None
    # the bound of a run is handed to every method's row of it, and only of it
    a = dict(_row(9.0, 8.5, 9.5, 0), crb_sd={"k": 0.5}, crb_kind="whittle")
    b, c = dict(_row(9.5, 8.5, 9.5, 0), method="n"), dict(_row(9.5, 8.5, 9.5, 1), method="n")
    validation.share_bounds([a, b, c])
    assert b["crb_sd"] == {"k": 0.5} and "crb_sd" not in c


def test_efficiency_verdict_per_speed():
    def by(eff, rmse, k, n=40):
        return {"gains": {"k": {"efficiency": eff, "rmse_pct": rmse}},
                "coverage_all_gains": {"coverage": k / n, "coverage_ci95": list(validation.coverage_interval(k, n)), "n": n}}
    S = {"methods": {"direct": {"by_speed": {"3.2": by(0.12, 4.0, 33), "7.4": by(0.5, 2.0, 40)}},
                     "whittle": {"by_speed": {"3.2": by(0.9, 1.5, 38), "7.4": by(0.65, 2.2, 38)}}}}
    v = validation.efficiency_verdict(S)
    w = v["methods"]["whittle"]
    assert w["min_efficiency"] == 0.65 and w["max_mse_ratio"] == pytest.approx((2.2 / 2.0) ** 2)
    assert w["targets_met"] == {"efficiency": False, "mse": False, "coverage": True}
    d = v["methods"]["direct"]
    assert d["by_speed"]["3.2"]["coverage_holds_95"] is False       # 33/40: the band excludes 95 %
    assert d["coverage_holds_95_everywhere"] is False and d["max_mse_ratio"] == 1.0


def test_the_study_bounds_each_run_once_on_its_own_record():
    """A one-run torque study with the Whittle bound: the bound is computed by the first method's
    task, from the run's own pre-processed record and the true remnant spectrum, and handed to the
    other method's row; it equals run_bound of the same simulated run."""
    from bikeid_core.ident import synthetic

    truth = validation.truth_by_speed(published.read_schwab2013())
    t = {3.2: truth[3.2]}
    s = validation.validation_study(t, methods=("direct", "two-stage"), n_runs=1, duration=30.0, bound="whittle",
                                    n_starts=1)
    a, b = s["runs"]
    assert a["status"] == "ok" and a["crb_kind"] == "whittle" and a["crb_error"] is None
    assert "crb_time_s" not in b and b["crb_sd"] == a["crb_sd"] and set(a["crb_sd"]) == set(FOUR_GAINS)
    run = synthetic.simulate_run(t[3.2]["speed"], t[3.2]["gains"], remnant_kind="torque", duration=30.0, seed=0)
    psd = validation.bound_spectrum(t[3.2]["speed"], t[3.2]["gains"])
    direct = validation.run_bound(run, t[3.2]["gains"], psd, kind="whittle", speed=t[3.2]["speed"])
    assert direct["sd"] == pytest.approx(a["crb_sd"], rel=1e-12)
    summ = validation.summarise_runs([a], FOUR_GAINS)["gains"]
    assert all(summ[g]["crb_sd_pct"] == pytest.approx(direct["sd_pct"][g]) for g in FOUR_GAINS)
    assert s["settings"]["bound"] == "whittle"
    noise_free = validation.study_tasks(t, n_runs=1, remnant_scale=0.0, bound="exact")
    assert noise_free[0]["bound"] is None            # no remnant: no bound
    with pytest.raises(ValueError, match="bound"):
        validation.study_tasks(t, n_runs=1, bound="asymptotic")


def test_methods_and_their_keywords():
    assert validation.available_methods()[:2] == ("two-stage", "direct")
    assert set(validation.available_methods()) <= set(validation.METHODS)
    assert validation.method_kwargs("two-stage", 5)["n_boot"] == 5
    with pytest.raises(ValueError, match="method"):
        validation.method_kwargs("three-stage")


def test_study_run_records_a_failure_instead_of_raising():
    row = validation.study_run({"speed_group": 3.0, "speed": 3.0, "gains": {"k_phi_p": 1e9}, "seed": 0,
                                "method": "direct", "identify_kw": {"n_boot": 0}, "remnant_kind": "output",
                                "remnant_scale": 0.0, "bicycle": "benchmark", "duration": 20.0})
    assert row["status"] == "failed" and "stabilise" in row["error"]


def test_noise_free_study_direct_exact_and_same_on_any_executor():
    """Noise-free runs on the benchmark bicycle: the direct method returns the truth; the study gives the
    same rows in this process and on a thread pool (the batch executor path)."""
    truth = {3.0: {"speed": 3.0, "gains": TRUE}}
    kw = dict(methods=("two-stage", "direct"), n_runs=1, remnant_scale=0.0, bicycle="benchmark", duration=30.0,
              n_starts=1)
    a = validation.validation_study(truth, **kw)
    with ThreadPoolExecutor(2) as ex:
        b = validation.validation_study(truth, executor=ex, **kw)
    assert [r["gains"] for r in a["runs"]] == [r["gains"] for r in b["runs"]]
    s = validation.summarise(a)["methods"]
    assert s["direct"]["n_failed"] == 0 and s["two-stage"]["n_failed"] == 0
    for g, e in s["direct"]["by_speed"]["3.0"]["gains"].items():
        assert abs(e["bias_pct"]) < 1e-3, g
    assert a["settings"]["ci95_kinds"] == ["jacobian", "spectral"]


def test_protocol_study_refuses_an_unstable_rider_and_bad_methods():
    with pytest.raises(ValueError, match="do not stabilise"):
        validation.protocol_study(3.0, {"k_phi_p": 1.0}, bicycle="benchmark", n_runs=1)
    with pytest.raises(ValueError, match="method"):
        validation.protocol_study(3.0, TRUE, methods=("fir",), bicycle="benchmark", n_runs=1)
    with pytest.raises(ValueError, match="gains"):
        validation.protocol_study(3.0, {"k_phi_q": 1.0}, bicycle="benchmark", n_runs=1)


@pytest.fixture(scope="module")
def truth_22():
    try:
        loader.load_run(105)
    except FileNotFoundError:
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")
    return validation.truth_by_speed(published.read_schwab2013())[2.2]


def test_the_fir_window_causes_the_two_stage_bias(truth_22):
    """At 2.2 m/s a quarter of the true impulse response lies outside the FIR window; fitted to the
    true response the parametric stage is exact, fitted to the window-cut response it is biased."""
    e = validation.window_energy(truth_22["speed"], truth_22["gains"])
    assert 0.15 < e["outside_steer"] < 0.4 and e["decay_1pct_s"] > e["window_s"]
    r = validation.window_fit(truth_22["speed"], truth_22["gains"], seeds=(0,))
    assert max(abs(b) for b in r["true"].values()) < 1e-4
    assert r["cut"]["k_delta_i"] > 10.0


def test_study_verdict_names_the_worst_spread_and_fails_a_missed_target():
    def method(bias, spread, coverage, worst=1.0):
        def gain(v, g):
            s = spread * (worst if (v, g) == ("3.2", "k_delta_i") else 1)
            return {"bias_pct": bias, "spread_pct": s, "rmse_pct": abs(bias) + s}

        by = {v: {"gains": {g: gain(v, g) for g in FOUR_GAINS}, "ci95_kinds": ["sandwich"]}
              for v in ("2.2", "3.2")}
        pooled = {"coverage": coverage, "coverage_ci95": [coverage - 0.05, coverage + 0.03], "n": 80}
        return {"by_speed": by, "n_failed": 1, "pooled": {"all": pooled}}

    S = {k: {"methods": {"direct": method(0.1, 1.5, 0.80, worst=4.0), "two-stage": method(-8.0, 2.0, 0.5)}}
         for k in validation.STUDY_KINDS}
    cause = {"2.2": {"energy": {"outside_roll": 0.3, "outside_steer": 0.2}}}
    v = validation.study_verdict({"summary": S}, cause)
    assert v["max_rmse_pct_torque"] == {"direct": 6.1, "two-stage": 10.0}
    assert v["worst_spread_ratio"] == ["3.2", "k_delta_i", 3.0]   # 4 * 1.5 / 2
    assert v["targets_met"] == {"noise_free_bias": True, "coverage": False, "spread": False}
    assert v["noise_free_max_bias_pct"] == {"direct": 0.1, "two-stage": 8.0}
    assert v["n_failed"]["torque"] == {"direct": 1, "two-stage": 1}
    assert v["ci95_kinds"]["direct"] == ["sandwich"]
    assert v["outside_window_2_2"] == [0.3, 0.2]


def test_truth_by_speed_is_group_mean():
    t = validation.truth_by_speed(published.read_schwab2013())
    assert t[2.2]["gains"]["k_phi_p"] == pytest.approx((5.17 + 28.97 + 24.25) / 3)


def test_noise_free_bias_is_the_fir_stage(stand_in_105):
    """A noise-free synthetic run: the fit to the steer angle is exact, the fit to the FIR
    response (what the pipeline does) is biased by several percent (the chapter says so)."""
    from bikeid_core.data import preprocess
    from bikeid_core.ident import synthetic
    from bikeid_core.ident import fir, output_error
    from bikeid_core.ident.problem import FitProblem
    from bikeid_core.models.rider import GAIN_NAMES
    from bikeid_core.thesis import printed

    t = validation.truth_by_speed(published.read_schwab2013())[3.2]
    pre = preprocess.preprocess(synthetic.simulate_run(t["speed"], t["gains"], remnant_scale=0.0, seed=0))
    truth = np.array([t["gains"].get(g, 0.0) for g in GAIN_NAMES])
    idx = [GAIN_NAMES.index(g) for g in FOUR_GAINS]
    direct = output_error.fit_gains(FitProblem(stand_in_105["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, pre.w,
                                               pre.steer, pre.fs), truth, FOUR_GAINS)
    assert np.allclose(direct.gains[idx], truth[idx], rtol=1e-4)
    idf = fir.identify_run(pre)
    via_fir = output_error.fit_gains(FitProblem(stand_in_105["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, idf.w,
                                                idf.steer_fir, idf.fs), truth, FOUR_GAINS)
    assert np.max(np.abs(via_fir.gains[idx] / truth[idx] - 1)) > 0.02
