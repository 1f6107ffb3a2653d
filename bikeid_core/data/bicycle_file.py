"""Bicycle parameter files in BicycleParameters' ``<Name>Benchmark.txt`` format.

BicycleParameters (Moore 2012) stores the Meijaard et al. (2007) benchmark parameter set of a
bicycle with its rigid rider as one line per parameter::

    c = 0.0686+/-0.00169464113488
    w = 1.121

``name = value`` or ``name = value+/-uncertainty`` (spaces around ``+/-`` allowed); a line
starting with ``#`` and the text after a ``#`` are comments; several comma-separated values on
one line are averaged, as ``bicycleparameters.io.load_parameter_text_file`` does. Units are SI
(m, kg, kg m^2, rad, m/s^2); the names are :data:`bikeid_core.models.whipple.PARAMETER_NAMES`.

:func:`read_benchmark_file` reads such a file strictly (every name once, every one of the 26
names, numbers only, a physical value for each: :func:`bikeid_core.models.whipple.validate_parameters`)
and returns the nominal values with the uncertainties apart; :func:`format_benchmark_file` writes
the same format back (values as ``repr`` floats, so a write and a read give the same numbers).

Examples
--------
>>> from bikeid_core.models.whipple import benchmark_parameters
>>> text = format_benchmark_file(benchmark_parameters())
>>> text.splitlines()[1]
'w = 1.02'
>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "BenchmarkBenchmark.txt"
>>> from bikeid_core.files import write_text
>>> _ = write_text(p, text)
>>> par, unc = read_benchmark_file(p)
>>> par == benchmark_parameters(), unc
(True, {})
"""
from __future__ import annotations

import math
from pathlib import Path

from bikeid_core.models.whipple import PARAMETER_NAMES, validate_parameters

__all__ = ["BicycleFileError", "read_benchmark_file", "parse_benchmark_text", "format_benchmark_file"]


class BicycleFileError(ValueError):
    """A bicycle parameter file that cannot be used as it is.

    Parameters
    ----------
    path : str or Path
        The file.
    key : str or None
        The parameter (or ``None`` for the file as a whole).
    message : str
        What is wrong and what to do.

    Examples
    --------
    >>> str(BicycleFileError("b.txt", "w", "line 3: w is 'x', not a number"))
    "b.txt: line 3: w is 'x', not a number"
    """

    def __init__(self, path, key, message):
        self.path = Path(path)
        self.key = key
        self.message = message
        super().__init__(f"{path}: {message}")

    def __reduce__(self):  # picklable (batch workers)
        return (type(self), (self.path, self.key, self.message))


