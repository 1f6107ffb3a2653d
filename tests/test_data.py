"""Tests of bikeid_core.data.runs: registry, validation of bad input, pre-processing."""
import csv
import hashlib

import numpy as np
import pytest
import scipy.io

from bikeid_core import config
from bikeid_core.data import runs as data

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
    par = {k: 1.0 for k in data.PARAMETER_NAMES}
    content = {**sig, **meta, **par, **(extra or {})}
    if nan_in is not None:
        var, idx = nan_in
        content[var] = content[var].copy()
        content[var][idx] = np.nan
    for k in drop:
        content.pop(k)
    scipy.io.savemat(path, content)
    return path


def test_registry_csv_matches_registry():
    rows = list(csv.DictReader(open(config.repo_root() / "data" / "registry.csv")))
    assert [int(r["run_id"]) for r in rows] == [i.run_id for i in data.REGISTRY]
    for r, info in zip(rows, data.REGISTRY):
        assert r["filename"] == info.filename
        assert r["rider"] == info.rider
        assert float(r["speed"]) == info.speed
        assert (r["sha256"] or None) == info.sha256
    assert data.registry_entry(105).sha256 == SHA_105


def test_unknown_run_is_a_clear_error():
    with pytest.raises(ValueError, match="not in the registry"):
        data.registry_entry(999)


def test_missing_file_says_where_and_how(tmp_path):
    with pytest.raises(FileNotFoundError) as exc:
        data.load_run(105, data_dir=tmp_path)
    msg = str(exc.value)
    assert str(tmp_path / "00105.mat") in msg
    assert "BIKEID_DATA_DIR" in msg and "make data" in msg


