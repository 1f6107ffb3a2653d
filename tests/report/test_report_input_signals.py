"""Tests of bikeid_core.report.input_signals: Table B-1 and crest factors beside the thesis."""
import numpy as np
import pytest

from bikeid_core.design import signals
from bikeid_core.report import input_signals as rep
from bikeid_core.thesis import printed


@pytest.fixture(scope="module")
def ms():
    return signals.design_multisine(fs=25.0, N=2**12, n_starts=2)


def test_table_b_1_frame_against_thesis():
    tb = signals.table_b_1(fs=20.0, N=2**12, f_band=(0.01, 4.0), seed=1)
    t = rep.table_b_1_frame(tb)
    assert list(t.index) == list(printed.TABLE_B_1)
    for name, th in printed.TABLE_B_1.items():
        assert t.loc[name, "thesis C"] == th["crest_factor"]
        assert t.loc[name, "C - thesis C"] == pytest.approx(tb["properties"][name]["crest_factor"] - th["crest_factor"])
        assert t.loc[name, "R_uu(0)"] == pytest.approx(1.0)                 # unit rms
    # the 20 Hz setting reproduces the printed spectral densities of the band-limited signals
    for name in ("swept sine", "random-phase multisine", "crested multisine"):
        assert t.loc[name, "spectral density S_uu"] == pytest.approx(t.loc[name, "thesis S_uu"], rel=0.02)
    assert t.loc["swept sine", "predictable (thesis)"] == "yes"


def test_crest_factor_comparison(ms):
    t = rep.crest_factor_comparison(ms, n_random=20)
    assert t.loc["ours (optimised)", "crest factor"] == ms.crest_factor
    # the optimised phases beat Schroeder's and the median random draw
    assert t["crest factor"].iloc[0] < t["crest factor"].iloc[1] < t["crest factor"].iloc[2]
    np.testing.assert_allclose(t.iloc[:, 1], 40.0 / t.iloc[:, 0])
    assert "random phases (median of 20)" in t.index
    c = signals.phase_crest_factors(ms, n_random=20)
    assert list(t["crest factor"].iloc[:3]) == [c["optimised"], c["schroeder"], c["random_median"]]
