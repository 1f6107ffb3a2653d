"""The ``bikeid`` command: identify a run, simulate a run, identify a batch, validate the methods,
export a run as a table, describe a table.

::

    bikeid identify RUN.mat [--out DIR] [--method direct|two-stage] [--model reduced|full]
                    [--delay none|pade|exact] [--fir-window thesis|auto] [--seed N]
    bikeid simulate --speed V --gains k_phi_p=..,k_phi_d=.. [--bicycle run105|benchmark]
                    [--remnant SCALE] [--remnant-kind output|torque] [--seed N] [--duration S] -o FILE.mat
    bikeid batch FOLDER_OR_FILES... [--jobs N] [--out DIR]
    bikeid validate --speed V --gains k_phi_p=..,.. [--runs N] [--method direct,whittle]
                    [--remnant-kind torque|output] [--remnant SCALE] [--seed S]
                    [--bound exact|whittle|none] [--jobs J] --out DIR
    bikeid export RUN.mat -o ride.csv [--angle-unit rad|deg] [--rate HZ]
    bikeid describe --template | bikeid describe ride.csv [--describe FILE]

A run is a BicycleDataProcessor ``.mat`` export or a ``.csv``/``.parquet`` table with a TOML
description (``ride.toml`` beside ``ride.csv``, or ``--describe FILE``; keys in
:mod:`bikeid_core.data.table`, a commented start from ``bikeid describe --template``).

``python -m bikeid_core`` is the same command. Each subcommand's ``--help`` explains its
options. The computation is the package's (:func:`bikeid_core.ident.pipeline.identify`,
:func:`bikeid_core.ident.synthetic.simulate_run`, :func:`bikeid_core.ident.batch.identify_many`);
this module parses arguments, prints and writes.

Files: every output is written atomically (``bikeid_core.files``) and only after the whole
computation succeeded; an existing file is never replaced unless ``--force`` is given (the
command checks before it starts, so a refusal costs nothing). On an error the command prints one
line ``bikeid <command>: error: <message>`` on stderr and exits with status 1 (2 for a usage
error), leaving no output behind. ``bikeid batch`` records a failing run in its table and goes
on; its exit status is 1 when any run failed. Ctrl-C or SIGTERM stops a command with one line
(status 130 or 143) and no output; the worker processes of ``--jobs`` end with the command,
even when it is killed.

Examples
--------
>>> main(["--version"])                           # doctest: +ELLIPSIS
bikeid ...
0
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
import threading
from pathlib import Path

from bikeid_core import __version__
from bikeid_core.files import OverwriteRefused, check_targets, write_bytes, write_text
from bikeid_core.models.rider import GAIN_NAMES, GAIN_UNITS

# Parsing (``--help``, a refused argument) imports no science: the choices of the options are typed
# here, and tests/cli/test_fast.py ties each to the constant of the module that implements it; a
# command imports its science inside its function (``bikeid --help``: 0.3 s instead of 4 s).
#: :data:`bikeid_core.ident.pipeline.DEFAULT_METHOD`, :data:`~bikeid_core.ident.pipeline.METHODS`,
#: ``FIR_WINDOWS``, ``MODELS``, ``DELAYS``.
DEFAULT_METHOD = "direct"
METHODS = ("direct", "two-stage", "whittle")
FIR_WINDOWS = ("thesis", "auto")
MODELS = ("reduced", "full")
DELAYS = ("none", "pade", "exact")
#: :data:`bikeid_core.ident.synthetic.BICYCLES` and ``REMNANT_KINDS``.
BICYCLES = ("run105", "benchmark")
REMNANT_KINDS = ("output", "torque")
#: :data:`bikeid_core.design.validation.METHODS`, ``DIRECT_STARTS`` and ``BOUND_KINDS``.
VALIDATION_METHODS = ("two-stage", "direct", "whittle")
DIRECT_STARTS = ("two-stage", "seeded")
BOUND_KINDS = ("exact", "whittle")
#: :data:`bikeid_core.data.table.ANGLE_UNITS`, ``MIN_RATE``, ``MAX_RATE`` (Hz), ``TABLE_SUFFIXES``.
ANGLE_UNITS = ("rad", "deg")
MIN_RATE, MAX_RATE = 50.0, 2000.0
TABLE_SUFFIXES = (".csv", ".parquet", ".pq")

__all__ = ["main", "build_parser", "parse_gains", "format_gains", "summary", "validation_summary"]

_EPILOG = ("Outputs are written only when the whole run succeeded, atomically, and an existing "
           "file is replaced only with --force. Errors: one line on stderr, exit status 1.")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bikeid`` (subcommands ``identify``, ``simulate``, ``batch``,
    ``export``, ``describe``).

    Returns
    -------
    argparse.ArgumentParser

    Examples
    --------
    >>> build_parser().parse_args(["identify", "run.mat"]).model
    'reduced'
    """
    parser = argparse.ArgumentParser(
        prog="bikeid",
        description="Identify the rider's feedback gains from runs of the instrumented bicycle "
                    "(de Lange 2011; Schwab, de Lange, Happee & Moore 2013), simulate runs with "
                    "known gains, and identify batches of runs.",
        epilog=_EPILOG)
    parser.add_argument("--version", action="store_true", help="print the package version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--method", default=DEFAULT_METHOD, choices=METHODS,
                        help="'two-stage': the thesis's method (FIR estimate of the closed loop, then the "
                             "parametric fit of its steer response); 'direct': the closed loop fitted "
                             "directly to the measured roll and steer angles (default: %(default)s)")
    common.add_argument("--fir-window", default="thesis", choices=FIR_WINDOWS,
                        help="FIR window of the two-stage method: the thesis's (lags to 3.84 s, tapered "
                             "from 2.24 s) or 'auto', a window that follows the identified loop's decay "
                             "(default %(default)s)")
    common.add_argument("--model", default="reduced", choices=MODELS,
                        help="'reduced': greedy reduction of the eight-gain fit and the selected "
                             "model (the smallest stable model within 5 VAF points of the full one, "
                             "as in the book); 'full': all eight gains (default: %(default)s)")
    common.add_argument("--free", default=None, metavar="GAINS",
                        help="fit exactly these gains instead (comma-separated names of "
                             f"{', '.join(GAIN_NAMES)}), and optionally the rider's neuromuscular "
                             "frequency f_c (Hz) and delay tau_d (s, Pade) beside them (direct method); "
                             "overrides --model")
    common.add_argument("--delay", default="none", choices=DELAYS,
                        help="rider time delay: none, Pade approximation (eq 4-42) or exact "
                             "(whole samples); default %(default)s")
    common.add_argument("--tau-d", type=float, default=None, metavar="S",
                        help="time delay in seconds for --delay pade/exact (default 0.03, eq 2-18)")
    common.add_argument("--seed", type=int, default=0, metavar="N",
                        help="seed of the random starts (N, N+1, N+2) and of the bootstrap (N+2011); "
                             "0 reproduces the book (default %(default)s)")
    common.add_argument("--n-boot", type=int, default=None, metavar="N",
                        help="block-bootstrap replicates for the standard errors; 0 skips the "
                             "bootstrap (default: 20 for two-stage, whose recommended interval is the "
                             "bootstrap's; 0 for direct, whose recommended interval needs none)")
    common.add_argument("--force", action="store_true",
                        help="replace existing output files (never done without it)")
    common.add_argument("--describe", default=None, metavar="FILE.toml",
                        help="TOML description of a .csv/.parquet run (default: the .toml beside "
                             "the table, same stem; `bikeid describe --template` prints one)")
    common.add_argument("--bicycle-uncertainty", default="auto", metavar="auto|off|NAME|FILE",
                        help="carry the bicycle parameters' standard uncertainties into ci95_total: "
                             "auto (those a table's bicycle file states; none for a .mat), off (none: "
                             "today's record), a BicycleParameters bicycle (e.g. Rigid: its shipped "
                             "<Name>Benchmark.txt's +/-) or a <Name>Benchmark.txt file")

    p_id = sub.add_parser(
        "identify", parents=[common], epilog=_EPILOG,
        help="identify the rider gains of one run",
        description="Identify the rider gains of one run (a BicycleDataProcessor export of any file "
                    "name and run id, or a described table): validation, pre-processing, FIR estimate, "
                    "the fit of the chosen method (--method direct, the default: the closed loop fitted "
                    "to the measured roll and steer angles, started from the two-stage estimate and "
                    "seeded starts; --method two-stage: the thesis's fit of the FIR steer response), "
                    "reduction, the method's 95 % intervals (direct: spectral sandwich; two-stage: "
                    "remnant block bootstrap) and a quality verdict (a warning: line per flag). Prints a summary and writes DIR/<file stem>.json (all numbers, "
                    "the settings and the package version) and DIR/<file stem>.png (roll and steer fit "
                    "and impulse responses).")
    p_id.add_argument("run", metavar="RUN",
                      help="the run: a BicycleDataProcessor .mat export, or a .csv/.parquet table "
                           "with its TOML description (any sample rate of 50-2000 Hz)")
    p_id.add_argument("--out", default=".", metavar="DIR",
                      help="folder for the .json and .png (created if missing; default: current folder)")
    p_id.add_argument("--json", action="store_true", help="print the JSON record instead of the summary")

    p_sim = sub.add_parser(
        "simulate", epilog=_EPILOG,
        help="write a synthetic run with known gains",
        description="Simulate the book's closed loop (bicycle, H_fw of eq 3-1, rider with "
                    "neuromuscular lag, no delay; the model the fit uses) with known gains, driven "
                    "by lateral pull-force pulses like run 105's, add a remnant with run 105's "
                    "spectrum (scaled), and write it as a .mat export in the format of a measured "
                    "run (200 Hz, same variable names and units, true gains and settings in the "
                    "variable BikeidSynthetic).")
    p_sim.add_argument("--speed", type=float, required=True, metavar="V",
                       help="forward speed in m/s (0.5 to 12)")
    p_sim.add_argument("--gains", type=parse_gains, required=True, metavar="NAME=VALUE,...",
                       help="rider gains, e.g. k_phi_p=36.8,k_phi_d=33,k_delta_i=89.5,k_delta_d=-3.25 "
                            "(names: " + ", ".join(f"{n} [{u}]" for n, u in zip(GAIN_NAMES, GAIN_UNITS))
                            + "; missing gains are 0)")
    p_sim.add_argument("--bicycle", default="run105", choices=BICYCLES,
                       help="bicycle+rider parameters: those of run 105's file (needs it) or the "
                            "Meijaard (2007) benchmark (default %(default)s)")
    p_sim.add_argument("--remnant", type=float, default=1.0, metavar="SCALE",
                       help="remnant amplitude relative to run 105's (0: noise-free; a positive value "
                            "needs run 105; default %(default)s)")
    p_sim.add_argument("--remnant-kind", default="output", choices=REMNANT_KINDS,
                       help="'output': noise added to the roll and steer angles with run 105's remnant "
                            "spectra; 'torque': the rider's remnant as steer torque (before the "
                            "neuromuscular lag) and roll torque inside the loop, with a cross-spectrum "
                            "fitted so that run 105's loop gives run 105's angle remnant "
                            "(default %(default)s, the historical behaviour)")
    p_sim.add_argument("--f-c", type=float, default=None, metavar="HZ",
                       help="the rider's neuromuscular cut-off frequency in Hz (default: eq 2-17's)")
    p_sim.add_argument("--delay", default="none", choices=DELAYS,
                       help="the rider's time delay: none, Pade (eq 4-42) or exact (whole samples; "
                            "not with --remnant-kind torque); default %(default)s")
    p_sim.add_argument("--tau-d", type=float, default=None, metavar="S",
                       help="time delay in seconds for --delay pade/exact (default 0.03, eq 2-18)")
    p_sim.add_argument("--seed", type=int, default=0, metavar="N",
                       help="seed of the pulse train and the remnant (default %(default)s)")
    p_sim.add_argument("--duration", type=float, default=60.0, metavar="S",
                       help="record length in seconds, 13 to 600 (default %(default)s)")
    p_sim.add_argument("--run-id", type=int, default=0, metavar="N",
                       help="RunID stored in the file (default %(default)s)")
    p_sim.add_argument("-o", "--output", required=True, metavar="FILE.mat", help="file to write")
    p_sim.add_argument("--force", action="store_true", help="replace an existing FILE.mat")

    p_b = sub.add_parser(
        "batch", parents=[common], epilog=_EPILOG,
        help="identify many runs into one table",
        description="Identify every run given (a folder stands for its .mat files) with the "
                    "settings of 'identify', in parallel, and write one row per file to "
                    "DIR/gains.csv: file, run id, rider, speed, the eight gains (0 when fixed), "
                    "their bootstrap (se_<gain>) and Jacobian (se_jac_<gain>) standard errors, "
                    "VAF, the quality verdict (ok or the flag codes), status and error message. A "
                    "failing run is recorded and the others go on; the exit status is 1 when any "
                    "run failed.")
    p_b.add_argument("items", nargs="+", metavar="FOLDER_OR_FILE",
                     help="runs (.mat files, .csv/.parquet tables) or folders of runs (their .mat "
                          "files and the tables that have a .toml description beside them)")
    p_b.add_argument("--jobs", type=int, default=1, metavar="N",
                     help="worker processes (default %(default)s)")
    p_b.add_argument("--out", default=".", metavar="DIR",
                     help="folder for gains.csv (created if missing; default: current folder)")
    p_b.add_argument("--no-progress", action="store_true", help="no progress bar")

    _add_validate(sub)
    p_x = sub.add_parser(
        "export", epilog=_EPILOG,
        help="write a run as a table with its description and bicycle file",
        description="Write a run (a .mat export, or a table) as a .csv or .parquet table, its TOML "
                    "description (same stem, .toml) and its bicycle parameter file "
                    "(<stem>_bicycle.txt, BicycleParameters' benchmark format): a working example "
                    "of the table format. Identifying the table gives the gains of the run. The "
                    "force point written for a .mat export is the one whose force map is the "
                    "thesis's eq 3-1 on that bicycle (the map the .mat's fit uses).")
    p_x.add_argument("run", metavar="RUN", help="the run to export (.mat, .csv or .parquet)")
    p_x.add_argument("-o", "--output", required=True, metavar="TABLE",
                     help="the table to write: ride.csv or ride.parquet")
    p_x.add_argument("--angle-unit", default="rad", choices=ANGLE_UNITS,
                     help="unit of the angle and rate columns (default %(default)s)")
    p_x.add_argument("--rate", type=float, default=None, metavar="HZ",
                     help=f"sample rate of the table, {MIN_RATE:g}-{MAX_RATE:g} Hz "
                          "(polyphase resampling; default: the run's, 200 Hz)")
    p_x.add_argument("--describe", default=None, metavar="FILE.toml",
                     help="description of RUN when it is a table")
    p_x.add_argument("--force", action="store_true", help="replace existing files")

    p_d = sub.add_parser(
        "describe", epilog=_EPILOG,
        help="print a description template, or check a table and its description",
        description="With --template: print a commented TOML description to start from "
                    "(bikeid describe --template > ride.toml). With a table: read it with its "
                    "description, validate both, and print what bikeid will use (rate, columns, "
                    "samples, speed, bicycle, force map).")
    p_d.add_argument("table", nargs="?", metavar="TABLE", help="a .csv/.parquet run to check")
    p_d.add_argument("--template", action="store_true", help="print the commented template")
    p_d.add_argument("--describe", default=None, metavar="FILE.toml",
                     help="the description (default: beside the table)")
    return parser


