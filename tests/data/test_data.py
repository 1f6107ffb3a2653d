"""Tests of bikeid_core.data: registry, loading and validation of bad input, pre-processing, fetch."""
import csv
import hashlib
import shutil
import tarfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from bikeid_core import config
from bikeid_core.data import fetch, loader, preprocess, registry
from bikeid_core.data.loader import Run, RunFileError
from bikeid_core.models.whipple import PARAMETER_NAMES, benchmark_parameters
from bikeid_core.thesis import printed

SHA_105 = "5c8ec39659e72fe96297a16a00289db08b40d2fe4be3f1a45c759764815c205f"


def _export(path, n=3000, run_id=105, drop=(), nan_in=None, extra=None):
    """Write a small BicycleDataProcessor-like export and return its path."""
    rng = np.random.default_rng(3)
    w = np.zeros(n)
    w[1500:1530] = -150.0
    sig = {"RollAngle": 0.01 * rng.standard_normal(n),
           "SteerAngle": 0.01 * rng.standard_normal(n),
           "PullForce": w, "ForwardSpeed": 3.0 + 0.01 * rng.standard_normal(n),
           "SteerTorque": rng.standard_normal(n), "RollRate": rng.standard_normal(n),
           "SteerRate": rng.standard_normal(n)}
    meta = dict(RunID=run_id, Rider="Jason", Bicycle="Rigid Rider",
                Maneuver="Track Straight Line With Disturbance",
                Environment="Horse Treadmill", DateTime="24-Feb-2011 18:28:23",
                NISampleRate=200)
    par = benchmark_parameters()
    content = {**sig, **meta, **par, **(extra or {})}
    if nan_in is not None:
        var, idx = nan_in
        content[var] = content[var].copy()
        content[var][idx] = np.nan
    for k in drop:
        content.pop(k)
    scipy.io.savemat(path, content)
    return path


def test_registry_csv_matches_registry_and_table_3_2():
    rows = list(csv.DictReader(open(config.repo_root() / "data" / "registry.csv")))
    assert [int(r["run_id"]) for r in rows] == [i.run_id for i in registry.REGISTRY]
    for r, info in zip(rows, registry.REGISTRY):
        thesis = printed.TABLE_3_2[info.run_id]
        assert r["filename"] == info.filename
        assert r["rider"] == thesis["rider"] and r["task"] == thesis["task"]
        assert float(r["speed"]) == thesis["speed"] and float(r["duration"]) == thesis["duration"]
        assert r["datetime"] == thesis["datetime"]
        assert (r["sha256"] or None) == info.sha256
    assert registry.registry_entry(105).sha256 == SHA_105


def test_run_105_ships_with_the_package():
    # one copy in git, data/00105.mat; the wheel carries it in the package's shipped/ folder
    path = config.run105_dir() / "00105.mat"
    assert path == config.repo_root() / "data" / "00105.mat"
    assert path.is_file() and not path.is_symlink() and registry.sha256(path) == SHA_105
    assert registry.registry_entry(105).shipped and registry.run_path(105) == path


def test_default_locations_without_setting(monkeypatch):
    """BIKEID_DATA_DIR unset: run 105 from the package's data, the others from data/cache/."""
    monkeypatch.delenv("BIKEID_DATA_DIR", raising=False)
    root = config.repo_root()
    assert registry.run_path(105) == config.run105_dir() / "00105.mat"
    assert registry.run_path(280) == root / "data" / "cache" / "00280.mat"
    assert 105 in registry.available_runs()
    assert loader.load_run(105).path == config.run105_dir() / "00105.mat"


def test_setting_is_the_only_folder_searched(tmp_path, monkeypatch):
    """BIKEID_DATA_DIR set to an empty folder: no run at all (the no-data book)."""
    monkeypatch.setenv("BIKEID_DATA_DIR", str(tmp_path))
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)
    assert registry.available_runs() == []
    runs, missing = loader.load_runs()
    assert runs == {} and missing == [105, 280, 282, 285]


