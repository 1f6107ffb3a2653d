"""Edges of the command and the files found by a probe of ``bikeid`` (issue 18, item 6): each one
refused early with one clear line, nothing written, nothing left behind."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import scipy.io

from bikeid_core import cli, config, files
from bikeid_core.data import loader, table
from bikeid_core.ident import synthetic
from bikeid_core.mechanics.perturbators import zero_gain_frequency
from bikeid_core.results import read_results, write_results

MAT105 = config.run105_dir() / "00105.mat"
BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


@pytest.fixture(scope="module")
def sim_mat(tmp_path_factory):
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    return synthetic.write_run(run, tmp_path_factory.mktemp("sim") / "sim.mat")


def _identify(*args):
    t = time.perf_counter()
    status = cli.main(["identify", *map(str, args)])
    return status, time.perf_counter() - t


# ----------------------------------------------------------------------------- --out


def test_dangling_symlink_out_is_refused_before_computing(tmp_path, capsys):
    out = tmp_path / "dangling"
    os.symlink(tmp_path / "nowhere", out)
    status, seconds = _identify(MAT105, "--out", out)
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0, err
    assert err.count("\n") == 1 and "is a symbolic link to" in err and "which does not exist" in err
    assert "Errno 17" not in err and not (tmp_path / "nowhere").exists()


def test_dangling_symlink_target_is_refused_and_the_link_kept(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    link = tmp_path / "out" / "00105.json"
    os.symlink(tmp_path / "gone.json", link)
    status, seconds = _identify(MAT105, "--out", tmp_path / "out")
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0 and "00105.json is a symbolic link" in err and "--force" in err
    assert link.is_symlink()


def test_read_only_out_is_refused_before_computing(tmp_path, capsys, monkeypatch):
    """A folder that cannot be written (read-only folder or file system): the probe file fails."""
    real = files.tempfile.mkstemp

    def mkstemp(*a, **kw):
        if kw.get("prefix", "").startswith(".bikeid-write-probe"):
            raise PermissionError(13, "Permission denied")
        return real(*a, **kw)

    monkeypatch.setattr(files.tempfile, "mkstemp", mkstemp)
    status, seconds = _identify(MAT105, "--out", tmp_path / "new" / "sub")
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0
    assert "cannot be written: Permission denied" in err and f"it would be created in {tmp_path}" in err
    assert not (tmp_path / "new").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_out_folder_for_real(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        status, seconds = _identify(MAT105, "--out", ro)
        assert status == 1 and seconds < 3.0 and "cannot be written" in capsys.readouterr().err
    finally:
        ro.chmod(0o755)


def test_refusal_says_force_on_the_command_line(tmp_path, capsys, sim_mat):
    (tmp_path / "sim.json").write_text("{}")
    status, seconds = _identify(sim_mat, "--out", tmp_path)
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0
    assert "sim.json exists; pass --force to replace it" in err and "overwrite=True" not in err
    target = tmp_path / "s.mat"
    target.write_bytes(b"x")
    assert cli.main(["simulate", "--speed", "3", "--gains", "k_phi_p=1", "-o", str(target)]) == 1
    err = capsys.readouterr().err
    assert "pass --force" in err and "overwrite=True" not in err
    # the library keeps its keyword's name
    with pytest.raises(files.OverwriteRefused, match="pass overwrite=True"):
        files.write_text(target, "y")


# ----------------------------------------------------------------------------- run files


@pytest.mark.parametrize("name", ["run.mat", "ride.csv"])
def test_fifo_run_path_is_reported_as_such(tmp_path, capsys, name):
    fifo = tmp_path / name
    os.mkfifo(fifo)
    status, seconds = _identify(fifo, "--out", tmp_path / "out")
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0
    assert "is a FIFO (named pipe), not a regular file" in err
    assert "not found" not in err and "BIKEID_DATA_DIR" not in err


def test_fifo_description_is_reported(tmp_path, sim_mat):
    paths = table.export_run(loader.load_file(sim_mat), tmp_path / "ride.csv")
    paths["description"].unlink()
    os.mkfifo(paths["description"])
    with pytest.raises(loader.RunFileError, match="ride.toml: is a FIFO"):
        table.load_any(paths["table"])


@pytest.mark.parametrize("value", ["[1, 2]", "not json {", '{"true_gains": [["k_phi_p", 1]]}',
                                   '{"true_gains": {"k_phi_p": "ten"}}', '{"true_gains": {"k_x": 1}}'])
def test_garbled_synthetic_metadata_is_a_clear_error_at_once(tmp_path, capsys, sim_mat, value):
    raw = scipy.io.loadmat(sim_mat, squeeze_me=True)
    raw = {k: v for k, v in raw.items() if not k.startswith("__")}
    raw[loader.SYNTHETIC_VARIABLE] = value
    bad = tmp_path / "garbled.mat"
    scipy.io.savemat(bad, raw)
    status, seconds = _identify(bad, "--out", tmp_path / "out", "--n-boot", "0")
    err = capsys.readouterr().err
    assert status == 1 and seconds < 3.0, err
    assert "BikeidSynthetic" in err and "unexpected" not in err and "please report" not in err
    assert not (tmp_path / "out").exists()


def test_synthetic_variable_names_agree():
    assert loader.SYNTHETIC_VARIABLE == synthetic.METADATA_VARIABLE


def test_matlab_v73_file_says_what_it_is(tmp_path, capsys):
    p = tmp_path / "run.mat"
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Feb 24 18:28:23 2011 HDF5 schema 1.00 ."
    p.write_bytes(header.ljust(512, b" ") + b"\x89HDF\r\n\x1a\n" + bytes(2000))
    status, _ = _identify(p, "--out", tmp_path / "out")
    err = capsys.readouterr().err
    assert status == 1 and "MATLAB v7.3 MAT-file (an HDF5 container)" in err and "-v7" in err
    assert "download" not in err.lower()
    assert "not damaged" not in err and "truncated" not in err   # its superblock cannot be read: no claim


def _v73(declared_eof: int, n_bytes: int) -> bytes:
    """A MATLAB v7.3 header and an HDF5 version-0 superblock (8-byte addresses) declaring
    ``declared_eof`` bytes after the superblock, padded or cut to ``n_bytes``."""
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Thu Feb 24 18:28:23 2011 HDF5 schema 1.00 ."
    sb = b"\x89HDF\r\n\x1a\n" + bytes([0, 0, 0, 0, 0, 8, 8, 0]) + (4).to_bytes(2, "little") \
        + (16).to_bytes(2, "little") + bytes(4)
    sb += (0).to_bytes(8, "little") + (2 ** 64 - 1).to_bytes(8, "little") + declared_eof.to_bytes(8, "little")
    return (header.ljust(512, b" ") + sb).ljust(n_bytes, b"\0")[:n_bytes]


@pytest.mark.parametrize("n_bytes, truncated", [(512 + 4000, False), (512 + 1500, True)])
def test_matlab_v73_truncated_file_is_not_called_intact(tmp_path, capsys, n_bytes, truncated):
    p = tmp_path / "run.mat"
    p.write_bytes(_v73(4000, n_bytes))
    status, _ = _identify(p, "--out", tmp_path / "out")
    err = capsys.readouterr().err
    assert status == 1 and err.count("\n") == 1 and "MATLAB v7.3 MAT-file" in err and "not damaged" not in err
    assert ("truncated: its HDF5 header says 4512 bytes, the file has 2012" in err) is truncated
    assert ("-v7" in err)


# ----------------------------------------------------------------------------- results


def test_write_results_checks_its_arguments(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(tmp_path))
    with pytest.raises(TypeError, match="chapter must be the chapter's name .* got int 5"):
        write_results(5, {"x": 1})
    with pytest.raises(TypeError, match="data must be a dict"):
        write_results("x", [1, 2])
    with pytest.raises(ValueError, match="invalid chapter name"):
        write_results("../x", {"x": 1})
    assert list(tmp_path.iterdir()) == []


def test_read_results_on_a_half_written_file_names_it(tmp_path, monkeypatch):
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(tmp_path))
    (tmp_path / "half.json").write_text('{"a": [1, 2,')
    with pytest.raises(ValueError, match=r"half.json is not valid JSON .*execute the 'half' notebook"):
        read_results("half")


def test_reading_does_not_create_a_mistyped_results_dir(tmp_path, monkeypatch):
    typo = tmp_path / "resluts"
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(typo))
    with pytest.raises(FileNotFoundError, match="does not exist"):
        read_results("system_description")
    assert not typo.exists()


# ----------------------------------------------------------------------------- stale temporaries

_KILLED_WRITER = r"""
import sys, time
from bikeid_core import files
with files.atomic_path(sys.argv[1], overwrite=True) as tmp:
    tmp.write_bytes(b"x" * 4_000_000)
    print("in-write", flush=True)
    time.sleep(60)