def _add_validate(sub) -> None:
    """The ``validate`` subcommand (the method study of one protocol)."""
    p_v = sub.add_parser(
        "validate", epilog=_EPILOG,
        help="how well do the methods recover known gains with your protocol?",
        description="The method study: simulate N synthetic runs with the given gains at the given "
                    "speed (run 105's pull-force protocol, a remnant scaled to run 105's), identify "
                    "each with each method and the structure of the gains given, and write "
                    "DIR/validation.json (per method and gain: truth, mean, bias_pct, spread_pct, "
                    "rmse_pct, coverage of the 95 % intervals with its Clopper-Pearson interval, "
                    "median_halfwidth_pct, crb_sd_pct (the Cramér–Rao bound of the runs), efficiency "
                    "(bound variance / mean squared error), n_runs; coverage_all_gains; n_failed with "
                    "reasons; the settings; every run) "
                    "and DIR/validation.png (each run's estimate and interval).")
    p_v.add_argument("--speed", type=float, required=True, metavar="V", help="forward speed in m/s (0.5 to 12)")
    p_v.add_argument("--gains", type=parse_gains, required=True, metavar="NAME=VALUE,...",
                     help="the true rider, e.g. k_phi_p=36.8,k_phi_d=33,k_delta_i=89.5,k_delta_d=-3.25; "
                          "the gains given are the ones identified")
    p_v.add_argument("--runs", type=int, default=10, metavar="N", help="synthetic runs (default %(default)s)")
    p_v.add_argument("--method", default=None, metavar="M[,M]",
                     help="methods, comma-separated, of " + ", ".join(VALIDATION_METHODS)
                          + " (default: every method this version can run)")
    p_v.add_argument("--remnant-kind", default="torque", choices=REMNANT_KINDS,
                     help="'torque' (the rider's remnant inside the loop, the realistic case) or "
                          "'output' (noise on the measured angles); default %(default)s")
    p_v.add_argument("--remnant", type=float, default=1.0, metavar="SCALE",
                     help="remnant amplitude relative to run 105's (0: noise-free; default %(default)s)")
    p_v.add_argument("--bicycle", default="run105", choices=BICYCLES,
                     help="bicycle+rider parameters (default %(default)s)")
    p_v.add_argument("--duration", type=float, default=60.0, metavar="S",
                     help="record length of each run in seconds (default %(default)s)")
    p_v.add_argument("--n-boot", type=int, default=0, metavar="N",
                     help="bootstrap replicates per identification (default %(default)s: the "
                          "method's interval without a bootstrap)")
    p_v.add_argument("--direct-start", default="two-stage", choices=DIRECT_STARTS,
                     help="starts of the direct method: from the two-stage estimate, or the seeded random "
                          "starts of 'bikeid identify --method direct' (default %(default)s)")
    p_v.add_argument("--n-starts", type=int, default=None, metavar="N",
                     help="starts per identification (default: each method's own)")
    p_v.add_argument("--seed", type=int, default=0, metavar="S",
                     help="run i has seed S + i (default %(default)s)")
    p_v.add_argument("--adequacy-runs", type=int, default=0, metavar="N",
                     help="also measure the adequacy checks' false-alarm rates on N runs of the given truth "
                          "(and their power with --truth-f-c/--truth-delay); recorded as 'adequacy' "
                          "(default %(default)s: not measured)")
    p_v.add_argument("--truth-f-c", type=float, default=None, metavar="HZ",
                     help="a mismatched truth for the adequacy power: the rider with this neuromuscular "
                          "frequency closest to the given one")
    p_v.add_argument("--truth-delay", type=float, default=None, metavar="S",
                     help="a mismatched truth for the adequacy power: the rider with this delay (s, Pade) "
                          "closest to the given one")
    p_v.add_argument("--bound", default="exact", choices=BOUND_KINDS + ("none",),
                     help="Cramér–Rao bound of each run: the exact finite-record bound (a few CPU seconds "
                          "per run), its Whittle approximation, or none (default %(default)s)")
    p_v.add_argument("--jobs", type=int, default=1, metavar="J", help="worker processes (default %(default)s)")
    p_v.add_argument("--out", default=".", metavar="DIR",
                     help="folder for validation.json and validation.png (default: current folder)")
    p_v.add_argument("--force", action="store_true", help="replace existing output files")
    p_v.add_argument("--no-progress", action="store_true", help="no progress bar")
    p_v.add_argument("--bicycle-uncertainty", default=None, metavar="NAME|FILE",
                     help="draw each run's bicycle from these standard uncertainties (a BicycleParameters "
                          "bicycle, e.g. Rigid, or a <Name>Benchmark.txt with +/-) and identify it with the "
                          "nominal bicycle and ci95_total (direct method): writes DIR/bicycle_study.json "
                          "(bias, coverage of ci95 and of ci95_total per gain) instead of the method study")


