"""Checks of results/experimental_data.json written by notebooks/02_experimental_data.md."""
import numpy as np
import pytest

from bikeid_core.thesis import printed

THESIS = printed.MATRICES_3_1_2  # thesis section 3-1-2


def _run105(r):
    if "105" not in r:
        pytest.skip("run 105 was not available when the notebook ran")
    return r["105"]


def test_structure(chapter_results):
    r = chapter_results("experimental_data")
    assert set(r["runs_found"]) | set(r["runs_missing"]) == {105, 280, 282, 285}
    assert r["H_fw_autolev"] == printed.H_FW_EQ_3_1.tolist()
    for e in r["errata"]:
        assert set(e) == {"id", "location", "printed", "used", "evidence"}


def test_run105_metadata_matches_table_3_2(chapter_results):
    r = _run105(chapter_results("experimental_data"))
    assert r["rider"] == "Jason" and r["fs"] == 200.0 and r["n_samples"] == 11938
    table = printed.TABLE_3_2[105]
    assert r["mean_speed"] == pytest.approx(table["speed"], abs=0.05)   # printed to 0.1 m/s
    assert r["duration"] == pytest.approx(table["duration"], abs=0.5)   # printed T = 60 s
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
    results = chapter_results("experimental_data")
    r = _run105(results)
    assert r["H_fw"][0] == pytest.approx(printed.H_FW_EQ_3_1[0], abs=1e-12)
    assert r["H_fw"][1] == pytest.approx(printed.H_FW_EQ_3_1[1], rel=1e-4)
    assert r["x_for_autolev_H_delta"] == pytest.approx(results["rope_point"]["x"], abs=1e-3)
