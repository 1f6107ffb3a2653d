"""Tests of the FIR window-length study (design.fir_window), its chapter helpers (report.fir_window)
and figure (plotting.fir_window)."""
import matplotlib
import numpy as np
import pytest

from bikeid_core.design import fir_window as study
from bikeid_core.models.rider import FOUR_GAINS
from bikeid_core.ident import fir, synthetic
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.report import fir_window as fw
from bikeid_core.report.missing import Unavailable

matplotlib.use("Agg")

# a fast, well-damped loop: the 2013 paper's mean gains at 7.4 m/s (truth_by_speed)
TRUE_74 = {"k_phi_p": 43.807, "k_phi_d": 27.84, "k_delta_i": 578.007, "k_delta_d": -5.687}
X_74 = np.array([TRUE_74.get(n, 0.0) for n in GAIN_NAMES])


@pytest.fixture(scope="module")
def run_74():
    return synthetic.simulate_run(7.34, TRUE_74, remnant_scale=0.0, seed=0, duration=40.0)


def test_two_stage_fit_recovers_a_fast_loop_with_the_thesis_window(run_74):
    r = study.two_stage_fit(run_74, "thesis", start=X_74)
    assert r["window"].lags == fir.LAGS and r["windows_s"] == [fir.LAGS[1] / 200.0]
    for g in FOUR_GAINS:
        assert r["gains"][g] == pytest.approx(TRUE_74[g], rel=1e-2), g
    assert not r["truncation"].slower_than_window
    # a fixed length gives the thesis's shape; auto stays near the thesis window for this loop
    assert study.two_stage_fit(run_74, 6.0, start=X_74)["window"].lags == (-256, 1200)
    auto = study.two_stage_fit(run_74, "auto", start=X_74)
    assert abs(auto["window"].lags[1] - fir.LAGS[1]) <= 0.05 * fir.LAGS[1]


def test_two_stage_fit_refuses_bad_arguments(run_74):
    with pytest.raises(ValueError, match="window"):
        study.two_stage_fit(run_74, "long")
    with pytest.raises(ValueError, match="start"):
        study.two_stage_fit(run_74, start=np.zeros(3))
    with pytest.raises(ValueError, match="2 seeds"):
        study.window_trade({7.4: {"speed": 7.34, "gains": TRUE_74}}, speeds=(7.4,), seeds=(1,))
    with pytest.raises(ValueError, match="speed group"):
        study.window_trade({7.4: {"speed": 7.34, "gains": TRUE_74}}, speeds=(2.2,))


def _fake_trade():
    def entry(length, nf, bias, spread):
        e = {"length_s": length, "identified_decay_s": 3.0, "identified_energy_beyond": 0.01}
        e.update({g: {"bias_noise_free_pct": nf, "bias_pct": bias, "spread_pct": spread} for g in FOUR_GAINS})
        return e
    row = {"speed": 2.0, "truth": TRUE_74, "true_decay_s": 17.9, "true_energy_beyond_thesis": 0.25,
           "windows": {"thesis": entry(3.84, 36.0, 27.0, 3.0), "6 s": entry(6.0, 16.0, 11.0, 3.5),
                       "10 s": entry(10.0, 5.0, 4.0, 4.0), "auto": entry(14.9, 1.6, 0.0, 4.4)}}
    return {"by_speed": {"2.2": row, "7.4": row}, "time_s": 12.0, "cpu_s": 10.0,
            "settings": {"seeds": [1, 2, 3], "duration_s": 60.0}}


def test_chapter_helpers_on_a_known_record():
    t = _fake_trade()
    tab = fw.trade_table(t)
    assert tab.shape[0] == 8 and tab.loc[("2.2", "auto"), ("k_delta_i", "spread (%)")] == 4.4
    p = fw.trade_panels(t)["2.2 m/s"]
    assert p["length"] == [3.84, 6.0, 10.0] and p["auto"]["length"] == 14.9
    n = fw.trade_numbers(t)
    assert n["fw_22_thesis_k_delta_i_nf"] == "+36.0" and n["fw_22_true_beyond"] == "25"
    assert n["fw_n_seeds"] == "3" and n["fw_sd_rel_se"] == "50" and n["fw_thesis_end"] == "3.52"
    assert n["fw_22_max_nf"] == "36.0"
    assert fw.plot_trade(t).shape == (2, 2)


def test_chapter_helpers_pass_a_missing_run_through():
    u = Unavailable([105])
    assert fw.window_trade(u) is u and fw.trade_table(u) is u and fw.plot_trade(u) is u
    n = fw.trade_numbers(u)
    # the thesis's window and the automatic window's tolerance need no data
    assert n.pop("fw_thesis_end") == "3.52" and n.pop("fw_auto_tol") == "5"
    assert set(n.values()) == {"n/a"} and n.keys() | {"fw_thesis_end", "fw_auto_tol"} == \
        fw.trade_numbers(_fake_trade()).keys()