def parse_gains(text: str) -> dict:
    """``"k_phi_p=36.8,k_phi_d=33"`` -> ``{"k_phi_p": 36.8, "k_phi_d": 33.0}``.

    Raises :class:`argparse.ArgumentTypeError` (shown by argparse as a usage error) for an
    unknown name, a repeated name or a value that is not a finite number.

    Parameters
    ----------
    text : str
        Comma-separated ``NAME=VALUE`` pairs; names from ``GAIN_NAMES``, values finite numbers in
        the gains' units (N m/rad, N m s/rad, ...).

    Examples
    --------
    >>> parse_gains("k_phi_p=36.8, k_delta_d=-3.25")
    {'k_phi_p': 36.8, 'k_delta_d': -3.25}
    """
    out = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, eq, value = part.partition("=")
        name = name.strip()
        if not eq or name not in GAIN_NAMES:
            raise argparse.ArgumentTypeError(
                f"{part!r} is not NAME=VALUE with NAME one of {', '.join(GAIN_NAMES)}")
        if name in out:
            raise argparse.ArgumentTypeError(f"gain {name} given twice")
        try:
            x = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name}: {value.strip()!r} is not a number") from None
        if not math.isfinite(x):
            raise argparse.ArgumentTypeError(f"{name}: {x} is not finite")
        out[name] = x
    if not out:
        raise argparse.ArgumentTypeError("no gains given")
    return out


