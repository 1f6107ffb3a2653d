"""The errata page of the book, rendered from the registry (:mod:`bikeid_core.errata`).

One block per erratum: its id and status (confirmed / dismissed / not checked) as the title,
then short lines for where it is, what the thesis prints and what the book uses, the evidence
sentence the check computed, and the check's key numbers in a two-column table. The blocks are
plain HTML (``IPython.display.HTML``) with the theme's admonition classes, so they are as wide
as the text column and nothing is clipped. The page groups them by chapter
(:data:`PAGE_GROUPS`); a chapter page shows its own items with the same function.

Examples
--------
>>> rec = {"id": "x-1", "location": "eq 1", "printed": "a < b", "used": "a > b", "status": "confirmed",
...        "evidence": "computed a = 2, b = 1", "numbers": {"a": 2, "b": 1.0}, "chapter": "none"}
>>> html = blocks([rec])
>>> html.count('class="bikeid-erratum'), "a &lt; b" in html, "confirmed" in html
(1, True, True)
"""
from __future__ import annotations

import html as _html

import numpy as np
import pandas as pd

from bikeid_core.data.registry import available_runs
from bikeid_core.report import missing

__all__ = ["PAGE_GROUPS", "STATUS_CLASS", "blocks", "number_rows", "overview", "missing_data_note",
           "grouped_chapters", "records_table"]

#: Chapters of the errata page, one group per section of the page, in page order (results names,
#: the ``chapter`` of each :class:`~bikeid_core.errata.Erratum`). Every chapter with a
#: registered erratum must be in one group (a test checks it).
PAGE_GROUPS = (
    ("system_description",),
    ("fir_identification",),
    ("parametric_fitting",),
    ("covariance",),
    ("experiment_design",),
    ("input_signals",),
    ("perturbators",),
    ("speed_dependence",),
    ("conclusions",),
    ("lunteren_stassen",),
    ("double_pendulum", "sensors"),
)

#: Admonition class per status (colour of the block).
STATUS_CLASS = {"confirmed": "warning", "dismissed": "tip", "not checked": "caution"}

#: Runs the data-dependent checks (``needs_data=True``) load.
_RUNS_NEEDED = (105,)

#: At most this many numbers per block.
_MAX_NUMBERS = 12


def grouped_chapters() -> list[str]:
    """Every chapter named in :data:`PAGE_GROUPS`, in page order.

    Returns
    -------
    list of str
    """
    return [c for group in PAGE_GROUPS for c in group]


def blocks(records, *chapters: str) -> str:
    """HTML of one block per erratum record, in the order given.

    Parameters
    ----------
    records : list of dict or pandas.DataFrame
        ``errata.for_chapter(...)`` records or an ``errata.check_all()`` table (keys ``id,
        location, printed, used, status, evidence, numbers, chapter``).
    *chapters : str
        Keep only the records of these chapters (all when none is given).

    Returns
    -------
    str
        ``<div class="bikeid-errata">`` holding one ``<div class="bikeid-erratum ...">`` per record.

    Raises
    ------
    ValueError
        A chapter is given that has no record.
    """
    if isinstance(records, pd.DataFrame):
        records = records.to_dict(orient="records")
    records = list(records)
    if chapters:
        known = {r["chapter"] for r in records}
        unknown = [c for c in chapters if c not in known]
        if unknown:
            raise ValueError(f"no errata for chapter(s) {unknown}; chapters with errata: {sorted(known)}")
        records = [r for r in records if r["chapter"] in chapters]
    return '<div class="bikeid-errata">' + "".join(_block(r) for r in records) + "</div>"


def number_rows(numbers: dict, max_items: int = _MAX_NUMBERS) -> list[tuple[str, str]]:
    """``(name, formatted value)`` rows of an erratum's numbers (nested dicts flattened one level).

    Parameters
    ----------
    numbers : dict
        ``Evidence.numbers`` (JSON types).
    max_items : int
        Keep at most this many rows.

    Returns
    -------
    list of (str, str)

    Examples
    --------
    >>> number_rows({"N": 32768, "f": [0.2, 0.62], "d": {"a": 1.23456}, "poles": [[0.0, 1.0]] * 9})
    [('N', '32768'), ('f', '0.2, 0.62'), ('d.a', '1.235'), ('poles', '9 values')]
    """
    rows = []
    for key, value in numbers.items():
        if isinstance(value, dict):
            rows += [(f"{key}.{k2}", _fmt(v2)) for k2, v2 in value.items()]
        else:
            rows.append((str(key), _fmt(value)))
    return rows[:max_items]


