"""Errata of the thesis: a registry of checks, each computing its own evidence.

Every inconsistency found in de Lange (2011) -- a typo in an equation, a number
that cannot be reproduced, a caption that names the wrong variable -- is an
:class:`Erratum` (where it is, what is printed, what the book uses) with a
zero-argument check function that returns :class:`Evidence`. The checks call
the package functions that produced the chapter's numbers (``rider``, ``loop``,
``design``, ``signals``, ``perturbators``, ``literature`` ...), so the page of
errata is re-computed at every build.

A candidate that turns out not to be an error stays in the registry with
``confirmed=False`` ("dismissed"). Checks that need measured data are
registered with ``needs_data=True``; when the run is missing and
:func:`bikeid_core.config.require_data` is False they are reported as
"not checked" instead of failing.

The ids are the ones the chapters use in the ``"errata"`` lists of their
``results/<chapter>.json``.

Examples
--------
>>> check("eq-5-6-N-T-fs").confirmed
True
>>> ERRATA["eq-5-6-N-T-fs"].location
'eq 5-6'
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from bikeid_core import config
from bikeid_core.results import to_jsonable

__all__ = [
    "Erratum",
    "Evidence",
    "ERRATA",
    "erratum",
    "check",
    "check_all",
    "status",
    "to_records",
    "key_numbers",
]



@dataclass(frozen=True)
class Erratum:
    """One registered erratum (or candidate) of the thesis.

    Parameters
    ----------
    id : str
        Short slug, the same as in the chapter's results ``"errata"`` list.
    location : str
        Where in the thesis (equation, table, figure, section).
    printed : str
        What the thesis prints.
    used : str
        What the book uses instead (or "as printed" for a dismissed candidate).
    chapter : str
        Results name of the book chapter that deals with it (e.g. ``"experiment_design"``).
    func : callable
        Zero-argument check returning :class:`Evidence`.
    needs_data : bool
        True when the check needs a measured run.
    """

    id: str
    location: str
    printed: str
    used: str
    chapter: str
    func: Callable[[], "Evidence"] = field(repr=False, compare=False)
    needs_data: bool = False


@dataclass
class Evidence:
    """Outcome of one check.

    Parameters
    ----------
    confirmed : bool or None
        True: the inconsistency is real; False: the candidate is dismissed;
        None: not checked (measured data missing).
    summary : str
        One sentence with the computed numbers.
    numbers : dict
        The key computed numbers (JSON-serialisable after :func:`to_jsonable`).
    """

    confirmed: bool | None
    summary: str
    numbers: dict = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"confirmed"``, ``"dismissed"`` or ``"not checked"``."""
        if self.confirmed is None:
            return "not checked"
        return "confirmed" if self.confirmed else "dismissed"


class _Registry(dict):
    """Ordered dict id -> Erratum with a short repr (the API page shows it)."""

    def __repr__(self):
        return f"<errata registry: {len(self)} items>"


#: Ordered registry id -> :class:`Erratum` (order of registration = order on the page).
ERRATA: dict[str, Erratum] = _Registry()


def erratum(*, id: str, location: str, printed: str, used: str, chapter: str, needs_data: bool = False):
    """Decorator registering a zero-argument check function in :data:`ERRATA`.

    Parameters
    ----------
    id, location, printed, used, chapter : str
        See :class:`Erratum`.
    needs_data : bool
        The check loads a measured run (reported "not checked" when it is missing).

    Returns
    -------
    callable
        The decorator; it returns the function unchanged.

    Examples
    --------
    >>> @erratum(id="_doctest", location="nowhere", printed="1 + 1 = 3", used="2", chapter="none")
    ... def _c():
    ...     return Evidence(1 + 1 != 3, f"1 + 1 = {1 + 1}", {"sum": 2})
    >>> check("_doctest").status
    'confirmed'
    >>> _ = ERRATA.pop("_doctest")
    """
    if not id or not isinstance(id, str):
        raise ValueError(f"erratum id must be a non-empty string, got {id!r}")

    def register(func):
        if id in ERRATA:
            raise ValueError(f"erratum id {id!r} is already registered (by {ERRATA[id].func.__name__}); "
                             "choose another id")
        if not callable(func):
            raise ValueError(f"erratum {id!r}: the check must be a function, got {type(func).__name__}")
        ERRATA[id] = Erratum(id=id, location=location, printed=printed, used=used, chapter=chapter,
                             func=func, needs_data=needs_data)
        return func

    return register


def check(id: str, include_data: bool = True) -> Evidence:
    """Run the check of one erratum.

    Parameters
    ----------
    id : str
        A key of :data:`ERRATA`.
    include_data : bool
        False: report checks that need measured data as "not checked" without loading it.

    Returns
    -------
    Evidence
        ``numbers`` converted to plain JSON types.

    Raises
    ------
    ValueError
        Unknown id.
    FileNotFoundError
        Measured data missing while ``BIKEID_REQUIRE_DATA`` is set.

    Examples
    --------
    >>> check("sec-5-9-delta-t").numbers["dt_from_fs_s"]
    0.005
    """
    if id not in ERRATA:
        raise ValueError(f"unknown erratum id {id!r}; registered ids: {', '.join(ERRATA)}")
    e = ERRATA[id]
    if e.needs_data and not include_data:
        return Evidence(None, "not checked: measured data excluded (include_data=False)", {})
    try:
        ev = e.func()
    except FileNotFoundError as exc:
        if not e.needs_data or config.require_data():
            raise
        return Evidence(None, f"not checked: run 105 missing ({exc})".split("\n")[0], {})
    if not isinstance(ev, Evidence):
        raise TypeError(f"check of {id!r} returned {type(ev).__name__}, expected Evidence")
    if ev.confirmed is not None:
        ev.confirmed = bool(ev.confirmed)
    ev.numbers = to_jsonable(ev.numbers)
    return ev


def check_all(include_data: bool = True):
    """Run every registered check.

    Parameters
    ----------
    include_data : bool
        False: skip the checks that need measured data (reported "not checked").

    Returns
    -------
    pandas.DataFrame
        One row per erratum in registry order; columns ``id, chapter, location,
        printed, used, confirmed, status, evidence, numbers``.
    """
    import pandas as pd

    rows = []
    for eid, e in ERRATA.items():
        ev = check(eid, include_data=include_data)
        rows.append({"id": eid, "chapter": e.chapter, "location": e.location, "printed": e.printed,
                     "used": e.used, "confirmed": ev.confirmed, "status": ev.status,
                     "evidence": ev.summary, "numbers": ev.numbers})
    return pd.DataFrame(rows, columns=["id", "chapter", "location", "printed", "used", "confirmed",
                                       "status", "evidence", "numbers"])


def status(table) -> dict:
    """Counts of ``confirmed``, ``dismissed`` and ``not checked`` in a :func:`check_all` table.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`check_all`.

    Returns
    -------
    dict[str, int]
    """
    counts = table["status"].value_counts()
    return {k: int(counts.get(k, 0)) for k in ("confirmed", "dismissed", "not checked")}


def to_records(table) -> list[dict]:
    """The ``results/errata.json`` entries of a :func:`check_all` table.

    Parameters
    ----------
    table : pandas.DataFrame
        Output of :func:`check_all`.

    Returns
    -------
    list of dict
        Keys ``id, location, printed, used, confirmed, status, evidence, numbers, chapter``.
    """
    cols = ["id", "location", "printed", "used", "confirmed", "status", "evidence", "numbers", "chapter"]
    return [{c: to_jsonable(r[c]) for c in cols} for r in table.to_dict(orient="records")]


def key_numbers(numbers: dict, max_items: int = 6) -> str:
    """Short text of the scalar (and short list) entries of ``Evidence.numbers``, for tables.

    Parameters
    ----------
    numbers : dict
        ``Evidence.numbers`` (nested dicts are flattened one level, ``outer.inner``).
    max_items : int
        Keep at most this many entries.

    Returns
    -------
    str

    Examples
    --------
    >>> key_numbers({"N": 32768, "T": 163.84, "f": [0.2, 0.62], "d": {"a": 1.23456}})
    'N = 32768; T = 163.8; f = [0.2, 0.62]; d.a = 1.235'
    """
    def fmt(v):
        if isinstance(v, bool) or isinstance(v, str):
            return str(v)
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return f"{float(v):.4g}"
        if isinstance(v, (list, tuple)) and len(v) <= 4 and all(isinstance(x, (int, float)) for x in v):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return None

    items = []
    for k, v in numbers.items():
        if isinstance(v, dict):
            items += [(f"{k}.{k2}", fmt(v2)) for k2, v2 in v.items()]
        else:
            items.append((k, fmt(v)))
    kept = [(k, v) for k, v in items if v is not None][:max_items]
    return "; ".join(f"{k} = {v}" for k, v in kept)


# ====================================================================== checks
# ---------------------------------------------------------------- chapter 2 (system description)

@erratum(id="eq-2-17-missing-s", location="eq 2-17", chapter="system_description",
         printed="G_nm = omega_c^2 / (s^2 + 2 zeta omega_c + omega_c^2)",
         used="G_nm = omega_c^2 / (s^2 + 2 zeta omega_c s + omega_c^2)")
def _eq_2_17_missing_s():
    from bikeid_core.models import rider

    wc, z = rider.OMEGA_C, rider.ZETA
    G = rider.neuromuscular_lag(wc, z)
    poles = np.asarray(G.poles())
    zeta_poles = float(-poles.real[0] / abs(poles[0]))
    # printed form: s^2 + (2 zeta omega_c + omega_c^2), no s^1 term
    printed_poles = np.roots([1.0, 0.0, 2 * z * wc + wc**2])
    dc_printed = wc**2 / (2 * z * wc + wc**2)
    dc_ours = float(abs(G(0)))
    return Evidence(
        bool(np.allclose(printed_poles.real, 0.0) and abs(dc_ours - 1) < 1e-12 and abs(zeta_poles - z) < 1e-9),
        f"with the s, G_nm(0) = {dc_ours:.3f} and the poles have damping ratio {zeta_poles:.4f} = zeta; as "
        f"printed the poles are undamped (+-{abs(printed_poles[0].imag):.2f}i rad/s, zeta plays no role as a "
        f"damping) and G_nm(0) = {dc_printed:.3f}; 2 zeta omega_c (rad/s) cannot be added to omega_c^2 ((rad/s)^2)",
        {"dc_gain_with_s": dc_ours, "dc_gain_printed": dc_printed, "pole_damping_with_s": zeta_poles,
         "printed_poles": printed_poles})


