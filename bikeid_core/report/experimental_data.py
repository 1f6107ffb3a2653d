"""Report helpers of chapter 3 (experimental data): tables, prose values and results.

The measured runs next to what the thesis prints (:data:`bikeid_core.thesis.printed.TABLE_3_2`,
section 3-1-2, eq 3-1); the runs are loaded and checked by :mod:`bikeid_core.data`, the matrices
and the force map computed by :mod:`bikeid_core.models`. The prose helpers return ``"n/a"`` for
every value of a missing run (the :class:`~bikeid_core.report.missing.Unavailable` stand-in), so
that every glue reference of the page resolves.

Examples
--------
>>> t = runs_table({})
>>> t.index.tolist(), bool(t["found"].any())
([105, 280, 282, 285], False)
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.data import registry
from bikeid_core.ident.pulses import pulse_statistics
from bikeid_core.models import external, whipple  # whipple: the examples
from bikeid_core.plotting.data import run_signals
from bikeid_core.report.missing import Unavailable, is_missing  # Unavailable: the examples
from bikeid_core.report.system_description import matrix_max_rel
from bikeid_core.thesis import printed

__all__ = ["runs_table", "force_map_table", "signals_figure", "run_prose",
           "matrix_prose", "force_map_prose", "chapter_results"]


def runs_table(runs: dict) -> pd.DataFrame:
    """Thesis Table 3-2 next to the metadata of the run files found.

    Parameters
    ----------
    runs : dict of int to Run
        Loaded runs (:func:`bikeid_core.data.loader.load_runs`); registry runs not in it get
        empty cells.

    Returns
    -------
    pandas.DataFrame
        Index ``run``; thesis columns (rider, task, speed m/s, duration s, date/time) and,
        from the file, mean speed (m/s, 3 decimals), duration (s, 2 decimals), date/time,
        maneuver, environment and ``found``.
    """
    rows = []
    for info in registry.REGISTRY:
        run = runs.get(info.run_id)
        thesis = printed.TABLE_3_2[info.run_id]
        rows.append({
            "run": info.run_id, "rider": thesis["rider"], "task (Table 3-2)": thesis["task"],
            "v thesis (m/s)": thesis["speed"],
            "mean v (m/s)": round(run.mean_speed, 3) if run else None,
            "T thesis (s)": thesis["duration"],
            "T (s)": round(run.duration, 2) if run else None,
            "date/time (file)": run.datetime.strftime("%d-%b-%Y %H:%M:%S") if run else None,
            "date/time (thesis)": thesis["datetime"],
            "maneuver (file)": run.maneuver if run else None,
            "environment (file)": run.environment if run else None,
            "found": run is not None,
        })
    return pd.DataFrame(rows).set_index("run")


def force_map_table(parameters: dict, x: float = external.ROPE_POINT[0],
                    z: float = external.ROPE_POINT[1], include_autolev: bool = True) -> pd.DataFrame:
    """H_fw from virtual power for several parameter sets, next to the thesis's eq 3-1.

    Parameters
    ----------
    parameters : dict of str to dict
        Meijaard parameter sets by row label (SI units).
    x, z : float, optional
        Force application point in the benchmark frame (m); default
        :data:`bikeid_core.models.external.ROPE_POINT`.
    include_autolev : bool, default True
        Append the row ``thesis eq 3-1 (Autolev)`` with
        :data:`bikeid_core.thesis.printed.H_FW_EQ_3_1`.

    Returns
    -------
    pandas.DataFrame
        Index ``source``; columns ``H_phi (m)``, ``H_delta (m)``
        (:func:`~bikeid_core.models.external.lateral_force_map`) and
        ``x for printed H_delta (m)`` (:func:`~bikeid_core.models.external.rope_x_for_steer_entry`
        of the printed steer entry; NaN for Autolev). Thesis eq 2-22 to 2-24 and eq 3-1.

    Examples
    --------
    >>> t = force_map_table({"benchmark": whipple.benchmark_parameters()})
    >>> t.shape, float(t.loc["benchmark", "H_phi (m)"])
    ((2, 3), 0.91)
    """
    H_printed = printed.H_FW_EQ_3_1
    rows = []
    for label, par in parameters.items():
        H = external.lateral_force_map(par, x, z)
        rows.append({"source": label, "H_phi (m)": H[0], "H_delta (m)": H[1],
                     "x for printed H_delta (m)": external.rope_x_for_steer_entry(par, H_printed[1])})
    if include_autolev:
        rows.append({"source": "thesis eq 3-1 (Autolev)", "H_phi (m)": H_printed[0],
                     "H_delta (m)": H_printed[1], "x for printed H_delta (m)": np.nan})
    return pd.DataFrame(rows).set_index("source")


def signals_figure(run):
    """Roll, steer and pull force of a run (thesis Fig 3-3); empty panels for a missing run.

    Parameters
    ----------
    run : Run or Unavailable

    Returns
    -------
    ndarray of matplotlib Axes, shape (3,)

    >>> import matplotlib; matplotlib.use("Agg")
    >>> signals_figure(Unavailable([105]))[0].get_title()
    'run 105 not available'
    """
    if is_missing(run):
        axes = run_signals(np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
        axes[0].set_title(f"run {', '.join(map(str, run.missing))} not available")
        return axes
    return run_signals(run.t, run.roll_angle, run.steer_angle, run.pull_force)


def run_prose(run) -> dict:
    """The numbers the chapter's prose quotes about one run, formatted for glue.

    Parameters
    ----------
    run : Run or Unavailable

    Returns
    -------
    dict of str to str
        Keys ``n_samples, fs, duration, mean_speed, speed_std, nominal_speed,
        n_nan_steer_rate, nan_steer_rate_first, n_pulses, width_min, width_max, peak_min,
        peak_max, gap_min, gap_max, roll_max, steer_max, last_pulse_before_end``; every value
        is ``"n/a"`` for a missing run.

    Examples
    --------
    >>> run_prose(Unavailable([105]))["mean_speed"]
    'n/a'
    """
    keys = ("n_samples", "fs", "duration", "mean_speed", "speed_std", "n_nan_steer_rate",
            "nan_steer_rate_first", "n_pulses", "width_min", "width_max", "peak_min", "peak_max",
            "gap_min", "gap_max", "roll_max", "steer_max", "last_pulse_before_end")
    if is_missing(run):
        return dict.fromkeys(keys, "n/a")
    ps = pulse_statistics(run.pull_force, run.fs, t=run.t)
    nan_idx = run.repaired.get("SteerRate", np.array([], dtype=int))
    width, peaks, gaps = ps["width"], ps["peak"], ps["spacing"]
    return {
        "n_samples": f"{run.n_samples}", "fs": f"{run.fs:.0f}", "duration": f"{run.duration:.2f}",
        "mean_speed": f"{run.mean_speed:.3f}", "speed_std": f"{run.forward_speed.std():.3f}",
        "n_nan_steer_rate": f"{nan_idx.size}",
        "nan_steer_rate_first": ", ".join(str(int(i)) for i in nan_idx[:6]),
        "n_pulses": f"{len(ps['pulses'])}",
        "width_min": f"{width.min():.2f}", "width_max": f"{width.max():.2f}",
        "peak_min": f"{peaks.min():.0f}", "peak_max": f"{peaks.max():.0f}",
        "gap_min": f"{gaps.min():.1f}", "gap_max": f"{gaps.max():.1f}",
        "roll_max": f"{np.abs(run.roll_angle).max():.2f}",
        "steer_max": f"{np.abs(run.steer_angle).max():.2f}",
        "last_pulse_before_end": f"{run.duration - ps['onset'][-1]:.2f}",
    }


def matrix_prose(matrix_table: pd.DataFrame) -> dict:
    """Prose numbers of the matrix comparison for run 105, formatted for glue.

    Parameters
    ----------
    matrix_table : pandas.DataFrame
        :func:`bikeid_core.report.system_description.matrices_vs_reference` of the runs' bicycles.

    Returns
    -------
    dict of str to str
        ``rel_max`` (%), ``rel_argmax`` (entry), ``M00`` (kg m^2); ``"n/a"`` without a run 105
        column (a prose helper returns every key, so the page's glue references always resolve).

    >>> matrix_prose(pd.DataFrame())["M00"]
    'n/a'
    """
    if "run 105" not in matrix_table:
        return dict.fromkeys(("rel_max", "rel_argmax", "M00"), "n/a")
    rel = 100 * matrix_table["rel. diff run 105"].abs()  # %
    return {"rel_max": f"{rel.max():.4f}", "rel_argmax": str(rel.idxmax()),
            "M00": f"{matrix_table.loc['M[phi,phi]', 'run 105']:.4f}"}


def force_map_prose(run, x: float = external.ROPE_POINT[0], z: float = external.ROPE_POINT[1]) -> dict:
    """Prose numbers of the H_fw comparison for one run, formatted for glue.

    Parameters
    ----------
    run : Run or Unavailable
    x, z : float, optional
        Force point (m).

    Returns
    -------
    dict of str to str
        ``w, c, lam`` (m, m, rad), ``H_phi, H_delta`` (m), ``H_delta_diff`` (% from eq 3-1),
        ``x_printed`` (m); ``"n/a"`` for a missing run.
    """
    keys = ("w", "c", "lam", "H_phi", "H_delta", "H_delta_diff", "x_printed")
    if is_missing(run):
        return dict.fromkeys(keys, "n/a")
    par = run.parameters
    H = external.lateral_force_map(par, x, z)
    H_delta_printed = printed.H_FW_EQ_3_1[1]
    return {"w": f"{par['w']:.4f}", "c": f"{par['c']:.4f}", "lam": f"{par['lam']:.4f}",
            "H_phi": f"{H[0]:.4f}", "H_delta": f"{H[1]:.6f}",
            "H_delta_diff": f"{100 * (H[1] - H_delta_printed) / H_delta_printed:+.3f}",
            "x_printed": f"{external.rope_x_for_steer_entry(par, H_delta_printed):.4f}"}


def chapter_results(runs: dict, missing, matrices: dict, matrix_table: pd.DataFrame,
                    x: float = external.ROPE_POINT[0], z: float = external.ROPE_POINT[1]) -> dict:
    """The headline numbers of the chapter, for ``results/experimental_data.json``.

    Parameters
    ----------
    runs : dict of int to Run
    missing : list of int
    matrices : dict of int to WhippleModel
        The runs' bicycles (``runs.map(system_description.davis_model)``).
    matrix_table : pandas.DataFrame
        :func:`bikeid_core.report.system_description.matrices_vs_reference` of ``matrices``.
    x, z : float, optional
        Force point (m).

    Returns
    -------
    dict
        ``runs_found``, ``runs_missing``, ``thesis_matrices``, ``H_fw_autolev``,
        ``rope_point``, ``errata`` (none registered for this chapter) and, per run found, its
        size, rate, speed and metadata (``n_samples``, ``fs`` (Hz), ``duration`` (s),
        ``mean_speed`` (m/s), ``rider``, ``maneuver``, ``environment``, ``datetime`` (ISO 8601),
        ``nan_repaired``: interpolated NaN samples per signal), its matrices, their largest
        relative difference from section 3-1-2 (%), ``H_fw`` and ``x_for_autolev_H_delta``.

    >>> r = chapter_results({}, [105], {}, pd.DataFrame())
    >>> r["runs_missing"], r["rope_point"]
    ([105], {'x': 0.23, 'z': -0.91})
    """
    results = {
        "runs_found": sorted(runs),
        "runs_missing": list(missing),
        "thesis_matrices": printed.MATRICES_3_1_2,
        "H_fw_autolev": printed.H_FW_EQ_3_1,
        "rope_point": {"x": x, "z": z},
        "errata": [],
    }
    for rid, run in runs.items():
        results[str(rid)] = {
            "n_samples": run.n_samples, "fs": run.fs, "duration": run.duration, "mean_speed": run.mean_speed,
            "rider": run.rider, "maneuver": run.maneuver, "environment": run.environment,
            "datetime": run.datetime.isoformat(),
            "nan_repaired": {k: int(v.size) for k, v in run.repaired.items()},
            "matrices": {k: getattr(matrices[rid], k) for k in printed.MATRICES_3_1_2},
            "matrices_max_rel_diff_percent": 100 * matrix_max_rel(matrix_table, f"run {rid}"),
            "H_fw": external.lateral_force_map(run.parameters, x, z),
            "x_for_autolev_H_delta": external.rope_x_for_steer_entry(run.parameters, printed.H_FW_EQ_3_1[1]),
        }
    return results