def format_gains(gains: dict) -> str:
    """``{"k_phi_p": 36.8, ...}`` as the ``--gains`` argument (the inverse of :func:`parse_gains`).

    Values are written with six significant digits (those become a simulated run's true gains).

    Parameters
    ----------
    gains : dict of str -> float
        Gains by name (``GAIN_NAMES``), in their units (N m/rad, ...).

    Returns
    -------
    str

    Examples
    --------
    >>> format_gains({"k_phi_p": 36.814750325, "k_delta_d": -3.25})
    'k_phi_p=36.8148,k_delta_d=-3.25'
    """
    return ",".join(f"{n}={v:.6g}" for n, v in gains.items())


def summary(res) -> str:
    """The printed summary of an identification: run, gains with standard errors, VAF, poles.

    Parameters
    ----------
    res : bikeid_core.ident.pipeline.Identification

    Returns
    -------
    str
        Several lines.
    """
    md = res.metadata
    src_fs = md.get("source_fs")
    resampled = f" (resampled from {src_fs:g} Hz)" if src_fs and src_fs != md.get("fs") else ""
    lines = [f"run {res.run_id} ({res.name}): rider {res.rider}, {res.speed:.3f} m/s, "
             f"{md.get('duration', float('nan')):.1f} s at {md.get('fs', float('nan')):g} Hz{resampled}, "
             f"{md.get('datetime', '')}, {md.get('maneuver', '')}, {md.get('environment', '')}",
             f"method {res.method}, model: {_model_text(res)}, delay {res.settings['delay']}"
             + (f" (tau_d = {res.settings['tau_d']:g} s)" if res.settings["delay"] != "none" else "")
             + f"; FIR VAF roll {res.vaf_fir['roll']:.1f} %, steer {res.vaf_fir['steer']:.1f} %",
             f"  {'gain':<11s} {'value':>10s} {'ci95 low':>10s} {'ci95 high':>10s} {'se boot':>9s} "
             f"{'se Jac':>9s}  unit"]
    true = md.get("true_gains")
    if true:
        lines[-1] += "            true"
    for n in res.free:
        se_b = res.stderr_bootstrap.get(n)
        lo, hi = res.ci95.get(n, (None, None))
        line = (f"  {n:<11s} {res.gains[n]:10.3f} {_fmt(lo, 10)} {_fmt(hi, 10)} {_fmt(se_b, 9)} "
                f"{_fmt(res.stderr_jacobian[n], 9)}  {_unit(n):<14s}")
        if true:
            tv = true.get(n, 0.0) if n in GAIN_NAMES else md.get("synthetic", {}).get(n)
            line += f"  {_fmt(tv, 10)}"
        lines.append(line)
    lines.append(f"  (ci95: {res.ci95_kind}, {res.settings.get('ci95_method', '')})")
    if res.bicycle_uncertainty.get("error"):
        lines.append(f"  (no ci95_total: {res.bicycle_uncertainty['error']})")
    if res.ci95_total:   # the bicycle's share (--bicycle-uncertainty)
        lines.append(f"  with the bicycle's uncertainty ({res.ci95_total_kind}; "
                     f"{res.bicycle_uncertainty['source']}):")
        for n in res.free:
            lo, hi = res.ci95_total[n]
            lines.append(f"  {n:<11s} ci95_total [{_fmt(lo, 0)}, {_fmt(hi, 0)}], se bicycle "
                         f"{_fmt(res.bicycle_uncertainty['stderr_bicycle'][n], 0, '.4f')}")
    if res.bootstrap["n_boot"]:
        b = res.bootstrap
        lines.append(f"  (bootstrap: {b['n_boot']} replicates, {b['n_unstable']} unstable, "
                     f"{b['n_runaway']} ran away)")
    vm = "n/a" if res.vaf_measured is None else f"{res.vaf_measured:.2f} %"
    if res.method == "two-stage":
        lines.append(f"VAF {res.vaf:.2f} % against the FIR response, {vm} against the measured steer angle")
    else:
        lines.append(f"VAF {vm} against the measured steer angle")
    poles = [p for p in res.poles if p.imag >= 0]
    txt = ", ".join(f"{p.real:.2f}" if p.imag == 0 else f"{p.real:.2f} ± {p.imag:.2f}j" for p in poles)
    lines.append(f"closed-loop poles (1/s): {txt} -> {'stable' if res.stable else 'UNSTABLE'}")
    checks = res.quality.get("checks") or {}
    if checks:
        lines.append("adequacy checks: " + ", ".join(
            f"{n} {'n/a' if c['statistic'] is None else format(c['statistic'], '.2f')}"
            f" ({'passed' if c['passed'] else 'not computed' if c['passed'] is None else 'FAILED'}, "
            f"threshold {c['threshold']:g})" for n, c in checks.items()))
    for f in res.quality["flags"]:
        lines.append(f"warning: {f['message']}")
    lines.append(f"time {res.timings['total']:.1f} s")
    return "\n".join(lines)


