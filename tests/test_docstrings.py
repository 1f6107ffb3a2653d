"""Docstrings must render under Sphinx ``-W`` (the API page autodocs every module).

A bare ``|x|`` in reStructuredText is a substitution reference and breaks the book build;
write absolute values as ````|x|```` (literal) or in math (``:math:`|x|```).
"""
import importlib
import inspect
import pkgutil
import re

import pytest

import bikeid_core

_LITERAL = re.compile(r"``.*?``|:math:`.*?`|`[^`]*`", re.S)
_SUBSTITUTION = re.compile(r"(?<![\w|])\|[^|\s][^|\n]*?\|(?![\w|])")


def _modules():
    names = ["bikeid_core"]
    for info in pkgutil.walk_packages(bikeid_core.__path__, "bikeid_core."):
        names.append(info.name)
    return names


def _docstrings(module):
    yield module.__name__, module.__doc__ or ""
    for name, obj in vars(module).items():
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield f"{module.__name__}.{name}", obj.__doc__ or ""
            if inspect.isclass(obj):
                for mname, member in vars(obj).items():
                    doc = getattr(member, "__doc__", None)
                    if doc and (inspect.isfunction(member) or isinstance(member, property)):
                        yield f"{module.__name__}.{name}.{mname}", doc


@pytest.mark.parametrize("modname", _modules())
def test_no_bare_substitution_references(modname):
    module = importlib.import_module(modname)
    bad = []
    for where, doc in _docstrings(module):
        text = _LITERAL.sub("", doc)
        in_doctest = False
        for line in text.splitlines():
            stripped = line.strip()
            if stripped.startswith(">>>"):
                in_doctest = True  # a doctest block runs to the next blank line
            elif not stripped:
                in_doctest = False
            if in_doctest:
                continue
            m = _SUBSTITUTION.search(line)
            if m:
                bad.append(f"{where}: {m.group(0)!r} in {line.strip()!r}")
    assert not bad, "bare |...| (reST substitution) in docstrings:\n" + "\n".join(bad)
