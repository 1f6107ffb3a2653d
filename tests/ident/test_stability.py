"""ident.stability: closed loops of a gain table, the delay margin against the Padé poles, margins."""
import numpy as np
import pandas as pd
import pytest

from bikeid_core.data import published
from bikeid_core.ident import stability
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models.whipple import WhippleModel, benchmark_parameters


@pytest.fixture(scope="module")
def template():
    bike = WhippleModel.from_parameters(benchmark_parameters())
    return FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)


def test_closed_loops_and_the_pade_check_on_the_benchmark_bicycle(template):
    t = pd.DataFrame({"run": [1, 2], "speed_m_s": [3.0, 3.0], "k_phi_p": [1.0, 0.0], "k_phi_d": [20.0, 0.0],
                      "k_delta_i": [2.0, 0.0], "k_delta_d": [-4.0, 0.0]})
    cl = stability.closed_loops(template, t)
    assert [c["stable"] for c in cl] == [True, False]          # no rider: the weave at 3 m/s
    assert cl[1]["delay_margin_s"] == 0.0 and cl[0]["delay_margin_s"] > 0
    assert cl[0]["dominant"] == cl[0]["poles"][0] and 0 < cl[0]["zeta"] <= 1
    check = stability.delay_margin_check(template, cl)
    assert check["agree"] and check["n_checked"] == 1
    # a margin that is too large by 10 % fails the bracket: the check can fail
    wrong = [dict(cl[0], delay_margin_s=1.1 * cl[0]["delay_margin_s"])]
    assert stability.delay_margin_check(template, wrong)["failures"] == [1]
    s = stability.stability_summary(cl)
    assert s["n_stable"] == 1 and s["delay_margin_ms"] == [1e3 * cl[0]["delay_margin_s"]] * 2
    assert stability.stability_summary(cl[1:])["delay_margin_ms"] is None
    with pytest.raises(ValueError, match="factor"):
        stability.delay_margin_check(template, cl, factor=1.5)


def test_published_closed_loops_stable_and_delay_margin_agrees_with_pade(stand_in_105):
    table = published.read_schwab2013()
    cl = stability.closed_loops(stand_in_105["template"], table)
    assert all(c["stable"] for c in cl)
    assert stability.stability_summary(cl)["n_stable"] == 15
    check = stability.delay_margin_check(stand_in_105["template"], cl)
    assert check["agree"] and check["n_checked"] == 15
    # the chapter's prose: the smallest margin is run 248, the published fit with the lowest VAF
    assert min(cl, key=lambda c: c["delay_margin_s"])["run"] == 248 == int(table.loc[table["vaf_percent"].idxmin(), "run"])


def test_loop_margins_bound_the_stable_band_of_gain_factors():
    from types import SimpleNamespace

    from bikeid_core.design import validation
    from bikeid_core.models import rider

    truth = validation.truth_by_speed(published.read_schwab2013())[3.2]   # the mean rider at 3.2 m/s
    res = SimpleNamespace(speed=truth["speed"], all_gains=truth["gains"],
                          metadata={"bicycle_parameters": benchmark_parameters()},
                          settings={"omega_c": rider.OMEGA_C, "zeta": rider.ZETA, "delay": "none", "tau_d": 0.0,
                                    "H_fw": [0.91, 0.014408]})
    m = stability.loop_margins(res)
    lo, hi = m["lower_gain_margin"], m["upper_gain_margin"]
    assert m["open_loop_unstable"] >= 1 and 0 < lo < 1 < hi
    assert len(m["check"]) == 4
    for factor, max_real in m["check"].items():
        assert (max_real < 0) == (lo < factor < hi), factor
