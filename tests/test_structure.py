"""The package's structure, checked: layers, no import cycles, one home per printed value.

These are the promises of CONTRIBUTING.md made executable: the science never imports the
report layer or plotting; no import cycle (function-level imports included); every distinctive
value printed in the thesis is typed in exactly one Python file (``bikeid_core/thesis/printed.py``);
notebooks define no functions; the API page lists every module. (That a built wheel holds every
subpackage and works outside the repository is tests/cli/test_wheel.py.)
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "bikeid_core"
SCIENCE = ("models", "data", "ident", "design", "mechanics")

#: The package's layers, bottom to top: a unit (a subpackage or a top-level module) may import
#: its own layer and the layers below, never one above. The foundation is the settings, the
#: argument checks, the atomic writes, the results record and the stand-in of a missing run; the printed values of the thesis
#: import nothing; the science stacks models < data (the loader builds the bicycle) < ident <
#: design (designs are judged by identifying) < mechanics (the perturbators are driven by the
#: designed multisine); the errata check the science; plotting takes arrays; the command runs
#: the science and draws; the report (chapters, tables, the identify page that runs the command)
#: is on top.
LAYERS = (
    ("bikeid_core", "config", "validate", "files", "results", "unavailable"),
    ("thesis",),
    ("models",),
    ("data",),
    ("ident",),
    ("design",),
    ("mechanics",),
    ("errata",),
    ("plotting",),
    ("cli", "__main__"),
    ("report",),
)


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


def _unit(module: str) -> str:
    """The layer unit of a module: its subpackage, or the top-level module itself."""
    parts = module.split(".")
    return parts[0] if len(parts) == 1 else parts[1]


RANK = {unit: i for i, layer in enumerate(LAYERS) for unit in layer}
UNIT_GRAPH: dict[str, set[str]] = {}
for _name, _deps in GRAPH.items():
    UNIT_GRAPH.setdefault(_unit(_name), set()).update(_unit(d) for d in _deps if _unit(d) != _unit(_name))


def test_every_unit_has_a_layer():
    assert set(UNIT_GRAPH) <= set(RANK), f"not in LAYERS: {sorted(set(UNIT_GRAPH) - set(RANK))}"


def test_no_upward_import_between_layers():
    up = sorted(f"{m} -> {d}" for m, deps in GRAPH.items() for d in deps
                if RANK.get(_unit(d), -1) > RANK.get(_unit(m), len(LAYERS)))
    assert not up, f"imports of a higher layer: {up}"


def test_no_cycle_among_subpackages():
    # depth-first search on the graph of layer units (subpackages, top-level modules)
    state, cycles = {}, []

    def visit(u, path):
        state[u] = "open"
        for w in sorted(UNIT_GRAPH.get(u, ())):
            if state.get(w) == "open":
                cycles.append(path[path.index(w):] + [w])
            elif w not in state:
                visit(w, path + [w])
        state[u] = "done"

    for u in sorted(UNIT_GRAPH):
        if u not in state:
            visit(u, [u])
    assert not cycles, f"cycles among subpackages: {cycles}"


def test_thesis_holds_only_the_printed_values():
    assert sorted(n for n in MODULES if _unit(n) == "thesis") == ["bikeid_core.thesis", "bikeid_core.thesis.printed"]
    assert not GRAPH["bikeid_core.thesis"] and not GRAPH["bikeid_core.thesis.printed"]


def test_errata_never_import_the_report():
    bad = sorted(f"{m} -> {d}" for m, deps in GRAPH.items() if _unit(m) == "errata"
                 for d in deps if _unit(d) in ("report", "plotting", "cli"))
    assert not bad, f"the errata check the science, not the report: {bad}"


@pytest.mark.parametrize("layer", SCIENCE)
def test_science_never_imports_report_or_plotting(layer):
    bad = {n: sorted(d for d in deps if d.startswith(("bikeid_core.report", "bikeid_core.plotting",
                                                       "bikeid_core.errata", "bikeid_core.cli")))
           for n, deps in GRAPH.items() if n.startswith(f"bikeid_core.{layer}")}
    bad = {n: d for n, d in bad.items() if d}
    assert not bad, f"science imports the report layer: {bad}"


def test_printed_values_import_nothing_of_the_package():
    assert not GRAPH["bikeid_core.thesis.printed"]


def test_plotting_computes_no_science():
    # arrays in, axes out; the stand-in of a missing run may pass through (bikeid_core.unavailable)
    bad = {n: sorted(d for d in deps if not d.startswith(("bikeid_core.plotting", "bikeid_core.unavailable")))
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


def _named(node) -> str:
    return node.id if isinstance(node, ast.Name) else node.attr if isinstance(node, ast.Attribute) else ""


def _bound_values(tree):
    """(name, value node) of every assignment, keyword, default and comparison in a module."""
    for n in ast.walk(tree):
        if isinstance(n, ast.Assign):
            yield from ((_named(t), n.value) for t in n.targets)
        elif isinstance(n, ast.AnnAssign) and n.value is not None:
            yield _named(n.target), n.value
        elif isinstance(n, ast.keyword):
            yield n.arg or "", n.value
        elif isinstance(n, ast.Compare):
            for c in n.comparators:
                yield _named(n.left), c
                yield _named(c), n.left
        elif isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = n.args
            pos = a.posonlyargs + a.args
            yield from ((x.arg, d) for x, d in zip(pos[len(pos) - len(a.defaults):], a.defaults))
            yield from ((x.arg, d) for x, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None)


def test_short_printed_inputs_typed_once():
    """The printed f_c (eq 2-17), zeta (eq 2-17) and tau_d (eq 2-18) are read from thesis.printed.

    Too short for the text search above: f_c is searched as text everywhere; a delay or damping
    ratio bound to the printed value (``tau_d = <printed>``, ``ZETA = sqrt(<2>)``) in the package
    or the scripts is a second home of it.
    """
    from bikeid_core.thesis import printed

    f_c = re.compile(r"(?<![\d.])" + re.escape(repr(printed.NEUROMUSCULAR_EQ_2_17["f_c"])) + r"(?!\d)")
    typed = sorted(str(p.relative_to(ROOT)) for p in _python_files() if p.exists() and f_c.search(p.read_text()))
    assert typed == ["bikeid_core/thesis/printed.py"], f"f_c typed in {typed}"
    zeta, tau = printed.NEUROMUSCULAR_EQ_2_17["zeta"], printed.TAU_D_EQ_2_18
    bad = []
    for top in ("bikeid_core", "scripts"):
        for path in (ROOT / top).rglob("*.py"):
            if path.name == "printed.py":
                continue
            for name, v in _bound_values(ast.parse(path.read_text())):
                low = name.lower()
                if "tau" in low and isinstance(v, ast.Constant) and v.value == tau:
                    bad.append(f"{path.relative_to(ROOT)}:{v.lineno} {name} = {v.value}")
                if ("zeta" in low and isinstance(v, ast.Call) and _named(v.func) == "sqrt" and len(v.args) == 1
                        and isinstance(v.args[0], ast.Constant) and np.sqrt(v.args[0].value) == zeta):
                    bad.append(f"{path.relative_to(ROOT)}:{v.lineno} {name} = sqrt(...)")
    assert not bad, f"printed tau_d / zeta typed outside thesis/printed.py: {bad}"


@pytest.mark.parametrize("nb", sorted((ROOT / "notebooks").glob("*.md")), ids=lambda p: p.stem)
def test_notebooks_define_nothing(nb):
    code = "\n".join(re.findall(r"```\{code-cell\}[^\n]*\n(.*?)```", nb.read_text(), re.S))
    bad = [line for line in code.splitlines() if re.match(r"\s*(def|class|async def) ", line)]
    assert not bad, f"{nb.name} defines {bad}: move it into the package"


#: The missing-data idioms the notebooks used before there was one (CONTRIBUTING, "Missing data").
_OTHER_MISSING_IDIOMS = re.compile(r"\b(load_runs?|chapter_runs|available|missing_note|is_missing|Unavailable)\("
                                   r"|\bin runs else\b")


def _code_cells(nb: Path) -> list[str]:
    """The code of each code cell (its options and captions left out)."""
    cells = re.findall(r"```\{code-cell\}[^\n]*\n(.*?)```", nb.read_text(), re.S)
    cells = [re.sub(r"\A---\n.*?\n---\n", "", c, flags=re.S) for c in cells]
    return ["\n".join(line for line in c.split("\n") if not line.startswith(":")) for c in cells]


@pytest.mark.parametrize("nb", sorted((ROOT / "notebooks").glob("*.md")), ids=lambda p: p.stem)
def test_one_missing_data_idiom(nb):
    """A page loads its runs once, with ``report.missing.run_or_missing``, and shows one ``note``
    in the same cell; the helpers pass the stand-in through (``needs_data``), so no cell guards."""
    cells = _code_cells(nb)
    code = "\n".join(cells)
    other = sorted({m.group(0) for m in _OTHER_MISSING_IDIOMS.finditer(code)})
    assert not other, f"{nb.name} handles missing data with {other}: use run_or_missing + note + needs_data"
    loads = [i for i, c in enumerate(cells) if re.search(r"\brun_or_missing\(", c)]
    notes = [i for i, c in enumerate(cells) if re.search(r"(?<![\w.])note\(", c)]
    assert len(loads) <= 1 and len(notes) == len(loads), \
        f"{nb.name}: run_or_missing in cells {loads}, note in cells {notes} (one of each, in one cell)"
    assert loads == notes, f"{nb.name}: the note belongs in the cell that loads the runs"
    if loads:
        cell = cells[loads[0]]
        assert len(re.findall(r"\brun_or_missing\(", cell)) == 1 and len(re.findall(r"(?<![\w.])note\(", cell)) == 1
        # the note is the cell's last statement: its value is what the notebook displays
        lines = cell.splitlines()
        start = next(i for i, line in enumerate(lines) if re.match(r"note\(", line))
        after = [line for line in lines[start + 1:] if line.strip() and not line.startswith((" ", "#", ")"))]
        assert not after, f"{nb.name}: statements after note(...) hide the admonition: {after}"


def test_api_page_lists_every_module():
    page = (ROOT / "book" / "api.md").read_text()
    listed = set(re.findall(r"automodule:: (bikeid_core[\w.]*)", page))
    public = {n for n in MODULES if not any(part.startswith("_") for part in n.split(".")[1:])}
    missing = sorted(public - listed - {"bikeid_core"})
    assert not missing, f"book/api.md misses {missing}"


#: Test folders: one per layer of the package (``cli`` also holds the files and results
#: writers its commands use), the thesis's numbers read back from ``results/``, and the
#: rendered book; structure and docstring tests stay at the top.
TEST_FOLDERS = ("models", "data", "ident", "design", "mechanics", "errata", "report", "cli", "results", "book")


def test_tests_mirror_the_layers():
    """Every test file lives in the folder of the layer it tests (issue: tests mirror the layers)."""
    tests = ROOT / "tests"
    top = sorted(p.name for p in tests.glob("test_*.py"))
    assert top == ["test_docstrings.py", "test_structure.py"], f"test files outside a layer folder: {top}"
    folders = sorted(p.name for p in tests.iterdir() if p.is_dir() and not p.name.startswith((".", "_")))
    assert folders == sorted(TEST_FOLDERS), folders
    layered = {name for layer in LAYERS for name in layer}
    assert set(TEST_FOLDERS) - {"results", "book"} <= layered, "a test folder names no layer of the package"
    for d in TEST_FOLDERS:
        assert list((tests / d).glob("test_*.py")), f"tests/{d}/ holds no tests"


def test_report_draws_nothing():
    """Figures are made in ``plotting/``: no report module imports matplotlib's pyplot."""
    bad = [name for name, path in MODULES.items() if name.startswith("bikeid_core.report")
           and re.search(r"^\s*(import matplotlib\.pyplot|from matplotlib import pyplot)", path.read_text(), re.M)]
    assert not bad, bad
