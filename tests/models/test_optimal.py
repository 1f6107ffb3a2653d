"""models.optimal: PID gains <-> state feedback, LQR, and the inverse LQR of an LQR rider."""
import numpy as np
import pytest

from bikeid_core.data import published
from bikeid_core.models import optimal
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.models.whipple import WhippleModel, benchmark_parameters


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


def test_kalman_optimality_only_at_highest_speed(stand_in_105):
    """Of the 2013 paper's runs, on run 105's stand-in bicycle, only the 7.4 m/s group is Kalman-optimal."""
    table = published.read_schwab2013()
    bike = stand_in_105["bike"]
    optimal_groups = set()
    for _, r in table.iterrows():
        g = {n: r[n] for n in FOUR_GAINS}
        K = optimal.pid_to_state_feedback(g, r["speed_m_s"], bike)
        if optimal.return_difference(bike, r["speed_m_s"], K)["optimal"]:
            optimal_groups.add(r["speed_group"])
    assert optimal_groups == {7.4}
