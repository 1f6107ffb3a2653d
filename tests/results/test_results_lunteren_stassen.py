"""Checks of results/lunteren_stassen.json (written by notebooks/a_lunteren_stassen.md)."""
import numpy as np
import pytest

from bikeid_core.thesis import printed
from bikeid_core.thesis.printed import TABLE_A3

KEYS = ["lunteren_stassen|1969", "lunteren_stassen|1972", "stratos|1969", "stratos|1972"]


def _c(pairs):
    a = np.asarray(pairs, dtype=float)
    return a[:, 0] + 1j * a[:, 1]


def test_poles_table_a3(chapter_results):
    r = chapter_results("lunteren_stassen")
    for key in KEYS:
        ours = _c(r["poles"][key])
        tol = 0.6e-4 if key.startswith("lunteren") else 5e-3  # stratos: rounding of Table A-2 (see notebook)
        np.testing.assert_allclose(ours.real, TABLE_A3[key].real, atol=tol, rtol=0)
        np.testing.assert_allclose(ours.imag, TABLE_A3[key].imag, atol=tol, rtol=0)
        assert ours.real.max() < 0


def test_uncorrected_unstable(chapter_results):
    r = chapter_results("lunteren_stassen")
    assert set(r["uncorrected_stable"]) == set(KEYS)
    assert not any(r["uncorrected_stable"].values())


def test_delays_unstable(chapter_results):
    r = chapter_results("lunteren_stassen")
    for key in KEYS:
        counts = r["delay_rhp_root_counts"][key]
        assert counts[-1] > counts[1] > 0
        assert len(r["pade2_rhp_poles"][key]) > 0


def test_impulse_dc_and_lqr(chapter_results):
    r = chapter_results("lunteren_stassen")
    np.testing.assert_allclose(r["lean_impulse_qdot"], printed.EQ_A14_QDOT, atol=0.006)
    assert r["dc_gains"]["T_delta"] == pytest.approx(printed.EQ_A15_DC["T_delta"], abs=1.7)
    assert r["dc_gains"]["T_theta"] == pytest.approx(printed.EQ_A15_DC["T_theta"], abs=1.9)
    assert set(r["lqr"]) == {"2", "3", "4", "5", "6", "7"}
    for v, d in r["lqr"].items():
        assert np.asarray(d["gains"]).shape == (2, 6)
        assert np.asarray(d["poles"])[:, 0].max() < 0
    assert r["omega_c"]["delays_omitted"] == pytest.approx(printed.FIG_A2_OMEGA_C, abs=0.05)


def test_errata_format(chapter_results):
    r = chapter_results("lunteren_stassen")
    ids = [e["id"] for e in r["errata"]]
    assert len(ids) == len(set(ids)) and "eq-a2-sign" in ids and "eq-a21-gain" in ids
    # appendix A collects the errata of appendices C and E too
    assert {e["chapter"] for e in r["errata"]} == {"lunteren_stassen", "double_pendulum", "sensors"}
    for e in r["errata"]:
        assert set(e) == {"id", "location", "printed", "used", "confirmed", "status", "evidence", "numbers",
                          "chapter"}
