"""``bikeid batch/validate --jobs 2`` stopped from outside: the workers end with the command.

Each case starts the command as a process of its own group, waits until its two worker
processes are busy, signals it, and checks that every process it started is gone within
10 s (before the fix the workers finished their run and then stayed idle for good):

* SIGKILL of the command (``batch`` and ``validate``): the workers cannot be told; the kernel
  (``PR_SET_PDEATHSIG``) or their watching thread ends them;
* SIGTERM of the command: it stops its workers and ends with one line and status 143;
* Ctrl-C (SIGINT to the whole process group, as a terminal sends it): one line, status 130,
  no traceback from the command or from a worker.

Linux only (the processes are found in /proc). Cost: about 45 s of wall time, two cores busy a few
seconds per case.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")]


def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (zombies excluded)."""
    parent_of = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if fields[0] != "Z":
                parent_of[int(entry.name)] = int(fields[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, p in parent_of.items() if p in frontier} - found
        found |= frontier
    return found


def _workers(pid: int) -> set[int]:
    out = set()
    for c in _children(pid):
        try:
            if b"spawn_main" in Path(f"/proc/{c}/cmdline").read_bytes():
                out.add(c)
        except OSError:
            pass
    return out


def _alive(pids) -> set[int]:
    left = set()
    for p in pids:
        try:
            state = Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state != "Z":
            left.add(p)
    return left


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    d = tmp_path_factory.mktemp("runs")
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    subprocess.run([sys.executable, "-m", "bikeid_core", "simulate", "--speed", "3.2", "--gains",
                    "k_phi_p=36.8,k_phi_d=33,k_delta_i=89.5,k_delta_d=-3.25", "--remnant", "0", "--duration", "40",
                    "-o", str(d / "r0.mat")], check=True, capture_output=True, env=env)
    for i in range(1, 6):
        shutil.copyfile(d / "r0.mat", d / f"r{i}.mat")
    return d


def _start(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, "-m", "bikeid_core", *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.monotonic() + 90
    while len(_workers(proc.pid)) < 2:
        assert proc.poll() is None, f"the command ended early: {proc.communicate()}"
        assert time.monotonic() < deadline, "no two workers within 90 s"
        time.sleep(0.2)
    time.sleep(4.0)   # the workers import the package and start a run
    workers = _children(proc.pid)
    assert proc.poll() is None, "the command finished before it was signalled: make the runs longer"
    return proc, workers


def _gone_within(pids, seconds=10.0) -> set[int]:
    deadline = time.monotonic() + seconds
    while _alive(pids) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = _alive(pids)
    for p in left:   # do not leave them behind, whatever the test says
        os.kill(p, signal.SIGKILL)
    return left


BATCH = ["batch", ".", "--jobs", "2", "--no-progress", "--n-boot", "0", "--out", "out"]
VALIDATE = ["validate", "--speed", "3.2", "--gains", "k_phi_p=36.8,k_phi_d=33,k_delta_i=89.5,k_delta_d=-3.25",
            "--runs", "6", "--jobs", "2", "--no-progress", "--out", "out", "--remnant", "0"]


@pytest.mark.parametrize("args", [BATCH, VALIDATE], ids=["batch", "validate"])
def test_sigkill_of_the_command_ends_its_workers(runs, args):
    proc, workers = _start(args, runs)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not _gone_within(workers), "workers outlived their killed parent"


@pytest.mark.parametrize("how", ["SIGTERM", "Ctrl-C"])
def test_sigterm_and_ctrl_c_end_the_command_in_one_line(runs, how):
    proc, workers = _start(BATCH, runs)
    if how == "SIGTERM":
        os.kill(proc.pid, signal.SIGTERM)
    else:
        os.killpg(proc.pid, signal.SIGINT)   # a terminal's Ctrl-C: the whole foreground group
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert not _gone_within(workers), f"workers outlived the command stopped by {how}"
    assert proc.returncode == (143 if how == "SIGTERM" else 130), err
    assert "Traceback" not in err and err.count("\n") == 1, err
    assert err.startswith(f"bikeid batch: stopped by {how}")
    assert not (runs / "out" / "gains.csv").exists()
