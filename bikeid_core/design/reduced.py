"""Reduced rider models of the experiment-design chapter (thesis chapter 5).

Chapter 5 designs the experiment for three reduced rider models (3.2, 4.3 and 7.4 m/s): the
rows of thesis Table 4-1 marked as selected (tau_d = 0), or our own identification of run 105
for 3.2 m/s. A :class:`ReducedModel` is a rider with its free (non-zero) gains; the input is
the roll torque of eq 5-8 (:data:`H_FW_ROLL`).

References
----------
de Lange (2011), MSc thesis TU Delft, sections 4-2-2 and 5-5.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bikeid_core.models.rider import GAIN_NAMES, RiderGains, RiderModel
# The published Table 4-1 gains are model inputs here (the 4.3 and 7.4 m/s riders of chapter 5).
from bikeid_core.thesis import printed

__all__ = [
    "H_FW_ROLL",
    "ReducedModel",
    "published_gains",
    "reduced_models",
]

#: Pure roll torque perturbation, eq 5-8: f_e = [1, 0]^T w with w in N m.
H_FW_ROLL = np.array([1.0, 0.0])


@dataclass(frozen=True)
class ReducedModel:
    """A reduced rider model at one speed.

    Attributes
    ----------
    v : float
        Forward speed (m/s).
    rider : RiderModel
        Rider (gains, lag, delay).
    free : tuple of str
        The non-zero (identified) gains, in :data:`GAIN_NAMES` order.
    label : str
        Short description for tables and figures.
    source : str
        Where the gains come from (e.g. ``"thesis Table 4-1"``).
    """

    v: float
    rider: RiderModel
    free: tuple
    label: str
    source: str

    @property
    def theta(self) -> np.ndarray:
        """Free gains as an array, shape (len(free),)."""
        return np.array([getattr(self.rider.gains, k) for k in self.free])


def published_gains(run_id: int) -> dict:
    """The gains of the selected tau_d = 0 row of thesis Table 4-1 for one run (removed gains left out).

    A model input: chapter 5's 4.3 and 7.4 m/s riders are these published rows.

    Parameters
    ----------
    run_id : int
        105, 282 or 285 (3.2, 4.3, 7.4 m/s).

    Returns
    -------
    dict of str to float
        Gain name -> value (N m/rad, N m/(rad s), N m s/rad, N m s^2/rad).

    Examples
    --------
    >>> sorted(published_gains(105))
    ['k_delta_d', 'k_delta_i', 'k_phi_d', 'k_phi_p']
    """
    return printed.free_gains(printed.selected_row(run_id)[0])


def reduced_models(gains_32: dict | None = None, source_32: str | None = None, v_32: float = 3.2) -> dict:
    """The three reduced models of chapter 5 (3.2, 4.3 and 7.4 m/s).

    Parameters
    ----------
    gains_32 : dict, optional
        Gains of our own reduced 3.2 m/s model (e.g. from ``bikeid_core.ident.reduction``);
        default: the thesis's Table 4-1 four-gain row.
    source_32 : str, optional
        Label of ``gains_32``.
    v_32 : float
        Speed (m/s) of the 3.2 m/s model (e.g. the run's measured mean speed).

    Returns
    -------
    dict[float, ReducedModel]
        Keyed by speed (m/s). Neuromuscular lag with ``rider.OMEGA_C`` and
        ``rider.ZETA``, no delay (Table 4-1's tau_d = 0 rows).

    Examples
    --------
    >>> m = reduced_models()
    >>> m[3.2].free
    ('k_phi_p', 'k_phi_d', 'k_delta_i', 'k_delta_d')
    """
    out = {}
    for run_id in (105, 282, 285):
        v, row = printed.TABLE_4_1[run_id]["v"], published_gains(run_id)
        src, short = "thesis Table 4-1 (published gains)", "thesis Table 4-1"
        v_model = v
        if v == 3.2 and gains_32 is not None:
            row, src, short, v_model = gains_32, source_32 or "our fit", "ours", float(v_32)
        bad = [k for k in row if k not in GAIN_NAMES]
        if bad:
            raise ValueError(f"unknown gain names {bad}; expected names from {GAIN_NAMES}")
        gains = RiderGains(**{k: float(x) for k, x in row.items()})
        free = tuple(k for k in GAIN_NAMES if getattr(gains, k) != 0.0)
        label = f"v = {v_model:.2f} m/s, {len(free)} gains ({short})"
        out[v] = ReducedModel(v=v_model, rider=RiderModel(gains), free=free, label=label, source=src)
    return out
