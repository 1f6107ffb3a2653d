"""Tests of bikeid_core.errata: every check runs and gives its expected status."""
import json
import re

import pytest

from bikeid_core import config
from bikeid_core.data.registry import available_runs
from bikeid_core import errata
from bikeid_core.errata import ERRATA, Evidence, check, check_all, erratum

#: Expected status of every registered check: True = confirmed erratum, False = dismissed candidate.
EXPECTED = {
    "eq-2-17-missing-s": True,
    "eq-2-17-zeta": True,
    "eq-2-17-critically-damped": True,
    "fig-2-2-unit": True,
    "eq-2-12-selector": True,
    "davis-matrices-digits": True,
    "tiny-delay-instability": True,
    "sec-4-3-1-state-count": False,
    "sec-4-3-1-real-part": True,
    "sec-4-2-speed-3-1": True,
    "figs-4-2-to-4-5-roll-symbol": True,
    "sec-4-2-1-noncausal-fir": True,
    "sec-4-2-1-butterworth-order": True,
    "sec-4-2-1-fir-length": False,
    "eq-2-17-zeta-fit": True,
    "table-4-1-failing-steps": True,
    "delay-destabilises": True,
    "eq-4-24-missing-1-over-N": True,
    "eq-D-20-transpose": True,
    "eq-D-4-factor-n": True,
    "eq-5-6-N-T-fs": True,
    "sec-5-9-delta-t": True,
    "eq-5-10-frequencies": True,
    "sec-5-5-4-torque-unit": True,
    "table-5-2-caption": True,
    "sec-5-8-accuracy-range": True,
    "table-5-1-caption": True,
    "sec-5-8-angles": False,
    "sec-5-7-sem-percent": False,
    "eq-5-3-weight": True,
    "eq-5-2-single-period": True,
    "eq-5-5-normalisation": True,
    "sec-5-7-offdiagonal": True,
    "app-b-sampling-rate": True,
    "app-b-6-predictable": True,
    "sec-5-4-nyquist-rule": False,
    "fig-5-5-caption-u": True,
    "eq-6-3-parentheses": True,
    "eq-6-10-tmt-notation": True,
    "eq-6-21-6-22-theta-for-phi": True,
    "sec-6-1-2-com-height": True,
    "sec-6-1-2-inertia-missing-m": True,
    "sec-6-1-2-swing-k11": True,
    "fig-6-3-zero-gain-band": True,
    "sec-6-2-2-slider-force": True,
    "sec-6-3-2-lateral-displacement": True,
    "sec-6-5-2-swing-angle": True,
    "sec-6-5-2-slider-deviation": True,
    "sec-7-6-crest-displacement": True,
    "eq-8-3-transposes": True,
    "sec-7-2-integral-sign": True,
    "sec-7-3-reduction-counts": False,
    "eq-a2-sign": True,
    "table-a3-stratos-digits": True,
    "eq-a14-digits": True,
    "eq-a15-dc-gains": True,
    "fig-a4-reference": True,
    "table-a3-caption-year": True,
    "dof-reduction": True,
    "eq-a21-gain": True,
    "lqr-gains-high": True,
    "eq-c-coordinates": True,
    "fig-c2-coupling-sign": True,
    "c2-steer-torque": True,
    "c-tu-force": True,
    "eq-e1-tau-ac": True,
    "e1-vision-mode": True,
    "table-4-1-vs-paper-7.4": True,
    "table-4-1-vs-paper-4.3": True,
    "table-4-1-vs-paper-3.2": False,
}

#: Chapters with a results file (team brief); other results files are covered by the glob test below.
CHAPTERS = ["system_description", "experimental_data", "fir_identification", "parametric_fitting",
            "experiment_design", "perturbators", "lunteren_stassen", "covariance"]


def _have_105():
    return 105 in available_runs()


def test_expected_covers_registry():
    assert set(EXPECTED) == set(ERRATA), (sorted(set(ERRATA) - set(EXPECTED)), sorted(set(EXPECTED) - set(ERRATA)))


@pytest.mark.parametrize("eid", list(EXPECTED))
def test_check_status(eid):
    e = ERRATA[eid]
    if e.needs_data and not _have_105() and not config.require_data():
        ev = check(eid)
        assert ev.status == "not checked" and "run 105" in ev.summary
        pytest.skip("run 105 missing")
    ev = check(eid)
    assert isinstance(ev, Evidence)
    assert ev.confirmed is EXPECTED[eid], ev.summary
    assert ev.summary and isinstance(ev.numbers, dict)
    json.dumps(ev.numbers)  # serialisable


def test_registry_fields():
    for eid, e in ERRATA.items():
        assert e.id == eid
        assert e.location and e.printed and e.used and e.chapter


def test_unknown_id():
    with pytest.raises(ValueError, match="unknown erratum id 'no-such'"):
        check("no-such")


def test_duplicate_id():
    with pytest.raises(ValueError, match="already registered"):
        @erratum(id="eq-5-6-N-T-fs", location="x", printed="x", used="x", chapter="x")
        def _dup():
            return Evidence(True, "x")


