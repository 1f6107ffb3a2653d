"""Check results/system_description.json (written by notebooks/01_system_description.md)
against published values: Meijaard et al. (2007) and the thesis (section 3-1-2, Table 4-2)."""
import math

import numpy as np
import pytest

# Meijaard et al. (2007): weave and capsize speeds of the benchmark bicycle (m/s)
WEAVE_MEIJAARD, CAPSIZE_MEIJAARD = 4.292382, 6.024262
# thesis section 3-1-2 as printed
MATRICES_THESIS = {
    "M": [[131.5085, 2.6812], [2.6812, 0.2495]],
    "C1": [[0.0, 42.748], [-0.31806, 1.6022]],
    "K0": [[-116.19, -2.7633], [-2.7633, -0.94874]],
    "K2": [[0.0, 102.02], [0.0, 2.5001]],
}
# thesis Table 4-2 (one of each conjugate pair)
TABLE_4_2 = {
    "3.2": [-22.76, -1.70 + 11.53j, -1.40 + 5.25j, -1.16 + 2.60j],
    "4.3": [-25.08, -2.31 + 13.12j, -1.88 + 5.76j, -0.99 + 2.99j],
    "7.4": [-36.57, -2.18 + 17.86j, -1.93 + 7.26j, -1.27 + 2.91j],
}


@pytest.fixture
def res(chapter_results):
    return chapter_results("system_description")


def test_benchmark_speeds(res):
    assert abs(res["benchmark"]["weave_speed"] - WEAVE_MEIJAARD) < 1e-5
    assert abs(res["benchmark"]["capsize_speed"] - CAPSIZE_MEIJAARD) < 1e-5


def test_davis_matrices(res):
    if res["davis"] is None:
        pytest.skip("run 105 was not available when the notebook ran")
    for name, printed in MATRICES_THESIS.items():
        ours = np.array(res["davis"][name])
        printed = np.array(printed)
        # zeros are structural and exact
        assert np.all(ours[printed == 0] == 0.0)
        # the printed 4-5 significant digits are not all reproduced: the recomputed matrices agree
        # to 1.2e-4 relative (see erratum davis-matrices-digits); tolerance 2e-4
        nz = printed != 0
        np.testing.assert_allclose(ours[nz], printed[nz], rtol=2e-4)


def test_table_4_2(res):
    for speed, ref in TABLE_4_2.items():
        ours = np.array([complex(*z) for z in res["table_4_2"][speed]])
        assert ours.size == 7  # 4 bicycle + 2 neuromuscular + 1 steer integrator
        assert np.all(ours.real < 0)
        for r in ref:
            for z in (r, np.conj(r)):
                # within 4 % of the printed eigenvalue (largest found: 3.7 % at 3.2 m/s)
                assert np.min(np.abs(ours - z)) / abs(z) < 0.04, (speed, z)


def test_zeta_and_omega_c(res):
    assert res["zeta"] == pytest.approx(1 / math.sqrt(2), abs=1e-15)
    assert res["omega_c"] == pytest.approx(2.17 * 2 * math.pi, rel=1e-12)
    # the least-squares damping ratio is near 1/sqrt(2), far from the printed sqrt(2) and from 1
    assert abs(res["zeta_fit"] - 1 / math.sqrt(2)) < 0.05
    err = res["zeta_max_rel_error"]
    assert err["1/sqrt(2)"] < 0.04
    assert err["sqrt(2) (printed)"] > 0.3 and err["1"] > 0.15


def test_selected_rows(res):
    # the reduced models of Table 4-2: rows 5, 3, 5 of the tau_d = 0 blocks of Table 4-1
    assert res["table_4_1_selected_rows"] == {"3.2": 5, "4.3": 3, "7.4": 5}


def test_errata_listed(res):
    ids = {e["id"] for e in res["errata"]}
    assert {"eq-2-17-missing-s", "eq-2-17-zeta", "eq-2-12-selector"} <= ids
    for e in res["errata"]:
        assert set(e) >= {"id", "location", "printed", "used", "evidence"}