def _table_4_2_errors(zeta: float, bike=None) -> dict:
    """Max relative eigenvalue error against Table 4-2 per speed for damping ratio ``zeta``."""
    from bikeid_core.design import experiment as design
    from bikeid_core.models import loop
    from bikeid_core.models.rider import RiderGains, RiderModel

    bike = design.thesis_bicycle() if bike is None else bike
    out = {}
    for v, row in design.THESIS_TABLE_4_1.items():
        p = loop.closed_loop_poles(bike, v, RiderModel(RiderGains(**row), zeta=zeta), loop.H_FW_THESIS)
        ref = loop.TABLE_4_2[f"{v:.1f}"]  # thesis Table 4-2, conjugates included
        out[v] = {"max_rel_error": float(loop.match_poles(p, ref)[1].max()), "n_poles": int(p.size),
                  "max_real": float(p.real.max())}
    return out


@erratum(id="eq-2-17-zeta", location="text below eq 2-17", chapter="system_description",
         printed="zeta = sqrt(2)", used="zeta = 1/sqrt(2) (rider.ZETA)")
def _eq_2_17_zeta():
    from bikeid_core.models import rider

    res = {name: _table_4_2_errors(z) for name, z in
           (("sqrt(2)", rider.ZETA_PRINTED), ("1/sqrt(2)", 1 / math.sqrt(2)), ("1", 1.0))}
    worst = {k: max(r["max_rel_error"] for r in v.values()) for k, v in res.items()}
    unstable_printed = [v for v, r in res["sqrt(2)"].items() if r["max_real"] >= 0]
    return Evidence(
        worst["1/sqrt(2)"] < 0.05 and worst["sqrt(2)"] > 0.2 and abs(rider.ZETA - 1 / math.sqrt(2)) < 1e-15,
        "largest relative error of the 21 eigenvalues of Table 4-2 (printed matrices of §3-1-2, Table 4-1 gains): "
        + ", ".join(f"zeta = {k}: {100 * w:.1f} %" for k, w in worst.items())
        + f"; with sqrt(2) the loop is unstable at {unstable_printed} m/s",
        {"max_rel_error": worst, "per_speed": {k: {str(v): r["max_rel_error"] for v, r in d.items()}
                                               for k, d in res.items()},
         "unstable_with_printed_zeta": unstable_printed, "zeta_used": rider.ZETA})


@erratum(id="eq-2-17-critically-damped", location="text below eq 2-17", chapter="system_description",
         printed="a critically damped second order filter with a cutoff frequency equal to omega_0",
         used="second order filter with zeta = 1/sqrt(2) and natural frequency omega_c")
def _eq_2_17_critically_damped():
    from bikeid_core.models import rider

    p_printed = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, rider.ZETA_PRINTED).poles())
    p_used = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, rider.ZETA).poles())
    p_crit = np.asarray(rider.neuromuscular_lag(rider.OMEGA_C, 1.0).poles())
    overdamped = bool(np.all(p_printed.imag == 0) and abs(p_printed[0] - p_printed[1]) > 1e-6)
    return Evidence(
        overdamped and bool(np.any(p_used.imag != 0)),
        f"zeta = sqrt(2) gives two distinct real poles {np.sort(p_printed.real).round(2).tolist()} rad/s "
        f"(overdamped); critical damping (zeta = 1) is a double pole at {p_crit.real[0]:.2f} rad/s, and the "
        f"zeta = 1/sqrt(2) that reproduces Table 4-2 gives {p_used[0].real:.2f} +- {abs(p_used[0].imag):.2f}i "
        "(underdamped); omega_0 is not defined (omega_c is meant)",
        {"poles_zeta_printed": p_printed, "poles_zeta_used": p_used, "poles_critical": p_crit})


@erratum(id="fig-2-2-unit", location="Fig 2-2 caption", chapter="system_description",
         printed="0 < v < 10 m/s^2", used="0 < v < 10 m/s")
def _fig_2_2_unit():
    from bikeid_core.models import whipple

    bench = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    v_w, v_c = bench.weave_speed(), bench.capsize_speed()
    return Evidence(True, f"editorial: v is a speed (m/s); the plotted benchmark eigenvalues change stability at "
                          f"the weave speed {v_w:.4f} m/s and the capsize speed {v_c:.4f} m/s",
                    {"weave_speed": v_w, "capsize_speed": v_c})


@erratum(id="eq-2-12-selector", location="eq 2-12", chapter="system_description",
         printed="H_zf = -[0, 0, 1, 0] H_yf", used="H_zf = -[1, 0] H_yf (z = -phi)")
def _eq_2_12_selector():
    from bikeid_core.design import experiment as design
    from bikeid_core.models import loop

    bike = design.thesis_bicycle()
    shape = tuple(bike.frequency_response(3.2, [1.0])[0].shape)
    P = loop.generalized_plant(bike, 3.2, loop.H_FW_THESIS)
    return Evidence(shape[0] != 4,
                    f"H_yf has shape {shape} (outputs phi, delta: C = [0 I] of eq 2-9), so a 1x4 selector cannot "
                    f"multiply it; the generalized plant has outputs {list(P.output_labels)}",
                    {"H_yf_shape": list(shape), "plant_outputs": list(P.output_labels)})


@erratum(id="davis-matrices-digits", location="§3-1-2 (M0, C1, K0, K2)", chapter="system_description",
         printed="M0[1,1] = 131.5085, K0[1,1] = -116.19, C1[2,2] = 1.6022, ...",
         used="matrices computed from the benchmark parameters stored in run 105", needs_data=True)
def _davis_matrices_digits():
    from bikeid_core.design import experiment as design
    from bikeid_core.models import whipple

    run = _run(105)
    davis = whipple.WhippleModel.from_parameters(run.parameters)
    rel, beyond = {}, 0
    for name, printed in design.THESIS_MATRICES.items():
        ours = getattr(davis, name)
        nz = printed != 0
        rel[name] = float(np.max(np.abs((ours[nz] - printed[nz]) / printed[nz])))
        # half a unit of the last printed digit (5 significant digits)
        half_ulp = 0.5 * 10.0 ** (np.floor(np.log10(np.abs(printed[nz]))) - 4)
        beyond += int(np.sum(np.abs(ours[nz] - printed[nz]) > half_ulp))
    return Evidence(beyond > 0,
                    f"{beyond} non-zero entries differ from the printed ones by more than their rounding, largest "
                    f"relative difference {max(rel.values()):.1e} (M[1,1] = {davis.M[0, 0]:.4f} vs 131.5085); the "
                    "digits cannot be reproduced from the parameters stored with run 105",
                    {"max_rel_diff": rel, "entries_beyond_rounding": beyond, "M11": davis.M[0, 0]})


@erratum(id="tiny-delay-instability", location="§4-2-2 (text before eq 4-42)", chapter="system_description",
         printed="Even for tiny time delays tau_d = 1e-6 the system destabilized",
         used="delay as Padé (eq 4-42, order 2 or 6) or exact sample delay in a state-space loop")
def _tiny_delay():
    from bikeid_core.design import experiment as design
    from bikeid_core.models import loop
    from bikeid_core.models.rider import RiderGains, RiderModel

    bike = design.thesis_bicycle()
    max_re = {}
    for v, row in design.THESIS_TABLE_4_1.items():
        g = RiderGains(**row)
        max_re[str(v)] = {
            "none": float(loop.closed_loop_poles(bike, v, RiderModel(g), loop.H_FW_THESIS).real.max()),
            "pade2": float(loop.closed_loop_poles(bike, v, RiderModel(g, tau_d=1e-6, delay="pade", pade_order=2),
                                                  loop.H_FW_THESIS).real.max())}
    stable = all(d["pade2"] < 0 for d in max_re.values())
    return Evidence(stable, "with tau_d = 1e-6 s (Padé 2) the largest real parts of the Table 4-2 loops are "
                    + ", ".join(f"{d['pade2']:.3f} 1/s at {v} m/s" for v, d in max_re.items())
                    + " (all stable, equal to the undelayed loop); the reported instability came from the "
                      "transfer-function computation, not from the model", {"max_real": max_re})


@erratum(id="sec-4-3-1-state-count", location="§4-3-1 (Table 4-2)", chapter="system_description",
         printed="the state has increased from 4 to 7 dimensions (1 integrator, 2 neuromuscular)",
         used="as printed")
def _state_count():
    from bikeid_core.design import experiment as design
    from bikeid_core.models import loop
    from bikeid_core.models.rider import RiderGains, RiderModel

    bike = design.thesis_bicycle()
    n = {str(v): int(loop.closed_loop_poles(bike, v, RiderModel(RiderGains(**row)), loop.H_FW_THESIS).size)
         for v, row in design.THESIS_TABLE_4_1.items()}
    return Evidence(any(k != 7 for k in n.values()),
                    f"dismissed: the closed loops of the three selected models have {sorted(set(n.values()))} "
                    "states (4 bicycle + 1 steer integrator + 2 lag), as the text says", {"n_states": n})


@erratum(id="sec-4-3-1-real-part", location="§4-3-1 (eigenvalue analysis)", chapter="system_description",
         printed="The positive part of the resulting eigenvalues are all negative, which indicates stability",
         used="the real parts of the eigenvalues are all negative")
def _real_part():
    res = _table_4_2_errors(1 / math.sqrt(2))
    mx = max(r["max_real"] for r in res.values())
    return Evidence(mx < 0, f"editorial: stability is about the real parts; the largest real part of the three "
                            f"Table 4-2 loops is {mx:.3f} 1/s (Table 4-2: -0.99 1/s)", {"max_real": mx})


# ---------------------------------------------------------------- chapter 4 (FIR identification)

@erratum(id="sec-4-2-speed-3-1", location="§4-2 (first paragraph)", chapter="fir_identification",
         printed="forward velocities of v = 2.1, 3.1, 4.3 and 7.4 m/s",
         used="3.2 m/s (run 105, Table 3-2)", needs_data=True)
def _v_3_1():
    run = _run(105)
    v = float(run.mean_speed)
    return Evidence(abs(v - 3.2) < abs(v - 3.1),
                    f"the mean speed of run 105 is {v:.3f} m/s, which rounds to {v:.1f} m/s (Table 3-2 and the rest "
                    f"of the thesis: 3.2 m/s); |v - 3.1| = {abs(v - 3.1):.3f} > |v - 3.2| = {abs(v - 3.2):.3f}",
                    {"mean_speed": v})