def main(argv=None) -> int:
    """Entry point of ``bikeid`` (and ``python -m bikeid_core``).

    Parameters
    ----------
    argv : list of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status: 0 success, 1 error (or a failed run in a batch), 2 usage error, 130 stopped by
        Ctrl-C, 143 stopped by SIGTERM (one line on stderr; the workers of --jobs end with it).
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        print(f"bikeid {__version__}")
        return 0
    if args.command is None:
        parser.print_help()
        return 2
    command = {"identify": _identify, "simulate": _simulate, "batch": _batch, "validate": _validate,
               "export": _export, "describe": _describe}[args.command]
    previous = _on_sigterm_raise()
    try:
        return command(args)
    except KeyboardInterrupt as exc:   # Ctrl-C, or SIGTERM (_Terminated): one line, no traceback
        how = "SIGTERM" if isinstance(exc, _Terminated) else "Ctrl-C"
        print(f"bikeid {args.command}: stopped by {how}; outputs are written only when a command finishes",
              file=sys.stderr)
        return 143 if isinstance(exc, _Terminated) else 130
    except OverwriteRefused as exc:  # the library says overwrite=True; the command's word is --force
        print(f"bikeid {args.command}: error: {exc.path} {exc.detail}; pass --force to replace it",
              file=sys.stderr)
        return 1
    except (ValueError, OSError) as exc:
        # bad input (not a run, NaNs, no pulses...), refused overwrite, unreadable file
        print(f"bikeid {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 1
    except Exception as exc:  # anything else is a bug: still one line, with its type
        from bikeid_core.ident.batch import one_line

        print(f"bikeid {args.command}: error: unexpected {one_line(exc)} (please report)",
              file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


class _Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so that the command stops as on Ctrl-C (its workers
    are stopped by ``ident.batch.map_tasks``, nothing half-written is left)."""


def _raise_terminated(signum, frame):
    raise _Terminated()


