"""The wheel works outside the repository (``pip install bikeid``).

One test, so that the wheel is built once (about 5 s) and installed once: it is built from a
copy of the sources (a stale ``build/`` folder cannot leak into it), holds every subpackage,
run 105 and the 2013 gains as package data and ``py.typed``; installed offline
(``--no-deps --no-index``) into a fresh virtual environment whose only other packages are the
project environment's dependencies (a ``.pth`` line names their folder; the editable install of
the repository is not activated by it), run from a folder outside the repository, it gives a
working ``bikeid simulate``, ``bikeid identify`` on the packaged run 105 (the same gains as in
the repository) and the front door's example. Cost: about 40 s of one core.
"""
from __future__ import annotations

import doctest
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

import bikeid_core
from bikeid_core import config

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "bikeid_core"
FOUR = "k_phi_p,k_phi_d,k_delta_i,k_delta_d"


def _build_wheel(tmp: Path) -> Path:
    src = tmp / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, src / name)
    shutil.copytree(PKG, src / "bikeid_core", ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    shutil.copy2(ROOT / "data" / "00105.mat", src / "bikeid_core" / "data" / "shipped" / "00105.mat")  # as make wheel
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "--no-index", "-w", str(tmp / "dist"), str(src)], check=True, capture_output=True)
    wheel, = (tmp / "dist").glob("bikeid-*-py3-none-any.whl")
    return wheel


def _venv(tmp: Path, wheel: Path) -> Path:
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    purelib = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                  check=True, capture_output=True, text=True).stdout.strip())
    # the project environment's dependencies (numpy, scipy, control...), not its editable bikeid
    (purelib / "_project_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    "--no-index", str(wheel)], check=True, capture_output=True)
    return venv


@pytest.mark.slow
def test_wheel_installs_and_works_outside_the_repository(tmp_path):
    wheel = _build_wheel(tmp_path)
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = {str(p.relative_to(ROOT)) for p in PKG.rglob("__init__.py")}
    assert packages <= names, f"wheel misses {sorted(packages - names)}"
    shipped = {f"bikeid_core/data/shipped/{n}" for n in ("00105.mat", "schwab2013_identified_gains.csv", "README.md")}
    assert shipped | {"bikeid_core/py.typed"} <= names, sorted(shipped - names)
    assert not any(n.startswith(("tests/", "data/", "notebooks/")) for n in names)

    venv = _venv(tmp_path, wheel)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BIKEID_", "PYTHON"))}
    env.update(PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}", HOME=str(tmp_path / "home"),
               OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")

    def run(*args):
        r = subprocess.run(list(args), cwd=work, env=env, capture_output=True, text=True)
        assert r.returncode == 0, f"{args}: {r.stderr[-2000:]}"
        return r.stdout

    where = json.loads(run("python", "-c", (
        "import json, sys, bikeid_core as bk; from bikeid_core import config; from bikeid_core.data import published\n"
        "try:\n    config.repo_root(); root = 'found'\nexcept RuntimeError:\n    root = None\n"
        "print(json.dumps({'file': bk.__file__, 'in_repository': config.in_repository(), 'root': root,"
        " 'shipped': str(config.shipped_data_dir()), 'data_dir': str(config.data_dir()),"
        " 'results': str(config.results_dir(create=False)), 'n_2013': len(published.read_schwab2013()),"
        " 'path': sys.path}))")))
    site = str(venv)
    assert where["file"].startswith(site) and where["shipped"].startswith(site)
    assert where["in_repository"] is False and where["root"] is None
    assert where["data_dir"] == str(tmp_path / "home" / ".cache" / "bikeid")
    assert where["results"] == str(work / "results") and where["n_2013"] == 15
    assert not any(p and Path(p).resolve() == ROOT for p in where["path"]), "the repository is on sys.path"

    assert run("bikeid", "--version").strip() == f"bikeid {bikeid_core.__version__}"
    # run 105's bicycle (the packaged file) and a noise-free remnant: cheap
    out = run("bikeid", "simulate", "--speed", "3.2", "--gains", "k_phi_p=36.8,k_phi_d=33,k_delta_i=89.5,k_delta_d=-3.25",
              "--remnant", "0", "--duration", "20", "-o", "sim.mat")
    assert (work / "sim.mat").is_file() and "bicycle run105" in out

    # bikeid identify on the packaged run 105 gives the repository's gains
    mat = Path(where["shipped"]) / "00105.mat"
    record = json.loads(run("bikeid", "identify", str(mat), "--free", FOUR, "--n-boot", "0", "--out", "out", "--json"))
    from bikeid_core.ident import pipeline

    here = pipeline.identify(config.run105_dir() / "00105.mat", model=tuple(FOUR.split(",")), n_boot=0)
    assert record["gains"].keys() == here.gains.keys()
    for g, v in here.gains.items():
        assert record["gains"][g] == pytest.approx(v, rel=1e-9, abs=1e-12), g
    assert (work / "out" / "00105.png").is_file()

    # the documented example: the front door's doctest, run by the installed package
    examples = len(doctest.DocTestFinder().find(bikeid_core)[0].examples)
    tried = run("python", "-c", "import doctest, bikeid_core; r = doctest.testmod(bikeid_core); print(r.failed, r.attempted)")
    assert tried.split() == ["0", str(examples)] and examples >= 4


def test_citation_file_cites_the_thesis_the_paper_and_the_software():
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    assert cff["version"] == bikeid_core.__version__
    paper = cff["preferred-citation"]
    assert paper["year"] == 2013 and [a["family-names"] for a in paper["authors"]] == [
        "Schwab", "de Lange", "Happee", "Moore"]
    thesis, = [r for r in cff["references"] if r["type"] == "thesis"]
    assert thesis["year"] == 2011 and "Delft" in thesis["institution"]["name"]
    data, = [r for r in cff["references"] if r["type"] == "data"]
    assert data["license"] == "CC-BY-3.0"
