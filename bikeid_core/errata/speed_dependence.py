"""Errata of the speed-dependence chapter: the thesis's Table 4-1 beside the 2013 paper's runs."""
from __future__ import annotations


from bikeid_core.thesis import printed
from bikeid_core.errata.registry import Evidence, erratum
from bikeid_core.data import published
from bikeid_core.models.rider import FOUR_GAINS

__all__ = ["selected_rows"]


def selected_rows() -> dict:
    """Thesis Table 4-1: the selected delay-free model of each run (printed values).

    Returns
    -------
    dict
        Run id -> ``{"speed" (m/s), "gains" (the gains not removed), "vaf" (%), "n_gains"}``.

    Examples
    --------
    >>> selected_rows()[285]["n_gains"]
    4
    """
    out = {}
    for run in printed.TABLE_4_1:
        row, vaf = printed.selected_row(run)
        g = printed.free_gains(row)
        out[run] = {"speed": printed.SPEED[run], "gains": g, "vaf": vaf, "n_gains": len(g)}
    return out


def _printed(run_id: int) -> str:
    row = selected_rows()[run_id]
    return ", ".join(f"{g} {v:.2f}" for g, v in row["gains"].items()) + f" (run {run_id})"


def _group_comparison(run_id: int):
    """z-scores of the thesis's selected Table 4-1 gains against the paper's runs at that speed."""

    table = published.read_schwab2013()
    row = selected_rows()[run_id]
    grp = table[table["speed_group"] == published.speed_group(row["speed"])]
    out = {}
    for g in FOUR_GAINS:
        if g not in row["gains"]:
            continue
        x = grp[g].to_numpy(float)
        out[g] = {"thesis": row["gains"][g], "paper_min": float(x.min()), "paper_max": float(x.max()),
                  "paper_mean": float(x.mean()), "z": float((row["gains"][g] - x.mean()) / x.std(ddof=1))}
    return row, grp, out


@erratum(id="table-4-1-vs-paper-7.4", location="Table 4-1 (v = 7.4 m/s)", chapter="speed_dependence",
         printed=_printed(285),
         used="the paper's four-gain fits of runs 255-257 at 7.3 m/s")
def _t41_74():
    row, grp, cmp = _group_comparison(285)
    outside = [g for g, d in cmp.items() if not d["paper_min"] <= d["thesis"] <= d["paper_max"]]
    return Evidence(len(outside) == len(cmp),
                    "every gain of the thesis's 7.4 m/s model lies outside the range of the paper's three runs at "
                    "that speed (runs " + ", ".join(str(int(r)) for r in grp["run"]) + "): " + "; ".join(
                        f"{g} {d['thesis']:.2f} vs {d['paper_min']:.2f}..{d['paper_max']:.2f} (z = {d['z']:.1f})"
                        for g, d in cmp.items()) + "; the thesis's run 285 (Luke, balance task) is not among the "
                    "paper's runs", {"comparison": cmp, "outside": outside})


@erratum(id="table-4-1-vs-paper-4.3", location="Table 4-1 (v = 4.3 m/s) and §8 'parameter reduction failed'",
         chapter="speed_dependence",
         printed=_printed(282) + "; reduction 'failed'",
         used="the paper's four-gain fits of runs 251-253 at 4.25 m/s")
def _t41_43():
    row, grp, cmp = _group_comparison(282)
    outside = [g for g, d in cmp.items() if not d["paper_min"] <= d["thesis"] <= d["paper_max"]]
    vaf = grp["vaf_percent"].to_numpy(float)
    return Evidence(row["n_gains"] > len(FOUR_GAINS) and vaf.min() > 85.0,
                    f"the thesis keeps {row['n_gains']} gains at 4.3 m/s and reports that the reduction failed, "
                    f"while the paper fits the four-gain model to its three runs at that speed with VAF "
                    f"{vaf.min():.1f}..{vaf.max():.1f} %; of the shared gains " +
                    (", ".join(outside) if outside else "none") + " lie outside the paper's range (" + "; ".join(
                        f"{g} {d['thesis']:.2f} vs {d['paper_min']:.2f}..{d['paper_max']:.2f}" for g, d in cmp.items())
                    + ")", {"comparison": cmp, "outside": outside, "paper_vaf": vaf.tolist()})


@erratum(id="table-4-1-vs-paper-3.2", location="Table 4-1 (v = 3.2 m/s)", chapter="speed_dependence",
         printed=_printed(105),
         used="as printed (compared with the paper's runs 184-186)")
def _t41_32():
    row, grp, cmp = _group_comparison(105)
    zmax = max(abs(d["z"]) for d in cmp.values())
    return Evidence(bool(zmax > 3.0),
                    "run 105's model against the paper's runs at 3.2 m/s: " + "; ".join(
                        f"{g} {d['thesis']:.2f} vs {d['paper_min']:.2f}..{d['paper_max']:.2f} (z = {d['z']:.1f})"
                        for g, d in cmp.items()) + f"; largest |z| = {zmax:.1f}: "
                    + ("inconsistent" if zmax > 3 else "consistent within the run-to-run scatter"),
                    {"comparison": cmp, "z_max": float(zmax)})