def _on_sigterm_raise():
    """Make SIGTERM raise :class:`_Terminated` while a command runs; return the previous handler
    (None when not in the main thread, where handlers cannot be set)."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


# --------------------------------------------------------------------------- private


def _identify_kw(args) -> dict:
    model = args.model if args.free is None else tuple(p.strip() for p in args.free.split(",") if p.strip())
    return {"method": args.method, "model": model, "delay": args.delay, "seed": args.seed,
            "n_boot": args.n_boot, "tau_d": args.tau_d, "fir_window": args.fir_window,
            "describe": args.describe, "bicycle_uncertainty": _bicycle_uncertainty(args.bicycle_uncertainty)}


def _bicycle_uncertainty(value):
    """``--bicycle-uncertainty``: "auto"/"off" as given, else the +/- of a shipped bicycle or a file."""
    if value in ("auto", "off"):
        return value
    from bikeid_core.data import bicycle_file

    path = bicycle_file.shipped_benchmark_files().get(value, Path(value))
    if not path.exists():
        raise FileNotFoundError(f"--bicycle-uncertainty {value}: neither auto, off, a bicycle BicycleParameters "
                                f"ships ({', '.join(bicycle_file.shipped_benchmark_files())}) nor a file")
    unc = bicycle_file.read_bicycle_file(path).uncertainties
    if not any(v > 0 for v in unc.values()):
        raise ValueError(f"--bicycle-uncertainty {value}: {path} states no uncertainty above 0")
    return unc


def _identify(args) -> int:
    src = Path(args.run)
    out_dir = Path(args.out)
    targets = [out_dir / f"{src.stem}.json", out_dir / f"{src.stem}.png"]
    check_targets(targets, args.force)  # before computing: a dangling link, a read-only folder...
    from bikeid_core.ident import pipeline
    from bikeid_core.plotting.identify import figure_png, identification_figure

    res = pipeline.identify(src, **_identify_kw(args))
    record = json.dumps(res.to_dict(), indent=2, sort_keys=True) + "\n"
    tr = res.traces
    fig = identification_figure(tr["t"], tr["steer"], tr["steer_fir"], tr["steer_model"], tr["tau"],
                                tr["g_fir"], tr["g_model"],
                                title=f"{res.name}: run {res.run_id}, {res.rider}, {res.speed:.2f} m/s, "
                                      f"{_model_text(res)}, VAF {res.vaf:.1f} %",
                                model_label=f"{sum(n in GAIN_NAMES for n in res.free)}-gain model",
                                roll=tr.get("roll"),
                                roll_fir=tr.get("roll_fir"), roll_model=tr.get("roll_model"))
    png = figure_png(fig)
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_all([(targets[0], record.encode()), (targets[1], png)], args.force)
    print(record if args.json else summary(res), end="" if args.json else "\n")
    if not args.json:
        print(f"wrote {targets[0]} and {targets[1]}")
    return 0


def _simulate(args) -> int:
    out = Path(args.output)
    if out.suffix.lower() != ".mat":
        raise ValueError(f"-o must name a .mat file, got {str(out)!r}")
    if not out.parent.is_dir() and not out.parent.is_symlink():
        raise FileNotFoundError(f"folder {out.parent} does not exist")
    check_targets([out], args.force)
    from bikeid_core.ident import synthetic

    run = synthetic.simulate_run(args.speed, args.gains, bicycle=args.bicycle, remnant_scale=args.remnant,
                                 seed=args.seed, duration=args.duration, run_id=args.run_id,
                                 remnant_kind=args.remnant_kind, f_c=args.f_c, delay=args.delay,
                                 tau_d=args.tau_d)
    synthetic.write_run(run, out, overwrite=args.force)
    md = run.metadata
    gains = ", ".join(f"{n}={v:g}" for n, v in md["true_gains"].items() if v != 0)
    print(f"wrote {out}: {run.duration:.1f} s at {run.fs:g} Hz, {len(md['pulses'])} pull-force pulses, "
          f"{md['speed']:g} m/s, bicycle {md['bicycle']}, {md['remnant_kind']} remnant x{md['remnant_scale']:g}, "
          f"seed {md['seed']}, f_c {md['f_c']:.3g} Hz, delay {md['delay']}"
          + (f" ({md['tau_d']:g} s)" if md["delay"] != "none" else "") + "; "
          f"true gains {gains}")
    return 0


def _batch(args) -> int:
    out_dir = Path(args.out)
    target = out_dir / "gains.csv"
    check_targets([target], args.force)
    jobs = args.jobs if args.jobs >= 1 else _bad_jobs(args.jobs)
    from bikeid_core.ident import batch

    items = batch.expand_items(args.items)
    kw = _identify_kw(args)
    table = batch.identify_many(items, jobs=jobs, progress=not args.no_progress, **kw)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_text(target, table.to_csv(index=False), overwrite=args.force)
    failed = table[table["status"] != "ok"]
    for _, row in failed.iterrows():
        print(f"bikeid batch: {row['file']}: {row['error']}", file=sys.stderr)
    print(f"{len(table)} run(s): {len(table) - len(failed)} identified, {len(failed)} failed; wrote {target}")
    return 1 if len(failed) else 0


def _validate(args) -> int:
    out_dir = Path(args.out)
    if args.bicycle_uncertainty is not None:   # the bicycle's uncertainty drawn into each run
        return _bicycle_study(args, out_dir)
    targets = [out_dir / "validation.json", out_dir / "validation.png"]
    check_targets(targets, args.force)  # before computing
    if args.runs < 1:
        raise ValueError(f"--runs must be >= 1, got {args.runs}")
    if args.adequacy_runs < 0 or ((args.truth_f_c is not None or args.truth_delay is not None)
                                  and args.adequacy_runs < 1):
        raise ValueError(f"--adequacy-runs must be >= 1 with --truth-f-c/--truth-delay (and >= 0), "
                         f"got {args.adequacy_runs}")
    jobs = args.jobs if args.jobs >= 1 else _bad_jobs(args.jobs)
    methods = None
    if args.method is not None:
        methods = tuple(m.strip() for m in args.method.split(",") if m.strip())
        bad = [m for m in methods if m not in VALIDATION_METHODS]
        if bad or not methods:
            raise ValueError(f"--method must be a comma-separated list of {', '.join(VALIDATION_METHODS)}, "
                             f"got {args.method!r}")
    import numpy as np

    from bikeid_core.design import validation
    from bikeid_core.plotting.identify import figure_png
    from bikeid_core.plotting.validation import estimates_figure
    from bikeid_core.results import to_jsonable

    rec = validation.protocol_study(args.speed, args.gains, methods=methods, n_runs=args.runs, seed=args.seed,
                                    remnant_kind=args.remnant_kind, remnant_scale=args.remnant,
                                    bicycle=args.bicycle, duration=args.duration, n_boot=args.n_boot,
                                    jobs=jobs, progress=not args.no_progress, n_starts=args.n_starts,
                                    direct_start=args.direct_start, bound=None if args.bound == "none" else args.bound)
    if args.adequacy_runs > 0 or args.truth_f_c is not None or args.truth_delay is not None:
        rec["adequacy"] = _adequacy_record(args)
    rec["package_version"] = __version__
    text = json.dumps(to_jsonable(rec), indent=2, sort_keys=True) + "\n"
    gains = list(rec["true_gains"])
    est, ivs = {}, {}
    for m in rec["methods"]:
        rows = [r for r in rec["runs"] if r["method"] == m]
        est[m] = {g: np.array([r["gains"][g] if r["gains"] else np.nan for r in rows]) for g in gains}
        ivs[m] = {g: np.array([r["ci95"][g] if r["ci95"] else [np.nan, np.nan] for r in rows]) for g in gains}
    fig = estimates_figure(gains, rec["true_gains"], est, ivs,
                           title=f"{args.runs} synthetic runs at {args.speed:g} m/s, {args.remnant_kind} remnant "
                                 f"x{args.remnant:g}")
    out_dir.mkdir(parents=True, exist_ok=True)
    _write_all([(targets[0], text.encode()), (targets[1], figure_png(fig))], args.force)
    print(validation_summary(rec))
    print(f"wrote {targets[0]} and {targets[1]}")
    return 0


def _adequacy_record(args) -> dict:
    """The adequacy checks' false alarms (and power) of ``bikeid validate`` (design.adequacy)."""
    from bikeid_core.design import adequacy

    return adequacy.validation_record(args.speed, args.gains, n_runs=args.adequacy_runs, seed=args.seed,
                                      duration=args.duration, truth_f_c=args.truth_f_c,
                                      truth_tau_d=args.truth_delay)