def test_bad_return_type():
    @erratum(id="_bad_return", location="x", printed="x", used="x", chapter="x")
    def _bad():
        return True

    try:
        with pytest.raises(TypeError, match="expected Evidence"):
            check("_bad_return")
    finally:
        ERRATA.pop("_bad_return")


def test_missing_data_is_not_checked(monkeypatch):
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)

    def _missing(run_id):
        raise FileNotFoundError(f"run {run_id} not found in /nowhere")

    monkeypatch.setattr(errata._inputs, "_run", _missing)
    ev = check("sec-4-2-speed-3-1")
    assert ev.confirmed is None and ev.status == "not checked"
    assert "run 105 missing" in ev.summary and "/nowhere" not in ev.summary   # no machine folder on the page
    # a textual check that uses data only optionally still runs
    assert check("figs-4-2-to-4-5-roll-symbol").confirmed is True
    monkeypatch.setenv("BIKEID_REQUIRE_DATA", "1")
    with pytest.raises(FileNotFoundError):
        check("sec-4-2-speed-3-1")


def test_check_all_without_data():
    table = check_all(include_data=False)
    assert list(table["id"]) == list(ERRATA)
    assert {"id", "location", "printed", "used", "confirmed", "evidence"} <= set(table.columns)
    needs = table["id"].map(lambda k: ERRATA[k].needs_data)
    assert (table.loc[needs, "status"] == "not checked").all()
    assert (table.loc[~needs, "status"] != "not checked").all()
    records = errata.to_records(table)
    json.dumps(records)
    assert errata.status(table)["not checked"] == int(needs.sum())


@pytest.mark.parametrize("chapter", CHAPTERS)
def test_chapter_errata_registered(chapter, chapter_results):
    r = chapter_results(chapter)
    ids = [e["id"] for e in r.get("errata", [])]
    missing = [i for i in ids if i not in ERRATA]
    assert not missing, f"errata of results/{chapter}.json not in bikeid_core.errata: {missing}"


def test_all_result_files_errata_registered():
    missing = {}
    for path in sorted(config.results_dir().glob("*.json")):
        if path.stem in ("errata",) or path.stem.startswith("_"):
            continue
        try:
            r = json.loads(path.read_text())
        except json.JSONDecodeError:
            continue
        ids = [e.get("id") for e in r.get("errata", []) if isinstance(e, dict)] if isinstance(r, dict) else []
        bad = [i for i in ids if i not in ERRATA]
        if bad:
            missing[path.stem] = bad
    assert not missing, f"chapter errata not in the registry: {missing}"


def test_errata_results(chapter_results):
    r = chapter_results("errata")
    assert [e["id"] for e in r["errata"]] == list(ERRATA)
    for e in r["errata"]:
        assert set(e) >= {"id", "location", "printed", "used", "confirmed", "evidence"}


# ---------------------------------------------------------------- the errata page (bikeid_core.report.errata)


def test_every_chapter_with_errata_has_a_place_on_the_page():
    from bikeid_core.report import errata as page

    chapters = {e.chapter for e in ERRATA.values()}
    assert chapters <= set(page.grouped_chapters()), sorted(chapters - set(page.grouped_chapters()))
    assert len(page.grouped_chapters()) == len(set(page.grouped_chapters()))


def test_blocks_one_per_record_escaped_and_filtered():
    from bikeid_core.report import errata as page

    records = errata.for_chapter("perturbators") + errata.for_chapter("conclusions")
    html = page.blocks(records, "conclusions")
    ids = re.findall(r'id="erratum-([^"]+)"', html)
    assert ids == [r["id"] for r in records if r["chapter"] == "conclusions"]
    assert html.count('class="bikeid-evidence"') == len(ids)
    assert "<=" not in page.blocks(records)  # printed text such as "2r <= sqrt2 h" is escaped
    assert "&lt;=" in page.blocks(records)
    with pytest.raises(ValueError, match="no errata for chapter"):
        page.blocks(records, "no_such_chapter")


def test_number_tables_have_two_columns():
    from bikeid_core.report import errata as page

    html = page.blocks(errata.for_chapter("perturbators"))
    for row in re.findall(r"<tr>.*?</tr>", html):
        assert len(re.findall(r"<t[hd]>", row)) == 2


def test_overview_and_missing_note(monkeypatch):
    from bikeid_core.report import errata as page

    table = check_all(include_data=False)
    ov = page.overview(table)
    assert list(ov.columns) == ["confirmed", "dismissed", "not checked"]
    assert int(ov.to_numpy().sum()) == len(table)
    assert list(ov.index)[:2] == ["system_description", "fir_identification"]
    note = page.missing_data_note(table)
    if (table["status"] == "not checked").any():
        assert note.count('class="admonition warning"') == 1 and ":::" not in note
    table.loc[:, "status"] = "confirmed"
    assert page.missing_data_note(table) == ""


def test_perturbator_notebook_builds_no_erratum_dicts():
    """The registry is the only place an erratum is written: the chapters ask for_chapter()."""
    for name in ("06_perturbators.md", "errata.md"):
        src = (config.repo_root() / "notebooks" / name).read_text()
        assert '"evidence"' not in src and "errata.append" not in src and "errata +=" not in src, name
    assert 'errata.for_chapter("perturbators")' in (config.repo_root() / "notebooks" / "06_perturbators.md").read_text()
