"""data.published: the 2013 paper's identified gains, read back exactly and checked."""
import csv

import pytest

from bikeid_core.data import published


def test_published_table_read_back_exactly():
    table = published.read_schwab2013()
    with open(published.schwab2013_path(), newline="") as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == published.SCHWAB2013_COLUMNS
    assert len(table) == len(rows) - 1 == 15
    for (_, r), raw in zip(table.iterrows(), rows[1:]):
        assert int(r["run"]) == int(raw[0])
        assert [float(r[c]) for c in published.SCHWAB2013_COLUMNS[1:]] == [float(x) for x in raw[1:]]
    assert table["speed_group"].value_counts().to_dict() == {v: 3 for v in published.SCHWAB2013_SPEEDS}


def test_published_reader_refuses_bad_files(tmp_path):
    text = published.schwab2013_path().read_text()
    bad = tmp_path / "x.csv"
    bad.write_text(text.replace("k_phi_p", "kpp"))
    with pytest.raises(ValueError, match="header"):
        published.read_schwab2013(bad, verify=False)
    bad.write_text("\n".join(text.splitlines()[:-1]))
    with pytest.raises(ValueError, match="15 data rows"):
        published.read_schwab2013(bad, verify=False)
    bad.write_text(text.replace("617.10", "nan"))
    with pytest.raises(ValueError, match="non-finite"):
        published.read_schwab2013(bad, verify=False)
    with pytest.raises(ValueError, match="sha256"):
        published.read_schwab2013(bad)