@erratum(id="figs-4-2-to-4-5-roll-symbol", location="captions of Figs 4-2 to 4-5", chapter="fir_identification",
         printed="Impulse response model for the roll angle δ (top) and steering angle δ (bottom)",
         used="roll angle phi (top), steer angle delta (bottom)")
def _roll_angle_delta():
    from bikeid_core.design import experiment as design
    from bikeid_core.models import loop

    m = design.reduced_models()[3.2]
    t, h = loop.impulse_response(loop.closed_loop(design.thesis_bicycle(), m.v, m.rider, loop.H_FW_THESIS),
                                 200.0, 4.0)
    pk = {name: float(h[np.abs(h[:, i, 0]).argmax(), i, 0]) for i, name in enumerate(("phi", "delta"))}
    nums = {"peak_model_rad_per_Ns": pk}
    text = (f"editorial: the top panel is the roll angle phi, a different signal from the steer angle delta "
            f"(3.2 m/s model impulse response peaks: phi {1e3 * pk['phi']:.2f}, delta {1e3 * pk['delta']:.2f} "
            "mrad/(N s))")
    try:
        from bikeid_core.data import runs as data
        from bikeid_core.ident import fir

        rf = fir.identify_run(data.preprocess(_run(105)))
        g = rf.model.g if rf.model.g is not None else rf.model.g_raw
        nums["peak_fir_105"] = {"phi": float(np.abs(g[:, 0]).max()), "delta": float(np.abs(g[:, 1]).max())}
        text += (f"; run 105 FIR (output 0 = roll): |g_phi| peak {1e3 * nums['peak_fir_105']['phi']:.2f}, "
                 f"|g_delta| peak {1e3 * nums['peak_fir_105']['delta']:.2f} mrad/(N s)")
    except FileNotFoundError:
        if config.require_data():
            raise
        text += "; run 105 not available for the FIR peaks"
    return Evidence(True, text, nums)


@erratum(id="sec-4-2-1-noncausal-fir", location="section 4-2-1, eq 4-30 to 4-36", chapter="fir_identification",
         printed="causal FIR model, k = 1..m, m = 768 samples; no pre-processing mentioned",
         used="non-causal FIR, lags -256..768, divided by the sample period, window (0 at lags <= 0, taper "
              "448..704), causal part for simulation; truncation, output-mean and force-drift removal "
              "(RiderID prefilter.m, firestimation.m)", needs_data=True)
def _noncausal_fir():
    from bikeid_core.data import runs as data
    from bikeid_core.ident import fir

    pre = data.preprocess(_run(105))
    res = fir.identify_run(pre)
    causal = fir.simulate_fir(fir.estimate_fir(pre.w, pre.y, pre.fs, lags=(0, 768)), pre.w)
    v_nc = np.array([res.vaf_roll, res.vaf_steer])
    v_c = np.asarray(fir.vaf(pre.y, causal), dtype=float)
    neg = res.model.lags < 0
    share = float(np.sum(res.model.g_raw[neg, 1] ** 2) / np.sum(res.model.g_raw[:, 1] ** 2))
    return Evidence(bool(v_nc[1] >= v_c[1]),
                    f"run 105 VAF roll/steer: non-causal (lags {res.model.lags[0]}..{res.model.lags[-1]}) "
                    f"{v_nc[0]:.2f}/{v_nc[1]:.2f} %, causal-only estimate {v_c[0]:.2f}/{v_c[1]:.2f} %; the raw steer "
                    f"coefficients at negative lags carry {100 * share:.1f} % of their energy (closed-loop "
                    "correlation between w and the outputs), which a causal k = 1..m model cannot represent",
                    {"vaf_noncausal": v_nc, "vaf_causal": v_c, "negative_lag_energy_share_steer": share})


@erratum(id="sec-4-2-1-butterworth-order", location="section 4-2-1 (smoothing)", chapter="fir_identification",
         printed="low pass 8th order Butterworth filter with a cutoff frequency of 10 Hz",
         used="4th-order Butterworth (10 Hz) applied forward and backward (filtfilt): zero phase, 8th-order "
              "roll-off, -6 dB at 10 Hz")
def _butterworth_order():
    from bikeid_core.ident import fir

    fs, lags = 200.0, np.arange(-2000, 2001)
    t = lags / fs
    gain = {}
    for f in (5.0, 8.97, 10.0, 20.0):
        x = np.cos(2 * np.pi * f * t)
        y = fir.smooth_and_window(x, lags, fs, cutoff_hz=fir.CUTOFF_HZ, apply_window=False)
        mid = slice(500, -500)
        gain[str(f)] = float(np.sqrt(np.mean(y[mid] ** 2) / np.mean(x[mid] ** 2)))
    return Evidence(abs(gain["10.0"] - 0.5) < 0.01,
                    f"the smoothing of fir.smooth_and_window (RiderID: butter(4) with filtfilt) has gain "
                    f"{gain['10.0']:.3f} (-6 dB) at 10 Hz, {gain['8.97']:.3f} at 8.97 Hz and {gain['20.0']:.4f} at "
                    "20 Hz: a zero-phase 4th-order filter applied twice, not an 8th-order Butterworth "
                    "(which would be -3 dB at 10 Hz)", {"gain": gain})


@erratum(id="sec-4-2-1-fir-length", location="§4-2-1 (after eq 4-36)", chapter="fir_identification",
         printed="m = 768 samples, which corresponds to finite response length of 3.84 seconds", used="as printed")
def _fir_length():
    from bikeid_core.ident import fir

    m = fir.LAGS[1]
    T = m / 200.0
    return Evidence(abs(T - 3.84) > 0.005,
                    f"dismissed: the FIR models use {m} causal lags (fir.LAGS = {tuple(fir.LAGS)}), {m} / 200 Hz = "
                    f"{T:.2f} s", {"m": m, "length_s": T})


# ---------------------------------------------------------------- chapter 4 (parametric fitting)

def _table_4_1_gains(key: str, row: int) -> np.ndarray:
    """Gains (GAIN_NAMES order, blanks = 0) of a printed Table 4-1 row of run 105."""
    from bikeid_core.ident import fit
    from bikeid_core.models.rider import GAIN_NAMES

    gains = fit.TABLE_4_1[105][key][row][0]
    return np.array([0.0 if gains[n] is None else float(gains[n]) for n in GAIN_NAMES])


@erratum(id="eq-2-17-zeta-fit", location="eq 2-17 (used in Table 4-1)", chapter="parametric_fitting",
         printed="zeta = sqrt(2)", used="zeta = 1/sqrt(2) (RiderID riderfunc.m)", needs_data=True)
def _zeta_fit():
    from bikeid_core.ident import fit
    from bikeid_core.models import rider

    problem = _problem105()
    g_41 = _table_4_1_gains("tau0", 0)
    r = fit.fit_gains(problem, g_41)
    nz = g_41 != 0
    dev = float(np.max(np.abs(r.gains[nz] / g_41[nz] - 1)))
    growth_printed = float(fit.closed_loop_poles(problem.with_(zeta=rider.ZETA_PRINTED), g_41).real.max())
    return Evidence(dev < 0.02 and growth_printed > 0,
                    f"refitting the 8 gains to run 105 from Table 4-1 with zeta = 1/sqrt2 moves them by at most "
                    f"{100 * dev:.2f} % (VAF {r.vaf_fir:.2f} %, Table 4-1: 97.56 %): Table 4-1 is the optimum for "
                    f"zeta = 1/sqrt2; with the printed zeta = sqrt2 the Table 4-1 gains give an unstable loop "
                    f"(growth rate {growth_printed:.3f} 1/s)",
                    {"max_rel_dev": dev, "vaf": r.vaf_fir, "growth_rate_printed_zeta": growth_printed})


@erratum(id="table-4-1-failing-steps", location="Table 4-1 (VAF 0.00 rows), section 4-3-2",
         chapter="parametric_fitting",
         printed="removing k_phi_p (tau=0, 4 -> 3 gains) or k_delta_dd (Pade, 5 -> 4) makes the loop unstable, VAF 0",
         used="stable reduced models exist for the same free sets", needs_data=True)
def _failing_steps():
    from bikeid_core.ident import fit
    from bikeid_core.models.rider import GAIN_NAMES

    problem = _problem105()
    g_fail = _table_4_1_gains("tau0", -1)
    g_fail_pade = _table_4_1_gains("pade", -1)
    growth = float(fit.closed_loop_poles(problem, g_fail).real.max())
    growth_pade = float(fit.closed_loop_poles(problem.with_(delay="pade"), g_fail_pade).real.max())
    free = tuple(n for n, g in zip(GAIN_NAMES, g_fail) if g != 0)
    r = fit.fit_gains(problem, fit.initial_gains(problem, seed=0, free=free), free)
    growth_refit = float(fit.closed_loop_poles(problem, r.gains).real.max())
    return Evidence(growth > 0 and growth_refit < 0 and r.vaf_fir > 50,
                    f"the printed gains of the failing rows are unstable (growth {growth:.3f} 1/s at tau = 0, "
                    f"{growth_pade:.3f} 1/s with Padé), but a fit of the same three free gains {list(free)} from a "
                    f"seeded random start (seed 0) is stable (max Re {growth_refit:.3f} 1/s) with VAF "
                    f"{r.vaf_fir:.1f} %: the failure came from the starting point, not the model set",
                    {"growth_printed_tau0": growth, "growth_printed_pade": growth_pade,
                     "refit_vaf": r.vaf_fir, "refit_max_real": growth_refit})


@erratum(id="delay-destabilises", location="section 4-2-2 (time delay), 4-4", chapter="parametric_fitting",
         printed="even tau_d = 1e-6 s destabilised the closed loop; the inversion (I - K P_yu)^-1 of the delay "
                 "acts as a preview",
         used="pure delays up to the delay margin keep the loop stable; the exact 6-sample delay fits as well as "
              "the Pade model", needs_data=True)
def _delay_destabilises():
    from bikeid_core.ident import fit

    problem = _problem105()
    g = _table_4_1_gains("tau0", 0)
    dm = float(fit.delay_margin(problem, g)["delay_margin_s"])
    tiny = float(fit.closed_loop_poles(problem.with_(delay="pade", tau_d=1e-6), g).real.max())
    return Evidence(dm > 1e-3 and tiny < 0,
                    f"run 105 loop with the 8 Table 4-1 gains (tau_d = 0): delay margin {1e3 * dm:.1f} ms; with "
                    f"tau_d = 1e-6 s (Padé) max Re = {tiny:.3f} 1/s (stable)",
                    {"delay_margin_s": dm, "max_real_tiny_delay": tiny})


