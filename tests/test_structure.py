"""The package's structure, checked: layers, no import cycles, one home per printed value.

These are the promises of CONTRIBUTING.md made executable: the science never imports the
report layer or plotting; no import cycle (function-level imports included); every distinctive
value printed in the thesis is typed in exactly one Python file (``bikeid_core/thesis/printed.py``);
notebooks define no functions; the API page lists every module; a built wheel holds every
subpackage.
"""
from __future__ import annotations

import ast
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "bikeid_core"
SCIENCE = ("models", "data", "ident", "design", "mechanics")


def _modules() -> dict[str, Path]:
    out = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(ROOT).with_suffix("")
        name = ".".join(rel.parts)
        out[name[: -len(".__init__")] if name.endswith(".__init__") else name] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """Package modules imported by ``name`` (anywhere in the file, function bodies included)."""
    found = set()
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:
                t = t.rpartition(".")[0]
            if t and t != name and t.startswith("bikeid_core"):
                found.add(t)
    return found


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def test_no_import_cycles():
    # a package importing its own submodules (to register or re-export them) is not a cycle;
    # ignore the edges from a package to its children
    graph = {n: {t for t in deps if not t.startswith(n + ".")} for n, deps in GRAPH.items()}
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def strong(v, counter=[0]):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    assert not cycles, f"import cycles: {cycles}"


@pytest.mark.parametrize("layer", SCIENCE)
def test_science_never_imports_report_or_plotting(layer):
    bad = {n: sorted(d for d in deps if d.startswith(("bikeid_core.report", "bikeid_core.plotting",
                                                       "bikeid_core.thesis.errata", "bikeid_core.cli")))
           for n, deps in GRAPH.items() if n.startswith(f"bikeid_core.{layer}")}
    bad = {n: d for n, d in bad.items() if d}
    assert not bad, f"science imports the report layer: {bad}"


def test_printed_values_import_nothing_of_the_package():
    assert not GRAPH["bikeid_core.thesis.printed"]


def test_plotting_computes_no_science():
    bad = {n: sorted(d for d in deps if not d.startswith(("bikeid_core.plotting", "bikeid_core.report.missing")))
           for n, deps in GRAPH.items() if n.startswith("bikeid_core.plotting")}
    bad = {n: d for n, d in bad.items() if d}
    assert not bad, f"plotting imports science: {bad}"


def _distinctive() -> list[str]:
    """Distinctive printed values, read from thesis.printed (so this file types none of them):
    the §3-1-2 matrices, every gain and VAF of Table 4-1, the passive perturbator coefficients of
    chapter 6."""
    from bikeid_core.thesis import printed

    values = {float(x) for m in printed.MATRICES_3_1_2.values() for x in np.ravel(m)}
    for table in printed.TABLE_4_1.values():
        for key in ("tau0", "pade"):
            for row, vaf in table.get(key, ()):
                values |= {float(x) for x in row.values() if x is not None}
                values.add(float(vaf))
    values |= {float(abs(x)) for d in printed.PASSIVE_6.values() for x in d.values()}
    # short numbers (0.0, 4.9 ...) also occur as ordinary constants; keep the ones with
    # at least four significant digits, which cannot be typed by chance
    text = {repr(abs(v)) for v in values}
    return sorted(s for s in text if len(s.replace(".", "").lstrip("0")) >= 4)


DISTINCTIVE = _distinctive()


def _python_files():
    for top in ("bikeid_core", "tests", "scripts"):
        yield from (ROOT / top).rglob("*.py")
    yield ROOT / "conftest.py"


@pytest.mark.parametrize("value", DISTINCTIVE)
def test_printed_value_typed_once(value):
    pattern = re.compile(r"(?<![\d.])" + re.escape(value) + r"0*(?!\d)")
    files = sorted(str(p.relative_to(ROOT)) for p in _python_files()
                   if p.exists() and pattern.search(p.read_text()))
    assert files == ["bikeid_core/thesis/printed.py"], f"{value} typed in {files}"


@pytest.mark.parametrize("nb", sorted((ROOT / "notebooks").glob("*.md")), ids=lambda p: p.stem)
def test_notebooks_define_nothing(nb):
    code = "\n".join(re.findall(r"```\{code-cell\}[^\n]*\n(.*?)```", nb.read_text(), re.S))
    bad = [line for line in code.splitlines() if re.match(r"\s*(def|class|async def) ", line)]
    assert not bad, f"{nb.name} defines {bad}: move it into the package"


def test_api_page_lists_every_module():
    page = (ROOT / "book" / "api.md").read_text()
    listed = set(re.findall(r"automodule:: (bikeid_core[\w.]*)", page))
    public = {n for n in MODULES if not any(part.startswith("_") for part in n.split(".")[1:])}
    missing = sorted(public - listed - {"bikeid_core"})
    assert not missing, f"book/api.md misses {missing}"


@pytest.mark.slow
def test_wheel_contains_every_subpackage(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path), str(ROOT)], check=True, capture_output=True)
    wheel, = tmp_path.glob("bikeid_core-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = {str(p.relative_to(ROOT)) for p in PKG.rglob("__init__.py")}
    assert packages <= names, f"wheel misses {sorted(packages - names)}"
    assert "bikeid_core/plotting/__init__.py" in names
