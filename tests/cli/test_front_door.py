"""The front door: ``import bikeid_core as bk; bk.identify(...)``.

``bikeid_core/__init__.py`` names the dozen things a user needs and imports each on first use
(PEP 562); its docstring's example (identify a synthetic run) runs with the doctests of the
package (``--doctest-modules bikeid_core``) and, installed from the wheel, in tests/cli/test_wheel.py.
"""
from __future__ import annotations

import ast
import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import bikeid_core

ROOT = Path(__file__).resolve().parents[2]
NEEDED = ("load_run", "identify", "simulate", "Identification", "RiderGains", "closed_loop", "protocol_study",
          "read_bicycle_file")


def test_front_door_names_what_a_user_needs():
    assert set(NEEDED) <= set(bikeid_core.FRONT_DOOR)
    assert 8 <= len(bikeid_core.FRONT_DOOR) <= 15
    assert set(bikeid_core.FRONT_DOOR) <= set(dir(bikeid_core))
    assert bikeid_core.__all__ == ["__version__", *bikeid_core.FRONT_DOOR]


@pytest.mark.parametrize("name", sorted(bikeid_core.FRONT_DOOR))
def test_each_name_is_the_implementation(name):
    module, attr = bikeid_core.FRONT_DOOR[name]
    assert getattr(bikeid_core, name) is getattr(importlib.import_module(module), attr)
    assert f"``{name}``" in bikeid_core.__doc__, f"{name} is not in the catalogue of the docstring"


def test_unknown_name_and_submodules():
    with pytest.raises(AttributeError, match="no attribute 'identfy'"):
        bikeid_core.identfy  # noqa: B018
    # a submodule is still a submodule (the front door shadows none of them)
    from bikeid_core import validate, config  # noqa: F401
    assert validate.__name__ == "bikeid_core.validate"
    shadowed = {n for n in bikeid_core.FRONT_DOOR
                if (ROOT / "bikeid_core" / f"{n}.py").exists() or (ROOT / "bikeid_core" / n).is_dir()}
    assert not shadowed


def test_import_is_cheap():
    code = ("import json, sys, bikeid_core; "
            "print(json.dumps(sorted(m for m in ('scipy', 'pandas', 'matplotlib', 'sympy', 'control', "
            "'bikeid_core.ident') if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(ROOT), "PATH": ""}).stdout
    assert json.loads(out) == []


def test_nothing_in_the_package_imports_the_front_door():
    # the front door sits on top of every layer: a module inside the package imports the real
    # module (a name from here would hide a layer violation from tests/test_structure.py)
    bad = []
    for path in (ROOT / "bikeid_core").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module == "bikeid_core" and not node.level:
                bad += [f"{path.relative_to(ROOT)}: {a.name}" for a in node.names if a.name in bikeid_core.FRONT_DOOR]
    assert not bad, bad
