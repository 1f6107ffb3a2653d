"""What the page "Your bicycle, your data" shows: tables, descriptions, and the loop in python-control.

The helpers that use run 105 pass a missing run's stand-in through (``report.missing.needs_data``).

Examples
--------
>>> t = gains_table({"a": {"gains": {"k_phi_p": 2.0}}, "b": {"gains": {"k_phi_p": 2.002}}}, "a")
>>> list(t.columns), round(float(t.loc["k_phi_p", "b - a (%)"]), 6)
(['a', 'b', 'b - a (%)'], 0.1)
"""
from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import pandas as pd

from bikeid_core.report.missing import is_missing, needs_data

__all__ = ["Text", "exported", "show_file", "logger_table", "gains_table", "poles_table", "margins_table",
           "chapter_results"]


class Text(str):
    """Text shown as a preformatted block with a title (a file's content)."""

    title = ""

    def _repr_html_(self):
        return f"<pre><b>{html.escape(self.title)}</b>\n{html.escape(str(self))}</pre>"


@needs_data
def exported(output) -> dict:
    """The files a ``bikeid export`` command wrote: ``table``, ``description``, ``bicycle``.

    Parameters
    ----------
    output : bikeid_core.report.identify.CommandOutput

    Returns
    -------
    dict of Path
    """
    t = Path(output.cwd) / (output.option("-o") or output.option("--output"))
    return {"table": t, "description": t.with_suffix(".toml"), "bicycle": t.with_name(f"{t.stem}_bicycle.txt")}


@needs_data
def logger_table(run_file, path, rate: float = 1000.0) -> Path:
    """Run 105 as another logger would store it: ``rate`` Hz, degrees, its own column names, a
    time column, no description (the reader writes one).

    Parameters
    ----------
    run_file : str or Path
        The ``.mat`` export.
    path : str or Path
        The ``.csv`` to write (with a bicycle file ``<stem>_bicycle.txt`` beside it).
    rate : float, optional
        Sample rate (Hz).

    Returns
    -------
    Path
        The table.
    """
    from bikeid_core.data import table

    paths = table.export_run(run_file, path, overwrite=True, angle_unit="deg", sample_rate=rate,
                             columns={"pull_force": "Fy (N)", "roll_angle": "Roll angle (deg)",
                                      "steer_angle": "Steer (deg)", "forward_speed": "Belt speed (m/s)",
                                      "steer_torque": "Steer torque (Nm)", "roll_rate": "Roll rate (deg/s)",
                                      "steer_rate": "Steer rate (deg/s)"}, time_column="Time (s)")
    paths["description"].unlink()  # the reader writes their own
    return paths["table"]


@needs_data
def show_file(path, lines: int | None = None, title: str | None = None) -> Text:
    """The first ``lines`` lines of a text file, for display.

    Parameters
    ----------
    path : str or Path
        The file.
    lines : int, optional
        How many lines (default all).
    title : str, optional
        Heading (default the file name).

    Returns
    -------
    Text
    """
    path = Path(path)
    body = path.read_text().splitlines()
    shown = body if lines is None else body[:lines]
    text = Text("\n".join(shown) + ("\n..." if len(shown) < len(body) else ""))
    text.title = title or path.name
    return text


@needs_data
def gains_table(records: dict, reference: str) -> pd.DataFrame:
    """The free gains of several identification records side by side, with differences.

    Parameters
    ----------
    records : dict
        Label -> identification record (``Identification.to_dict()`` or the JSON), same free gains.
    reference : str
        The label the others are compared with.

    Returns
    -------
    pandas.DataFrame
        One row per gain, one column per record, and ``<label> - <reference> (%)`` for the others.
    """
    ref = records[reference]["gains"]
    out = pd.DataFrame({label: pd.Series(rec["gains"]) for label, rec in records.items()}).loc[list(ref)]
    for label in records:
        if label != reference:
            out[f"{label} - {reference} (%)"] = 100.0 * (out[label] / out[reference] - 1.0)
    return out


