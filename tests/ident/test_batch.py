"""Batches: one row per item, failures recorded, any executor (including dask.distributed)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from bikeid_core.ident import synthetic
from bikeid_core.ident import batch
from bikeid_core.models.rider import GAIN_NAMES

TRUE = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
FAST = {"method": "two-stage", "model": tuple(TRUE), "n_boot": 0, "n_starts": 1}   # a fixed structure: one quick fit


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Two good synthetic runs and two corrupt files."""
    d = tmp_path_factory.mktemp("runs")
    for seed in (1, 2):
        run = synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.0, duration=14.0, seed=seed)
        synthetic.write_run(run, d / f"good_{seed}.mat")
    (d / "text.mat").write_text("not a MATLAB file\n")
    (d / "truncated.mat").write_bytes((d / "good_1.mat").read_bytes()[:3000])
    (d / "notes.txt").write_text("ignored: not a .mat file\n")
    return d


def test_expand_items(folder, tmp_path):
    files = batch.expand_items([folder])
    assert [p.name for p in files] == ["good_1.mat", "good_2.mat", "text.mat", "truncated.mat"]
    assert batch.expand_items([folder / "text.mat", folder]) [0].name == "text.mat"
    with pytest.raises(ValueError, match="holds no .mat file"):
        batch.expand_items([tmp_path])
    with pytest.raises(FileNotFoundError):
        batch.expand_items([tmp_path / "missing.mat"])


def test_serial_batch_records_failures_and_goes_on(folder):
    table = batch.identify_many(batch.expand_items([folder]), progress=False, **FAST)
    assert list(table.columns) == list(batch.COLUMNS)
    assert table["status"].tolist() == ["ok", "ok", "failed", "failed"]
    ok = table[table.status == "ok"]
    assert set(GAIN_NAMES) <= set(table.columns) and f"se_{GAIN_NAMES[0]}" in table.columns
    for name, value in TRUE.items():
        np.testing.assert_allclose(ok[name], value, rtol=0.05)      # benchmark bicycle: FIR bias < 5 %
    assert (ok["k_phi_i"] == 0.0).all() and ok["se_jac_k_phi_i"].isna().all()
    assert "Error: " in table.loc[2, "error"] and "text.mat" in table.loc[2, "error"]   # "<type>: <message>"
    assert table["run_id"].tolist()[:2] == [0, 0] and table["run_id"].isna().tolist()[2:] == [True, True]
    # each run's quality verdict: these 14 s runs hold a single pull-force pulse
    assert ok["quality"].str.contains("few_pulses").all() and table["quality"].isna().tolist()[2:] == [True, True]
    assert (table["method"] == "two-stage").all()


def test_any_executor_gives_the_same_rows(folder):
    files = batch.expand_items([folder])
    serial = batch.identify_many(files, progress=False, **FAST)
    with ThreadPoolExecutor(2) as ex:
        threaded = batch.identify_many(files, executor=ex, progress=False, **FAST)
    cols = ["file", "status", *GAIN_NAMES]
    assert threaded[cols].equals(serial[cols])


def test_dask_distributed_executor(folder):
    distributed = pytest.importorskip("distributed")
    files = batch.expand_items([folder])[1:3]          # one good, one corrupt
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        table = batch.identify_many(files, executor=client.get_executor(), progress=False, **FAST)
    assert table["status"].tolist() == ["ok", "failed"]
    serial = batch.identify_many(files[:1], progress=False, **FAST)
    assert table.loc[0, "k_phi_d"] == serial.loc[0, "k_phi_d"]


def test_progress_bar_and_process_pool(folder, capsys):
    files = batch.expand_items([folder])[2:]             # the corrupt ones: quick
    table = batch.identify_many(files, jobs=2, progress=True, **FAST)
    assert table["status"].tolist() == ["failed", "failed"]
    assert "2/2" in capsys.readouterr().err
