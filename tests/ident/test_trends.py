"""ident.trends: power laws of the published gains over speed, the inverse LQR's summary per speed group."""
import numpy as np
import pytest

from bikeid_core.data import published
from bikeid_core.ident import trends


def test_lqr_summary_groups_only_determined_weights():
    def fit(v, q, det, opt):
        return {"speed": v, "rel_error": {"k_phi_p": 0.5}, "kalman": {"optimal": opt},
                "lqr_gains": {"k_delta_p": 10 * v}, "log10_q": {"psi": q}, "determined": {"psi": det}}

    s = trends.lqr_summary([fit(2.2, 1.0, True, False), fit(2.21, 3.0, True, False), fit(7.4, 9.0, False, True)])
    assert s["log10_q_by_speed"]["psi"] == {2.2: 2.0}
    assert s["kalman_speeds"] == [7.4] and s["n_kalman_optimal"] == 1
    assert s["k_delta_p_range"] == [22.0, 74.0] and s["max_abs_error_pct"] == 50.0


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