@needs_data
def poles_table(identified_poles, G) -> pd.DataFrame:
    """The identification's closed-loop poles next to those of the python-control system.

    Parameters
    ----------
    identified_poles : array_like, complex
        ``Identification.poles`` (1/s).
    G : control.StateSpace
        ``Identification.closed_loop()``.

    Returns
    -------
    pandas.DataFrame
        ``real``, ``imag`` (1/s) of both, sorted, and the largest difference.
    """
    a = np.sort_complex(np.asarray(identified_poles, dtype=complex))
    b = np.sort_complex(np.asarray(G.poles(), dtype=complex))
    return pd.DataFrame({"identified, real": a.real, "identified, imag": a.imag,
                         "control.StateSpace, real": b.real, "control.StateSpace, imag": b.imag,
                         "|difference|": np.abs(a - b)})


@needs_data
def margins_table(loop_margins: dict) -> pd.DataFrame:
    """The loop's stability margins as a table (:func:`bikeid_core.ident.stability.loop_margins`).

    Parameters
    ----------
    loop_margins : dict
        :func:`bikeid_core.ident.stability.loop_margins` of an identification.

    Returns
    -------
    pandas.DataFrame
        One row per quantity (``value`` as text: a number, or the list of crossings), with its unit;
        the check rows give the largest real part of the closed-loop poles with every gain scaled.

    Examples
    --------
    >>> m = {"gain_margins": [0.4, 2.5], "gain_crossing": [1.0, 9.0], "lower_gain_margin": 0.4,
    ...      "upper_gain_margin": 2.5, "phase_margins": [40.0], "phase_crossing": [3.0], "phase_margin": 40.0,
    ...      "phase_margin_frequency": 3.0, "open_loop_unstable": 1, "check": {0.388: -0.1, 0.412: 0.2}}
    >>> margins_table(m).loc["lower gain margin", "value"], len(margins_table(m))
    ('0.4', 10)
    """
    def many(xs, spec):
        return ", ".join(f"{x:{spec}}" for x in xs) or "none"

    def one(x, spec):
        return "none" if x is None else f"{x:{spec}}"

    m = loop_margins
    rows = [("lower gain margin", one(m["lower_gain_margin"], ".3g"), "-"),
            ("upper gain margin", one(m["upper_gain_margin"], ".3g"), "-"),
            ("gain margins, each -180 deg crossing", many(m["gain_margins"], ".3g"), "-"),
            ("-180 deg crossings", many(m["gain_crossing"], ".3g"), "rad/s"),
            ("phase margin (python-control)", one(m["phase_margin"], ".1f"), "deg"),
            ("at", one(m["phase_margin_frequency"], ".3g"), "rad/s"),
            ("phase margins, each unit-gain crossing", many(m["phase_margins"], ".1f"), "deg"),
            ("open-loop poles in the right half-plane", f"{m['open_loop_unstable']:d}", "-")]
    rows += [(f"largest real part of the closed-loop poles, gains x {f:g}", f"{v:+.3g}", "1/s")
             for f, v in m["check"].items()]
    return pd.DataFrame(rows, columns=["quantity", "value", "unit"]).set_index("quantity")


def chapter_results(mat, table_200, table_1000, poles, loop_margins, timings, settings) -> dict:
    """The page's results for ``results/your_bicycle.json``.

    Parameters
    ----------
    mat, table_200, table_1000 : dict
        Identification records of the ``.mat`` export, its table at 200 Hz and the logger-style
        table at 1000 Hz.
    poles : pandas.DataFrame
        :func:`poles_table`.
    loop_margins : dict
        :func:`bikeid_core.ident.stability.loop_margins`.
    timings : dict
        Wall times (s).
    settings : dict
        The settings used.

    Returns
    -------
    dict
    """
    if is_missing(mat):   # the no-data build records which run it needed
        return {"missing_runs": list(mat.missing), "settings": settings}

    def rel(a, b):
        return {k: a["gains"][k] / b["gains"][k] - 1.0 for k in b["gains"]}

    return {"gains": {"mat": mat["gains"], "table_200": table_200["gains"], "table_1000": table_1000["gains"]},
            "rel_difference": {"table_200": rel(table_200, mat), "table_1000": rel(table_1000, mat)},
            "H_fw": {"mat": mat["settings"]["H_fw"], "table_200": table_200["settings"]["H_fw"],
                     "table_1000": table_1000["settings"]["H_fw"]},
            "source_fs": {"table_200": table_200["metadata"]["source_fs"],
                          "table_1000": table_1000["metadata"]["source_fs"]},
            "poles_max_difference": float(poles["|difference|"].max()),
            "margins": loop_margins, "schema_version": mat["schema_version"],
            "settings": settings, "timings": timings}
