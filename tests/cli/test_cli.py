"""The ``bikeid`` command, run as a command: outputs, Table 4-1, bad input, batches."""
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
import scipy.io

from bikeid_core import __version__, cli
from bikeid_core.config import repo_root
from bikeid_core.data import registry
from bikeid_core.ident import synthetic
from bikeid_core.ident import batch
from bikeid_core.thesis import printed

BENCH = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}


def _command(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(repo_root()))
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "bikeid_core", *map(str, args)], capture_output=True,
                          text=True, env=env, cwd=cwd, timeout=300)
    return proc, time.perf_counter() - t


@pytest.fixture(scope="module")
def run105_identified(tmp_path_factory):
    """``bikeid identify`` on a copy of run 105 under another name (few bootstrap replicates)."""
    if 105 not in registry.available_runs():
        pytest.skip("run 105 not available (set BIKEID_DATA_DIR)")
    d = tmp_path_factory.mktemp("run105")
    src = d / "jason treadmill.mat"
    shutil.copyfile(registry.run_path(105), src)
    proc, seconds = _command("identify", src, "--out", d / "out", "--n-boot", 4, "--method", "two-stage")
    return d, src, proc, seconds


def test_identify_run_105_reproduces_table_4_1(run105_identified):
    d, src, proc, seconds = run105_identified
    assert proc.returncode == 0, proc.stderr
    rec = json.loads((d / "out" / "jason treadmill.json").read_text())
    row, _ = printed.selected_row(105)
    thesis = {n: g for n, g in row.items() if g is not None}
    assert rec["free"] == list(thesis)
    for name, value in thesis.items():
        assert rec["gains"][name] == pytest.approx(value, rel=0.005), name
    assert rec["run_id"] == 105 and rec["rider"] == "Jason" and rec["name"] == "jason treadmill"
    assert rec["settings"]["package_version"] == __version__ and rec["settings"]["n_boot"] == 4
    assert rec["bootstrap"]["n_boot"] == 4 and all(v is not None for v in rec["stderr_bootstrap"].values())
    assert rec["stable"] and len(rec["poles"]) == 7
    assert rec["method"] == "two-stage" and rec["quality"]["ok"] and rec["quality"]["flags"] == []   # run 105 is clean
    assert rec["quality"]["checks"] == {}        # the adequacy checks are the direct method's
    assert set(rec["ci95"]) == set(thesis) and rec["ci95_kind"] == "bootstrap_percentile"
    png = (d / "out" / "jason treadmill.png").read_bytes()
    assert png[:4] == b"\x89PNG"
    # the summary names the gains, the VAF, the poles and the run
    for text in ("k_phi_p", "k_delta_d", "VAF", "closed-loop poles", "Jason", "stable", "ci95", "two-stage"):
        assert text in proc.stdout
    assert "warning:" not in proc.stdout
    assert proc.stderr == ""


def test_identify_never_overwrites_without_force(run105_identified, capsys):
    d, src, _, _ = run105_identified
    out = d / "out" / "jason treadmill.json"
    before = out.read_bytes()
    t = time.perf_counter()
    assert cli.main(["identify", str(src), "--out", str(d / "out")]) == 1
    assert time.perf_counter() - t < 1.0                  # refused before any computation
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "exists; pass --force" in err
    assert out.read_bytes() == before


def test_simulate_then_identify_recovers_the_gains(tmp_path, capsys):
    sim = tmp_path / "sim.mat"
    gains = ",".join(f"{k}={v}" for k, v in BENCH.items())
    assert cli.main(["simulate", "--speed", "3", "--gains", gains, "--bicycle", "benchmark",
                     "--remnant", "0", "--duration", "20", "-o", str(sim)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert cli.main(["simulate", "--speed", "3", "--gains", gains, "--bicycle", "benchmark",
                     "--remnant", "0", "-o", str(sim)]) == 1           # exists
    assert "exists; pass --force" in capsys.readouterr().err
    assert cli.main(["identify", str(sim), "--out", str(tmp_path), "--free", ",".join(BENCH),
                     "--n-boot", "0", "--json", "--method", "two-stage"]) == 0
    rec = json.loads(capsys.readouterr().out)
    assert rec["metadata"]["true_gains"]["k_phi_d"] == 25.0
    assert rec["settings"]["model"] == list(BENCH)
    for name, value in BENCH.items():
        assert rec["gains"][name] == pytest.approx(value, rel=0.05)   # benchmark bicycle: FIR bias a few %
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sim.json", "sim.mat", "sim.png"]


def test_single_pulse_run_prints_its_warnings(tmp_path, capsys):
    sim = tmp_path / "one_pulse.mat"
    gains = ",".join(f"{k}={v}" for k, v in BENCH.items())
    assert cli.main(["simulate", "--speed", "3", "--gains", gains, "--bicycle", "benchmark", "--remnant", "0",
                     "--duration", "14", "-o", str(sim)]) == 0
    capsys.readouterr()
    assert cli.main(["identify", str(sim), "--out", str(tmp_path), "--free", ",".join(BENCH), "--n-boot", "0",
                     "--method", "two-stage"]) == 0
    out = capsys.readouterr().out
    assert "warning: only 1 pull-force pulse(s)" in out
    rec = json.loads((tmp_path / "one_pulse.json").read_text())
    assert not rec["quality"]["ok"] and out.count("warning:") == len(rec["quality"]["flags"])


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    run = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0)
    n = run.n_samples
    (d / "text.mat").write_text("this is not a run\n")
    scipy.io.savemat(d / "other.mat", {"x": np.arange(3.0)})
    variants = {
        "no_pulses": {"pull_force": np.zeros(n)},
        "nan_steer": {"steer_angle": np.r_[run.steer_angle[:50], np.nan, run.steer_angle[51:]]},
        "slow": {"forward_speed": np.full(n, 0.3), "mean_speed": 0.3},
    }
    for name, changes in variants.items():
        synthetic.write_run(dataclasses.replace(run, **changes), d / f"{name}.mat")
    slow_rate = synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0, duration=20.0, fs=100.0)
    synthetic.write_run(slow_rate, d / "rate_100hz.mat")
    return d