def overview(table: pd.DataFrame) -> pd.DataFrame:
    """Counts per chapter and status, in page order.

    Parameters
    ----------
    table : pandas.DataFrame
        ``errata.check_all()`` output.

    Returns
    -------
    pandas.DataFrame
        Index: chapter; columns ``confirmed, dismissed, not checked`` (three columns, so the
        table fits the page).
    """
    order = [c for c in grouped_chapters() if c in set(table["chapter"])]
    order += sorted(set(table["chapter"]) - set(order))
    counts = pd.crosstab(table["chapter"], table["status"]).reindex(index=order, fill_value=0)
    counts = counts.reindex(columns=["confirmed", "dismissed", "not checked"], fill_value=0)
    counts.index.name, counts.columns.name = "chapter", None
    return counts


def missing_data_note(table: pd.DataFrame) -> str:
    """The page's one missing-data admonition (HTML), or ``""`` when every check ran.

    Parameters
    ----------
    table : pandas.DataFrame
        ``errata.check_all()`` output.

    Returns
    -------
    str
    """
    skipped = table.loc[table["status"] == "not checked", "id"].tolist()
    if not skipped:
        return ""
    found = set(available_runs())
    runs = [r for r in _RUNS_NEEDED if r not in found] or list(_RUNS_NEEDED)
    return missing.admonition(
        runs, f"{len(skipped)} checks that refit the measured run are shown as not checked: "
              f"{', '.join(skipped)}.", missing.where_runs_are_looked_up(),
        "Run <code>make data</code>, or set <code>BIKEID_DATA_DIR</code> to the folder holding "
        "<code>00105.mat</code>.")


# --------------------------------------------------------------------------- private


def records_table(records: list) -> pd.DataFrame:
    """The chapter's errata records (``bikeid_core.errata.for_chapter``) as a table.

    Parameters
    ----------
    records : list of dict
        Records with ``id, location, printed, used, status, evidence``.

    Returns
    -------
    pandas.DataFrame
        Index ``id``; columns ``location``, ``printed``, ``used``, ``status``, ``evidence``.

    Examples
    --------
    >>> records_table([{"id": "x", "location": "eq 1", "printed": "a", "used": "b", "status": "confirmed",
    ...                "evidence": "e"}]).shape
    (1, 5)
    """
    cols = ["location", "printed", "used", "status", "evidence"]
    return pd.DataFrame([{k: r.get(k) for k in ["id"] + cols} for r in records]).set_index("id")


def _fmt(v) -> str:
    """Short text of one number (or short list or string)."""
    if isinstance(v, (bool, np.bool_)) or v is None:
        return str(v)
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.4g}"
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)):
        if len(v) <= 6 and all(isinstance(x, (int, float, str, bool)) or x is None for x in v):
            return ", ".join(_fmt(x) for x in v)
        return f"{len(v)} values"
    return str(v)


def _block(r: dict) -> str:
    """HTML of one erratum."""
    e = _html.escape
    status = r["status"]
    rows = number_rows(r.get("numbers") or {})
    table = ""
    if rows:
        body = "".join(f"<tr><td><code>{e(k)}</code></td><td>{e(v)}</td></tr>" for k, v in rows)
        table = ('<table class="table bikeid-erratum-numbers"><thead><tr><th>number</th><th>value</th></tr>'
                 f"</thead><tbody>{body}</tbody></table>")
    return (f'<div class="bikeid-erratum admonition {STATUS_CLASS.get(status, "note")}" id="erratum-{e(r["id"])}">'
            f'<p class="admonition-title">{e(r["id"])} &mdash; <span class="bikeid-status">{e(status)}</span></p>'
            f'<p class="bikeid-line"><strong>Where:</strong> {e(r["location"])}</p>'
            f'<p class="bikeid-line"><strong>Printed:</strong> {e(r["printed"])}</p>'
            f'<p class="bikeid-line"><strong>Used:</strong> {e(r["used"])}</p>'
            f'<p class="bikeid-evidence"><strong>Evidence:</strong> {e(r["evidence"])}</p>'
            f"{table}</div>")
