"""What the bad-input sweep of issue 25 found, each refused or handled (the orphaned workers are
tests/cli/test_stopping.py, the v7.3 messages tests/cli/test_edges.py).

* a pull force in the wrong unit (1000 times too large) or with one absurd sample: refused with
  its magnitude, before any identification;
* ``export --force`` onto its own table leaves the user's description and bicycle file alone;
  ``export`` creates its output folder (and removes it again when the export fails);
* ``--free k_phi_p,k_phi_p`` is refused;
* the record names a FIR window only for the method that has one;
* ``Identification.closed_loop(outputs="phi")``: one output;
* a time column that is not increasing is reported without numpy reprs.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.io

from bikeid_core import cli, config
from bikeid_core.data import table
from bikeid_core.data.loader import Run, RunFileError
from bikeid_core.data.preprocess import MAX_PULL_FORCE, check_pull_force, preprocess
from bikeid_core.ident import pipeline, synthetic

MAT105 = config.run105_dir() / "00105.mat"
BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


@pytest.fixture(scope="module")
def raw105():
    raw = scipy.io.loadmat(MAT105)
    return {k: v for k, v in raw.items() if not k.startswith("__")}


@pytest.fixture(scope="module")
def sim_run():
    return synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0)


def _mat(tmp_path, raw, name, **changes):
    path = tmp_path / name
    scipy.io.savemat(path, {**raw, **changes})
    return path


def test_force_in_millinewtons_is_refused_with_its_magnitude(tmp_path, raw105, capsys):
    path = _mat(tmp_path, raw105, "milli.mat", PullForce=raw105["PullForce"] * 1000.0)
    assert cli.main(["identify", str(path), "--out", str(tmp_path / "out"), "--n-boot", "0"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "PullForce reaches 2.717e+05 N" in err and "in mN" in err
    assert f"exceed {MAX_PULL_FORCE:g} N" in err and "pulse near the start" not in err
    assert err.count(str(path)) == 1   # the file is named once
    assert not (tmp_path / "out").exists()


def test_one_absurd_force_sample_is_named(tmp_path, raw105, capsys):
    w = raw105["PullForce"].astype(float).copy()
    w.flat[5000] = 1e300
    path = _mat(tmp_path, raw105, "absurd.mat", PullForce=w)
    assert cli.main(["identify", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "PullForce reaches 1e+300 N at sample 5000 (t = 25.00 s)" in err and "1 sample(s)" in err
    assert "corrupt sample" in err


def test_force_that_is_not_a_pulse_train_is_refused():
    n = 6000
    w = np.full(n, 80.0)   # an offset above the pulse threshold (50 N)
    w[3000:3030] = 250.0
    with pytest.raises(RunFileError, match=r"100\.0 % of the PullForce samples exceed the pulse threshold 50 N"):
        preprocess(Run.from_arrays(w))
    ok = np.zeros(n)
    ok[3000:3030] = 250.0
    check_pull_force(Run.from_arrays(ok), ok, 50.0)   # a pulse train passes


def test_export_force_onto_its_own_table_keeps_the_users_files(tmp_path, capsys):
    ride = tmp_path / "ride.csv"
    assert cli.main(["export", str(MAT105), "-o", str(ride)]) == 0
    toml = ride.with_suffix(".toml")
    mine = toml.read_text().replace('ride_bicycle.txt', 'mine_bicycle.txt') + "# my notes on this ride\n"
    assert mine != toml.read_text() + "# my notes on this ride\n"
    toml.write_text(mine)
    (tmp_path / "ride_bicycle.txt").rename(tmp_path / "mine_bicycle.txt")
    capsys.readouterr()
    assert cli.main(["export", str(ride), "-o", str(ride), "--force"]) == 1
    err = capsys.readouterr().err
    assert "is the run being exported" in err and "--force never replaces an input" in err
    assert toml.read_text() == mine and not (tmp_path / "ride_bicycle.txt").exists()
    # onto its description by another table name (ride.parquet -> ride.toml), and onto its bicycle file
    assert cli.main(["export", str(ride), "-o", str(tmp_path / "ride.parquet"), "--force"]) == 1
    assert "is the description of the run being exported" in capsys.readouterr().err
    assert cli.main(["export", str(ride), "-o", str(tmp_path / "mine.parquet"), "--force"]) == 1
    assert "(the export's bicycle file) is the bicycle file of the run being exported" in capsys.readouterr().err
    assert toml.read_text() == mine and not (tmp_path / "mine.parquet").exists()


def test_export_creates_its_output_folder(tmp_path, capsys):
    out = tmp_path / "new" / "deeper" / "ride.csv"
    assert cli.main(["export", str(MAT105), "-o", str(out)]) == 0
    assert out.is_file() and out.with_suffix(".toml").is_file()
    # a failing export leaves no folder behind
    bad = tmp_path / "other" / "ride.csv"
    assert cli.main(["export", str(MAT105), "-o", str(bad), "--rate", "5000"]) == 1
    assert "sample_rate must be in 50-2000 Hz" in capsys.readouterr().err
    assert not (tmp_path / "other").exists()


def test_repeated_free_gain_is_refused(tmp_path, capsys, sim_run):
    path = synthetic.write_run(sim_run, tmp_path / "sim.mat")
    assert cli.main(["identify", str(path), "--free", "k_phi_p,k_phi_p", "--out", str(tmp_path)]) == 1
    assert "name each gain once; repeated: k_phi_p" in capsys.readouterr().err
    with pytest.raises(ValueError, match="repeated: k_phi_d"):
        pipeline.identify(sim_run, model=("k_phi_d", "k_phi_p", "k_phi_d"))


@pytest.mark.parametrize("method", ["direct", "two-stage"])
def test_fir_window_recorded_only_for_the_method_that_has_one(sim_run, method):
    res = pipeline.identify(sim_run, method=method, model=tuple(BENCH), n_boot=0, n_starts=1,
                            fir_window="auto", keep_traces=False)
    settings = json.loads(json.dumps(res.to_dict()))["settings"]
    assert ("fir_window" in settings) is (method == "two-stage")
    if method == "two-stage":
        assert settings["fir_window"] == "auto"


def test_closed_loop_with_one_output_name(sim_run):
    res = pipeline.identify(sim_run, model=tuple(BENCH), n_boot=0, n_starts=1, keep_traces=False)
    G = res.closed_loop(outputs="phi")
    assert G.noutputs == 1 and G.output_labels == ["phi"]
    assert res.closed_loop().noutputs == 2
    with pytest.raises(ValueError, match=r"outputs must be one or more of phi, delta, T_delta_u, got 'roll'$"):
        res.closed_loop(outputs="roll")


def test_time_column_error_has_no_numpy_repr(tmp_path, sim_run):
    paths = table.export_run(sim_run, tmp_path / "ride.csv", time_column="time [s]")
    import pandas as pd

    df = pd.read_csv(paths["table"])
    df.loc[7, "time [s]"] = df.loc[6, "time [s]"]
    df.to_csv(paths["table"], index=False)
    with pytest.raises(RunFileError, match=r"is not increasing \(row 7: 0\.03 s -> 0\.03 s\)") as info:
        table.load_any(paths["table"])
    assert "np." not in str(info.value) and "float64" not in str(info.value)