def parse_benchmark_text(text: str, path="<text>") -> tuple[dict, dict]:
    """Parse the text of a ``<Name>Benchmark.txt`` file.

    Parameters
    ----------
    text : str
        The file's content.
    path : str or Path, optional
        How messages name the file.

    Returns
    -------
    parameters : dict[str, float]
        The 26 nominal values (SI units), validated.
    uncertainties : dict[str, float]
        The stated uncertainties (same units), only for the lines that give one.

    Raises
    ------
    BicycleFileError
        A line that is not ``name = value``, an unknown or repeated name, a value that is not a
        number, a missing parameter or a non-physical value; the message names the file, the
        line and the parameter.

    Examples
    --------
    >>> parse_benchmark_text("w = 1.0+/-0.1")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.bicycle_file.BicycleFileError: <text>: lacks the parameter(s) ['c', 'lam', ...
    """
    par, unc, where = {}, {}, {}
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        name, eq, value = line.partition("=")
        name = name.strip()
        if not eq or not name:
            raise BicycleFileError(path, None, f"line {i}: {raw.strip()!r} is not 'name = value'")
        if name not in PARAMETER_NAMES:
            raise BicycleFileError(path, name, f"line {i}: unknown parameter {name!r}; the benchmark "
                                               f"names are {', '.join(PARAMETER_NAMES)}")
        if name in par:
            raise BicycleFileError(path, name, f"line {i}: {name} given twice (first on line {where[name]})")
        nominal, sigma = [], []
        for part in value.split(","):
            x, pm, s = part.partition("+/-")
            try:
                nominal.append(float(x))
                if pm:
                    sigma.append(float(s))
            except ValueError:
                raise BicycleFileError(path, name, f"line {i}: {name} = {value.strip()!r} is not a "
                                                   "number (or number+/-uncertainty)") from None
        if not all(map(math.isfinite, nominal + sigma)):
            raise BicycleFileError(path, name, f"line {i}: {name} = {value.strip()!r} is not finite")
        par[name] = sum(nominal) / len(nominal)
        if sigma:
            unc[name] = sum(sigma) / len(sigma)
        where[name] = i
    missing = [n for n in PARAMETER_NAMES if n not in par]
    if missing:
        raise BicycleFileError(path, missing[0], f"lacks the parameter(s) {missing}; a benchmark file "
                                                 f"lists all of {', '.join(PARAMETER_NAMES)}")
    try:
        par = validate_parameters(par)
    except (TypeError, ValueError) as exc:
        culprit = next((n for n in PARAMETER_NAMES if repr(n) in str(exc)), None)
        if culprit is None and "inertia of body" in str(exc):  # not positive definite
            culprit = f"I{str(exc).split('inertia of body ')[1][0]}xz"
        line = f"line {where[culprit]}: " if culprit else ""
        raise BicycleFileError(path, culprit, f"{line}implausible bicycle: {exc}") from None
    return par, unc


def read_benchmark_file(path) -> tuple[dict, dict]:
    """Read a BicycleParameters ``<Name>Benchmark.txt`` file (see the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    parameters : dict[str, float]
        The 26 Meijaard parameters (SI units).
    uncertainties : dict[str, float]
        The uncertainties the file states (SI units).

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    BicycleFileError
        See :func:`parse_benchmark_text`; also a path that is not a regular file or not text.

    Examples
    --------
    >>> read_benchmark_file("/nonexistent/RigidBenchmark.txt")
    Traceback (most recent call last):
    ...
    FileNotFoundError: bicycle parameter file /nonexistent/RigidBenchmark.txt not found
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"bicycle parameter file {path} not found")
    if not path.is_file():
        raise BicycleFileError(path, None, "is not a regular file (a folder, FIFO or device); a "
                                           "bicycle parameter file is a text file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise BicycleFileError(path, None, "is not a text file (expected name = value lines)") from None
    return parse_benchmark_text(text, path)


def format_benchmark_file(parameters: dict, uncertainties: dict | None = None,
                          header: str | None = None) -> str:
    """The text of a ``<Name>Benchmark.txt`` file for these parameters.

    Parameters
    ----------
    parameters : dict
        The 26 Meijaard parameters (SI units); validated.
    uncertainties : dict, optional
        Uncertainty per parameter (written as ``value+/-uncertainty``).
    header : str, optional
        A comment written first (each line prefixed with ``#``).

    Returns
    -------
    str
        One ``name = value`` line per parameter in :data:`PARAMETER_NAMES` order, values as
        ``repr`` floats (exact round trip).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> format_benchmark_file(benchmark_parameters(), {"w": 0.002}).splitlines()[:2]
    ['# Meijaard benchmark parameters, SI units (m, kg, kg m^2, rad, m/s^2)', 'w = 1.02+/-0.002']
    """
    par = validate_parameters(parameters)
    unc = dict(uncertainties or {})
    lines = [f"# {h}" for h in (header or "Meijaard benchmark parameters, SI units "
                                          "(m, kg, kg m^2, rad, m/s^2)").splitlines()]
    for n in PARAMETER_NAMES:
        s = f"{n} = {par[n]!r}"
        if n in unc:
            s += f"+/-{float(unc[n])!r}"
        lines.append(s)
    return "\n".join(lines) + "\n"