def test_data_dir_setting_is_used(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_DATA_DIR", str(tmp_path))
    assert data.run_path(105) == tmp_path.resolve() / "00105.mat"
    assert data.available_runs() == []
    _export(tmp_path / "00280.mat", run_id=280)
    assert data.available_runs() == [280]


def test_checksum_mismatch(tmp_path):
    _export(tmp_path / "00105.mat")
    with pytest.raises(ValueError, match="checksum mismatch"):
        data.load_run(105, data_dir=tmp_path)
    run = data.load_run(105, data_dir=tmp_path, verify=False)  # opt out works
    assert run.run_id == 105


def test_truncated_file(tmp_path):
    p = _export(tmp_path / "x.mat")
    blob = p.read_bytes()
    p.write_bytes(blob[: len(blob) // 3])
    with pytest.raises(ValueError, match="not a readable MATLAB file"):
        data.load_file(p)


def test_corrupt_file(tmp_path):
    p = tmp_path / "x.mat"
    p.write_bytes(b"this is not a mat file at all" * 10)
    with pytest.raises(ValueError, match="not a readable MATLAB file"):
        data.load_file(p)


@pytest.mark.parametrize("var", ["PullForce", "RollAngle", "NISampleRate", "lam"])
def test_missing_variable(tmp_path, var):
    p = _export(tmp_path / "x.mat", drop=(var,))
    with pytest.raises(ValueError, match=f"lacks required variable.*{var}"):
        data.load_file(p)


def test_nan_in_required_signal(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("SteerAngle", [10, 11]))
    with pytest.raises(ValueError, match="SteerAngle has 2 non-finite"):
        data.load_file(p)


def test_nan_in_rate_is_interpolated_and_recorded(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("SteerRate", [0, 20, 21]))
    raw = scipy.io.loadmat(p, squeeze_me=True)["SteerRate"]
    run = data.load_file(p)
    assert np.all(np.isfinite(run.steer_rate))
    np.testing.assert_array_equal(run.repaired["SteerRate"], [0, 20, 21])
    assert run.steer_rate[20] == pytest.approx((raw[19] * 2 + raw[22]) / 3)
    assert run.steer_rate[0] == raw[1]  # edge: nearest value


def test_too_many_nans_in_rate(tmp_path):
    p = _export(tmp_path / "x.mat", nan_in=("RollRate", slice(0, 100)))
    with pytest.raises(ValueError, match="RollRate has 100 non-finite"):
        data.load_file(p)


def test_wrong_run_id(tmp_path):
    _export(tmp_path / "00280.mat", run_id=281)
    with pytest.raises(ValueError, match="RunID 281, expected 280"):
        data.load_run(280, data_dir=tmp_path)


def test_unequal_lengths(tmp_path):
    p = _export(tmp_path / "x.mat", extra={"SteerAngle": np.zeros(10)})
    with pytest.raises(ValueError, match="SteerAngle has 10 samples"):
        data.load_file(p)


def test_load_file_fields(tmp_path):
    p = _export(tmp_path / "00105.mat")
    run = data.load_file(p, expected_sha256=hashlib.sha256(p.read_bytes()).hexdigest())
    assert run.fs == 200.0 and run.n_samples == 3000
    assert run.t[1] == pytest.approx(0.005)
    assert run.datetime.year == 2011 and run.rider == "Jason"
    assert run.mean_speed == pytest.approx(np.mean(run.forward_speed))
    assert set(run.parameters) == set(data.PARAMETER_NAMES)


def test_load_runs_missing_and_require_data(tmp_path, monkeypatch):
    monkeypatch.delenv("BIKEID_REQUIRE_DATA", raising=False)
    runs, missing = data.load_runs(data_dir=tmp_path)
    assert runs == {} and missing == [105, 280, 282, 285]
    monkeypatch.setenv("BIKEID_REQUIRE_DATA", "1")
    with pytest.raises(FileNotFoundError, match="00105.mat"):
        data.load_runs(data_dir=tmp_path)
    runs, missing = data.load_runs([280], data_dir=tmp_path)  # 280 is not required
    assert missing == [280]


def test_preprocess_truncation_and_drift():
    n = 8000
    w = np.zeros(n)
    w[600:630] = -200.0      # first pulse within 1024 samples of the start
    w[7500:7530] = -200.0    # last pulse within 1024 samples of the end
    w[4000:4030] = 180.0
    drift = 0.5 + 1e-3 * np.arange(n)
    roll = np.sin(np.arange(n) / 50.0) + 0.3
    run = data._synthetic_run(w + drift, roll=roll, steer=roll * 2)
    pre = data.preprocess(run)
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
    pre = data.preprocess(data._synthetic_run(w))
    assert (pre.i_start, pre.i_stop) == (0, n)


def test_preprocess_without_pulses_is_an_error():
    with pytest.raises(ValueError, match="no sample with"):
        data.preprocess(data._synthetic_run(np.ones(5000)))


def test_fetch_places_and_verifies_files(tmp_path, monkeypatch):
    """fetch() with pooch.retrieve replaced by a local archive (no network in tests)."""
    import tarfile

    import pooch

    src = tmp_path / "src" / "data" / "measurements"
    src.mkdir(parents=True)
    _export(src / "00280.mat", run_id=280)
    archive = tmp_path / "a.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(src.parent.parent, arcname="rider_id")

    def fake_retrieve(url, known_hash, path, processor, progressbar):
        assert url == "https://example.invalid/a.tar.gz"
        out = tmp_path / "extract"
        with tarfile.open(archive) as tar:
            tar.extractall(out, filter="data")
        return [str(p) for p in out.rglob("*") if p.is_file()]

    monkeypatch.setattr(pooch, "retrieve", fake_retrieve)
    dest = tmp_path / "dest"
    placed = data.fetch(dest, url="https://example.invalid/a.tar.gz")
    assert [p.name for p in placed] == ["00280.mat"]
    assert data.available_runs(dest) == [280]


def test_fetch_failure_says_how_to_place_files(tmp_path, monkeypatch):
    import pooch

    def failing(*args, **kwargs):
        raise OSError("no route to host")

    monkeypatch.setattr(pooch, "retrieve", failing)
    with pytest.raises(RuntimeError, match="by hand.*doi.org/10.6084/m9.figshare.659465"):
        data.fetch(tmp_path, url="https://example.invalid/x.tar.gz")
    assert data.main(["fetch", "--dest", str(tmp_path), "--url", "https://x.invalid"]) == 1


def test_fetch_rejects_bad_checksum(tmp_path, monkeypatch):
    import pooch

    fake = _export(tmp_path / "00105.mat")
    monkeypatch.setattr(pooch, "retrieve", lambda *a, **k: [str(fake)])
    with pytest.raises(ValueError, match="fails its registry checksum"):
        data.fetch(tmp_path / "dest", url="https://example.invalid/x.tar.gz")


@pytest.fixture
def run105():
    try:
        return data.load_run(105)
    except FileNotFoundError:
        if config.require_data():
            raise
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")


def test_run105_contents(run105):
    assert run105.rider == "Jason" and run105.fs == 200.0
    assert run105.n_samples == 11938
    assert run105.datetime.isoformat() == "2011-02-24T18:28:23"
    assert run105.mean_speed == pytest.approx(3.2, abs=0.05)  # Table 3-2: 3.2 m/s
    assert run105.repaired["SteerRate"].size == 17
    assert run105.parameters["lam"] == pytest.approx(0.3504683704)


def test_run105_preprocess(run105):
    pre = data.preprocess(run105)
    assert (pre.i_start, pre.i_stop, pre.n_samples) == (0, 11747, 11747)
    assert np.max(np.abs(pre.w)) > 200


def test_status_command(tmp_path, capsys):
    _export(tmp_path / "00282.mat", run_id=282)
    assert data.main(["status", "--dest", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "282  00282.mat  found" in out and "105  00105.mat  missing" in out


# ----------------------------------------------------------------- chapter tables
def test_missing_runs_html_names_runs_and_remedy():
    html = data.missing_runs_html([105], [280, 282], "Only run 105 is shown.", data_dir="/some/dir")
    assert "<code>/some/dir</code>: 105. Not found: 280, 282." in html
    assert "Only run 105 is shown." in html and "make data" in html and "BIKEID_DATA_DIR" in html
    assert ": none." in data.missing_runs_html([], [105], "x", data_dir="/d")


def test_runs_table_and_metadata_synthetic():
    run = data._synthetic_run(np.zeros(400), run_id=105)
    t = data.runs_table({105: run})
    assert list(t.index) == [r.run_id for r in data.REGISTRY]
    assert bool(t.loc[105, "found"]) and not bool(t.loc[280, "found"])
    assert t.loc[105, "v thesis (m/s)"] == data.registry_entry(105).speed
    md = data.run_metadata(run)
    assert md["n_samples"] == 400 and md["datetime"] == run.datetime.isoformat()


def test_preprocessing_table():
    w = np.zeros(5000)
    w[2000:2030] = -150.0
    run = data._synthetic_run(w)
    pre = data.preprocess(run)
    t = data.preprocessing_table({0: pre}, {0: run})
    assert t.loc[0, "raw samples"] == 5000 and t.loc[0, "n after pre-processing"] == pre.n_samples
    assert data.preprocessing_table({}, {}).empty


def test_run105_tables(run105):
    t = data.runs_table({105: run105})
    assert t.loc[105, "mean v (m/s)"] == pytest.approx(3.2, abs=0.05)
    assert data.run_metadata(run105)["nan_repaired"] == {"SteerRate": 17}