@erratum(id="eq-4-24-missing-1-over-N", location="eq 4-24, eq D-4", chapter="parametric_fitting",
         printed="cov theta = lambda [1/N sum psi psi^T]^-1",
         used="cov theta = lambda [sum psi psi^T]^-1 = lambda (J^T J)^-1 (Ljung's asymptotic covariance divided by "
              "N; RiderID parametricmod.m)")
def _eq_4_24():
    mc = _least_squares_mc()
    r_ok, r_pr, N = mc["std_over_sem"], mc["std_over_sem_printed"], mc["N"]
    return Evidence(bool(np.all(np.abs(r_ok - 1) < 0.15) and np.all(np.abs(r_pr * math.sqrt(N) - 1) < 0.15)),
                    f"known-truth linear least squares (N = {N}, 3 parameters, {mc['n_rep']} seeded noise draws): "
                    f"empirical std / SEM = {r_ok.min():.2f}-{r_ok.max():.2f} with lambda (J^T J)^-1 and "
                    f"{r_pr.min():.4f}-{r_pr.max():.4f} (about 1/sqrt(N) = {1 / math.sqrt(N):.4f}) with the printed "
                    "form, which is N times too large", {"std_over_sem": r_ok, "std_over_sem_printed": r_pr, "N": N})


def _least_squares_mc(N: int = 2000, n_rep: int = 400, sigma: float = 0.1, seed: int = 424) -> dict:
    """Known-truth linear least squares: empirical spread against the Jacobian covariances of eq 4-24 / D-4."""
    from bikeid_core.ident import uncertainty

    rng = np.random.default_rng(seed)
    J = rng.standard_normal((N, 3))
    theta = np.array([1.0, -2.0, 0.5])
    E = sigma * rng.standard_normal((n_rep, N))
    est = np.linalg.lstsq(J, (J @ theta)[:, None] + E.T, rcond=None)[0].T  # (n_rep, 3)
    std_mc = est.std(axis=0, ddof=1)
    e0 = E[0] - J @ (est[0] - theta)  # residual of the first draw
    P = uncertainty.covariance_jacobian(e0, J)
    P_printed = uncertainty.covariance_printed(e0, J)
    return {"std_over_sem": std_mc / np.sqrt(np.diag(P)), "std_over_sem_printed": std_mc / np.sqrt(np.diag(P_printed)),
            "ratio_printed": float(P_printed[0, 0] / P[0, 0]), "N": N, "n_rep": n_rep, "J": J}


# ---------------------------------------------------------------- appendix D (covariance)

@erratum(id="eq-D-20-transpose", location="eq D-20", chapter="covariance",
         printed="P = lambda [1/n jacobian . jacobian^T]^-1", used="P = lambda (J^T J)^-1")
def _eq_d_20():
    rng = np.random.default_rng(20)
    n, p = 300, 4
    J = rng.standard_normal((n, p))
    r_JJT = int(np.linalg.matrix_rank(J @ J.T))
    r_JTJ = int(np.linalg.matrix_rank(J.T @ J))
    return Evidence(r_JJT < n and r_JTJ == p,
                    f"for a Jacobian J of shape ({n}, {p}) (seeded), J J^T is {n}x{n} of rank {r_JJT}, not invertible; "
                    f"J^T J is {p}x{p} of rank {r_JTJ}", {"rank_JJT": r_JJT, "rank_JTJ": r_JTJ, "n": n, "p": p})


@erratum(id="eq-D-4-factor-n", location="eq D-4, D-18 (and eq 4-24)", chapter="covariance",
         printed="P = lambda [1/n sum psi psi^T]^-1", used="P = lambda [sum psi psi^T]^-1")
def _eq_d_4():
    mc = _least_squares_mc()
    r_ok = mc["std_over_sem"]
    return Evidence(abs(mc["ratio_printed"] - mc["N"]) < 1e-6 * mc["N"] and bool(np.all(np.abs(r_ok - 1) < 0.15)),
                    f"uncertainty.covariance_printed / covariance_jacobian = {mc['ratio_printed']:.1f} = n = {mc['N']}; "
                    f"in a known-truth least-squares problem ({mc['n_rep']} seeded draws) the empirical std is "
                    f"{r_ok.min():.2f}-{r_ok.max():.2f} times the SEM of lambda [sum psi psi^T]^-1",
                    {"ratio_printed": mc["ratio_printed"], "N": mc["N"], "std_over_sem": r_ok})


# ---------------------------------------------------------------- chapter 5 (experiment design)

@erratum(id="eq-5-6-N-T-fs", location="eq 5-6", chapter="experiment_design",
         printed="N = T/F_s", used="N = T f_s")
def _eq_5_6():
    ms = _multisine()
    return Evidence(abs(ms.T * ms.fs - ms.N) < 1e-9 and abs(ms.T / ms.fs - ms.N) > 1,
                    f"the book's multisine has N = {ms.N} samples, T = {ms.T:g} s, f_s = {ms.fs:g} Hz: "
                    f"T f_s = {ms.T * ms.fs:g}, while the printed T/f_s = {ms.T / ms.fs:.4f}",
                    {"N": ms.N, "T": ms.T, "fs": ms.fs, "T_times_fs": ms.T * ms.fs, "T_over_fs": ms.T / ms.fs})


@erratum(id="sec-5-9-delta-t", location="§5-9 and §8-1-4", chapter="experiment_design",
         printed="200 Hz, which corresponds to a time resolution of Delta T = 0.05 s; T = N Delta T = 163.84 s",
         used="Delta T = 1/f_s = 0.005 s")
def _delta_t():
    ms = _multisine()
    dt = 1.0 / ms.fs
    return Evidence(abs(dt - 0.05) > 1e-9 and abs(ms.N * dt - 163.84) < 1e-9,
                    f"1/f_s = {dt:g} s; N Delta T = {ms.N * dt:.2f} s with 0.005 s (the printed 163.84 s), "
                    f"but {ms.N * 0.05:.1f} s with the printed 0.05 s", {"dt_from_fs_s": dt,
                                                                         "T_with_printed_dt": ms.N * 0.05,
                                                                         "T_with_1_over_fs": ms.N * dt})


@erratum(id="eq-5-10-frequencies", location="eq 5-10", chapter="experiment_design",
         printed="f_w = [0.020, 0.061, ..., 0.395] Hz",
         used="ten lines between 0.2 and 4 Hz (printed values x 10); book: signals.design_multisine")
def _eq_5_10():
    from bikeid_core.design.experiment import EQ_5_10_PRINTED as _EQ_5_10_PRINTED  # Hz, as printed

    ms = _multisine()
    below = int(np.sum(_EQ_5_10_PRINTED < 0.2))
    scaled = 10 * _EQ_5_10_PRINTED
    even = np.linspace(scaled[0], scaled[-1], 10)
    in_band = bool(np.all((scaled >= 0.2 - 1e-9) & (scaled <= 4.0)))
    return Evidence(below > 0 and in_band and np.max(np.abs(scaled - even)) < 0.01,
                    f"{below} of the 10 printed frequencies lie below the 0.2 Hz band edge of eq 5-9 and all below "
                    f"0.4 Hz; ten times the printed values are equally spaced from {scaled[0]:.2f} to "
                    f"{scaled[-1]:.2f} Hz, inside the band (max deviation from equal spacing {np.max(np.abs(scaled - even)):.3f} Hz); the book's lines "
                    f"are {ms.frequencies_hz[0]:.3f} to {ms.frequencies_hz[-1]:.3f} Hz",
                    {"printed_hz": _EQ_5_10_PRINTED, "printed_times_10_hz": scaled,
                     "book_hz": ms.frequencies_hz, "n_below_band": below})


@erratum(id="sec-5-5-4-torque-unit", location="§5-5-4 (input power)", chapter="experiment_design",
         printed="the maximum input torque is set to 40N/m which corresponds roughly to a mass of 4kg with a "
                 "lever arm of 1m", used="40 N m")
def _torque_unit():
    ms = _multisine()
    mgl = 4.0 * 9.81 * 1.0
    return Evidence(abs(mgl - 40.0) / 40.0 < 0.05,
                    f"4 kg x 9.81 m/s^2 x 1 m = {mgl:.2f} N m (a torque, N m, not a stiffness N/m); the book's "
                    f"multisine has max |w| = {np.abs(ms.w).max():.2f} N m",
                    {"m_g_l": mgl, "max_abs_w": float(np.abs(ms.w).max())})


def _table_5_2_rel():
    from bikeid_core.design import experiment as design

    t = design.THESIS_TABLE_5_2
    rel = {k: (t["true"][k] - t["estimated"][k]) / t["true"][k] for k in t["true"]}
    return t, rel


@erratum(id="table-5-2-caption", location="Table 5-2 caption", chapter="experiment_design",
         printed="The maximum error for this simulation experiment is around 10%",
         used="the maximum relative error in the table is 2.85 %")
def _table_5_2_caption():
    t, rel = _table_5_2_rel()
    col_ok = all(abs(rel[k] - t["relative_error"][k]) < 0.5e-4 + 1e-12 for k in rel)
    mx = max(abs(r) for r in rel.values())
    return Evidence(mx < 0.05 and col_ok,
                    f"recomputed (theta_0 - theta_hat)/theta_0 from the printed columns: "
                    + ", ".join(f"{k} {100 * r:.3f} %" for k, r in rel.items())
                    + f"; they match the printed column (to its 4 decimals: {col_ok}) and the largest is "
                      f"{100 * mx:.2f} %, not around 10 %",
                    {"relative_error": rel, "max_abs": mx, "printed_column_reproduced": col_ok})


@erratum(id="sec-5-8-accuracy-range", location="§5-8 (text after Table 5-2)", chapter="experiment_design",
         printed="the true parameters are estimated with 0.6 to 2.8 % accuracy",
         used="0.06 to 2.85 % (Table 5-2)")
def _accuracy_range():
    t, rel = _table_5_2_rel()
    lo, hi = min(abs(r) for r in rel.values()), max(abs(r) for r in rel.values())
    return Evidence(abs(100 * lo - 0.6) > 0.1,
                    f"the relative errors of Table 5-2 range from {100 * lo:.3f} % (k_delta_d) to {100 * hi:.2f} %; "
                    "the lower end is 0.06 %, not 0.6 %", {"min_percent": 100 * lo, "max_percent": 100 * hi})


