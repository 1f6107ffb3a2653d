"""Check results/system_description.json (written by notebooks/01_system_description.md)
against published values: Meijaard et al. (2007) and the thesis (section 3-1-2, Table 4-2)."""
import math

import numpy as np
import pytest

from bikeid_core.report.system_description import MEIJAARD_2007_SPEEDS
from bikeid_core.thesis import printed


@pytest.fixture
def res(chapter_results):
    return chapter_results("system_description")


def test_benchmark_speeds(res):
    assert abs(res["benchmark"]["weave_speed"] - MEIJAARD_2007_SPEEDS["weave speed v_w"]) < 1e-5
    assert abs(res["benchmark"]["capsize_speed"] - MEIJAARD_2007_SPEEDS["capsize speed v_c"]) < 1e-5


def test_davis_matrices(res):
    if res["davis"] is None:
        pytest.skip("run 105 was not available when the notebook ran")
    for name, ref in printed.MATRICES_3_1_2.items():
        ours = np.array(res["davis"][name])
        # zeros are structural and exact
        assert np.all(ours[ref == 0] == 0.0)
        # the printed 4-5 significant digits are not all reproduced: the recomputed matrices agree
        # to 1.2e-4 relative (see erratum davis-matrices-digits); tolerance 2e-4
        nz = ref != 0
        np.testing.assert_allclose(ours[nz], ref[nz], rtol=2e-4)


def test_table_4_2(res):
    for run, ref in printed.TABLE_4_2_PRINTED.items():
        speed = f"{printed.SPEED[run]:.1f}"
        ours = np.array([complex(*z) for z in res["table_4_2"][speed]])
        assert ours.size == 7  # 4 bicycle + 2 neuromuscular + 1 steer integrator
        assert np.all(ours.real < 0)
        for r in ref:
            for z in (r, np.conj(r)):
                # within 4 % of the printed eigenvalue (largest found: 3.7 % at 3.2 m/s)
                assert np.min(np.abs(ours - z)) / abs(z) < 0.04, (speed, z)


def test_zeta_and_omega_c(res):
    assert res["zeta"] == pytest.approx(1 / math.sqrt(2), abs=1e-15)
    assert res["omega_c"] == pytest.approx(printed.NEUROMUSCULAR_EQ_2_17["f_c"] * 2 * math.pi, rel=1e-12)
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
        assert set(e) >= {"id", "location", "printed", "used", "evidence", "status", "numbers"}
        assert e["chapter"] == "system_description"
