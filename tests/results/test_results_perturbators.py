"""Checks of results/perturbators.json written by notebooks/06_perturbators.md."""
import pytest

from bikeid_core import errata
from bikeid_core.thesis import printed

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
    for name, ref in printed.PASSIVE_6.items():
        assert r[name]["m11"] == pytest.approx(ref["m11"], abs=0.005)
        assert r[name]["k11"] == pytest.approx(ref["k11"], rel=2e-3)  # swing: 0.12 % off (erratum)
    assert r["rope"]["m11"] == 0.0 and r["rope"]["k11"] == 0.0


def test_table_6_1_in_size(chapter_results):
    """Peaks depend on the multisine's phases: agreement in size (factor 2), not to the digit."""
    r = chapter_results("perturbators")
    for name in DESIGNS:
        for key, ref in printed.TABLE_6_1[name].items():
            assert 0.5 < r[name][key] / ref < 2.0, (name, key, r[name][key], ref)
    # phase independent: max |f_u| = max |w| / h
    assert r["lateral"]["max_force"] == pytest.approx(printed.TABLE_6_1["lateral"]["max_force"], rel=1e-3)
    assert r["lateral"]["max_force"] == pytest.approx(
        r["multisine"]["max_abs"] / printed.PERTURBATOR_EXAMPLES["lateral"]["h"], rel=1e-9)


def test_zero_gain_minimum(chapter_results):
    r = chapter_results("perturbators")
    assert r["zero_gain_min_hz"] == pytest.approx(printed.ZERO_GAIN_MIN_HZ, abs=0.01)
    assert r["zero_gain_min_hz"] > 0.2


def test_scores_match_table_6_2(chapter_results):
    r = chapter_results("perturbators")
    for name, ref in printed.TABLE_6_2_SCORES.items():
        assert r["scores"][name] == pytest.approx(ref, abs=1e-9)


def test_crest_on_u_reduces_peak_like_thesis(chapter_results):
    c = chapter_results("perturbators")["crest_on_u"]
    assert c["max_u_u_crested"] < c["max_u_w_crested"]
    # thesis section 7-6: "around 15 %"
    assert 0.05 < c["reduction"] < 0.30
    assert abs(c["reduction"] - printed.CREST_7_6["reduction"]) < 0.1


def test_errata_are_the_registry_items(chapter_results):
    """The chapter's errata are the registry's perturbator items (the notebook writes none of its own)."""
    entries = chapter_results("perturbators")["errata"]
    registered = [e for e in errata.ERRATA.values() if e.chapter == "perturbators"]
    assert [e["id"] for e in entries] == [e.id for e in registered]
    for rec, reg in zip(entries, registered):
        assert (rec["location"], rec["printed"], rec["used"]) == (reg.location, reg.printed, reg.used)
        assert rec["status"] == "confirmed" and rec["evidence"]


def test_lateral_adds_no_passive_contribution(chapter_results):
    lat = chapter_results("perturbators")["lateral"]
    assert lat["m11"] == 0.0 and lat["k11"] == 0.0
    ex = printed.PERTURBATOR_EXAMPLES["lateral"]
    assert lat["m11_rider_bicycle"] == pytest.approx(ex["m"] * ex["h"] ** 2)  # m h^2 of the rider and bicycle
    assert lat["k11_rider_bicycle"] == pytest.approx(-ex["m"] * ex["g"] * ex["h"])
