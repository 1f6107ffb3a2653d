"""results/your_bicycle.json, written by notebooks/your_bicycle.md: a table gives the gains of its
.mat, another rate and other names give them within 2 %, python-control gets the identified loop."""
import pytest

from bikeid_core.ident import pipeline


@pytest.fixture
def res(chapter_results):
    return chapter_results("your_bicycle")


def test_table_gives_the_gains_of_the_mat(res):
    for k, d in res["rel_difference"]["table_200"].items():
        assert abs(d) <= 1e-6, k
    assert res["H_fw"]["table_200"] == pytest.approx(res["H_fw"]["mat"], rel=1e-14)


def test_logger_at_1000_hz_in_degrees_gives_the_same_gains(res):
    assert res["source_fs"]["table_1000"] == 1000.0
    for k, d in res["rel_difference"]["table_1000"].items():
        assert abs(d) <= 0.02, k


def test_python_control_loop_has_the_identified_poles(res):
    assert res["poles_max_difference"] <= 1e-9
    assert res["schema_version"] == pipeline.SCHEMA_VERSION


def test_margins_bound_the_stable_band(res):
    m = res["margins"]
    lo, hi = m["lower_gain_margin"], m["upper_gain_margin"]
    assert 0 < lo < 1 < hi and m["open_loop_unstable"] >= 1
    for factor, max_real in m["check"].items():
        inside = lo < float(factor) < hi
        assert (max_real < 0) == inside, factor
