"""Atomic writes (bikeid_core.files, results.write_results): a killed writer or a racing reader
never sees a truncated, empty or half-written file."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from bikeid_core import config, files
from bikeid_core.results import read_results, write_results

N = 200_000  # payload entries: a results file of about 1.6 MB

WRITER = r"""
import os, sys, time, pathlib
from bikeid_core import files
from bikeid_core.results import write_results
mode, n = sys.argv[1], int(sys.argv[2])
if mode == "stop-before-rename":      # the whole new content is in the temporary file
    real_fsync = os.fsync
    def fsync(fd):
        real_fsync(fd)
        print("in-write", flush=True)
        time.sleep(60)
    files.os.fsync = fsync
elif mode == "stop-half-written":     # half of the new content is written
    def write_text(self, text, encoding=None, errors=None, newline=None):
        with open(self, "w", encoding=encoding) as fh:
            fh.write(text[: len(text) // 2])
            fh.flush()
        print("in-write", flush=True)
        time.sleep(60)
    pathlib.Path.write_text = write_text
i = 1
while True:
    write_results("big", {"i": i, "payload": [i] * n})
    print("wrote", i, flush=True)
    i += 1
"""


def _writer(tmp_path, mode):
    env = dict(os.environ, PYTHONPATH=str(config.repo_root()), BIKEID_RESULTS_DIR=str(tmp_path))
    return subprocess.Popen([sys.executable, "-c", WRITER, mode, str(N)], env=env,
                            stdout=subprocess.PIPE, text=True)


def _check_complete(path, previous_i=None):
    """The file parses and holds one whole record; return its counter."""
    blob = path.read_bytes()
    assert len(blob) > 0
    data = json.loads(blob)
    assert len(data["payload"]) == N and set(data["payload"]) == {data["i"]}
    if previous_i is not None:
        assert data["i"] >= previous_i
    return data["i"]


def _kill(proc):
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    proc.stdout.close()


@pytest.mark.parametrize("mode", ["stop-before-rename", "stop-half-written"])
def test_sigkill_mid_write_keeps_the_previous_file(tmp_path, monkeypatch, mode):
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(tmp_path))
    path = write_results("big", {"i": 0, "payload": [0] * N})
    before = path.read_bytes()
    proc = _writer(tmp_path, mode)
    try:
        assert proc.stdout.readline().strip() == "in-write"  # killed while writing, for sure
    finally:
        _kill(proc)
    assert path.read_bytes() == before
    assert _check_complete(path) == 0
    assert read_results("big")["i"] == 0
    # the interrupted write leaves at most its own temporary file, never a partial target
    stray = [p.name for p in tmp_path.iterdir() if p.name != "big.json"]
    assert all(s.startswith(".big.json.") and s.endswith(".tmp") for s in stray)


def test_readers_racing_a_writer_never_see_a_partial_file(tmp_path, monkeypatch):
    """A writer rewrites a large results file in a loop; a reader polls it; then SIGKILL."""
    monkeypatch.setenv("BIKEID_RESULTS_DIR", str(tmp_path))
    path = write_results("big", {"i": 0, "payload": [0] * N})
    proc = _writer(tmp_path, "loop")
    reads, last = 0, 0
    try:
        assert proc.stdout.readline().startswith("wrote")
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            last = _check_complete(path, last)
            reads += 1
    finally:
        _kill(proc)
    assert reads >= 5 and last >= 1
    _check_complete(path, last)


def test_atomic_path_refuses_to_overwrite_and_cleans_up(tmp_path):
    p = files.write_text(tmp_path / "a.txt", "one")
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        files.write_text(p, "two")
    with pytest.raises(RuntimeError):
        with files.atomic_path(p, overwrite=True) as tmp:
            tmp.write_text("half")
            raise RuntimeError("crash while writing")
    assert p.read_text() == "one"
    assert [q.name for q in tmp_path.iterdir()] == ["a.txt"]
    with pytest.raises(NotADirectoryError, match="is not a folder"):
        files.write_text(p / "b.txt", "x")


def test_copy_file_copies_whole_or_truncated_and_refuses_to_overwrite(tmp_path):
    src = files.write_bytes(tmp_path / "run.mat", bytes(range(256)) * 20)
    assert files.copy_file(src, tmp_path / "copy.mat").read_bytes() == src.read_bytes()
    assert files.copy_file(src, tmp_path / "broken.mat", n_bytes=3000).read_bytes() == src.read_bytes()[:3000]
    with pytest.raises(FileExistsError, match="pass overwrite=True"):
        files.copy_file(src, tmp_path / "copy.mat", n_bytes=10)
    assert (tmp_path / "copy.mat").stat().st_size == 5120
    files.copy_file(src, tmp_path / "copy.mat", overwrite=True, n_bytes=10)
    assert (tmp_path / "copy.mat").read_bytes() == src.read_bytes()[:10]


def test_written_files_get_the_usual_permissions(tmp_path):
    """mkstemp's owner-only mode is not left on the user's outputs."""
    import os
    import stat

    from bikeid_core.files import write_text

    mask = os.umask(0o022)
    try:
        p = write_text(tmp_path / "gains.csv", "a,b\n")
        assert stat.S_IMODE(p.stat().st_mode) == 0o644
        os.chmod(p, 0o600)  # a file the user restricted keeps its mode when replaced
        write_text(p, "c,d\n", overwrite=True)
        assert stat.S_IMODE(p.stat().st_mode) == 0o600
    finally:
        os.umask(mask)