@erratum(id="table-5-1-caption", location="Table 5-1 caption", chapter="experiment_design",
         printed="the actual SEM can be calculated according to sigma_k = sigma_bar_k",
         used="sigma_k = sigma_bar_k |k|")
def _table_5_1_caption():
    from bikeid_core.design import experiment as design

    F = np.diag([4.0, 1.0])
    theta = np.array([36.81, 32.99])
    r = design.sem(F, theta=theta)
    k = design.THESIS_TABLE_4_1[3.2]["k_phi_p"]
    s_bar = design.THESIS_TABLE_5_1[3.2]["k_phi_p"]
    ok = bool(np.allclose(r["sem"], r["sem_normalized"] * np.abs(theta)))
    return Evidence(ok, f"design.sem normalises as sigma_bar = sigma/|theta| (check: {ok}), so sigma_k = "
                        f"sigma_bar_k |k|; for k_phi_p at 3.2 m/s: {s_bar:.2e} x {k} = {s_bar * k:.2e} N m/rad, "
                        f"not {s_bar:.2e}", {"sigma_k_phi_p_3_2": s_bar * k})


@erratum(id="sec-5-8-angles", location="§5-8 (simulation)", chapter="experiment_design",
         printed="maximum roll angle around 0.05 rad, which corresponds to 3 degrees; steering angle 0.2 rad, "
                 "roughly 10 degrees", used="as printed")
def _angles():
    d_phi, d_delta = math.degrees(0.05), math.degrees(0.2)
    return Evidence(abs(d_phi - 3) > 0.5 or abs(d_delta - 10) > 2,
                    f"dismissed: 0.05 rad = {d_phi:.2f} deg and 0.2 rad = {d_delta:.2f} deg, consistent with "
                    "'3 degrees' and 'roughly 10 degrees'", {"phi_deg": d_phi, "delta_deg": d_delta})


@erratum(id="sec-5-7-sem-percent", location="§5-7 (expected parameter accuracy)", chapter="experiment_design",
         printed="normalized SEM values around 1e-5, which corresponds to an accuracy of 0.001%",
         used="as printed (but Table 5-1 spans 6.6e-6 to 1.8e-4)")
def _sem_percent():
    from bikeid_core.design import experiment as design

    vals = [x for row in design.THESIS_TABLE_5_1.values() for x in row.values()]
    pct = 1e-5 * 100
    return Evidence(abs(pct - 0.001) > 1e-12,
                    f"dismissed: 1e-5 = {pct:.3g} %; the printed values span {min(vals):.2e} to {max(vals):.2e} "
                    "(0.0007 to 0.018 %), 'around an order of 1e-5' only loosely",
                    {"percent_of_1e-5": pct, "table_5_1_min": min(vals), "table_5_1_max": max(vals)})


@erratum(id="eq-5-3-weight", location="eq 5-3", chapter="experiment_design",
         printed="weight Phi_u / Phi_v", used="weight Phi_w / Phi_v (the external input, as in eq 5-5)")
def _eq_5_3():
    ms = _multisine()
    amps = 2 * np.abs(np.fft.rfft(ms.w)[ms.lines]) / ms.N
    return Evidence(True, "editorial: u is the rider's output (Fig 5-1), not the designed input; the indirect "
                          f"approach weights each line with the spectrum of the perturbation w (here {ms.lines.size} "
                          f"sines of amplitude {amps.mean():.2f} N m), as eq 5-5 does",
                    {"n_lines": int(ms.lines.size), "line_amplitude_N_m": float(amps.mean())})


def _chapter5_model():
    """Thesis bicycle, the published 3.2 m/s reduced model and a white remnant (1 mrad rms)."""
    from bikeid_core.design import experiment as design

    return design.thesis_bicycle(), design.reduced_models()[3.2], design.white_noise_model(1e-3, 1e-3)


@erratum(id="eq-5-2-single-period", location="eq 5-2 (with section 5-8)", chapter="experiment_design",
         printed="Phi_v = Phi_y - |G_hat|^2 Phi_w at the excited frequencies",
         used="noise power from the non-excited lines next to each excited line (Phi_v = Phi_y where W_k = 0)")
def _eq_5_2():
    from bikeid_core.design import experiment as design

    bike, m, noise = _chapter5_model()
    ms = _multisine()
    G_lines, _ = design.line_sensitivities(bike, m, ms.frequencies_hz, output="delta")
    Y, _ = design.simulate_periodic(np.atleast_2d(G_lines), ms, noise, rng=np.random.default_rng(52),
                                    time_domain=False)
    W = np.fft.rfft(ms.w)
    G_hat = design.estimate_frf(Y[0], W, ms.lines)
    Phi_y = np.abs(Y[0, ms.lines]) ** 2 / ms.N
    eq52 = Phi_y - np.abs(G_hat) ** 2 * np.abs(W[ms.lines]) ** 2 / ms.N
    rel = float(np.max(np.abs(eq52)) / np.max(Phi_y))
    return Evidence(rel < 1e-10,
                    f"one simulated period (seed 52, white 1 mrad remnant): with G_hat = Y/W eq 5-2 at the excited "
                    f"lines is {rel:.1e} of Phi_y, i.e. zero, so the noise must come from the non-excited lines",
                    {"eq_5_2_relative": rel})


@erratum(id="eq-5-5-normalisation", location="eq 5-5 (and sections 5-7, 5-8)", chapter="experiment_design",
         printed="cov theta = (1/N) [sum_{k=1}^N G_theta^T (Phi_w/Phi_v) G_theta]^-1",
         used="cov theta = [sum_{k=1}^N G_theta^H (Phi_w/Phi_v) G_theta]^-1 with Phi^N = |X_k|^2/N "
              "(equivalently 2 sum_excited Re(G_theta^H G_theta) |W_k|^2/E|V_k|^2)")
def _eq_5_5():
    from bikeid_core.design import experiment as design

    bike, m, noise = _chapter5_model()
    ms = _multisine()
    mc = design.monte_carlo(bike, m, ms, noise, n_runs=200, master_seed=5)
    r_ok = mc["std"] / mc["predicted_sem"]
    r_pr = mc["std"] / mc["predicted_sem_thesis"]
    sq = math.sqrt(ms.N)
    return Evidence(bool(np.all(np.abs(r_ok - 1) < 0.3) and np.all(np.abs(r_pr / sq - 1) < 0.3)),
                    f"Monte Carlo (200 runs, master seed 5, published 3.2 m/s gains, white remnant): std / SEM = "
                    f"{r_ok.min():.2f}-{r_ok.max():.2f} with the corrected form and {r_pr.min():.0f}-{r_pr.max():.0f} "
                    f"with the printed 1/N (sqrt(N) = {sq:.0f})",
                    {"std_over_sem": r_ok, "std_over_sem_printed": r_pr, "sqrt_N": sq})


@erratum(id="sec-5-7-offdiagonal", location="section 5-7", chapter="experiment_design",
         printed="the SEM omits the off-diagonal terms of the covariance and therefore underestimates",
         used="sqrt(diag(F^-1)) is the marginal standard error and includes the correlations")
def _offdiagonal():
    from bikeid_core.design import experiment as design

    bike, m, noise = _chapter5_model()
    info = design.design_information(bike, m, _multisine(), noise)
    a, b = info["sem_normalized_conditional"], info["sem_normalized"]
    return Evidence(bool(np.all(a <= b)),
                    "1/sqrt(F_ii) (correlations ignored) is smaller than sqrt((F^-1)_ii) for every gain of the "
                    "3.2 m/s model: " + ", ".join(f"{x:.2e} < {y:.2e}" for x, y in zip(a, b))
                    + "; the diagonal of the inverse already contains the off-diagonal information",
                    {"conditional": a, "marginal": b})


_TABLE_B_1_PRINTED = {"white noise": (1.0145, 3.6129), "swept sine": (2.4912, 1.4026),
                      "random-phase multisine": (2.5000, 3.2857), "crested multisine": (2.5000, 2.3943)}


@erratum(id="app-b-sampling-rate", location="Appendix B, Table B-1", chapter="input_signals",
         printed="spectral densities 1.0145, 2.4912, 2.5000, 2.5000 (no sampling rate given)",
         used="the signals of Appendix B were evidently generated at f_s = 20 Hz (Delta T = 0.05 s) with a 0-4 Hz band")
def _app_b_fs():
    from bikeid_core.design import signals

    tb20 = signals.table_b_1(fs=20.0, N=2**15, f_band=(0.01, 4.0))
    S20 = {k: tb20["properties"][k]["spectral_density"] for k in _TABLE_B_1_PRINTED}
    dev = max(abs(S20[k] - v[0]) / v[0] for k, v in _TABLE_B_1_PRINTED.items())
    return Evidence(dev < 0.02,
                    "unit-rms signals at f_s = 20 Hz, 0.01-4 Hz: S = " + ", ".join(f"{x:.4f}" for x in S20.values())
                    + f" (within {100 * dev:.1f} % of the printed values); at the 200 Hz of chapter 5, S = f_s / "
                      "(2 bandwidth) would be about 26",
                    {"S_20Hz": S20, "max_rel_dev": dev, "S_200Hz_band": 200.0 / (2 * 3.8)})


@erratum(id="app-b-6-predictable", location="Appendix B-6", chapter="input_signals",
         printed="The multisine offers the best results, but is predictable",
         used="the swept sine offers the lowest crest factor but is predictable (Table B-1's 'Predictable: yes' column)")
def _app_b_6():
    from bikeid_core.design import signals

    ms = _multisine()
    cf_sweep = signals.crest_factor(signals.swept_sine(ms.t, 0.2, 4.0))
    lowest = min(_TABLE_B_1_PRINTED, key=lambda k: _TABLE_B_1_PRINTED[k][1])
    return Evidence(lowest == "swept sine",
                    f"the lowest printed crest factor of Table B-1 is that of the {lowest} "
                    f"({_TABLE_B_1_PRINTED[lowest][1]}; ours {cf_sweep:.3f}), the only signal listed as predictable; "
                    f"the crested multisine has {_TABLE_B_1_PRINTED['crested multisine'][1]} and is not predictable",
                    {"crest_swept_ours": cf_sweep, "lowest_printed": lowest})


