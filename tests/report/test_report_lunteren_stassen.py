"""Tests of bikeid_core.report.lunteren_stassen: Appendix A against the printed thesis values."""
import numpy as np
import pytest

from bikeid_core.mechanics import literature as lit
from bikeid_core.mechanics import rounding
from bikeid_core.report import lunteren_stassen as report
from bikeid_core.thesis import printed


def test_rounding_bound_linear():
    b = rounding.rounding_bound(lambda x: np.array([3 * x[0] - 2j * x[1]]), [1.0, 1.0], [0.1, 0.2])
    assert b[0] == pytest.approx(0.3 + 0.4j)


def test_rounding_bound_bad_input():
    with pytest.raises(ValueError, match="unknown coefficient"):
        rounding.pole_rounding_bound(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"], {"mass": 1.0})
    with pytest.raises(ValueError, match="same shape"):
        rounding.rounding_bound(lambda x: x, [1.0, 2.0], [0.1])


def test_published_model_and_bad_keys():
    b, r = lit.published_model("stratos", "1972")
    assert b == lit.TABLE_A2["stratos"]  # the thesis's own Stratos model: only the rider's lean sign undone
    assert r.K_theta == -lit.TABLE_A1["1972"].K_theta
    with pytest.raises(ValueError, match="bike"):
        lit.published_model("batavus", "1972")
    with pytest.raises(ValueError, match="rider"):
        lit.published_model("stratos", "1973")


def test_table_a3_comparison_reads_the_printed_table():
    table, poles, poles_a2 = report.table_a3_comparison()
    assert set(poles) == set(printed.TABLE_A3) == set(report.COMBINATIONS)
    assert len(table) == sum(p.size for p in printed.TABLE_A3.values())
    strat = table[table.bicycle == report.BIKES["stratos"]]
    assert (strat["|diff|, printed A-2"] <= strat["rounding bound"]).all() and strat["|diff|, printed A-2"].max() > 0


def test_sign_tables():
    t, stable = report.sign_comparison()
    assert not any(stable.values()) and (t["max Re, corrected [1/s]"] < 0).all()
    assert (report.eq_a2_sign_table()["max Re with eq A-2 signs [1/s]"] > 0).all()


def test_lean_impulse_and_dc_tables_within_bounds():
    t, qdot, bound = report.lean_impulse_table()
    assert np.all(np.abs(qdot - printed.EQ_A14_QDOT) <= bound)
    t, dc, bound = report.dc_gain_table("1972")
    assert np.all(np.abs(t["difference"]) <= bound)
    with pytest.raises(ValueError, match="half_ulp"):
        rounding.lean_impulse_bound(0.0)
    with pytest.raises(ValueError, match="rider_key"):
        report.dc_gain_table("1973")


def test_lqr_tables():
    t, lqr = report.lqr_table([3.0, 4.0])
    assert set(lqr) == {"3", "4"} and (t["max Re(pole) [1/s]"] < 0).all()
    ident = report.lqr_vs_identified()
    first = {printed.TABLE_4_1[run]["v"]: printed.TABLE_4_1[run]["tau0"][0][0] for run in printed.SPEED}
    for r in ident.to_dict(orient="records"):
        assert r["identified (Table 4-1, published)"] == first[r["v [m/s]"]][r["gain"]]
    with pytest.raises(ValueError, match="speeds"):
        report.lqr_table([])


def test_crossover_table_against_fig_a2():
    t, wc, wc_delay = report.crossover_table(lit.TABLE_A2["stratos"], lit.TABLE_A1["1972"])
    assert t.loc[0, "thesis"] == printed.FIG_A2_OMEGA_C
    assert abs(wc[0] - printed.FIG_A2_OMEGA_C) < 0.05
    # the printed "-2 slope" is read from the Bode plot; ours is -1.85 at the crossover itself
    assert t.loc[3, "ours"] == pytest.approx(printed.FIG_A2_SLOPE, abs=0.2)