def test_data_dir_setting_naming_a_file(tmp_path, monkeypatch):
    f = tmp_path / "file.txt"
    f.write_text("x")
    monkeypatch.setenv("BIKEID_DATA_DIR", str(f))
    with pytest.raises(NotADirectoryError, match="BIKEID_DATA_DIR=.*names a file, not a folder"):
        registry.run_path(105)


def test_results_dir_setting_naming_a_file(tmp_path, monkeypatch):
    f = tmp_path / "results.json"
    f.write_text("{}")
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(f))
    with pytest.raises(NotADirectoryError, match="BIKEID_RESULTS_DIR=.*names a file"):
        config.results_dir()


@pytest.mark.parametrize("bad", ["abc", 105.9, None, [105], True])
def test_run_id_that_is_not_an_integer(bad):
    with pytest.raises(TypeError, match="run_id must be an integer"):
        loader.load_run(bad)


def test_unknown_run_is_a_clear_error():
    with pytest.raises(ValueError, match="not in the registry"):
        registry.registry_entry(999)


def test_missing_file_says_where_and_how(tmp_path):
    with pytest.raises(FileNotFoundError) as exc:
        loader.load_run(105, data_dir=tmp_path)
    msg = str(exc.value)
    assert str(tmp_path / "00105.mat") in msg
    assert "BIKEID_DATA_DIR" in msg and "make data" in msg