def validation_summary(rec: dict) -> str:
    """The printed summary of ``bikeid validate``: one table per method.

    Parameters
    ----------
    rec : dict
        :func:`bikeid_core.design.validation.protocol_study` output.

    Returns
    -------
    str
        Several lines.
    """
    st = rec["settings"]
    lines = [f"{st['n_runs']} synthetic run(s) at {rec['speed']:g} m/s, {st['remnant_kind']} remnant "
             f"x{st['remnant_scale']:g}, bicycle {st['bicycle']}, seeds {st['seed']}..{st['seed'] + st['n_runs'] - 1}, "
             f"{rec['time_s']:.1f} s"]
    for m, s in rec["methods"].items():
        kinds = ", ".join(s["ci95_kinds"]) or "none"
        lines.append(f"method {m}: {s['n_runs']} identified, {s['n_failed']} failed; intervals: {kinds}")
        c = s.get("coverage_all_gains") or {}
        if c.get("coverage") is not None:
            lo, hi = c["coverage_ci95"]
            lines.append(f"  coverage at {rec['speed']:g} m/s, every gain: {c['coverage']:.3f} "
                         f"(Clopper-Pearson {lo:.3f}-{hi:.3f}, {c['n']} intervals)")
        lines.append(f"  {'gain':<11s} {'truth':>9s} {'mean':>9s} {'bias %':>7s} {'spread %':>8s} "
                     f"{'rmse %':>7s} {'coverage':>8s} {'(95 % CI)':>13s} {'half-width %':>12s} "
                     f"{'bound sd %':>10s} {'efficiency':>10s}")
        for g, e in s["gains"].items():
            cov = "n/a" if e["coverage"] is None else f"{e['coverage']:.2f}"
            ci = "" if e["coverage_ci95"] is None else f"({e['coverage_ci95'][0]:.2f}-{e['coverage_ci95'][1]:.2f})"
            lines.append(f"  {g:<11s} {e['truth']:9.3f} {_fmt(e['mean'], 9)} {_fmt(e['bias_pct'], 7, '.2f')} "
                         f"{_fmt(e['spread_pct'], 8, '.2f')} {_fmt(e['rmse_pct'], 7, '.2f')} {cov:>8s} {ci:>13s} "
                         f"{_fmt(e['median_halfwidth_pct'], 12, '.2f')} {_fmt(e.get('crb_sd_pct'), 10, '.2f')} "
                         f"{_fmt(e.get('efficiency'), 10, '.2f')}")
        for f in s["failures"]:
            lines.append(f"  failed: seed {f['seed']}: {f['error']}")
    for kind, a in (rec.get("adequacy") or {}).items():
        if kind == "target":
            continue
        rates = ", ".join(f"{n} {c['n_failed']}/{a['n_runs']}" for n, c in a["checks"].items())
        lines.append(f"adequacy {kind.replace('_', ' ')}: {rates}; verdict flagged {a['n_flagged']}/{a['n_runs']}")
    return "\n".join(lines)


def _export(args) -> int:
    out = Path(args.output)
    if out.suffix.lower() not in TABLE_SUFFIXES:
        raise ValueError(f"-o must name a .csv or .parquet table, got {str(out)!r}")
    bike = out.with_name(f"{out.stem}_bicycle.txt")
    targets = {"table": out, "description": out.with_suffix(".toml"), "bicycle file": bike}
    check_targets(targets.values(), args.force)   # the folder may be missing: it is created below
    from bikeid_core.data import table as run_table

    _refuse_own_inputs(run_table, Path(args.run), args.describe, targets)
    run = run_table.load_any(args.run, args.describe)
    new = [d for d in (out.parent, *out.parent.parents) if not d.exists()]   # created here, removed on failure
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        paths = run_table.export_run(run, out, overwrite=args.force, angle_unit=args.angle_unit,
                                     sample_rate=args.rate)
    except BaseException:
        for d in new:
            with contextlib.suppress(OSError):
                d.rmdir()
        raise
    rate = run.fs if args.rate is None else args.rate
    print(f"wrote {paths['table']} ({run.n_samples} samples of run {run.run_id} at {rate:g} Hz, angles "
          f"in {args.angle_unit}), {paths['description']} and {paths['bicycle']}; identify it with "
          f"`bikeid identify {paths['table']}`")
    return 0