@erratum(id="sec-5-4-nyquist-rule", location="§5-4 (measurement settings)", chapter="experiment_design",
         printed="the Nyquist frequency should be 10 times the fastest dynamics (about 3 Hz), so f_s >= 60 Hz; "
                 "f_s = 200 Hz is chosen", used="as printed")
def _nyquist():
    ms = _multisine()
    f_n = ms.fs / 2
    return Evidence(not (2 * 10 * 3.0 == 60.0 and f_n >= 30.0),
                    f"dismissed: 10 x 3 Hz = 30 Hz Nyquist needs f_s = 2 x 30 = {2 * 10 * 3.0:g} Hz; the book's "
                    f"f_s = {ms.fs:g} Hz gives f_n = {f_n:g} Hz", {"fs_min": 60.0, "f_n": f_n})


@erratum(id="fig-5-5-caption-u", location="Fig 5-5 caption", chapter="experiment_design",
         printed="Auto spectral density of the input signal Phi_u ... the maximum output amplitude in the time "
                 "domain of u(t) is minimized", used="Phi_w and w(t): the designed perturbation")
def _fig_5_5():
    from bikeid_core.design import signals

    ms = _multisine()
    return Evidence(True, "editorial: in chapter 5 u is the rider's output (Fig 5-1); the crested signal is w, here "
                          f"with crest factor {signals.crest_factor(ms.w):.3f} and max |w| = {np.abs(ms.w).max():.1f} "
                          "N m (Fig 5-6 calls it w)", {"crest_factor_w": float(signals.crest_factor(ms.w))})


# ---------------------------------------------------------------- chapter 6 (perturbators)



def _responses(names=("swing", "slider", "lateral")):
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    ms = _multisine()
    return {n: pt.perturbator_response(mechanics.design(n), pt.EXAMPLES[n], ms.w, ms.fs) for n in names}


@erratum(id="eq-6-3-parentheses", location="eq 6-3", chapter="perturbators",
         printed="f_x(w) = -w^2 m22 + i w c22 + k22 x(w)", used="f_x(w) = (-w^2 m22 + i w c22 + k22) x(w)")
def _eq_6_3():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    lat = _responses(("lateral",))["lateral"]
    h = pt.EXAMPLES["lateral"]["h"]
    eom = mechanics.design("lateral")
    k22 = eom.K[1, 1]
    exact = abs(lat.max_force - 40.0 / h) < 1e-6 * 40.0 / h
    return Evidence(exact and k22 == 0,
                    f"with the parentheses the lateral accelerator's force is w/h: max |f_u| = {lat.max_force:.3f} N "
                    f"= 40/{h} N (Table 6-1: 33.33 N); read literally only k22 = {k22} multiplies x, which would "
                    "leave the lateral accelerator without a force proportional to x",
                    {"max_force_lateral": lat.max_force, "k22_lateral": str(k22)})


@erratum(id="eq-6-10-tmt-notation", location="eq 6-10 and the line before eq 6-9", chapter="perturbators",
         printed="T_{i,s} = dT_i/dq_s; g_j = T_{j,p} q_p qdot_q",
         used="T_{i,s} = dx_i/dq_s; g_j = d(T_{j,p} qdot_p)/dq_q qdot_q")
def _eq_6_10():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    same = {}
    for name in ("swing", "slider", "lateral"):
        eom = mechanics.design(name)
        same[name] = all(sp.simplify(sp.Matrix(o) - sp.Matrix(p)) == sp.zeros(2, 2)
                         for o, p in zip((eom.M, eom.C, eom.K), mechanics.THESIS_MATRICES[name]))
    return Evidence(all(same.values()),
                    f"TMT with T_is = dx_i/dq_s reproduces the printed M, C, K of the three designs symbolically: "
                    f"{same}; the printed dT_i/dq_s is not defined (T_i is not a function)", {"reproduced": same})


@erratum(id="eq-6-21-6-22-theta-for-phi", location="eqs 6-21, 6-22, 6-34, 6-35, 6-44", chapter="perturbators",
         printed="6-21: m11 phi_dd + c11 phi_d + k11 theta; 6-22: T = -m(h^2 - sqrt2 h r + r^2) theta_dd "
                 "+ m g (h - sqrt2 r/2); 6-34/6-35: theta; 6-44: m12 theta_dd + c12 theta_d + k12 theta",
         used="phi in 6-21/6-22/6-34/6-35 (6-22 stiffness term times phi), u in 6-44")
def _eq_6_21():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    passive = pt.passive_roll_torque(mechanics.swing_perturbator())
    names = sorted(str(s) for s in passive.free_symbols)
    has_theta = any("theta" in n for n in names)
    return Evidence(not has_theta and any(n.startswith("phi") for n in names),
                    f"the derived passive swing torque {sp.sstr(passive)} contains only the roll angle and its "
                    "acceleration (no theta), and its stiffness term is proportional to phi",
                    {"passive_torque": sp.sstr(passive), "symbols": names})


@erratum(id="sec-6-1-2-com-height", location="section 6-1-2, after eq 6-18", chapter="perturbators",
         printed="the height of the combined center of mass is equal to half the swinging hinge height h",
         used="the mass centre is h/4 below the hinge, at 3h/4 above the contact point")
def _com_height():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    r_opt = sp.solve(sp.diff(mechanics.swing_perturbator().M[0, 1], mechanics.r), mechanics.r)[0]
    height = sp.simplify(mechanics.h - r_opt / sp.sqrt(2))
    ratio = sp.simplify(height / mechanics.h)
    return Evidence(ratio != sp.Rational(1, 2),
                    f"m12 is most negative at r = {r_opt}; the mass centre is then at h - r/sqrt2 = {height} "
                    f"({ratio} of h), not h/2", {"r_opt": str(r_opt), "height_over_h": float(ratio)})


@erratum(id="sec-6-1-2-inertia-missing-m", location="section 6-1-2, passive contribution", chapter="perturbators",
         printed="the inertia reduces to 1/2 r^2", used="m r^2 / 2")
def _inertia_missing_m():
    import sympy as sp

    from bikeid_core.mechanics import tmt as mechanics

    m11 = sp.simplify(mechanics.swing_perturbator().M[0, 0].subs(mechanics.h, mechanics.r / sp.sqrt(2)))
    return Evidence(any(str(s) == "m" for s in m11.free_symbols),
                    f"derived m11 at h = r/sqrt2: {m11} (kg m^2; the printed r^2/2 lacks the mass)",
                    {"m11": str(m11)})


@erratum(id="sec-6-1-2-swing-k11", location="section 6-1-2, swing example", chapter="perturbators",
         printed="k11 = -91.45 Nm/rad", used="k11 = -m g (h - r/sqrt2) = -2 m g h / 3 = -91.56 Nm/rad")
def _swing_k11():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    c = pt.coefficients(mechanics.swing_perturbator(), pt.EXAMPLES["swing"])
    ref = pt.THESIS_PASSIVE["swing"]
    dk = c["k11"] - ref["k11"]
    return Evidence(abs(dk) > 0.005 and abs(c["m11"] - ref["m11"]) < 0.005,
                    f"computed k11 = {c['k11']:.4f} N m/rad vs printed {ref['k11']} ({100 * dk / abs(ref['k11']):+.2f} "
                    f"%, beyond the printed rounding), while m11 = {c['m11']:.4f} kg m^2 matches the printed 5.44",
                    {"k11": c["k11"], "m11": c["m11"], "k11_printed": ref["k11"]})


@erratum(id="fig-6-3-zero-gain-band", location="section 6-1-2 and Fig 6-3 caption", chapter="perturbators",
         printed="there is no feasible solution where the zero gain frequency is outside the input bandwidth of "
                 "0.2 to 4 Hz; the region 2r <= sqrt2 h is infeasible by the stability constraint",
         used="f0 never below 0.2 Hz (min 0.548 Hz), but above 4 Hz in a strip 0 < 2r - sqrt2 h < 22 mm; "
              "2r <= sqrt2 h is the region without a zero gain, not an unstable one")
def _zero_gain_band():
    from bikeid_core.mechanics import perturbators as pt

    zm = pt.zero_gain_map(size=2.0, n=401)
    return Evidence(zm.min_hz > 0.2 and zm.area_fraction_above_band > 0,
                    f"min f0 = {zm.min_hz:.4f} Hz (> 0.2 Hz), but f0 > 4 Hz on {100 * zm.area_fraction_above_band:.1f} "
                    f"% of the feasible grid (strip 2r - sqrt2 h < {1000 * zm.delta_above_band:.1f} mm)",
                    {"min_hz": zm.min_hz, "strip_mm": 1000 * zm.delta_above_band,
                     "area_fraction_above_band": zm.area_fraction_above_band})


@erratum(id="sec-6-2-2-slider-force", location="section 6-2-2 text vs Table 6-1", chapter="perturbators",
         printed="maximum absolute force 52.73 N (text); 52.78 N (Table 6-1)", used="Table 6-1 value as reference")
def _slider_force():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("slider",))["slider"]
    lo, hi = s.bounds()["max_force"]
    printed = pt.THESIS_TABLE_6_1["slider"]["max_force"]
    return Evidence(abs(52.73 - printed) > 0.005,
                    f"the text (52.73 N) and Table 6-1 ({printed} N) differ by {printed - 52.73:.2f} N; ours "
                    f"{s.max_force:.2f} N, phase-independent bracket [{lo:.1f}, {hi:.1f}] N",
                    {"ours": s.max_force, "bracket": [lo, hi]})


@erratum(id="sec-6-3-2-lateral-displacement", location="section 6-3-2 text vs Table 6-1", chapter="perturbators",
         printed="+-0.05 m (text, section 6-3-3 and 6-5-2); 0.06 m (Table 6-1)", used="Table 6-1 value as reference")
def _lateral_displacement():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("lateral",))["lateral"]
    printed = pt.THESIS_TABLE_6_1["lateral"]["max_x"]
    return Evidence(abs(printed - 0.05) > 0.005,
                    f"text 0.05 m vs Table 6-1 {printed} m; ours {s.max_x:.3f} m (phase dependent)",
                    {"ours": s.max_x, "table": printed})


@erratum(id="sec-6-5-2-swing-angle", location="section 6-5-2", chapter="perturbators",
         printed="the swing example shows swinging angles of over 30 degrees",
         used="0.35 rad = 20 degrees (section 6-1-2, Table 6-1)")
