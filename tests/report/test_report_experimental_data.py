"""Tests of bikeid_core.report.experimental_data (chapter 3 tables and prose values)."""
import numpy as np
import pytest

from bikeid_core.report.missing import note, run_or_missing

from bikeid_core import config
from bikeid_core.data import loader, registry
from bikeid_core.data.loader import Run
from bikeid_core.models import external, whipple
from bikeid_core.report import experimental_data as report
from bikeid_core.report.missing import Unavailable
from bikeid_core.report.system_description import matrices_vs_reference
from bikeid_core.thesis import printed

PAR_105 = {"w": 1.07592990113, "c": 0.0717614614396, "lam": 0.350468370354}


@pytest.fixture
def run105():
    try:
        return loader.load_run(105)
    except FileNotFoundError:
        if config.require_data():
            raise
        pytest.skip("run 105 not available")


def test_missing_note_names_runs_and_remedy():
    html = note([280, 282], "Only run 105 is shown.").data
    assert 'class="admonition warning"' in html and "Not found: 280, 282." in html
    assert "Only run 105 is shown." in html and "make data" in html and "BIKEID_DATA_DIR" in html
    assert ":::" not in html
    assert note([], "x") is None


def test_chapter_runs_with_an_empty_data_folder(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_DATA_DIR", str(tmp_path))
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)
    runs = run_or_missing(None)
    run105, missing = runs[105], runs.missing
    assert runs == {} and missing == [105, 280, 282, 285] and isinstance(run105, Unavailable)
    assert "Not found: 105, 280, 282, 285." in note(runs, "x").data
    with pytest.raises(KeyError):
        runs[999]
    assert set(report.run_prose(run105).values()) == {"n/a"}
    assert set(report.force_map_prose(run105).values()) == {"n/a"}
    assert set(report.matrix_prose(matrices_vs_reference({})).values()) == {"n/a"}
    # where it looked, named by the setting: the page never shows the building machine's folders
    text = note(missing, "x").data
    assert "Looked in <code>the folder named by BIKEID_DATA_DIR</code>" in text
    assert str(tmp_path) not in text
    monkeypatch.setenv("BIKEID_REQUIRE_DATA", "1")
    with pytest.raises(FileNotFoundError, match="00105.mat"):
        run_or_missing(None)
    with pytest.raises(FileNotFoundError, match="00105.mat"):
        run_or_missing(105)
    monkeypatch.delenv("BIKEID_REQUIRE_DATA")
    assert isinstance(run_or_missing(105), Unavailable)


def test_runs_table_and_metadata_synthetic():
    run = Run.from_arrays(np.zeros(400), run_id=105)
    t = report.runs_table({105: run})
    assert list(t.index) == [r.run_id for r in registry.REGISTRY]
    assert bool(t.loc[105, "found"]) and not bool(t.loc[280, "found"])
    assert t.loc[105, "v thesis (m/s)"] == printed.TABLE_3_2[105]["speed"]
    run = Run.from_arrays(np.zeros(400), run_id=105, parameters=whipple.benchmark_parameters())
    md = report.chapter_results({105: run}, [], {105: whipple.thesis_model()},
                                matrices_vs_reference({"run 105": whipple.thesis_model()}))["105"]
    assert md["n_samples"] == 400 and md["datetime"] == run.datetime.isoformat()
    assert md["matrices_max_rel_diff_percent"] == 0.0 and md["nan_repaired"] == {}
    prose = report.matrix_prose(matrices_vs_reference({"run 105": whipple.thesis_model()}))
    assert prose == {"rel_max": "0.0000", "rel_argmax": "M[phi,phi]",
                     "M00": f"{printed.MATRICES_3_1_2['M'][0, 0]:.4f}"}


def test_force_map_table_rows():
    t = report.force_map_table({"run 105": PAR_105})
    assert list(t.index) == ["run 105", "thesis eq 3-1 (Autolev)"]
    np.testing.assert_allclose(t.loc["run 105", ["H_phi (m)", "H_delta (m)"]].to_numpy(float),
                               external.lateral_force_map(PAR_105))
    assert t.loc["run 105", "x for printed H_delta (m)"] == pytest.approx(
        external.rope_x_for_steer_entry(PAR_105, printed.H_FW_EQ_3_1[1]))
    assert t.loc["thesis eq 3-1 (Autolev)", "H_delta (m)"] == printed.H_FW_EQ_3_1[1]
    assert np.isnan(t.loc["thesis eq 3-1 (Autolev)", "x for printed H_delta (m)"])
    assert len(report.force_map_table({"a": PAR_105}, include_autolev=False)) == 1


def test_run105_tables_and_prose(run105):
    t = report.runs_table({105: run105})
    assert t.loc[105, "mean v (m/s)"] == pytest.approx(printed.TABLE_3_2[105]["speed"], abs=0.05)
    md = report.chapter_results({105: run105}, [], {105: whipple.thesis_model()},
                                matrices_vs_reference({"run 105": whipple.thesis_model()}))["105"]
    assert md["nan_repaired"] == {"SteerRate": 17}
    prose = report.run_prose(run105)
    assert prose["n_samples"] == "11938" and prose["n_nan_steer_rate"] == "17"
    assert float(prose["mean_speed"]) == pytest.approx(run105.mean_speed, abs=5e-4)
    fm = report.force_map_prose(run105)
    assert float(fm["x_printed"]) == pytest.approx(external.ROPE_POINT[0], abs=1e-3)
