"""Tests of chapter 4's report modules: the tables beside Table 4-1 and 4-2, the prose numbers, the record."""
from types import SimpleNamespace

import numpy as np
import pytest

from bikeid_core.ident import output_error as oe
from bikeid_core.ident import problem as pr
from bikeid_core.ident import synthetic as kt
from bikeid_core.models import rider
from bikeid_core.report import parametric_fitting as rep
from bikeid_core.report import parametric_tables as rpf
from bikeid_core.thesis import printed
from bikeid_core.unavailable import Unavailable
from bikeid_core.models.rider import FOUR_GAINS

TRUE = kt.KNOWN_TRUTH_GAINS


def _result(gains, vaf=97.0, free=rider.GAIN_NAMES, stable=True):
    return pr.FitResult(np.asarray(gains, float), tuple(free), 0.0, vaf, vaf - 1, stable,
                        np.zeros(1), np.zeros((1, len(free))), 0, 0.0, "none")


def test_choice_table_puts_table_4_1_first():
    row, vaf_t = printed.TABLE_4_1[105]["tau0"][0]
    ref = np.array([row[n] for n in rider.GAIN_NAMES])
    t = rpf.choice_table({"exact": _result(ref, vaf_t), "10 % off": _result(ref * 1.1, 90.0)})
    assert list(t.index) == ["Table 4-1", "exact", "10 % off"]
    assert t.loc["Table 4-1", "VAF (%)"] == vaf_t and t.loc["10 % off", "VAF (%)"] == 90.0
    np.testing.assert_allclose(t.loc["10 % off", list(rider.GAIN_NAMES)].astype(float), 1.1 * ref)


def test_sequence_table_against_table_4_1():
    thesis = printed.TABLE_4_1[105]["tau0"]
    g, vaf_t = thesis[4]
    gains = np.array([0.0 if g[n] is None else 1.01 * g[n] for n in rider.GAIN_NAMES])
    free = tuple(n for n in rider.GAIN_NAMES if g[n] is not None)
    seq = [_result(gains, vaf_t, free) for _ in range(5)]
    t = rpf.sequence_table(seq, thesis)
    diff = t.loc[(4, "difference (%)")]
    np.testing.assert_allclose(diff[list(free)].astype(float), 1.0, rtol=1e-9)
    assert diff[[n for n in rider.GAIN_NAMES if n not in free]].isna().all()
    assert t.loc[(4, "Table 4-1"), "n"] == 4
    assert diff["VAF (%)"] == 0.0


def test_eigenvalue_table_orders_and_checks():
    p = kt.synthetic_problem(noise_level=0.0, w=kt.hann_pulses(100, starts=(10,)))
    lam = oe.loop_poles(p, TRUE)
    t = rpf.eigenvalue_table(lam, lam[::-1])
    assert np.all(t["|difference|"] == 0.0)
    assert t["ours"].tolist() == [f"{z.real:.2f} {z.imag:+.2f}i" for z in lam[np.lexsort((lam.imag, lam.real))]]
    with pytest.raises(ValueError, match="eigenvalues"):
        rpf.eigenvalue_table(lam, [-1.0])


def test_observation_checks_state_the_analysis():
    sel = _result(TRUE, 95.0, FOUR_GAINS)
    a = SimpleNamespace(selected=sel, heading_error=0.0123, signs_conserved=False,
                        contributions={"early_max": {"k_phi_p": 1.0, "k_phi_d": 3.0}, "peak_roll_t": 0.215})
    checks = rpf.observation_checks(a)["check"].tolist()
    assert len(checks) == 5
    assert checks[0].startswith("k_phi_p = 10.00 > 0 and k_phi_d = 25.00 > 0")
    assert "first 0.1 s: k_phi_d" in checks[1] and "t = 0.21 s" in checks[2]
    assert "within 1.2 % RMS" in checks[3] and checks[4].endswith(": False")


def test_failing_step_check_reads_the_steps_by_size():
    p = kt.synthetic_problem(noise_level=0.0, w=kt.hann_pulses(100, starts=(10,)))
    three = _result(TRUE, 61.0, ("k_phi_d", "k_delta_i", "k_delta_d"))
    four = _result(TRUE, 0.0, FOUR_GAINS, stable=False)
    fitted = SimpleNamespace(sequences={"none": [_result(TRUE), three], "pade": [_result(TRUE), four]})
    t = rpf.failing_step_check(p, fitted)
    assert t["our refit, same free set: VAF (%)"].tolist() == [61.0, 0.0]
    assert t["our refit stable?"].tolist() == [True, False]


def test_method_table_uses_the_selected_row():
    row, _ = printed.selected_row(105)
    r = SimpleNamespace(gains={n: 1.1 * v for n, v in printed.free_gains(row).items()},
                        ci95={n: (0.0, 2 * v) for n, v in printed.free_gains(row).items()}, ci95_kind="jacobian")
    t = rpf.method_table({"two-stage": r})
    assert t.loc["interval", "two-stage ci95"] == "jacobian"
    np.testing.assert_allclose(t.loc[list(printed.free_gains(row)), "two-stage difference (%)"].astype(float), 10.0)


def test_a_missing_run_gives_n_a_numbers_and_a_short_record():
    u = Unavailable([105])
    numbers = rep.chapter_numbers(u)
    assert numbers and set(numbers.values()) == {"n/a"}
    assert set(rep.method_numbers(u).values()) == {"n/a"}
    assert rep.seed_table(u) is u and rpf.observation_checks(u) is u and rep.analyse(None, u, None, None) is u
    record = rep.results_record(u, _result(TRUE), [], [], {"results": {}}, methods=u)
    assert record == {"errata": [], "runs": [], "methods": u}
