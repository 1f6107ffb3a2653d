"""Checks of results/experimental_data.json written by notebooks/02_experimental_data.md."""
import numpy as np
import pytest

THESIS = {  # thesis section 3-1-2
    "M": [[131.5085, 2.6812], [2.6812, 0.2495]],
    "C1": [[0.0, 42.748], [-0.31806, 1.6022]],
    "K0": [[-116.19, -2.7633], [-2.7633, -0.94874]],
    "K2": [[0.0, 102.02], [0.0, 2.5001]],
}


def _run105(r):
    if "105" not in r:
        pytest.skip("run 105 was not available when the notebook ran")
    return r["105"]


def test_structure(chapter_results):
    r = chapter_results("experimental_data")
    assert set(r["runs_found"]) | set(r["runs_missing"]) == {105, 280, 282, 285}
    assert r["H_fw_autolev"] == [0.91, 0.014408]
    for e in r["errata"]:
        assert set(e) == {"id", "location", "printed", "used", "evidence"}


def test_run105_metadata_matches_table_3_2(chapter_results):
    r = _run105(chapter_results("experimental_data"))
    assert r["rider"] == "Jason" and r["fs"] == 200.0 and r["n_samples"] == 11938
    assert r["mean_speed"] == pytest.approx(3.2, abs=0.05)   # printed to 0.1 m/s
    assert r["duration"] == pytest.approx(60.0, abs=0.5)     # printed T = 60 s
    assert r["datetime"] == "2011-02-24T18:28:23"
    assert r["nan_repaired"] == {"SteerRate": 17}


def test_run105_matrices_match_section_3_1_2(chapter_results):
    """Own-parameter matrices vs the printed ones: within 0.02 % (the printed values
    differ from ours in the fifth digit, more than their rounding)."""
    r = _run105(chapter_results("experimental_data"))
    for name, ref in THESIS.items():
        np.testing.assert_allclose(r["matrices"][name], ref, rtol=2e-4, atol=1e-12)
    assert r["matrices_max_rel_diff_percent"] < 0.02


def test_run105_H_fw_reproduces_autolev(chapter_results):
    """Virtual power at the rope point (0.23, -0.91) vs eq 3-1 [0.91, 0.014408]."""
    r = _run105(chapter_results("experimental_data"))
    assert r["H_fw"][0] == pytest.approx(0.91, abs=1e-12)
    assert r["H_fw"][1] == pytest.approx(0.014408, rel=1e-4)
    assert r["x_for_autolev_H_delta"] == pytest.approx(0.23, abs=1e-3)