def _describe(args) -> int:
    from bikeid_core.data import table as run_table

    if args.template:
        if args.table is not None:
            raise ValueError("give either --template or a table, not both")
        print(run_table.template(), end="")
        return 0
    if args.table is None:
        raise ValueError("give a table to check, or --template to print a description to start from")
    src = Path(args.table)
    run = run_table.load_any(src, args.describe)
    rate = f"{run.fs:g} Hz" if run.source_fs is None else f"{run.fs:g} Hz (resampled from {run.source_fs:g} Hz)"
    H = run.H_fw
    print(f"{src}: run {run.run_id}, rider {run.rider or '?'}, bicycle {run.bicycle}, "
          f"{run.n_samples} samples ({run.duration:.1f} s) at {rate}, mean speed "
          f"{run.mean_speed:.3f} m/s; force point {list(run.force_point) if run.force_point else 'n/a'} m "
          + (f"-> H_fw = [{H[0]:.6g}, {H[1]:.6g}] m" if H is not None else "(.mat: H_fw of eq 3-1)")
          + "; the description is valid")
    if run.description is not None:   # which bicycle the [bicycle] parameters describe
        d = run_table.read_description(run.description)
        print(f"bicycle parameters ({d.parameters_source}): {d.bicycle_summary}")
    return 0


def _bicycle_study(args, out_dir) -> int:
    target = out_dir / "bicycle_study.json"
    check_targets([target], args.force)
    if args.runs < 1:
        raise ValueError(f"--runs must be >= 1, got {args.runs}")
    sigma = _bicycle_uncertainty(args.bicycle_uncertainty)
    from bikeid_core.design import bicycle_study
    from bikeid_core.results import to_jsonable

    kw = {"n_starts": args.n_starts or 1, "direct_start": "seeded", "n_boot": args.n_boot}
    rec = bicycle_study.bicycle_study(
        args.speed, args.gains, sigma, n_runs=args.runs, seed=args.seed, bicycle=args.bicycle,
        duration=args.duration, remnant_scale=args.remnant, remnant_kind=args.remnant_kind, identify_kw=kw,
        progress=None if args.no_progress else (lambda i, n: print(f"bikeid validate: run {i}/{n}", file=sys.stderr)))
    rec["package_version"] = __version__
    out_dir.mkdir(parents=True, exist_ok=True)
    write_text(target, json.dumps(to_jsonable(rec), indent=2, sort_keys=True) + "\n", overwrite=args.force)
    for g, e in rec["summary"].items():
        if not e["n_runs"]:
            print(f"  {g:<11s} no run identified ({e['n_failed']} failed)")
            continue
        c, ct = e["coverage_ci95"], e["coverage_total_ci95"]
        print(f"  {g:<11s} bias {e['bias_pct']:+7.2f} %  coverage ci95 {e['coverage']:.2f} [{c[0]:.2f}, {c[1]:.2f}]"
              f"  ci95_total {e['coverage_total']:.2f} [{ct[0]:.2f}, {ct[1]:.2f}]  ({e['n_runs']} runs, "
              f"{e['n_failed']} failed)")
    print(f"wrote {target}")
    return 0


def _refuse_own_inputs(run_table, src: Path, describe, targets: dict) -> None:
    """Refuse an export onto its own input (the run, its description, its bicycle file): --force
    replaces earlier outputs, never the files being read (a user's .toml with its comments)."""
    inputs = {"run": src}
    if src.suffix.lower() in TABLE_SUFFIXES:
        desc = run_table.description_path(src, describe)
        inputs["description"] = desc
        with contextlib.suppress(ValueError, OSError):   # an unreadable one is load_any's error
            source = run_table.read_description(desc).parameters_source
            if source != "inline":
                inputs["bicycle file"] = Path(source)
    for kind, target in targets.items():
        for what, path in inputs.items():
            if target.resolve() == path.resolve():
                read = "the run being exported" if what == "run" else f"the {what} of the run being exported"
                raise ValueError(f"{target} (the export's {kind}) is {read}: write the export under another "
                                 "name (-o); --force never replaces an input")


def _bad_jobs(jobs):
    raise ValueError(f"--jobs must be >= 1, got {jobs}")


def _write_all(items, overwrite: bool) -> None:
    """Write every (path, bytes); if one fails, remove the ones this call created."""
    created = []
    try:
        for path, content in items:
            existed = path.exists()
            write_bytes(path, content, overwrite=overwrite)
            if not existed:
                created.append(path)
    except BaseException:
        for p in created:
            with contextlib.suppress(OSError):
                p.unlink()
        raise


def _model_text(res) -> str:
    kind = res.settings["model"]
    kind = kind if isinstance(kind, str) else "fixed structure"
    n_gains = sum(n in GAIN_NAMES for n in res.free)
    extra = [n for n in res.free if n not in GAIN_NAMES]
    return f"{kind} ({n_gains} of 8 gains" + (f", {', '.join(extra)} free)" if extra else ")")


def _unit(name: str) -> str:
    """Unit of a gain or of a rider parameter (f_c in Hz, tau_d in s)."""
    return GAIN_UNITS[GAIN_NAMES.index(name)] if name in GAIN_NAMES else {"f_c": "Hz", "tau_d": "s"}.get(name, "")


def _fmt(x, width: int, spec: str = ".3f") -> str:
    return f"{'n/a':>{width}s}" if x is None else f"{x:{width}{spec}}"
