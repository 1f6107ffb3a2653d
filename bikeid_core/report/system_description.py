"""Chapter 2 (system description) side by side with the thesis: tables, checks and results.

The science is in :mod:`bikeid_core.models` (the bicycle, the rider, the closed loop and, in
:mod:`bikeid_core.models.pole_analysis`, the agreement of closed-loop poles with reference
poles); this module puts it next to what the thesis prints: the Davis bicycle matrices of
§3-1-2, the rows of Table 4-1 that produced Table 4-2, the damping ratio of the neuromuscular
lag (eq 2-17); the loop in time and the delay remark of §4-2-2 are in
:mod:`bikeid_core.report.rider_loop`. The printed values come from
:mod:`bikeid_core.thesis.printed` (keyed by run id); the chapter shows the three runs by their
speed as a string (:data:`SPEED_LABELS`), as in ``results/system_description.json``.

Examples
--------
>>> sorted(SPEED_LABELS.values())
['3.2', '4.3', '7.4']
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.models import pole_analysis, rider, whipple
from bikeid_core.models.rider import GAIN_NAMES, RiderGains
from bikeid_core.models.whipple import WhippleModel
from bikeid_core.report.missing import Unavailable, needs_data
from bikeid_core.report.tables import matrix_side_by_side
from bikeid_core.thesis import printed

__all__ = ["MEIJAARD_2007_SPEEDS", "SPEED_LABELS", "table_4_1_by_speed", "table_4_2_by_speed",
           "table_4_2_cases", "matrices_vs_reference", "davis_model", "matrix_max_rel", "closed_loop_bicycle",
           "table_4_1_candidates", "selected_gains", "zeta_comparison", "table_4_2_comparison",
           "table_4_2_error_sources", "chapter_results"]

#: Weave and capsize speeds of the benchmark bicycle published by Meijaard et al. (2007), m/s
#: (a published reference value, not a thesis value; the thesis's Fig 2-2 is taken from that paper).
MEIJAARD_2007_SPEEDS = {"weave speed v_w": 4.292382, "capsize speed v_c": 6.024262}

#: Run id -> the label the chapter shows it by: its speed (m/s) as a string, ``"3.2"``.
SPEED_LABELS = {run: f"{v:.1f}" for run, v in printed.SPEED.items()}


def table_4_1_by_speed() -> dict:
    """Thesis Table 4-1 (tau_d = 0) by speed label: ``(gains (8,) with 0 for a removed gain, VAF %)``.

    Returns
    -------
    dict of str to list of (list of float, float)
        Rows in printed order, gains in :data:`bikeid_core.models.rider.GAIN_NAMES` order.
    """
    return {SPEED_LABELS[run]: [([0.0 if row[k] is None else row[k] for k in GAIN_NAMES], vaf)
                                  for row, vaf in printed.TABLE_4_1[run]["tau0"]] for run in printed.SPEED}


def table_4_2_by_speed() -> dict:
    """Thesis Table 4-2 (1/s, conjugates included, shape (7,)) by speed label.

    Returns
    -------
    dict of str to ndarray, shape (7,), complex
    """
    return {SPEED_LABELS[run]: printed.TABLE_4_2[run] for run in printed.SPEED}


def table_4_2_cases(gains: dict) -> list:
    """The ``(v, gains, Table 4-2 poles)`` cases of :func:`bikeid_core.models.neuromuscular.fit_zeta`.

    Parameters
    ----------
    gains : dict of str to RiderGains
        Selected gains by speed label (:func:`selected_gains`).

    Returns
    -------
    list of (float, RiderGains, ndarray)
        Speed (m/s), gains, the seven printed poles (1/s).
    """
    return [(float(s), g, table_4_2_by_speed()[s]) for s, g in gains.items()]


def matrices_vs_reference(matrices: dict, reference: dict | None = None) -> pd.DataFrame:
    """Entries of several sets of ``M, C1, K0, K2`` next to the printed ones.

    Parameters
    ----------
    matrices : dict of str to dict
        ``{label: {"M": (2, 2), "C1": (2, 2), "K0": (2, 2), "K2": (2, 2)}}``, e.g. one
        set per run (units as in :class:`~bikeid_core.models.whipple.WhippleModel`). A
        ``WhippleModel`` may be given instead of the inner dict.
    reference : dict, optional
        Reference matrices by name; default the printed matrices of thesis §3-1-2
        (:data:`bikeid_core.thesis.printed.MATRICES_3_1_2`).

    Returns
    -------
    pandas.DataFrame
        One row per entry (index ``"M[phi,delta]"`` etc.); column ``thesis`` and, per label,
        ``<label>``, ``<label> − thesis`` and ``rel. diff <label>`` (relative difference
        ``(ours - thesis) / |thesis|``, NaN where the printed entry is 0). Built with
        :func:`bikeid_core.report.tables.matrix_side_by_side`. A missing set (the
        :class:`~bikeid_core.report.missing.Unavailable` stand-in) gives the stand-in.

    Raises
    ------
    ValueError
        A matrix of the wrong shape.

    Examples
    --------
    >>> t = matrices_vs_reference({"printed": whipple.thesis_model()})
    >>> t.shape, float(t["rel. diff printed"].abs().max())
    ((16, 4), 0.0)
    """
    reference = printed.MATRICES_3_1_2 if reference is None else reference
    missing = [m for m in matrices.values() if isinstance(m, Unavailable)]
    if missing:
        return missing[0]
    out = None
    for label, mats in matrices.items():
        if isinstance(mats, WhippleModel):
            mats = {k: getattr(mats, k) for k in reference}
        t = matrix_side_by_side({k: mats[k] for k in reference}, reference)
        if out is None:
            out = pd.DataFrame({"thesis": t["thesis"]})
        out[label] = t["ours"]
        out[f"{label} − thesis"] = t["difference"]
        out[f"rel. diff {label}"] = t["relative"]
    if out is None:
        t = matrix_side_by_side(reference, reference)
        out = pd.DataFrame({"thesis": t["thesis"]})
    return out


# ------------------------------------------------------------------ the Davis bicycle (run 105)
@needs_data
def davis_model(run) -> WhippleModel:
    """The Davis bicycle with rigid rider from the benchmark parameters stored in ``run``.

    Parameters
    ----------
    run : Run or Unavailable
        A loaded run (its ``parameters``), or the stand-in (returned unchanged).

    Returns
    -------
    WhippleModel or Unavailable
    """
    return WhippleModel.from_parameters(run.parameters)


@needs_data
def matrix_max_rel(table: pd.DataFrame, label: str = "run 105") -> float:
    """Largest relative difference of the non-zero entries of one set in a :func:`matrices_vs_reference`.

    Parameters
    ----------
    table : pandas.DataFrame or Unavailable
        From :func:`matrices_vs_reference`.
    label : str
        The set's label in the table.

    Returns
    -------
    float or Unavailable
        ``max |ours - thesis| / |thesis|`` (a fraction, not %).
    """
    return float(np.nanmax(np.abs(table[f"rel. diff {label}"])))


def closed_loop_bicycle(davis) -> tuple[WhippleModel, str]:
    """The bicycle of the Table 4-2 analysis: the Davis model, or the printed matrices without it.

    Parameters
    ----------
    davis : WhippleModel or Unavailable
        From :func:`davis_model`.

    Returns
    -------
    bike : WhippleModel
    source : str
        Where its matrices come from (stored in the results).

    """
    if isinstance(davis, Unavailable):
        return whipple.thesis_model(), "matrices printed in thesis §3-1-2 (run 105 not available)"
    return davis, "matrices computed from the run 105 parameters"


# ------------------------------------------------------------------ Table 4-1 / 4-2, damping ratio
# (against the printed Table 4-2 and H_fw of eq 3-1; pole_analysis takes any reference)
def table_4_1_candidates(bike: WhippleModel, zetas: dict, table: dict | None = None) -> pd.DataFrame:
    """Which Table 4-1 rows (tau_d = 0), with which damping ratio, produced Table 4-2.

    The table of :func:`bikeid_core.models.pole_analysis.scan_zeta` for every row.

    Parameters
    ----------
    bike : WhippleModel
        E.g. from run 105's parameters, or :func:`bikeid_core.models.whipple.thesis_model`.
    zetas : dict of str to float
        Damping ratios to try, by label (e.g. ``{"1/sqrt(2)": 0.7071}``).
    table : dict, optional
        Gains by speed (m/s, as str): list of ``(gains (8,), VAF %)``; default
        :func:`table_4_1_by_speed`.

    Returns
    -------
    pandas.DataFrame
        Index ``(v (m/s), Table 4-1 row)`` (rows numbered from 1 within each speed);
        columns ``VAF (%)`` and, per zeta label, ``n, zeta=<label>`` (number of poles),
        ``max rel. error, zeta=<label>`` (NaN with fewer than 7 poles) and
        ``stable, zeta=<label>``.

    Examples
    --------
    >>> t = table_4_1_candidates(whipple.thesis_model(), {"1/sqrt(2)": 2 ** -0.5},
    ...                          table={"3.2": table_4_1_by_speed()["3.2"][4:5]})
    >>> bool(t["max rel. error, zeta=1/sqrt(2)"].iloc[0] < 0.1)
    True
    """
    zetas = _check_zetas(zetas)
    rows = []
    for speed, candidates in (table_4_1_by_speed() if table is None else table).items():
        cases = [(float(speed), RiderGains.from_array(g), table_4_2_by_speed()[speed]) for g, _ in candidates]
        scan = pole_analysis.scan_zeta(bike, cases, list(zetas.values()), printed.H_FW_EQ_3_1)
        for i, (_, vaf) in enumerate(candidates):
            row = {"v (m/s)": speed, "Table 4-1 row": i + 1, "VAF (%)": vaf}
            for j, label in enumerate(zetas):
                row |= {f"n, zeta={label}": scan["n_poles"][i, j],
                        f"max rel. error, zeta={label}": scan["max_rel_error"][i, j],
                        f"stable, zeta={label}": bool(scan["max_real"][i, j] < 0)}
            rows.append(row)
    return pd.DataFrame(rows).set_index(["v (m/s)", "Table 4-1 row"])


def selected_gains(candidates: pd.DataFrame, zeta_label: str = "1/sqrt(2)", table: dict | None = None):
    """The Table 4-1 row that best reproduces Table 4-2 at each speed, and its gains.

    Parameters
    ----------
    candidates : pandas.DataFrame
        Output of :func:`table_4_1_candidates`.
    zeta_label : str
        Which damping ratio's error column decides.
    table : dict, optional
        The rows the candidates were computed from; default :func:`table_4_1_by_speed`.

    Returns
    -------
    rows : dict of str to int
        Speed (m/s, as str) -> row number (from 1 within each speed).
    gains : dict of str to RiderGains
        The gains of those rows.

    Raises
    ------
    ValueError
        ``zeta_label`` is not one of the table's damping ratios.

    Examples
    --------
    >>> sub = {"3.2": table_4_1_by_speed()["3.2"][3:5]}
    >>> rows, gains = selected_gains(table_4_1_candidates(whipple.thesis_model(), {"a": 0.7}, sub), "a", sub)
    >>> rows, gains["3.2"].k_phi_p == printed.TABLE_4_1[105]["tau0"][4][0]["k_phi_p"]
    ({'3.2': 2}, True)
    """
    col = f"max rel. error, zeta={zeta_label}"
    if col not in candidates:
        labels = [c.split("zeta=", 1)[1] for c in candidates if c.startswith("max rel. error, zeta=")]
        raise ValueError(f"zeta_label must be one of {labels}, got {zeta_label!r}")
    table = table_4_1_by_speed() if table is None else table
    speeds = dict.fromkeys(candidates.index.get_level_values(0))
    rows = {s: int(candidates.loc[s, col].idxmin()) for s in speeds}
    return rows, {s: RiderGains.from_array(table[s][r - 1][0]) for s, r in rows.items()}


def zeta_comparison(bike: WhippleModel, gains: dict, zetas: dict) -> pd.DataFrame:
    """Largest relative Table 4-2 pole error per speed, for several damping ratios.

    Parameters
    ----------
    bike : WhippleModel
        The bicycle of the analysis (:func:`closed_loop_bicycle`).
    gains : dict of str to RiderGains
        Selected gains by speed (m/s, as str).
    zetas : dict of str to float
        Damping ratios by label.

    Returns
    -------
    pandas.DataFrame
        Index: the zeta labels; columns ``zeta``, ``max rel. error at <v> m/s`` per speed
        and ``all three loops stable`` (:func:`bikeid_core.models.pole_analysis.scan_zeta`).

    """
    zetas = _check_zetas(zetas)
    scan = pole_analysis.scan_zeta(bike, table_4_2_cases(gains), list(zetas.values()), printed.H_FW_EQ_3_1)
    errors = {f"max rel. error at {s} m/s": e for s, e in zip(gains, scan["max_rel_error"])}
    return pd.DataFrame({"zeta": list(zetas.values()), **errors,
                         "all three loops stable": (scan["max_real"] < 0).all(axis=0)}, index=list(zetas))


def table_4_2_comparison(bike: WhippleModel, gains: dict, zeta: float):
    """Our closed-loop eigenvalues next to thesis Table 4-2.

    Parameters
    ----------
    bike : WhippleModel
        The bicycle of the analysis (:func:`closed_loop_bicycle`).
    gains : dict of str to RiderGains
        Selected gains by speed (m/s, as str), tau_d = 0.
    zeta : float
        Damping ratio of G_nm (eq 2-17), > 0.

    Returns
    -------
    table : pandas.DataFrame
        Index ``v (m/s)``; one row per reference pole: ``Table 4-2`` and ``ours`` (text,
        2 decimals), ``|difference|`` (1/s) and ``relative``.
    matched : dict of str to ndarray, shape (7,), complex
        Per speed, our poles paired with the Table 4-2 ones, in their order (1/s).
    """
    zeta = validate.positive("zeta", zeta)
    rows, matched = [], {}
    for s, g in gains.items():
        ref = table_4_2_by_speed()[s]
        _, matched[s], rel = pole_analysis.matched_poles(bike, float(s), g, ref, printed.H_FW_EQ_3_1, zeta)
        rows += [{"v (m/s)": s, "Table 4-2": f"{r.real:.2f} {r.imag:+.2f}i",
                  "ours": f"{ours.real:.2f} {ours.imag:+.2f}i", "|difference|": abs(ours - r), "relative": e}
                 for r, ours, e in zip(ref, matched[s], rel)]
    return pd.DataFrame(rows).set_index("v (m/s)"), matched


def table_4_2_error_sources(bike: WhippleModel, gains: dict, n_draws: int = 100, half_width: float = 0.005,
                            seed: int = 20111) -> pd.DataFrame:
    """How far gain rounding and the printed matrices move the Table 4-2 poles.

    Gain rounding: :func:`bikeid_core.models.pole_analysis.rounding_shift`, speeds in the
    order of ``gains`` from one ``numpy.random.default_rng(seed)`` stream; the printed
    matrices: :func:`bikeid_core.models.whipple.thesis_model`.

    Parameters
    ----------
    bike : WhippleModel
        The bicycle of our poles (:func:`closed_loop_bicycle`).
    gains : dict of str to RiderGains
        Selected gains by speed (m/s, as str).
    n_draws : int, default 100
        Perturbed gain sets per speed, >= 1.
    half_width : float, default 0.005
        Largest gain perturbation (gain units), >= 0.
    seed : int, default 20111
        Seed of the random stream.

    Returns
    -------
    pandas.DataFrame
        Index ``v (m/s)``; columns ``max |ours - Table 4-2| (1/s)``, ``max shift from gain
        rounding (1/s)`` and ``max shift with printed matrices (1/s)``.

    Examples
    --------
    >>> g = {"3.2": RiderGains.from_array(table_4_1_by_speed()["3.2"][4][0])}
    >>> t = table_4_2_error_sources(whipple.thesis_model(), g, n_draws=3)
    >>> bool(t.iloc[0, 2] < 1e-9)  # the printed bicycle itself: no shift
    True
    """
    rng, H, bike_printed = np.random.default_rng(seed), printed.H_FW_EQ_3_1, whipple.thesis_model()
    rows = []
    for s, g in gains.items():
        v, ref = float(s), table_4_2_by_speed()[s]
        ours = pole_analysis.matched_poles(bike, v, g, ref, H)[1]
        rows.append({"v (m/s)": s, "max |ours - Table 4-2| (1/s)": np.abs(ours - ref).max(),
                     "max shift from gain rounding (1/s)":
                         pole_analysis.rounding_shift(bike, v, g, ref, H, rng, n_draws, half_width),
                     "max shift with printed matrices (1/s)":
                         np.abs(pole_analysis.matched_poles(bike_printed, v, g, ref, H)[1] - ours).max()})
    return pd.DataFrame(rows).set_index("v (m/s)")


# ------------------------------------------------------------------ results
def chapter_results(*, v_w, v_c, davis, davis_speeds, max_rel, bike_source, rows, gains, poles,
                    max_rel_4_2, zeta_fit, zeta_table, tiny_stable, errata) -> dict:
    """The ``results/system_description.json`` content (keys as before the restructuring).

    Parameters
    ----------
    v_w, v_c : float
        Benchmark weave and capsize speeds (m/s).
    davis : WhippleModel or Unavailable
        The Davis bicycle (stored as ``None`` when missing).
    davis_speeds : tuple of float or Unavailable
        Its weave and capsize speeds (m/s).
    max_rel : float or Unavailable
        :func:`matrix_max_rel` of its matrices.
    bike_source : str
        See :func:`closed_loop_bicycle`.
    rows, gains : dict
        :func:`selected_gains`.
    poles : dict of str to ndarray
        Matched closed-loop poles per speed (:func:`table_4_2_comparison`).
    max_rel_4_2 : float
        Largest relative error against Table 4-2.
    zeta_fit : float
        :func:`bikeid_core.models.neuromuscular.fit_zeta`.
    zeta_table : pandas.DataFrame
        :func:`zeta_comparison`.
    tiny_stable : bool
        From :func:`bikeid_core.report.rider_loop.delay_stability`.
    errata : list of dict
        ``errata.for_chapter("system_description")``.

    Returns
    -------
    dict
    """
    max_cols = [c for c in zeta_table if c.startswith("max")]
    return {
        "benchmark": {"weave_speed": v_w, "capsize_speed": v_c, "meijaard2007": MEIJAARD_2007_SPEEDS},
        "davis": None if isinstance(davis, Unavailable) else {
            "M": davis.M, "C1": davis.C1, "K0": davis.K0, "K2": davis.K2,
            "weave_speed": davis_speeds[0], "capsize_speed": davis_speeds[1], "max_rel_diff_thesis": max_rel},
        "matrices_thesis": printed.MATRICES_3_1_2,
        "closed_loop_bicycle": bike_source,
        "table_4_1_selected_rows": rows,
        "table_4_1_selected_gains": {s: g.as_dict() for s, g in gains.items()},
        "table_4_2": {s: [complex(z) for z in p] for s, p in poles.items()},
        "table_4_2_thesis": {s: [complex(z) for z in p] for s, p in table_4_2_by_speed().items()},
        "table_4_2_max_rel_error": max_rel_4_2,
        "zeta": rider.ZETA, "zeta_printed": printed.NEUROMUSCULAR_EQ_2_17["zeta"], "zeta_fit": zeta_fit,
        "zeta_max_rel_error": zeta_table[max_cols].max(axis=1).to_dict(),
        "omega_c": rider.OMEGA_C, "H_fw": printed.H_FW_EQ_3_1, "tiny_delay_stable": tiny_stable,
        "errata": errata,
    }


# ------------------------------------------------------------------ private
def _check_zetas(zetas: dict) -> dict:
    if not isinstance(zetas, dict) or not zetas:
        raise ValueError(f"zetas must be a non-empty dict label -> damping ratio, got {zetas!r}")
    return {label: validate.positive(f"zetas[{label!r}]", z) for label, z in zetas.items()}
