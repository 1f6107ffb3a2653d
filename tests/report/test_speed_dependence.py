"""Speed-dependence chapter: published table, trends, LQR mapping, validation summary."""
import csv

import numpy as np
import pytest

from bikeid_core.data import published
from bikeid_core.design import validation
from bikeid_core.ident import trends
from bikeid_core.models import optimal
from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
from bikeid_core.thesis import printed


def test_published_table_read_back_exactly():
    table = published.read_schwab2013()
    with open(published.schwab2013_path(), newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == published.SCHWAB2013_COLUMNS
    assert len(table) == len(rows) - 1 == 15
    for (_, r), raw in zip(table.iterrows(), rows[1:]):
        assert int(r["run"]) == int(raw[0])
        assert [float(r[c]) for c in published.SCHWAB2013_COLUMNS[1:]] == [float(x) for x in raw[1:]]
    assert table["speed_group"].value_counts().to_dict() == {v: 3 for v in published.SCHWAB2013_SPEEDS}


def test_published_reader_refuses_bad_files(tmp_path):
    text = published.schwab2013_path().read_text()
    bad = tmp_path / "x.csv"
    bad.write_text(text.replace("k_phi_p", "kpp"))
    with pytest.raises(ValueError, match="header"):
        published.read_schwab2013(bad, verify=False)
    bad.write_text("\n".join(text.splitlines()[:-1]))
    with pytest.raises(ValueError, match="15 data rows"):
        published.read_schwab2013(bad, verify=False)
    bad.write_text(text.replace("617.10", "nan"))
    with pytest.raises(ValueError, match="non-finite"):
        published.read_schwab2013(bad, verify=False)
    with pytest.raises(ValueError, match="sha256"):
        published.read_schwab2013(bad)


def test_power_law_recovers_exponent_and_interval_covers():
    v = np.repeat([2.2, 3.2, 4.3, 6.0, 7.4], 3)
    rng = np.random.default_rng(1)
    k = 3.0 * v**2.5 * np.exp(0.05 * rng.standard_normal(v.size))
    fit = trends.power_law_fit(v, k)
    assert fit["ci95_b"][0] < 2.5 < fit["ci95_b"][1]
    assert abs(fit["b"] - 2.5) < 0.1


def test_k_delta_i_exponent_published():
    tr = trends.gain_trends(published.read_schwab2013())
    pl = tr["k_delta_i"]["power_law"]
    # log-log least squares on the 15 published runs (independent check with numpy.polyfit)
    t = published.read_schwab2013()
    b, _ = np.polyfit(np.log(t["speed_m_s"]), np.log(t["k_delta_i"]), 1)
    assert pl["b"] == pytest.approx(b, rel=1e-12)
    assert pl["ci95_b"][0] > 2.0                    # v^2 rejected
    assert tr["k_delta_i"]["test_heading"]["p"] < 0.01
    assert tr["k_phi_p"]["anova"]["p"] > 0.05       # roll gain: no difference between groups


def test_pid_state_feedback_roundtrip_and_lqr_optimality():
    bike = WhippleModel.from_parameters(benchmark_parameters())
    g = {"k_phi_p": 30.0, "k_phi_d": 25.0, "k_delta_p": 1.5, "k_delta_i": 100.0, "k_delta_d": -3.0}
    back = optimal.state_feedback_to_pid(optimal.pid_to_state_feedback(g, 4.0, bike), 4.0, bike)
    assert back == pytest.approx(g, rel=1e-12)
    K, poles = optimal.lqr(bike, 4.0, [1.0, 0.1, 100.0, 1.0, 10.0])
    assert poles.real.max() < 0
    assert optimal.return_difference(bike, 4.0, K)["min"] >= 1.0 - 1e-9


def test_inverse_lqr_recovers_weights_of_an_lqr_rider():
    bike = WhippleModel.from_parameters(benchmark_parameters())
    q = np.array([1.0, 0.1, 100.0, 1.0, 10.0])
    truth = optimal.lqr_pid_gains(bike, 4.0, q)
    out = optimal.fit_weights(bike, 4.0, truth, names=optimal.PID_NAMES, n_starts=4)
    assert max(abs(e) for e in out["rel_error"].values()) < 1e-4
    for s, lq in zip(optimal.STATE_NAMES, np.log10(q)):
        if out["determined"][s]:
            assert out["log10_q"][s] == pytest.approx(lq, abs=1e-2)


def test_truth_by_speed_is_group_mean():
    t = validation.truth_by_speed(published.read_schwab2013())
    assert t[2.2]["gains"]["k_phi_p"] == pytest.approx((5.17 + 28.97 + 24.25) / 3)


def test_speed_errata_statuses():
    from bikeid_core import errata

    status = {r["id"]: r["confirmed"] for r in errata.for_chapter("speed_dependence")}
    assert status == {"table-4-1-vs-paper-7.4": True, "table-4-1-vs-paper-4.3": True,
                      "table-4-1-vs-paper-3.2": False}


@pytest.fixture(scope="module")
def stand_in():
    from bikeid_core.data import loader, registry
    from bikeid_core.report import speed_dependence as rep

    if 105 not in registry.available_runs():
        pytest.skip("run 105 not in the data directory")
    return rep.stand_in(loader.load_run(105))


def test_kalman_optimality_only_at_highest_speed(stand_in):
    table = published.read_schwab2013()
    bike = stand_in["bike"]
    optimal_groups = set()
    for _, r in table.iterrows():
        g = {n: r[n] for n in FOUR_GAINS}
        K = optimal.pid_to_state_feedback(g, r["speed_m_s"], bike)
        if optimal.return_difference(bike, r["speed_m_s"], K)["optimal"]:
            optimal_groups.add(r["speed_group"])
    assert optimal_groups == {7.4}


def test_noise_free_bias_is_the_fir_stage(stand_in):
    """A noise-free synthetic run: the fit to the steer angle is exact, the fit to the FIR
    response (what the pipeline does) is biased by several percent (the chapter says so)."""
    from bikeid_core.data import preprocess
    from bikeid_core.ident import synthetic
    from bikeid_core.ident import fir, output_error
    from bikeid_core.ident.problem import FitProblem
    from bikeid_core.models import loop
    from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES

    t = validation.truth_by_speed(published.read_schwab2013())[3.2]
    pre = preprocess.preprocess(synthetic.simulate_run(t["speed"], t["gains"], remnant_scale=0.0, seed=0))
    truth = np.array([t["gains"].get(g, 0.0) for g in GAIN_NAMES])
    idx = [GAIN_NAMES.index(g) for g in FOUR_GAINS]
    direct = output_error.fit_gains(FitProblem(stand_in["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, pre.w,
                                               pre.steer, pre.fs), truth, FOUR_GAINS)
    assert np.allclose(direct.gains[idx], truth[idx], rtol=1e-4)
    idf = fir.identify_run(pre)
    via_fir = output_error.fit_gains(FitProblem(stand_in["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, idf.w,
                                                idf.steer_fir, idf.fs), truth, FOUR_GAINS)
    assert np.max(np.abs(via_fir.gains[idx] / truth[idx] - 1)) > 0.02

