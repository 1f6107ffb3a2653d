"""Appendix B (input signals): Table B-1 and the crest factors beside the thesis's.

The signals, their properties and the crest factors of other phases are computed by
:mod:`bikeid_core.design.signals`; the printed values are :data:`bikeid_core.thesis.printed.TABLE_B_1`.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core.design.signals import DEFAULT_SEED, Multisine, phase_crest_factors
from bikeid_core.thesis import printed

__all__ = ["table_b_1_frame", "crest_factor_comparison", "crested_numbers"]


def table_b_1_frame(tb: dict, thesis: dict | None = None) -> "pd.DataFrame":
    """Table B-1: our signal properties beside the printed ones.

    Parameters
    ----------
    tb : dict
        Output of :func:`bikeid_core.design.signals.table_b_1`.
    thesis : dict, optional
        Printed values by signal name; default :data:`bikeid_core.thesis.printed.TABLE_B_1`.

    Returns
    -------
    pandas.DataFrame
        One row per signal; columns ``mean``, ``R_uu(0)`` (mean square of the unit-rms
        signal), ``spectral density S_uu``, ``thesis S_uu``, ``share of power in band``,
        ``crest factor C``, ``thesis C``, ``C - thesis C``, ``predictable (thesis)``.

    Examples
    --------
    >>> from bikeid_core.design.signals import table_b_1
    >>> t = table_b_1_frame(table_b_1(fs=20.0, N=2**11, f_band=(0.05, 4.0), seed=1))
    >>> t.shape, round(float(t.loc["swept sine", "R_uu(0)"]), 6)
    ((4, 9), 1.0)
    """
    thesis = printed.TABLE_B_1 if thesis is None else thesis
    rows = {}
    for name, p in tb["properties"].items():
        th = thesis[name]
        rows[name] = {"mean": p["mean"], "R_uu(0)": float(np.mean(tb["signals"][name] ** 2)),
                      "spectral density S_uu": p["spectral_density"], "thesis S_uu": th["spectral_density"],
                      "share of power in band": p["band_power_fraction"],
                      "crest factor C": p["crest_factor"], "thesis C": th["crest_factor"],
                      "C - thesis C": p["crest_factor"] - th["crest_factor"],
                      "predictable (thesis)": th["predictable"]}
    return pd.DataFrame(rows).T


def crest_factor_comparison(ms: Multisine, n_random: int = 200, seed: int = DEFAULT_SEED,
                            thesis_crest: float | None = None, peak: float | None = None) -> "pd.DataFrame":
    """Crest factor of the designed multisine against Schroeder and random phases, and the thesis's.

    Parameters
    ----------
    ms : Multisine
        The design (its lines and amplitudes are kept, only the phases change).
    n_random : int, optional
        Random-phase draws of :func:`bikeid_core.design.signals.phase_crest_factors`; their
        median crest factor is shown.
    seed : int, optional
        Seed of the random phases.
    thesis_crest : float, optional
        The thesis's crested multisine; default Table B-1 (:data:`bikeid_core.thesis.printed.TABLE_B_1`).
    peak : float, optional
        Peak ``max |w|`` (N m) at which the rms is given; default the 40 N m of section 5-5-4.

    Returns
    -------
    pandas.DataFrame
        Rows ``ours (optimised)``, ``Schroeder phases``, ``random phases (median of
        <n_random>)``, ``thesis crested (Table B-1)``; columns ``crest factor`` and
        ``rms w at max |w| = 40 N m (N m)`` (= peak / crest factor).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> crest_factor_comparison(ms, n_random=5).shape
    (4, 2)
    """
    thesis_crest = printed.TABLE_B_1["crested multisine"]["crest_factor"] if thesis_crest is None else thesis_crest
    peak = printed.MAX_TORQUE_5_5_4 if peak is None else peak
    c = phase_crest_factors(ms, n_random, seed)
    cf = [c["optimised"], c["schroeder"], c["random_median"], thesis_crest]
    return pd.DataFrame(
        {"crest factor": cf, f"rms w at max |w| = {peak:g} N m (N m)": [peak / x for x in cf]},
        index=["ours (optimised)", "Schroeder phases", f"random phases (median of {n_random})",
               "thesis crested (Table B-1)"])


def crested_numbers(table: pd.DataFrame) -> dict:
    """Crest factors of the crested multisine quoted in Appendix B's prose, formatted for glue.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`table_b_1_frame`.

    Returns
    -------
    dict of str to str
        ``crest_crested_20`` (ours), ``crest_crested_thesis`` (Table B-1) and
        ``crest_crested_over_sweep`` (ours / the swept sine's).
    """
    c = table["crest factor C"]
    return {"crest_crested_20": f"{c['crested multisine']:.3f}",
            "crest_crested_thesis": f"{printed.TABLE_B_1['crested multisine']['crest_factor']:.3f}",
            "crest_crested_over_sweep": f"{c['crested multisine'] / c['swept sine']:.2f}"}
