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

Every ``<Name>Benchmark.txt`` BicycleParameters ships is read (:func:`read_bicycle_file` says how):

* **extra bodies** (the UC Davis instrumented bicycles, e.g. ``RigidBenchmark.txt``): the handlebar
  ``G`` and the fork ``S`` (``mG, xG, zG, IGxx, IGxz, IGyy, IGzz`` and the same for ``S``), the two
  parts of the front assembly ``H``. A file that also gives ``H`` is read as BicycleParameters reads it
  (``Bicycle.eig`` and ``benchmark_par_to_canonical`` use the file's ``H``; ``G`` and ``S`` are not
  used) and the combination of ``G`` and ``S`` is reported beside it (``BicycleFile.notes``; in
  BicycleParameters 1.5.2's ``RigidBenchmark.txt`` they disagree: mG + mS = 5.7 kg, mH = 5.4 kg);
  a file without ``H`` gets ``H`` from ``G`` and ``S`` with BicycleParameters' own combination
  (``com.total_com``, ``inertia.parallel_axis``, as ``main.calculate_benchmark_from_measured``),
  uncertainties propagated (``uncertainties``);
* **symmetry keys** (``SilverBenchmark.txt``): ``IRzz``, ``IFzz`` (a wheel's inertia about its
  radial axis z) must equal ``IRxx``, ``IFxx`` and ``yB``, ``yH`` (lateral centre of mass) must be
  0 -- what the Whipple model assumes; other values are refused with that reason;
* a file with no wheels (``rR = mR = 0`` or ``rF = mF = 0``, e.g. BicycleParameters' two-mass skate
  ``TmsBenchmark.txt``) is refused: it cannot describe a Whipple bicycle.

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

from dataclasses import dataclass, field

from bikeid_core.models.whipple import PARAMETER_NAMES, validate_parameters

__all__ = ["BicycleFileError", "BicycleFile", "EXTRA_BODY_NAMES", "SYMMETRY_NAMES", "read_benchmark_file",
           "read_bicycle_file", "parse_bicycle_text", "parse_benchmark_text", "format_benchmark_file",
           "shipped_benchmark_files", "read_shipped"]

#: The extra bodies of a split front assembly (BicycleParameters: handlebar G, fork S), per body.
EXTRA_BODY_NAMES = {b: (f"m{b}", f"x{b}", f"z{b}", f"I{b}xx", f"I{b}xz", f"I{b}yy", f"I{b}zz") for b in "GS"}
#: Keys the Whipple model fixes: name -> (what it must equal, why).
SYMMETRY_NAMES = {
    "IRzz": ("IRxx", "the Whipple model's rear wheel is axisymmetric (IRzz = IRxx)"),
    "IFzz": ("IFxx", "the Whipple model's front wheel is axisymmetric (IFzz = IFxx)"),
    "yB": (0.0, "the Whipple model's rear frame is laterally symmetric (yB = 0)"),
    "yH": (0.0, "the Whipple model's front assembly is laterally symmetric (yH = 0)"),
}
_H_NAMES = ("mH", "xH", "zH", "IHxx", "IHxz", "IHyy", "IHzz")
_KNOWN = set(PARAMETER_NAMES) | {n for v in EXTRA_BODY_NAMES.values() for n in v} | set(SYMMETRY_NAMES)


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


@dataclass(frozen=True)
class BicycleFile:
    """What a ``<Name>Benchmark.txt`` file describes (:func:`read_bicycle_file`).

    Attributes
    ----------
    parameters : dict[str, float]
        The 26 Meijaard parameters (SI units), validated.
    uncertainties : dict[str, float]
        The stated standard uncertainties (same units) of the parameters that have one.
    name : str
        The bicycle's name (the file's stem without ``Benchmark``).
    extras : dict[str, float]
        The other keys the file gives (extra bodies, symmetry keys), nominal values.
    notes : tuple of str
        How the extras were used (one sentence each).
    """

    parameters: dict
    uncertainties: dict
    name: str = "bicycle"
    extras: dict = field(default_factory=dict)
    notes: tuple = ()

    def summary(self) -> str:
        """One line: the bicycle, its source keys and what was done with the extras.

        Examples
        --------
        >>> from bikeid_core.models.whipple import benchmark_parameters
        >>> BicycleFile(benchmark_parameters(), {}, "Benchmark").summary()
        'Benchmark: the 26 Meijaard benchmark parameters (no stated uncertainties)'
        """
        n = sum(1 for v in self.uncertainties.values() if v > 0)
        unc = f"{n} with a stated uncertainty above 0" if n else "no stated uncertainties"
        out = f"{self.name}: the 26 Meijaard benchmark parameters ({unc})"
        return out + "".join(f"; {n}" for n in self.notes)


def parse_bicycle_text(text: str, path="<text>", name: str | None = None) -> BicycleFile:
    """Parse the text of a ``<Name>Benchmark.txt`` file, extra bodies and symmetry keys included.

    Parameters
    ----------
    text : str
        The file's content.
    path : str or Path, optional
        How messages name the file.
    name : str, optional
        The bicycle's name (default: from ``path``, ``RigidBenchmark.txt`` -> ``Rigid``).

    Returns
    -------
    BicycleFile

    Raises
    ------
    BicycleFileError
        A line that is not ``name = value``, an unknown or repeated name, a value that is not a
        number, a missing parameter, a file without wheels, a symmetry key the Whipple model
        cannot take or a non-physical value; the message names the file, the line and the
        parameter.

    References
    ----------
    BicycleParameters (Moore 2012): ``io.load_parameter_text_file``,
    ``main.calculate_benchmark_from_measured`` (the combination of G and S into H).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> text = format_benchmark_file(benchmark_parameters()) + "IRzz = 0.0603\\nyB = 0.0\\n"
    >>> parse_bicycle_text(text, "SilverBenchmark.txt").notes[0]
    'IRzz = IRxx, yB = 0 as the Whipple model assumes'
    """
    par, unc, where = {}, {}, {}
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        key, eq, value = line.partition("=")
        key = key.strip()
        if not eq or not key:
            raise BicycleFileError(path, None, f"line {i}: {raw.strip()!r} is not 'name = value'")
        if key not in _KNOWN:
            raise BicycleFileError(path, key, f"line {i}: unknown parameter {key!r}; the benchmark "
                                              f"names are {', '.join(PARAMETER_NAMES)} (and the extra "
                                              "bodies G, S: mG, xG, zG, IGxx, IGxz, IGyy, IGzz, ...; "
                                              "IRzz, IFzz, yB, yH)")
        if key in par:
            raise BicycleFileError(path, key, f"line {i}: {key} given twice (first on line {where[key]})")
        nominal, sigma = [], []
        for part in value.split(","):
            x, pm, sd = part.partition("+/-")
            try:
                nominal.append(float(x))
                if pm:
                    sigma.append(float(sd))
            except ValueError:
                raise BicycleFileError(path, key, f"line {i}: {key} = {value.strip()!r} is not a "
                                                  "number (or number+/-uncertainty)") from None
        if not all(map(math.isfinite, nominal + sigma)):
            raise BicycleFileError(path, key, f"line {i}: {key} = {value.strip()!r} is not finite")
        if any(x < 0 for x in sigma):
            raise BicycleFileError(path, key, f"line {i}: {key} = {value.strip()!r}: an uncertainty "
                                              "cannot be negative")
        par[key] = sum(nominal) / len(nominal)
        if sigma:
            unc[key] = sum(sigma) / len(sigma)
        where[key] = i
    notes = []
    missing_h = [n for n in _H_NAMES if n not in par]
    split = [b for b, names in EXTRA_BODY_NAMES.items() if all(n in par for n in names)]
    partial = [b for b, names in EXTRA_BODY_NAMES.items() if b not in split and any(n in par for n in names)]
    if partial:
        b = partial[0]
        lacking = [n for n in EXTRA_BODY_NAMES[b] if n not in par]
        raise BicycleFileError(path, lacking[0], f"gives part of the extra body {b} but lacks {lacking}; "
                                                 f"an extra body needs all of {list(EXTRA_BODY_NAMES[b])}")
    if split == ["G", "S"]:
        combined, combined_unc = _combine_front_assembly(par, unc)
        if missing_h:
            par.update(combined)
            unc.update({k: v for k, v in combined_unc.items() if v > 0})
            notes.append("front assembly H combined from the handlebar G and the fork S as "
                         "BicycleParameters does (com.total_com, inertia.parallel_axis)")
        else:
            worst = max(_H_NAMES, key=lambda n: abs(combined[n] - par[n]) / max(abs(par[n]), 1e-12))
            rel = abs(combined[worst] - par[worst]) / max(abs(par[worst]), 1e-12)
            notes.append("H read as given, as BicycleParameters reads it (G and S, the handlebar and "
                         "fork, not used)" + ("" if rel < 1e-3 else
                                               f"; G + S combined differ from it by up to {100 * rel:.0f} % "
                                               f"({worst}: {combined[worst]:.4g} vs {par[worst]:.4g})"))
    elif split:
        raise BicycleFileError(path, EXTRA_BODY_NAMES[split[0]][0],
                               f"gives the extra body {split[0]} without its partner "
                               f"{'S' if split[0] == 'G' else 'G'}: the front assembly H is G and S together")
    for key, (must, why) in SYMMETRY_NAMES.items():
        if key not in par:
            continue
        target = par.get(must, math.nan) if isinstance(must, str) else must
        scale = max(abs(target), 1e-12) if isinstance(must, str) else 1.0
        if not abs(par[key] - target) <= 1e-9 * scale:
            raise BicycleFileError(path, key, f"line {where[key]}: {key} = {par[key]!r}, but {why}; this "
                                              "file describes a bicycle the Whipple model cannot")
    given = [k for k in SYMMETRY_NAMES if k in par]
    if given:
        notes.append(", ".join(f"{k} = {SYMMETRY_NAMES[k][0]}" if isinstance(SYMMETRY_NAMES[k][0], str)
                               else f"{k} = 0" for k in given) + " as the Whipple model assumes")
    missing = [n for n in PARAMETER_NAMES if n not in par]
    if missing:
        raise BicycleFileError(path, missing[0], f"lacks the parameter(s) {missing}; a benchmark file "
                                                 f"lists all of {', '.join(PARAMETER_NAMES)}")
    no_wheel = [w for w, (r, m) in {"rear": ("rR", "mR"), "front": ("rF", "mF")}.items()
                if par[r] == 0.0 and par[m] == 0.0]
    if no_wheel:
        r, m = ("rR", "mR") if no_wheel[0] == "rear" else ("rF", "mF")
        raise BicycleFileError(path, r, f"line {where[r]}: {r} = {m} = 0: no {' and no '.join(no_wheel)} "
                                        "wheel (a two-mass skate, like BicycleParameters' "
                                        "TmsBenchmark.txt); the Whipple model is a bicycle on two wheels "
                                        "of positive radius and mass, so this file cannot describe one")
    try:
        clean = validate_parameters(par)
    except (TypeError, ValueError) as exc:
        culprit = next((n for n in PARAMETER_NAMES if repr(n) in str(exc)), None)
        if culprit is None and "inertia of body" in str(exc):  # not positive definite
            culprit = f"I{str(exc).split('inertia of body ')[1][0]}xz"
        line = f"line {where[culprit]}: " if culprit in where else ""
        raise BicycleFileError(path, culprit, f"{line}implausible bicycle: {exc}") from None
    if name is None:
        stem = Path(str(path)).stem
        name = stem.removesuffix("Benchmark").removesuffix("_bicycle") or stem
    extras = {k: v for k, v in par.items() if k not in PARAMETER_NAMES}
    return BicycleFile(parameters=clean, uncertainties={k: v for k, v in unc.items() if k in PARAMETER_NAMES},
                       name=name, extras=extras, notes=tuple(notes))


def parse_benchmark_text(text: str, path="<text>") -> tuple[dict, dict]:
    """Parse the text of a ``<Name>Benchmark.txt`` file: :func:`parse_bicycle_text`'s parameters.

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
        See :func:`parse_bicycle_text`.

    Examples
    --------
    >>> parse_benchmark_text("w = 1.0+/-0.1")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.bicycle_file.BicycleFileError: <text>: lacks the parameter(s) ['c', 'lam', ...
    """
    bf = parse_bicycle_text(text, path)
    return bf.parameters, bf.uncertainties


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
    bf = read_bicycle_file(path)
    return bf.parameters, bf.uncertainties


def read_bicycle_file(path) -> BicycleFile:
    """Read a BicycleParameters ``<Name>Benchmark.txt`` file with what it says beside the parameters.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    BicycleFile
        Parameters, uncertainties, the bicycle's name and how its extra keys were used.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    BicycleFileError
        See :func:`parse_bicycle_text`; also a path that is not a regular file or not text.

    Examples
    --------
    >>> files = shipped_benchmark_files()
    >>> read_bicycle_file(files["Rigid"]).notes[0][:22] if files else 'H read as given, as Bi'
    'H read as given, as Bi'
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
    return parse_bicycle_text(text, path)


def shipped_benchmark_files() -> dict:
    """The ``<Name>Benchmark.txt`` files of the installed BicycleParameters package.

    Returns
    -------
    dict[str, Path]
        Bicycle name -> file (``app-data/bicycles/<Name>/Parameters/``), sorted by name; empty
        when the package ships none.

    Examples
    --------
    >>> sorted(shipped_benchmark_files())[:2]  # doctest: +SKIP
    ['Benchmark', 'Browser']
    """
    import bicycleparameters

    root = Path(bicycleparameters.__file__).parent / "app-data" / "bicycles"
    found = sorted(root.glob("*/Parameters/*Benchmark.txt"))
    return {p.name.removesuffix("Benchmark.txt"): p for p in found}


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


def read_shipped(name: str) -> BicycleFile:
    """One of the bicycles the installed BicycleParameters ships, read (:func:`read_bicycle_file`).

    Parameters
    ----------
    name : str
        The bicycle (``Rigid``, ``Browser``, ...; :func:`shipped_benchmark_files`).

    Returns
    -------
    BicycleFile

    Raises
    ------
    ValueError
        A name the package does not ship.

    Examples
    --------
    >>> read_shipped("Benchmark").parameters["w"] if shipped_benchmark_files() else 1.02
    1.02
    """
    files = shipped_benchmark_files()
    if name not in files:
        raise ValueError(f"BicycleParameters ships no bicycle {name!r}; it ships {', '.join(files) or 'none'}")
    return read_bicycle_file(files[name])


def _combine_front_assembly(par: dict, unc: dict) -> tuple[dict, dict]:
    """H from the handlebar G and the fork S with BicycleParameters' functions, uncertainties
    propagated (as ``bicycleparameters.main.calculate_benchmark_from_measured``)."""
    import numpy as np
    from bicycleparameters import com, inertia
    from uncertainties import ufloat, UFloat

    u = {k: ufloat(par[k], unc.get(k, 0.0)) for b in "GS" for k in EXTRA_BODY_NAMES[b]}
    coordinates = np.array([[u["xG"], u["xS"]], [0.0, 0.0], [u["zG"], u["zS"]]], dtype=object)
    masses = np.array([u["mG"], u["mS"]], dtype=object)
    mH, cH = com.total_com(coordinates, masses)
    typed = dict(u, IBxx=u["IGxx"])   # part_inertia_tensor picks its dtype from IBxx
    IG = inertia.part_inertia_tensor(typed, "G")
    IS = inertia.part_inertia_tensor(typed, "S")
    dG = np.array([u["xG"] - cH[0], 0.0, u["zG"] - cH[2]], dtype=object)
    dS = np.array([u["xS"] - cH[0], 0.0, u["zS"] - cH[2]], dtype=object)
    IH = inertia.parallel_axis(IG, u["mG"], dG) + inertia.parallel_axis(IS, u["mS"], dS)
    out = {"mH": mH, "xH": cH[0], "zH": cH[2], "IHxx": IH[0, 0], "IHxz": IH[0, 2], "IHyy": IH[1, 1],
           "IHzz": IH[2, 2]}
    nominal = {k: float(v.nominal_value if isinstance(v, UFloat) else v) for k, v in out.items()}
    sigma = {k: float(v.std_dev if isinstance(v, UFloat) else 0.0) for k, v in out.items()}
    return nominal, sigma
