"""ident.trends: the inverse LQR's summary per speed group."""
from bikeid_core.ident import trends


def test_lqr_summary_groups_only_determined_weights():
    def fit(v, q, det, opt):
        return {"speed": v, "rel_error": {"k_phi_p": 0.5}, "kalman": {"optimal": opt},
                "lqr_gains": {"k_delta_p": 10 * v}, "log10_q": {"psi": q}, "determined": {"psi": det}}

    s = trends.lqr_summary([fit(2.2, 1.0, True, False), fit(2.21, 3.0, True, False), fit(7.4, 9.0, False, True)])
    assert s["log10_q_by_speed"]["psi"] == {2.2: 2.0}
    assert s["kalman_speeds"] == [7.4] and s["n_kalman_optimal"] == 1
    assert s["k_delta_p_range"] == [22.0, 74.0] and s["max_abs_error_pct"] == 50.0