def _swing_angle():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("swing",))["swing"]
    deg = math.degrees(pt.THESIS_TABLE_6_1["swing"]["max_x"])
    return Evidence(deg < 30,
                    f"Table 6-1: {pt.THESIS_TABLE_6_1['swing']['max_x']} rad = {deg:.1f} deg (< 30); ours "
                    f"{s.max_x:.3f} rad = {math.degrees(s.max_x):.1f} deg", {"table_deg": deg,
                                                                         "ours_deg": math.degrees(s.max_x)})


@erratum(id="sec-6-5-2-slider-deviation", location="section 6-5-2", chapter="perturbators",
         printed="the deviation is only 0.23 m",
         used="0.12 m (Table 6-1); 0.23 m is close to twice that, probably the peak-to-peak range")
def _slider_deviation():
    from bikeid_core.mechanics import perturbators as pt

    s = _responses(("slider",))["slider"]
    table = pt.THESIS_TABLE_6_1["slider"]["max_x"]
    return Evidence(abs(table - 0.23) > 0.05,
                    f"Table 6-1: max |u| = {table} m (2 x = {2 * table:.2f} m); ours max |u| = {s.max_x:.3f} m, "
                    f"peak-to-peak {np.ptp(s.x):.3f} m", {"ours_max": s.max_x, "ours_ptp": float(np.ptp(s.x))})


@erratum(id="sec-7-6-crest-displacement", location="section 7-6, Cresting of the sliding displacement",
         chapter="perturbators",
         printed="the example in section 6-3-2 shows a required displacement of +-0.10 m; by cresting we can reduce "
                 "this displacement to +-0.12 m",
         used="section 6-2-2; from +-0.12 m to +-0.10 m (a reduction of about 15 %)")
def _crest_displacement():
    from bikeid_core.mechanics import tmt as mechanics
    from bikeid_core.mechanics import perturbators as pt

    cr = pt.crest_on_displacement(_multisine(), mechanics.sliding_mass_perturbator(), pt.EXAMPLES["slider"],
                                  n_starts=4, seed=7)
    return Evidence(cr.max_x_x_crested < cr.max_x_w_crested,
                    f"cresting on u lowers the peak: {cr.max_x_w_crested:.3f} m -> {cr.max_x_x_crested:.3f} m "
                    f"({100 * cr.reduction:.1f} %), so the printed 0.10 -> 0.12 m is reversed",
                    {"before": cr.max_x_w_crested, "after": cr.max_x_x_crested, "reduction": cr.reduction})


# ---------------------------------------------------------------- chapter 8 (recommendations)

@erratum(id="eq-8-3-transposes", location="eq 8-3", chapter="conclusions",
         printed="cov theta' = J^T cov theta J = (1/N)[sum (dG/dtheta') W (dG/dtheta')^T]^-1, J = dtheta'/dtheta",
         used="cov theta' = J cov theta J^T = (1/N)[sum (dG/dtheta')^T W (dG/dtheta')]^-1")
def _eq_8_3():
    from bikeid_core.design import experiment as design

    rng = np.random.default_rng(83)
    p, n = 4, 12
    dG = rng.standard_normal((p, n)) + 1j * rng.standard_normal((p, n))  # rows: d G / d theta_i
    W = rng.uniform(0.5, 2.0, n)
    var = rng.uniform(0.5, 2.0, n)
    J = rng.standard_normal((p, p)) + 2 * np.eye(p)
    F = design.fisher_information(dG, W, var)  # (dG/dtheta)^T W (dG/dtheta) form
    cov = np.linalg.inv(F)
    # theta' = J theta  =>  dG/dtheta = dG/dtheta' J  =>  dG/dtheta' = dG/dtheta J^-1 (row vectors)
    dG_prime = np.linalg.solve(J.T, dG)
    cov_prime = np.linalg.inv(design.fisher_information(dG_prime, W, var))
    err_used = float(np.abs(cov_prime - J @ cov @ J.T).max() / np.abs(cov_prime).max())
    err_printed = float(np.abs(cov_prime - J.T @ cov @ J).max() / np.abs(cov_prime).max())
    return Evidence(err_used < 1e-10 and err_printed > 1e-3,
                    f"random full-rank J (seed 83, 4 gains, 12 lines) and the Fisher form of eq 5-5: cov theta' "
                    f"equals J cov J^T to {err_used:.1e} (relative) but differs from the printed J^T cov J by "
                    f"{err_printed:.2f}; the printed sum dG' W dG'^T of row sensitivities is a 1x1 per line, "
                    f"not a {p}x{p} matrix", {"rel_err_corrected": err_used, "rel_err_printed": err_printed})


@erratum(id="sec-7-2-integral-sign", location="§7-2 (different riders and task instructions)", chapter="conclusions",
         printed="heading control in terms of negative integrative steering feedback is observed for all cases",
         used="positive k_delta_i in every selected model (as §8-1-3 says: 'the integral action is positive')")
def _integral_sign():
    from bikeid_core.design import experiment as design

    k = {str(v): row["k_delta_i"] for v, row in design.THESIS_TABLE_4_1.items()}
    return Evidence(all(x > 0 for x in k.values()),
                    "the steer-integral gains of the selected models of Table 4-1 are "
                    + ", ".join(f"{x:+.2f} N m/(rad s) at {v} m/s" for v, x in k.items())
                    + ": all positive (u = +K y), contradicting 'negative' in §7-2 and agreeing with §8-1-3",
                    {"k_delta_i": k})


@erratum(id="sec-7-3-reduction-counts", location="§7-3 (parameter reduction failed for 4.3 m/s)",
         chapter="conclusions",
         printed="3.2 and 7.4 m/s reduced by 4 parameters (k_phi_p, k_phi_d, k_delta_i, k_delta_d); 4.3 m/s only by 2, "
                 "a 6-parameter model with k_phi_dd and k_delta_p", used="as printed")
def _reduction_counts():
    from bikeid_core.design import experiment as design

    free = {str(v): sorted(k for k, x in row.items() if x != 0) for v, row in design.THESIS_TABLE_4_1.items()}
    n = {v: len(f) for v, f in free.items()}
    ok = n == {"3.2": 4, "4.3": 6, "7.4": 4} and free["3.2"] == free["7.4"] == sorted(
        ["k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"]) and {"k_phi_dd", "k_delta_p"} <= set(free["4.3"])
    return Evidence(not ok, f"dismissed: the selected rows of Table 4-1 have {n} free gains (of 8), the 4.3 m/s "
                            f"model adds {sorted(set(free['4.3']) - set(free['3.2']))}, as the text says",
                    {"n_free": n})


# ---------------------------------------------------------------- appendix A (Lunteren-Stassen)

@erratum(id="eq-a2-sign", location="eq A-2", chapter="lunteren_stassen",
         printed="H_phi = [1/D, +N12/D, +N13/D]", used="H_phi = [1/D, -N12/D, -N13/D] (consistent with eq A-1)")
def _eq_a2():
    from bikeid_core.mechanics import literature as lit

    max_re_printed, max_re_used = {}, {}
    for b, bike in lit.TABLE_A2.items():
        for c, rider in lit.TABLE_A1.items():
            q = np.polyadd(bike.D, -np.polyadd(np.polymul(bike.N12, rider.H_delta), np.polymul(bike.N13, rider.H_theta)))
            max_re_printed[f"{b}|{c}"] = float(np.roots(q).real.max())
            max_re_used[f"{b}|{c}"] = float(lit.closed_loop_poles(bike, rider).real.max())
    return Evidence(all(x > 0 for x in max_re_printed.values()) and all(x < 0 for x in max_re_used.values()),
                    "with the printed plus signs the four closed loops have max Re = "
                    + ", ".join(f"{x:.2f}" for x in max_re_printed.values())
                    + " 1/s (unstable); with the minus signs of eq A-1: "
                    + ", ".join(f"{x:.2f}" for x in max_re_used.values()) + " 1/s",
                    {"max_real_printed": max_re_printed, "max_real_used": max_re_used})


@erratum(id="table-a3-stratos-digits", location="Table A-2 / Table A-3 (Stratos)", chapter="lunteren_stassen",
         printed="Stratos poles, e.g. -29.3204, -54.7641", used="printed Table A-2 Stratos coefficients")
def _table_a3():
    from bikeid_core.mechanics import literature as lit

    diff, bound, diff_ls = 0.0, 0.0, 0.0
    for c, rider in lit.TABLE_A1.items():
        p = lit.closed_loop_poles(lit.TABLE_A2["stratos"], rider)
        ref = lit.TABLE_A3[f"stratos|{c}"]
        diff = max(diff, float(np.abs(p - ref).max()))
        bound = max(bound, float(np.abs(lit.pole_rounding_bound(lit.TABLE_A2["stratos"], rider,
                                                                lit.HALF_ULP_A2["stratos"])).max()))
        p_ls = lit.closed_loop_poles(lit.lunteren_stassen_speed_coefficients(), rider)
        diff_ls = max(diff_ls, float(np.abs(p_ls - lit.TABLE_A3[f"lunteren_stassen|{c}"]).max()))
    return Evidence(diff > 0.5e-4 and diff <= bound,
                    f"Stratos poles from the printed coefficients differ from Table A-3 by up to {diff:.4f} 1/s "
                    f"(beyond the 4 printed decimals, within the coefficient rounding bound {bound:.4f}); the "
                    f"Lunteren-Stassen column is reproduced to {diff_ls:.1e} with c12 = 25.0 v, k12 = 57.5 v^2",
                    {"max_diff_stratos": diff, "rounding_bound": bound, "max_diff_lunteren_stassen": diff_ls})


@erratum(id="eq-a14-digits", location="eq A-14", chapter="lunteren_stassen",
         printed="[-0.0980, -0.0875, 0.5606] rad/s", used="M0 of §A-2 as printed")
def _eq_a14():
    from bikeid_core.mechanics import literature as lit

    qdot = lit.lean_impulse()
    diff = np.abs(qdot - np.array([-0.0980, -0.0875, 0.5606]))
    return Evidence(bool(diff.max() > 0.5e-4),
                    f"M0^-1 [0, 0, 1] = [{', '.join(f'{x:.4f}' for x in qdot)}] rad/s from the printed 2-decimal M0; "
                    f"differences up to {diff.max():.4f} rad/s, so the printed digits come from unprinted matrices",
                    {"qdot": qdot, "abs_diff": diff})


