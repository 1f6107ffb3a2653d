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


# --- every parameter documented (numpydoc ``Parameters`` section) -----------------------

_SECTION_HEADER = re.compile(r"^(\S[^\n]*)\n-{3,}\s*$", re.M)


def _documented_parameters(doc):
    """Names listed at the base indentation of the docstring's ``Parameters`` section.

    Returns None when there is no ``Parameters`` section.  A line ``name : type`` or
    ``name1, name2 : type`` documents each name; ``*args`` / ``**kwargs`` count as
    ``args`` / ``kwargs``.
    """
    lines = inspect.cleandoc(doc).splitlines()
    start = None
    for i in range(len(lines) - 1):
        if lines[i].strip() == "Parameters" and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            start = i + 2
            break
    if start is None:
        return None
    names = set()
    for i in range(start, len(lines)):
        line = lines[i]
        if i + 1 < len(lines) and line and not line[0].isspace() \
                and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            break  # the next section begins
        if line and not line[0].isspace():
            head = line.split(" : ")[0].strip()
            for name in head.split(","):
                names.add(name.strip().lstrip("*"))
    return names


def _public_callables(module):
    """(qualified name, function) for public functions and public methods of public classes."""
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj):
            yield name, obj
        elif inspect.isclass(obj):
            for mname, member in vars(obj).items():
                if mname.startswith("_"):
                    continue
                if isinstance(member, (staticmethod, classmethod)):
                    member = member.__func__
                if inspect.isfunction(member):
                    yield f"{name}.{mname}", member


def _undocumented_parameters(module):
    bad = []
    for where, func in _public_callables(module):
        params = [p for p in inspect.signature(func).parameters if p not in ("self", "cls")]
        if not params:
            continue
        documented = _documented_parameters(func.__doc__ or "")
        missing = params if documented is None else [p for p in params if p not in documented]
        if missing:
            bad.append(f"{module.__name__}.{where}: {missing}")
    return bad


def test_parameter_check_can_fail():
    def f(x, y, *args, **kwargs):
        """Add.

        Parameters
        ----------
        x : float
            First.
            y : not at the base indentation, so not documented
        *args
            Extra.

        Returns
        -------
        kwargs : dict
            A Returns entry documents nothing.
        """
    documented = _documented_parameters(f.__doc__)
    assert documented == {"x", "args"}
    assert _documented_parameters("No sections.") is None


@pytest.mark.parametrize("modname", _modules())
def test_every_parameter_documented(modname):
    module = importlib.import_module(modname)
    bad = _undocumented_parameters(module)
    assert not bad, "parameters missing from the numpydoc Parameters section:\n" + "\n".join(bad)