@pytest.mark.parametrize("name, message", [
    ("text.mat", None),                 # the loader's message (data.loader): not a readable file
    ("other.mat", None),                # the loader's: required variables missing
    ("no_pulses.mat", "no pull-force pulse"),
    ("nan_steer.mat", None),            # the loader's: non-finite values in SteerAngle
    ("slow.mat", "below 0.5 m/s"),
    ("rate_100hz.mat", "100"),          # the loader refuses it (and check_run for a run in memory)
    ("missing.mat", None),
])
def test_bad_input_one_line_nonzero_nothing_written(bad_files, tmp_path, capsys, name, message):
    out = tmp_path / "out"
    assert cli.main(["identify", str(bad_files / name), "--out", str(out), "--n-boot", "0"]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and captured.err.startswith("bikeid identify: error: ")
    assert name in captured.err and (message is None or message in captured.err)
    assert not out.exists()


def test_bad_input_as_a_process(bad_files, tmp_path):
    """``python -m bikeid_core`` is the command (``bikeid`` is its console script)."""
    proc, _ = _command("identify", bad_files / "text.mat", "--out", tmp_path / "out")
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "text.mat" in proc.stderr
    assert not (tmp_path / "out").exists()


def test_batch_folder_with_good_and_corrupt_files(bad_files, tmp_path, capsys):
    runs = tmp_path / "runs"
    runs.mkdir()
    for seed in (1, 2):
        synthetic.write_run(synthetic.simulate_run(3.0, BENCH, bicycle="benchmark", remnant_scale=0.0,
                                                   duration=14.0, seed=seed), runs / f"good_{seed}.mat")
    for name in ("text.mat", "no_pulses.mat", "nan_steer.mat"):
        shutil.copyfile(bad_files / name, runs / name)
    out = tmp_path / "out"
    args = ["batch", str(runs), "--out", str(out), "--free", ",".join(BENCH), "--n-boot", "0", "--no-progress"]
    assert cli.main(args) == 1                                      # some runs failed
    captured = capsys.readouterr()
    assert "5 run(s): 2 identified, 3 failed" in captured.out
    assert captured.err.count("\n") == 3                           # one line per failed run
    import pandas as pd

    table = pd.read_csv(out / "gains.csv")
    assert len(table) == 5 and list(table.columns) == list(batch.COLUMNS)
    assert table.set_index(table["file"].map(lambda f: f.rsplit("/", 1)[-1]))["status"].to_dict() == {
        "good_1.mat": "ok", "good_2.mat": "ok", "nan_steer.mat": "failed", "no_pulses.mat": "failed",
        "text.mat": "failed"}
    before = (out / "gains.csv").read_bytes()
    assert cli.main(args) == 1 and "exists; pass --force" in capsys.readouterr().err
    assert (out / "gains.csv").read_bytes() == before


def test_output_folder_is_a_file(bad_files, tmp_path, capsys):
    (tmp_path / "out").write_text("a file, not a folder\n")
    assert cli.main(["identify", str(bad_files / "slow.mat"), "--out", str(tmp_path / "out")]) == 1
    assert "is not a folder" in capsys.readouterr().err


def test_batch_folder_without_runs(tmp_path, capsys):
    (tmp_path / "readme.txt").write_text("no runs here\n")
    assert cli.main(["batch", str(tmp_path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds no .mat file" in err
    assert not (tmp_path / "out").exists()


def test_help_explains_every_option(capsys):
    parser = cli.build_parser()
    for command in ("identify", "simulate", "batch", "validate"):
        with pytest.raises(SystemExit) as exc:
            cli.main([command, "--help"])
        assert exc.value.code == 0
        text = capsys.readouterr().out
        sub = parser._subparsers._group_actions[0].choices[command]
        for action in sub._actions:
            assert action.help, (command, action.dest)
            for opt in action.option_strings:
                assert opt in text
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert all(c in text for c in ("identify", "simulate", "batch"))


def test_usage_errors(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["simulate", "--speed", "3", "--gains", "k_phi_q=1", "-o", "x.mat"])
    assert exc.value.code == 2 and "k_phi_q=1" in capsys.readouterr().err
    assert cli.parse_gains("k_phi_p=1.5,k_delta_d=-2") == {"k_phi_p": 1.5, "k_delta_d": -2.0}
    gains = {"k_phi_p": 36.814750325, "k_delta_i": 89.5, "k_delta_d": -3.25}
    assert cli.format_gains(gains) == "k_phi_p=36.8148,k_delta_i=89.5,k_delta_d=-3.25"
    assert cli.parse_gains(cli.format_gains(gains)) == {"k_phi_p": 36.8148, "k_delta_i": 89.5, "k_delta_d": -3.25}
    assert cli.main([]) == 2


# --------------------------------------------------------------------------- bikeid validate

_VALIDATE = ["validate", "--speed", "3", "--gains", ",".join(f"{k}={v}" for k, v in BENCH.items()),
             "--bicycle", "benchmark", "--duration", "20", "--no-progress"]


def test_validate_writes_the_study(tmp_path, capsys):
    out = tmp_path / "study"
    args = _VALIDATE + ["--runs", "2", "--remnant", "0", "--method", "two-stage,direct", "--out", str(out)]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    assert "method direct: 2 identified, 0 failed" in text and "wrote" in text
    rec = json.loads((out / "validation.json").read_text())
    assert set(rec["methods"]) == {"two-stage", "direct"}
    for m, s in rec["methods"].items():
        assert s["n_failed"] == 0 and s["failures"] == []
        assert set(s["gains"]) == set(BENCH)
        for g, e in s["gains"].items():
            assert {"truth", "mean", "bias_pct", "spread_pct", "rmse_pct", "coverage", "coverage_ci95",
                    "median_halfwidth_pct", "n_runs"} <= set(e)
            assert e["truth"] == BENCH[g] and e["n_runs"] == 2
    assert max(abs(e["bias_pct"]) for e in rec["methods"]["direct"]["gains"].values()) < 1e-3
    st = rec["settings"]
    assert (st["remnant_kind"], st["remnant_scale"], st["n_runs"], st["bicycle"]) == ("torque", 0.0, 2, "benchmark")
    assert rec["package_version"] == __version__ and len(rec["runs"]) == 4
    assert (out / "validation.png").read_bytes()[:4] == b"\x89PNG"
    # never replaced without --force, and the refusal costs nothing
    before = (out / "validation.json").read_bytes()
    assert cli.main(args) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err
    assert (out / "validation.json").read_bytes() == before
    assert cli.main(args[:-2] + ["--method", "direct", "--runs", "1", "--out", str(out), "--force"]) == 0
    assert set(json.loads((out / "validation.json").read_text())["methods"]) == {"direct"}


def test_validate_reports_the_bound_efficiency_and_the_coverage_at_the_speed(tmp_path, capsys):
    """With a torque remnant each run's Cramér–Rao bound (here its Whittle form) gives crb_sd_pct and
    the efficiency per gain; the summary prints them and the coverage of every gain's intervals."""
    out = tmp_path / "study"
    args = _VALIDATE + ["--runs", "2", "--method", "direct", "--bound", "whittle", "--duration", "30",
                        "--out", str(out)]
    assert cli.main(args) == 0
    text = capsys.readouterr().out
    assert "bound sd %" in text and "efficiency" in text and "coverage at" in text
    rec = json.loads((out / "validation.json").read_text())
    s = rec["methods"]["direct"]
    assert rec["settings"]["bound"] == "whittle" and s["coverage_all_gains"]["n"] == 2 * len(BENCH)
    for e in s["gains"].values():
        assert e["crb_sd_pct"] > 0 and e["efficiency"] == pytest.approx((e["crb_sd_pct"] / e["rmse_pct"]) ** 2)
    assert all(r["crb_kind"] == "whittle" for r in rec["runs"])


@pytest.mark.parametrize("extra, message", [
    (["--runs", "0"], "--runs must be >= 1"),
    (["--jobs", "0"], "--jobs must be >= 1"),
    (["--method", "fir"], "--method must be a comma-separated list"),
    (["--remnant", "-1"], "remnant_scale"),
    (["--speed", "0.1"], "speed must be in"),
])
def test_validate_bad_arguments_one_line(tmp_path, capsys, extra, message):
    assert cli.main(_VALIDATE + extra + ["--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("bikeid validate: error:") and message in err
    assert not (tmp_path / "o").exists()


def test_validate_refuses_an_unstable_rider(tmp_path, capsys):
    args = ["validate", "--speed", "3", "--gains", "k_phi_p=1", "--bicycle", "benchmark", "--out", str(tmp_path)]
    assert cli.main(args) == 1
    assert "do not stabilise" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