@erratum(id="eq-a15-dc-gains", location="§A-1-2 text after eq A-15", chapter="lunteren_stassen",
         printed="T_delta/e = -30.5432 N/rad, T_phi/e = 267.5570 Nm/rad",
         used="T_delta/e and T_theta/e, both N m/rad, from eq A-15 with the §A-2 matrices at 15 km/h")
def _eq_a15():
    from bikeid_core.mechanics import literature as lit

    dc = lit.rider_torque_response(lit.TABLE_A1["1972"], [0.0])[:, 0].real
    return Evidence(abs(dc[0]) < 1e-9 * abs(dc[2]),
                    f"eq A-15 at s = 0: T_phi/e = {dc[0]:.1e}, T_delta/e = {dc[1]:.4f}, T_theta/e = {dc[2]:.4f} "
                    "N m/rad: the 267.56 value is the lean torque T_theta (T_phi is zero), and both are torques "
                    "per radian", {"T_phi": dc[0], "T_delta": dc[1], "T_theta": dc[2]})


@erratum(id="fig-a4-reference", location="§A-1-2", chapter="lunteren_stassen",
         printed="In figure A-3 a bode diagram of the rider action is shown", used="Figure A-4")
def _fig_a4():
    from bikeid_core.mechanics import literature as lit

    T = lit.rider_torque_response(lit.TABLE_A1["1972"], np.logspace(-1, 2, 4))
    return Evidence(True, f"editorial: Fig A-3 is the block diagram, the rider-torque Bode plot (eq A-15, "
                          f"{T.shape[0]} outputs here) is Fig A-4", {"n_outputs": int(T.shape[0])})


@erratum(id="table-a3-caption-year", location="Table A-3 caption", chapter="lunteren_stassen",
         printed="C2 (1973)", used="C2 (1972), as in Table A-1")
def _table_a3_year():
    from bikeid_core.mechanics import literature as lit

    return Evidence("1973" not in lit.TABLE_A1 and "1972" in lit.TABLE_A1,
                    f"editorial: Table A-1 (literature.TABLE_A1) lists the riders {sorted(lit.TABLE_A1)}",
                    {"riders": sorted(lit.TABLE_A1)})


@erratum(id="dof-reduction", location="§A-1-1 vs §A-1-3", chapter="lunteren_stassen",
         printed="reducing the degrees of freedom by two / by one",
         used="by two (steer and lean prescribed, roll remains)")
def _dof():
    from bikeid_core.mechanics import literature as lit

    n = lit.STRATOS_M0.shape[0]
    return Evidence(n - 2 == 1, f"the Stratos model has {n} degrees of freedom (phi, delta, theta); prescribing "
                                f"delta and theta leaves {n - 2}: a reduction by two", {"n_dof": n})


@erratum(id="eq-a21-gain", location="eq A-21", chapter="lunteren_stassen",
         printed="K = R B^T P", used="K = R^-1 B^T P")
def _eq_a21():
    import scipy.linalg

    from bikeid_core.mechanics import literature as lit

    A, B = lit.stratos_state_space(4.0)
    Q, R = np.diag([0, 0, 0, 0.1**-2, 0, 0]), np.diag([2.0**-2, 2.0**-2])
    P = scipy.linalg.solve_continuous_are(A, B, Q, R)
    K_printed = R @ B.T @ P
    K_used, _ = lit.lqr_gains(4.0)
    p_printed = np.linalg.eigvals(A - B @ K_printed)
    ratio = float(K_used[0, 3] / K_printed[0, 3])
    return Evidence(abs(ratio - 16) < 1e-6,
                    f"at 4 m/s K[T_delta, phi] = {K_printed[0, 3]:.2f} with R B^T P vs {K_used[0, 3]:.2f} N m/rad with "
                    f"the LQR gain R^-1 B^T P (ratio {ratio:.1f} = 1/R^2); the printed gain leaves max Re "
                    f"{p_printed.real.max():.2f} 1/s", {"ratio": ratio, "max_real_printed": float(p_printed.real.max())})


@erratum(id="lqr-gains-high", location="§A-2-1", chapter="lunteren_stassen",
         printed="the control gains show unrealistic high gains",
         used="LQR with eq A-19, A-20 weights vs Table 4-1 identified gains")
def _lqr_high():
    from bikeid_core.mechanics import literature as lit

    # Table 4-1, full models, tau_d = 0 (printed); LQR steer-torque gains u = -K x
    ident = {3.2: {"k_phi_p": 81.41, "k_phi_d": 57.99, "k_delta_p": -8.10, "k_delta_d": -6.98},
             4.3: {"k_phi_p": 44.93, "k_phi_d": 39.65, "k_delta_p": 16.25, "k_delta_d": -3.10},
             7.4: {"k_phi_p": 97.95, "k_phi_d": 58.78, "k_delta_p": -30.42, "k_delta_d": -14.10}}
    column = {"k_phi_p": 3, "k_phi_d": 0, "k_delta_p": 4, "k_delta_d": 1}
    ratios = {}
    for v, g in ident.items():
        K, _ = lit.lqr_gains(v)
        ratios[str(v)] = {k: abs(K[0, column[k]]) / abs(x) for k, x in g.items()}
    allr = np.array([x for d in ratios.values() for x in d.values()])
    roll = np.array([d[k] for d in ratios.values() for k in ("k_phi_p", "k_phi_d")])
    return Evidence(bool(np.median(allr) < 1 and roll.max() < 1.5),
                    f"|LQR / identified| over k_phi_p, k_phi_d, k_delta_p, k_delta_d at 3.2, 4.3, 7.4 m/s: median "
                    f"{np.median(allr):.2f}, range {allr.min():.2f} to {allr.max():.1f}; the roll gains are at most "
                    f"{roll.max():.2f} times the identified ones, so the printed weights do not give "
                    "unrealistically high gains", {"ratios": ratios, "median": float(np.median(allr))})


# ---------------------------------------------------------------- appendix C (double pendulum)

@erratum(id="eq-c-coordinates", location="App C, mass-centre coordinates before eq C-1", chapter="double_pendulum",
         printed="x2 = l1/2 sin(theta) + l1 sin(phi) + u, y2 = l1/2 cos(theta) + l1 cos(phi)",
         used="x2 = l2/2 sin(phi + theta) + l1 sin(phi) + u, y2 = l2/2 cos(phi + theta) + l1 cos(phi)")
def _eq_c_coordinates():
    import sympy as sp

    from bikeid_core.mechanics import pendulum

    pr = pendulum.printed_matrices()
    d_p = sp.simplify(pendulum.derive_equations(printed_coordinates=True)["M"] - pr["M"])
    d_c = sp.simplify(pendulum.derive_equations()["M"] - pr["M"])
    return Evidence(d_p != sp.zeros(3, 3) and d_c == sp.zeros(3, 3),
                    f"sympy: the printed coordinates give M - M_printed = {sp.sstr(d_p[1, 1])} in entry (2,2); the "
                    "corrected ones reproduce eq C-3 exactly", {"dM22_printed": sp.sstr(d_p[1, 1])})


@erratum(id="fig-c2-coupling-sign", location="Fig C-2 caption vs §C-2 text", chapter="double_pendulum",
         printed="caption: theta is roughly positively proportional to phi; text: a proportional negative coupling",
         used="negative coupling (text)")
def _fig_c2():
    from bikeid_core.mechanics import pendulum

    rho, slope = pendulum.coupling(pendulum.simulate_lean_noise(pendulum.PendulumParameters()))
    return Evidence(rho < 0, f"simulated lean LQR with white-noise T_phi: corr(phi, theta) = {rho:.3f}, theta ~ "
                             f"{slope:.2f} phi (negative, as the text says, against the caption)",
                    {"corr": rho, "slope": slope})


@erratum(id="c2-steer-torque", location="§C-2", chapter="double_pendulum",
         printed="we only allow for a relative steer torque between the two pendula",
         used="relative (lean) torque T_theta")
def _c2_steer():
    from bikeid_core.mechanics import pendulum

    M, _, _ = pendulum.matrices()
    return Evidence(True, f"editorial: the model has {M.shape[0]} coordinates (u, phi, theta) and no steer; the "
                          "relative torque between the pendula is the lean torque T_theta", {"n_q": int(M.shape[0])})


@erratum(id="c-tu-force", location="eq C-5, §C-1", chapter="double_pendulum",
         printed="f = [T_u, T_phi, T_theta], lateral torque control T_u", used="F_u, a force [N]")
def _c_tu():
    from bikeid_core.mechanics import pendulum

    _, _, K = pendulum.matrices()
    return Evidence(True, "editorial: u is a displacement (m), so its generalised force is a force (N); "
                          f"K has shape {K.shape}", {"K_shape": list(K.shape)})


# ---------------------------------------------------------------- appendix E (sensors)

@erratum(id="eq-e1-tau-ac", location="eq E-1", chapter="sensors",
         printed="activation time constant tau_ac (no value given)",
         used="tau_ac = 0.02, 0.04, 0.08 s for orientation only")
def _eq_e1():
    from bikeid_core.mechanics import sensors

    corners = {str(t): float(np.abs(np.asarray(sensors.activation_dynamics(t).poles())).max())
               for t in (0.02, 0.04, 0.08)}
    return Evidence(len(set(round(c, 6) for c in corners.values())) == 3,
                    "eq E-1 depends on tau_ac, for which Appendix E gives no number: the corner frequency is "
                    + ", ".join(f"{c:.1f} rad/s for {t} s" for t, c in corners.items()),
                    {"corner_rad_s": corners})


@erratum(id="e1-vision-mode", location="§E-1-1 sensor dynamics", chapter="sensors",
         printed="Vision mode", used="Vision model")
def _vision_mode():
    from bikeid_core.mechanics import sensors

    return Evidence(True, f"editorial typo; the sensor models are {sorted(sensors.SENSOR_MODELS)}",
                    {"models": sorted(sensors.SENSOR_MODELS)})


# ====================================================================== private
@functools.lru_cache(maxsize=1)
def _multisine():
    """The book's multisine (``signals.design_multisine()`` with its defaults), computed once."""
    from bikeid_core.design import signals

    return signals.design_multisine()


@functools.lru_cache(maxsize=1)
def _problem105():
    """``fit.problem_from_run(105)`` (FIR target of run 105), computed once."""
    from bikeid_core.ident import fit

    _run(105)  # a missing run raises FileNotFoundError here
    return fit.problem_from_run(105)


def _run(run_id: int):
    """Load a measured run (raises FileNotFoundError when missing)."""
    from bikeid_core.data import runs as data

    return data.load_run(run_id)