"""


def test_a_killed_writers_temporary_file_is_removed_by_the_next_write(tmp_path):
    target = tmp_path / "results.json"
    files.write_text(target, "old")
    env = dict(os.environ, PYTHONPATH=str(config.repo_root()))
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(target)], env=env,
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "in-write"
        stray = [p for p in tmp_path.iterdir() if p.name != "results.json"]
        assert len(stray) == 1 and stray[0].stat().st_size == 4_000_000
        # a write while the writer is alive leaves its temporary file alone
        files.write_text(target, "while alive", overwrite=True)
        assert stray[0].exists()
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        proc.stdout.close()
    assert stray[0].exists()            # killed: left behind ...
    files.write_text(target, "new", overwrite=True)
    assert not stray[0].exists()        # ... and removed by the next write of the file
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]
    assert target.read_text() == "new"


def test_old_temporaries_without_a_pid_are_removed(tmp_path):
    target = tmp_path / "a.json"
    old = tmp_path / ".a.json.k2j3h4.json.tmp"   # the naming of earlier versions
    fresh = tmp_path / ".a.json.zz9.json.tmp"
    other = tmp_path / ".b.json.1.x.json.tmp"   # another file's
    for p in (old, fresh, other):
        p.write_text("half")
    os.utime(old, (time.time() - 2 * files.STALE_SECONDS,) * 2)
    files.write_text(target, "{}")
    assert not old.exists() and fresh.exists() and other.exists()


# ----------------------------------------------------------------------------- perturbators


@pytest.mark.parametrize("r,h", [(float("nan"), 2.0), (2.0, float("nan")), (float("inf"), 2.0),
                                 ([2.0, float("nan")], 2.0)])
def test_zero_gain_frequency_refuses_non_finite_input(r, h):
    with pytest.raises(ValueError, match="must be finite"):
        zero_gain_frequency(r, h)
    assert np.isnan(zero_gain_frequency(1.0, 2.0))   # a real "no zero gain" is still NaN


def test_validate_truth_needs_adequacy_runs(tmp_path, capsys):
    from bikeid_core.cli import main
    rc = main(["validate", "--speed", "3.2", "--gains", "k_phi_p=34", "--truth-f-c", "1.7", "--out", str(tmp_path)])
    assert rc == 1 and not (tmp_path / "validation.json").exists()
    assert "--adequacy-runs must be >= 1 with --truth-f-c" in capsys.readouterr().err
