"""Checks of results/model_adequacy.json written by notebooks/09_model_adequacy.md (run 105's adequacy).

They check that the chapter recorded every check and candidate structure consistently; the
findings (which checks run 105 fails) are reported in the chapter as found, not asserted here."""
import math

import pytest

from bikeid_core.ident import adequacy
from bikeid_core.ident.quality import CHECK_FLAGS
from bikeid_core.models.rider import FOUR_GAINS


def _results(chapter_results):
    r = chapter_results("model_adequacy")
    if "missing_runs" in r:
        pytest.skip("run 105 missing: the chapter is empty")
    return r


def test_every_check_recorded_with_its_verdict_and_flag(chapter_results):
    r = _results(chapter_results)
    assert set(r["checks"]) == set(adequacy.CHECKS)
    for name, c in r["checks"].items():
        assert c["passed"] == (c["statistic"] <= c["threshold"])
        assert (CHECK_FLAGS[name] in r["flags"]) or c["passed"]
    assert r["checks"]["halves"]["threshold"] == adequacy.HALVES_MAX_Z
    assert set(r["checks"]["halves"]["z"]) == set(FOUR_GAINS)


def test_candidate_structures_aic_bic_and_selection(chapter_results):
    r = _results(chapter_results)
    s = r["structures"]
    assert set(s) == set(adequacy.CANDIDATES)
    n = None
    for name, c in s.items():
        assert c["k"] == len(FOUR_GAINS) + len(adequacy.CANDIDATES[name])
        assert set(c["values"]) == set(FOUR_GAINS) | set(adequacy.CANDIDATES[name])
        # AIC and BIC share N ln det Sigma: their difference is k (ln N - 2), the same N for all
        n_c = math.exp((c["bic"] - c["aic"]) / c["k"] + 2.0)
        n = n_c if n is None else n
        assert n_c == pytest.approx(n, rel=1e-9)
    assert r["selected"]["aic"] == min(s, key=lambda k: s[k]["aic"])
    assert r["selected"]["bic"] == min(s, key=lambda k: s[k]["bic"])
    assert r["selected"]["cv"] == max(s, key=lambda k: s[k]["cv_vaf"])
    fixed = s["fixed rider (eq 2-17, no delay)"]["values"]
    assert all(fixed[g] == pytest.approx(r["gains"][g], rel=1e-5) for g in FOUR_GAINS)
