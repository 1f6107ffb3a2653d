"""Checks of results/perturbators.json written by notebooks/06_perturbators.md."""
import pytest

from bikeid_core.mechanics import perturbators as pt

DESIGNS = ("swing", "slider", "lateral")
KEYS = ("m11", "k11", "max_x", "max_xdot", "max_force", "max_power")


def test_all_keys_present(chapter_results):
    r = chapter_results("perturbators")
    for name in DESIGNS:
        for key in KEYS:
            assert key in r[name], (name, key)
    for key in ("zero_gain_min_hz", "scores", "errata", "crest_on_u"):
        assert key in r


def test_passive_terms_match_thesis(chapter_results):
    r = chapter_results("perturbators")
    for name, ref in pt.THESIS_PASSIVE.items():
        assert r[name]["m11"] == pytest.approx(ref["m11"], abs=0.005)
        assert r[name]["k11"] == pytest.approx(ref["k11"], rel=2e-3)  # swing: 0.12 % off (erratum)
    assert r["rope"]["m11"] == 0.0 and r["rope"]["k11"] == 0.0


def test_table_6_1_in_size(chapter_results):
    """Peaks depend on the multisine's phases: agreement in size (factor 2), not to the digit."""
    r = chapter_results("perturbators")
    for name in DESIGNS:
        for key, ref in pt.THESIS_TABLE_6_1[name].items():
            assert 0.5 < r[name][key] / ref < 2.0, (name, key, r[name][key], ref)
    # phase independent: max |f_u| = max |w| / h = 40 / 1.2
    assert r["lateral"]["max_force"] == pytest.approx(33.33, rel=1e-3)


def test_zero_gain_minimum(chapter_results):
    r = chapter_results("perturbators")
    assert r["zero_gain_min_hz"] == pytest.approx(pt.THESIS_ZERO_GAIN_MIN_HZ, abs=0.01)
    assert r["zero_gain_min_hz"] > 0.2


def test_scores_match_table_6_2(chapter_results):
    r = chapter_results("perturbators")
    for name, ref in pt.THESIS_SCORES.items():
        assert r["scores"][name] == pytest.approx(ref, abs=1e-9)


def test_crest_on_u_reduces_peak_like_thesis(chapter_results):
    c = chapter_results("perturbators")["crest_on_u"]
    assert c["max_u_u_crested"] < c["max_u_w_crested"]
    # thesis section 7-6: "around 15 %" (0.12 -> 0.10 m)
    assert 0.05 < c["reduction"] < 0.30


def test_errata_entries_are_complete(chapter_results):
    errata = chapter_results("perturbators")["errata"]
    ids = [e["id"] for e in errata]
    assert len(ids) == len(set(ids))
    assert "eq-6-3-parentheses" in ids and "sec-7-6-crest-displacement" in ids
    for e in errata:
        assert set(e) == {"id", "location", "printed", "used", "evidence"}
        assert all(isinstance(v, str) and v for v in e.values())


def test_lateral_adds_no_passive_contribution(chapter_results):
    lat = chapter_results("perturbators")["lateral"]
    assert lat["m11"] == 0.0 and lat["k11"] == 0.0
    assert lat["m11_rider_bicycle"] == pytest.approx(80 * 1.2**2)  # m h^2 of the rider and bicycle
    assert lat["k11_rider_bicycle"] == pytest.approx(-80 * 9.81 * 1.2)
