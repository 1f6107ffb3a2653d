"""The command starts instantly: parsing, ``--help`` and a refused argument import no science.

``bikeid_core.cli`` types the choices of its options (so that ``bikeid --help`` does not import
scipy, pandas, matplotlib, sympy or python-control, 4 s on the build machine); these tests tie
each typed choice to the constant of the module that implements it, and check in a fresh
interpreter which modules parsing imports.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from bikeid_core import cli

ROOT = Path(__file__).resolve().parents[2]
HEAVY = ("scipy", "pandas", "matplotlib", "sympy", "control")


def test_typed_choices_are_the_implementations():
    from bikeid_core.data import table
    from bikeid_core.design import validation
    from bikeid_core.ident import pipeline, synthetic

    assert cli.DEFAULT_METHOD == pipeline.DEFAULT_METHOD
    assert cli.METHODS == tuple(pipeline.METHODS)
    assert cli.FIR_WINDOWS == tuple(pipeline.FIR_WINDOWS)
    assert cli.MODELS == tuple(pipeline.MODELS)
    assert cli.DELAYS == tuple(pipeline.DELAYS)
    assert cli.BICYCLES == tuple(synthetic.BICYCLES)
    assert cli.REMNANT_KINDS == tuple(synthetic.REMNANT_KINDS)
    assert cli.VALIDATION_METHODS == tuple(validation.METHODS)
    assert cli.DIRECT_STARTS == tuple(validation.DIRECT_STARTS)
    assert cli.BOUND_KINDS == tuple(validation.BOUND_KINDS)
    assert cli.ANGLE_UNITS == tuple(table.ANGLE_UNITS)
    assert (cli.MIN_RATE, cli.MAX_RATE) == (table.MIN_RATE, table.MAX_RATE)
    assert cli.TABLE_SUFFIXES == tuple(table.TABLE_SUFFIXES)


_PROBE = """
import contextlib, io, json, sys
from bikeid_core import cli
statuses = []
for argv in {argvs!r}:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            statuses.append(cli.main(argv))
        except SystemExit as exc:
            statuses.append(exc.code)
heavy = sorted(m for m in {heavy!r} if m in sys.modules)
print(json.dumps({{"statuses": statuses, "heavy": heavy}}))
"""

#: Each must end before any science is imported: help texts, usage errors, and the refusals the
#: commands make before computing (an output of the wrong kind, a bad --jobs or --method).
ARGVS = [
    ["--help"], ["--version"], [],
    *([c, "--help"] for c in ("identify", "simulate", "batch", "validate", "export", "describe")),
    ["identify"], ["identify", "r.mat", "--method", "whittle-or-not"], ["identify", "r.mat", "--seed", "x"],
    ["simulate", "--speed", "fast", "--gains", "k_phi_p=1", "-o", "x.mat"],
    ["simulate", "--speed", "3", "--gains", "k_phi_p=1,k_phi_p=2", "-o", "x.mat"],
    ["simulate", "--speed", "3", "--gains", "k_phi_p=1", "-o", "x.txt"],
    ["validate", "--speed", "3", "--gains", "k_phi_p=1", "--method", "nope", "--out", "{tmp}"],
    ["validate", "--speed", "3", "--gains", "k_phi_p=1", "--runs", "0", "--out", "{tmp}"],
    ["batch", "x.mat", "--jobs", "0", "--out", "{tmp}"],
    ["export", "r.mat", "-o", "x.txt"],
]


def test_parsing_imports_no_science(tmp_path):
    argvs = [[a.replace("{tmp}", str(tmp_path)) for a in argv] for argv in ARGVS]
    code = _PROBE.format(argvs=argvs, heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""}, check=True).stdout
    got = json.loads(out)
    assert got["heavy"] == [], f"parsing imported {got['heavy']}"
    # help and --version: 0; no command: 2; usage errors: 2; the commands' own refusals: 1
    assert got["statuses"][:3] == [0, 0, 2]
    assert got["statuses"][3:9] == [0] * 6
    assert got["statuses"][9:12] == [2, 2, 2]
    assert got["statuses"][12:14] == [2, 2]
    assert got["statuses"][14:] == [1] * 5


def test_the_probe_sees_an_import(tmp_path):
    # not vacuous: a command that runs (describe --template reads the table module) imports scipy
    code = _PROBE.format(argvs=[["describe", "--template"]], heavy=HEAVY)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""}, check=True).stdout
    got = json.loads(out)
    assert got["statuses"] == [0] and "scipy" in got["heavy"]