def test_data_dir_setting_is_used(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_DATA_DIR", str(tmp_path))
    assert registry.run_path(105) == tmp_path.resolve() / "00105.mat"
    assert registry.available_runs() == []
    _export(tmp_path / "00280.mat", run_id=280)
    assert registry.available_runs() == [280]


def test_checksum_mismatch(tmp_path):
    _export(tmp_path / "00105.mat")
    with pytest.raises(ValueError, match="checksum mismatch"):
        loader.load_run(105, data_dir=tmp_path)
    run = loader.load_run(105, data_dir=tmp_path, verify=False)  # opt out works
    assert run.run_id == 105


def test_truncated_file(tmp_path):
    p = _export(tmp_path / "x.mat")
    blob = p.read_bytes()
    p.write_bytes(blob[: len(blob) // 3])
    with pytest.raises(ValueError, match="not a readable MATLAB file"):
        loader.load_file(p)


def test_corrupt_file(tmp_path):
    p = tmp_path / "x.mat"
    p.write_bytes(b"this is not a mat file at all" * 10)
    with pytest.raises(ValueError, match="not a readable MATLAB file"):
        loader.load_file(p)


@pytest.mark.parametrize("var", ["PullForce", "RollAngle", "NISampleRate", "lam"])
def test_missing_variable(tmp_path, var):
    p = _export(tmp_path / "x.mat", drop=(var,))
    with pytest.raises(ValueError, match=f"lacks the required variable.*{var}"):
        loader.load_file(p)


def test_nan_in_required_signal(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("SteerAngle", [10, 11]))
    with pytest.raises(ValueError, match="SteerAngle has 2 non-finite"):
        loader.load_file(p)


def test_nan_in_rate_is_interpolated_and_recorded(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("SteerRate", [0, 20, 21]))
    raw = scipy.io.loadmat(p, squeeze_me=True)["SteerRate"]
    run = loader.load_file(p)
    assert np.all(np.isfinite(run.steer_rate))
    np.testing.assert_array_equal(run.repaired["SteerRate"], [0, 20, 21])
    assert run.steer_rate[20] == pytest.approx((raw[19] * 2 + raw[22]) / 3)
    assert run.steer_rate[0] == raw[1]  # edge: nearest value


def test_too_many_nans_in_rate(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("RollRate", slice(0, 100)))
    with pytest.raises(ValueError, match="RollRate has 100 non-finite"):
        loader.load_file(p)


def test_wrong_run_id(tmp_path):
    _export(tmp_path / "00280.mat", run_id=281)
    with pytest.raises(ValueError, match="RunID 281, expected 280"):
        loader.load_run(280, data_dir=tmp_path)


def test_unequal_lengths(tmp_path):
    p = _export(tmp_path / "x.mat", extra={"SteerAngle": np.zeros(10)})
    with pytest.raises(ValueError, match="SteerAngle has 10 samples"):
        loader.load_file(p)


N = 3000
#: Bad inputs that used to be read silently wrong or to crash without naming the culprit:
#: (case, variable override(s), culprit variable, message fragment).
BAD_FILES = [
    ("2-D signal (was flattened)", {"SteerAngle": np.zeros((N, 2))}, "SteerAngle", "SteerAngle must be 1-D"),
    ("complex signal", {"RollAngle": np.zeros(N) + 1e-3j}, "RollAngle", "RollAngle must be real"),
    ("text signal", {"PullForce": "abc"}, "PullForce", "PullForce must be an array of real numbers"),
    ("RunID 105.9 (was read as 105)", {"RunID": 105.9}, "RunID", "RunID must be an integer, got float 105.9"),
    ("RunID as text", {"RunID": "105"}, "RunID", "RunID must be a number, got str '105'"),
    ("RunID as a vector", {"RunID": np.array([105, 106])}, "RunID", "RunID must be a single number"),
    ("sample rate as text", {"NISampleRate": "200"}, "NISampleRate", "NISampleRate must be a number"),
    ("sample rate as a vector", {"NISampleRate": np.array([200.0, 200.0])}, "NISampleRate",
     "NISampleRate must be a single number"),
    ("sample rate not 200 Hz", {"NISampleRate": 100}, "NISampleRate", "refuses \\(does not resample\\)"),
    ("sample rate contradicting NINumSamples and Duration",
     {"NINumSamples": N, "Duration": 2 * N / 200.0}, "NISampleRate", "contradicts NINumSamples"),
    ("signals shorter than Duration (truncated export)", {"Duration": 60.0}, "Duration",
     "the signals last 15 s .* but Duration is 60 s"),
    ("parameter as text", {"lam": "0.35"}, "lam", "lam must be a number, got str '0.35'"),
    ("parameter as a vector", {"mB": np.array([80.0, 85.0])}, "mB", "mB must be a single number"),
    ("parameter NaN", {"mB": np.nan}, "mB", "mB must be finite"),
    ("parameter non-physical", {"mB": -85.0}, "mB", r"'mB' \(mass, kg\) must be in \(0"),
    ("speed below 0.5 m/s", {"ForwardSpeed": np.full(N, 0.2)}, "ForwardSpeed", "below 0.5 m/s"),
    ("speed not in m/s", {"ForwardSpeed": np.full(N, 11.5 * 3.6)}, "ForwardSpeed", "above 20 m/s"),
    ("NaN in a required signal", {"PullForce": np.r_[np.nan, np.zeros(N - 1)]}, "PullForce",
     "PullForce has 1 non-finite"),
    ("inf in a required signal", {"RollAngle": np.r_[np.inf, np.zeros(N - 1)]}, "RollAngle",
     "RollAngle has 1 non-finite"),
    ("angle in degrees / scrambled columns", {"RollAngle": np.full(N, 30.0)}, "RollAngle",
     "RollAngle reaches 30 rad"),
    ("metadata text as a number", {"Rider": 7.0}, "Rider", "Rider must be a single text"),
    ("unreadable date", {"DateTime": "yesterday"}, "DateTime", "DateTime 'yesterday' is not of the form"),
]


@pytest.mark.parametrize("case, override, variable, message", BAD_FILES, ids=[c[0] for c in BAD_FILES])
def test_bad_file_is_a_named_error(tmp_path, case, override, variable, message):
    p = _export(tmp_path / "00105.mat", n=N, extra=override)
    with pytest.raises(RunFileError, match=message) as exc:
        loader.load_file(p)
    assert exc.value.variable == variable
    assert str(p) in str(exc.value)


def test_file_that_is_not_a_run(tmp_path):
    p = tmp_path / "other.mat"
    scipy.io.savemat(p, {"x": np.arange(3.0)})
    with pytest.raises(RunFileError, match="is not a BicycleDataProcessor export of a run"):
        loader.load_file(p)
    (tmp_path / "notes.txt").write_text("a run, honestly")
    with pytest.raises(RunFileError, match="not a readable MATLAB file"):
        loader.load_file(tmp_path / "notes.txt")
    with pytest.raises(RunFileError, match="is a folder"):
        loader.load_file(tmp_path)
    with pytest.raises(TypeError, match="path must be a str or pathlib.Path"):
        loader.load_file(105)


def test_run_without_pulses(tmp_path):
    run = loader.load_file(_export(tmp_path / "x.mat", extra={"PullForce": np.full(N, 3.0)}))
    with pytest.raises(RunFileError, match="no pull-force pulse.*largest \\|w\\| is 3 N") as exc:
        preprocess.preprocess(run)
    assert exc.value.variable == "PullForce"


def test_preprocess_arguments():
    run = Run.from_arrays(np.r_[np.zeros(3000), -200.0 * np.ones(30), np.zeros(3000)])
    with pytest.raises(TypeError, match="run must be a bikeid_core.data.loader.Run"):
        preprocess.preprocess({"pull_force": []})
    with pytest.raises(ValueError, match="threshold must be in"):
        preprocess.preprocess(run, threshold=-1)
    with pytest.raises(TypeError, match="n_drift must be an integer"):
        preprocess.preprocess(run, n_drift=10.5)


def test_results_keys_that_collide():
    from bikeid_core.results import to_jsonable

    with pytest.raises(ValueError, match="results keys .* both become the JSON key '1'"):
        to_jsonable({"runs": {1: 0.5, "1": 0.7}})


def test_load_file_fields(tmp_path):
    p = _export(tmp_path / "00105.mat")
    run = loader.load_file(p, expected_sha256=hashlib.sha256(p.read_bytes()).hexdigest())
    assert run.fs == 200.0 and run.n_samples == 3000
    assert run.t[1] == pytest.approx(0.005)
    assert run.datetime.year == 2011 and run.rider == "Jason"
    assert run.mean_speed == pytest.approx(np.mean(run.forward_speed))
    assert set(run.parameters) == set(PARAMETER_NAMES)


def test_load_runs_missing_and_require_data(tmp_path, monkeypatch):
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)
    runs, missing = loader.load_runs(data_dir=tmp_path)
    assert runs == {} and missing == [105, 280, 282, 285]
    monkeypatch.setenv("BIKEID_REQUIRE_DATA", "1")
    with pytest.raises(FileNotFoundError, match="00105.mat"):
        loader.load_runs(data_dir=tmp_path)
    runs, missing = loader.load_runs([280], data_dir=tmp_path)  # 280 is not required
    assert missing == [280]


def test_preprocess_truncation_and_drift():
    n = 8000
    w = np.zeros(n)
    w[600:630] = -200.0      # first pulse within 1024 samples of the start
    w[7500:7530] = -200.0    # last pulse within 1024 samples of the end
    w[4000:4030] = 180.0
    drift = 0.5 + 1e-3 * np.arange(n)
    roll = np.sin(np.arange(n) / 50.0) + 0.3
    run = Run.from_arrays(w + drift, roll=roll, steer=roll * 2)
    pre = preprocess.preprocess(run)
    # MATLAB: i1 = min(ii) + 100, i2 = max(ii) - 100 (1-based) -> raw[700:7430]
    assert (pre.i_start, pre.i_stop) == (700, 7529 - 100 + 1)
    assert pre.n_samples == pre.i_stop - pre.i_start
    assert abs(pre.roll.mean()) < 1e-12 and abs(pre.steer.mean()) < 1e-12
    # the drift line passes through the window means at the first and last sample
    wk = (w + drift)[700:7430]
    assert pre.drift[0] == pytest.approx(wk[:1024].mean())
    assert pre.drift[1] == pytest.approx(wk[-1025:].mean())
    assert pre.w[0] == pytest.approx(wk[0] - pre.drift[0])
    assert pre.w[-1] == pytest.approx(wk[-1] - pre.drift[1])
    # a linear drift far from the pulses is removed up to the window-offset residue
    assert abs(pre.w[2000]) < 0.6


def test_preprocess_keeps_whole_record_when_pulses_are_inside():
    n = 6000
    w = np.zeros(n)
    w[2000:2030] = 100.0
    pre = preprocess.preprocess(Run.from_arrays(w))
    assert (pre.i_start, pre.i_stop) == (0, n)


def test_preprocess_without_pulses_is_an_error():
    with pytest.raises(RunFileError, match="no pull-force pulse"):
        preprocess.preprocess(Run.from_arrays(np.ones(5000)))


def _archive(tmp_path, files, name="a.tar.gz"):
    """A .tar.gz laid out like the published archive, holding ``files`` (name -> source path)."""
    src = tmp_path / "src" / "rider_id" / "data" / "measurements"
    src.mkdir(parents=True, exist_ok=True)
    for fname, source in files.items():
        shutil.copyfile(source, src / fname)
    archive = tmp_path / name
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(src.parent.parent, arcname="rider_id")
    return archive


@pytest.fixture
def fake_download(tmp_path, monkeypatch):
    """Replace the downloader by a local archive (no network in tests); returns a setter."""
    state = {}

    def download(url, known_hash, folder):
        state["calls"] = state.get("calls", 0) + 1
        return state["archive"]

    monkeypatch.setattr(fetch, "_download", download)

    def use(files):
        state["archive"] = _archive(tmp_path, files, name=f"a{len(state)}.tar.gz")
        return state

    return use


def test_fetch_places_and_verifies_files(tmp_path, fake_download):
    fake_download({"00280.mat": _export(tmp_path / "x280.mat", run_id=280),
                   "00105.mat": config.repo_root() / "data" / "00105.mat"})
    dest = tmp_path / "dest"
    status = fetch.fetch(dest, url="https://example.invalid/a.tar.gz")
    assert status["00280.mat"] == fetch.PLACED and status["00105.mat"] == fetch.PLACED
    assert status["00282.mat"] == fetch.ABSENT
    assert registry.available_runs(dest) == [105, 280]
    assert registry.sha256(dest / "00105.mat") == SHA_105
    assert sorted(p.name for p in dest.iterdir()) == ["00105.mat", "00280.mat", "download"]
    assert list((dest / "download").iterdir()) == []  # the extraction folder is gone


def test_fetch_leaves_a_verified_file_alone(tmp_path, fake_download):
    dest = tmp_path / "dest"
    dest.mkdir()
    shutil.copyfile(config.repo_root() / "data" / "00105.mat", dest / "00105.mat")
    before = (dest / "00105.mat").stat()
    fake_download({"00105.mat": config.repo_root() / "data" / "00105.mat"})
    status = fetch.fetch(dest, url="https://example.invalid/a.tar.gz", force=True)
    assert status["00105.mat"] == fetch.IDENTICAL
    after = (dest / "00105.mat").stat()
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)


def test_fetch_never_replaces_an_edited_file_without_force(tmp_path, fake_download, capsys):
    """A user's edited run (checksum differs) is kept and the command says so; --force replaces it."""
    dest = tmp_path / "dest"
    dest.mkdir()
    mine = _export(dest / "00280.mat", run_id=280, n=2500)
    mine_bytes = mine.read_bytes()
    fake_download({"00280.mat": _export(tmp_path / "pub280.mat", run_id=280)})
    status = fetch.fetch(dest, url="https://example.invalid/a.tar.gz")
    assert status["00280.mat"] == fetch.KEPT and "--force" in fetch.KEPT
    assert mine.read_bytes() == mine_bytes
    assert fetch.main(["--dest", str(dest), "--url", "https://example.invalid/a.tar.gz"]) == 1
    assert "00280.mat: kept: differs from the download; pass --force" in capsys.readouterr().err
    assert mine.read_bytes() == mine_bytes
    status = fetch.fetch(dest, url="https://example.invalid/a.tar.gz", force=True)
    assert status["00280.mat"] == fetch.REPLACED
    assert mine.read_bytes() == (tmp_path / "pub280.mat").read_bytes()


def test_fetch_rejects_a_download_that_fails_its_checksum(tmp_path, fake_download):
    """The bad download is not placed and the file in place is untouched."""
    dest = tmp_path / "dest"
    dest.mkdir()
    (dest / "00105.mat").write_bytes(b"my own file")
    fake_download({"00105.mat": _export(tmp_path / "fake105.mat"),
                   "00280.mat": _export(tmp_path / "x280.mat", run_id=280)})
    with pytest.raises(ValueError, match="fails its registry checksum"):
        fetch.fetch(dest, url="https://example.invalid/x.tar.gz", force=True)
    assert (dest / "00105.mat").read_bytes() == b"my own file"
    assert (dest / "00280.mat").is_file()  # the good one was placed


def test_fetch_interrupted_copy_leaves_the_previous_file(tmp_path, fake_download, monkeypatch):
    """A copy that fails half-way (disk full, kill) never touches the file in place."""
    dest = tmp_path / "dest"
    dest.mkdir()
    mine = _export(dest / "00280.mat", run_id=280, n=2500)
    mine_bytes = mine.read_bytes()
    fake_download({"00280.mat": _export(tmp_path / "pub280.mat", run_id=280)})

    def half_copy(src, dst):
        with open(dst, "wb") as fh:
            fh.write(open(src, "rb").read()[:100])
        raise OSError("No space left on device")

    monkeypatch.setattr(fetch.shutil, "copyfile", half_copy)
    with pytest.raises(OSError, match="No space left"):
        fetch.fetch(dest, url="https://example.invalid/a.tar.gz", force=True)
    assert mine.read_bytes() == mine_bytes
    assert sorted(p.name for p in dest.iterdir()) == ["00280.mat", "download"]


def test_fetch_from_a_local_archive(tmp_path):
    archive = _archive(tmp_path, {"00280.mat": _export(tmp_path / "x280.mat", run_id=280)})
    status = fetch.fetch(tmp_path / "dest", archive=archive)
    assert status["00280.mat"] == fetch.PLACED


def test_fetch_of_something_that_is_not_an_archive(tmp_path):
    bad = tmp_path / "a.tar.gz"
    bad.write_bytes(b"<html>moved</html>")
    with pytest.raises(RuntimeError, match="not a readable .tar.gz archive"):
        fetch.fetch(tmp_path / "dest", archive=bad)


def test_fetch_failure_says_how_to_place_files(tmp_path, monkeypatch):
    import pooch

    def failing(*args, **kwargs):
        raise OSError("no route to host")

    monkeypatch.setattr(pooch, "retrieve", failing)
    with pytest.raises(RuntimeError, match="by hand.*doi.org/10.6084/m9.figshare.659465"):
        fetch.fetch(tmp_path, url="https://example.invalid/x.tar.gz")
    assert fetch.main(["--dest", str(tmp_path), "--url", "https://x.invalid"]) == 1


@pytest.fixture
def run105():
    try:
        return loader.load_run(105)
    except FileNotFoundError:
        if config.require_data():
            raise
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")


def test_run105_contents(run105):
    assert run105.rider == "Jason" and run105.fs == 200.0
    assert run105.n_samples == 11938
    assert run105.datetime.isoformat() == "2011-02-24T18:28:23"
    assert run105.mean_speed == pytest.approx(printed.TABLE_3_2[105]["speed"], abs=0.05)  # Table 3-2
    assert run105.repaired["SteerRate"].size == 17
    assert run105.parameters["lam"] == pytest.approx(0.3504683704)


def test_run105_preprocess(run105):
    pre = preprocess.preprocess(run105)
    assert (pre.i_start, pre.i_stop, pre.n_samples) == (0, 11747, 11747)
    assert np.max(np.abs(pre.w)) > 200


def test_status_command(tmp_path, capsys):
    _export(tmp_path / "00282.mat", run_id=282)
    assert fetch.main(["--status", "--dest", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "282  00282.mat  found" in out and "105  00105.mat  missing" in out
