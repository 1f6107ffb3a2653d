"""The neuromuscular lag's damping ratio, fitted to printed closed-loop poles (eq 2-17, Table 4-2).

The thesis prints ``zeta = sqrt(2)`` below eq 2-17, but its Table 4-2 poles are reproduced by a
damping ratio near ``1/sqrt(2)`` (erratum ``eq-2-17-zeta``). :func:`fit_zeta` finds the
``zeta`` whose closed loops (:func:`bikeid_core.models.loop.closed_loop_poles`) match a set of
reference poles best in the least-squares sense.

Examples
--------
>>> from bikeid_core.models.whipple import thesis_model
>>> from bikeid_core.thesis import printed
>>> row, _vaf = printed.selected_row(105)
>>> cases = [(printed.SPEED[105], RiderGains(**printed.free_gains(row)), printed.TABLE_4_2[105])]
>>> 0.5 < fit_zeta(thesis_model(), cases, printed.H_FW_EQ_3_1) < 1.0
True
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from bikeid_core import validate
from bikeid_core.models import loop
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.models.whipple import WhippleModel

__all__ = ["fit_zeta"]


def fit_zeta(bike: WhippleModel, cases, H_fw, bounds=(0.3, 1.6)) -> float:
    """Damping ratio of G_nm that best reproduces reference closed-loop poles (least squares).

    Minimises the sum over the cases of the squared relative pole errors
    ``|p - p_ref| / |p_ref|`` (after :func:`bikeid_core.models.loop.match_poles`) with a
    bounded scalar search.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    cases : iterable of (float, RiderGains, array_like)
        ``(v, gains, reference poles)``: forward speed (m/s), rider gains, the reference
        closed-loop poles (1/s, conjugates included).
    H_fw : array_like, shape (2,)
        Force map (m).
    bounds : tuple of float, default (0.3, 1.6)
        Search interval of zeta (dimensionless).

    Returns
    -------
    float
        Least-squares zeta (tolerance 1e-6).

    References
    ----------
    de Lange (2011), eq 2-17 and Table 4-2.

    Examples
    --------
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.thesis import printed
    >>> cases = [(printed.SPEED[105], RiderGains(**printed.free_gains(printed.selected_row(105)[0])),
    ...           printed.TABLE_4_2[105])]
    >>> round(fit_zeta(thesis_model(), cases, printed.H_FW_EQ_3_1), 1)
    0.7
    """
    lo, hi = validate.band("bounds", bounds, 0.0, None, unit="")
    cases = [(float(v), g, np.asarray(ref)) for v, g, ref in cases]
    if not cases:
        raise ValueError("cases must hold at least one (v, gains, reference poles) triple")

    def total_error(zeta):
        return sum(np.sum(loop.match_poles(loop.closed_loop_poles(
            bike, v, RiderModel(RiderGains.from_array(g.as_array()), zeta=zeta), H_fw), ref)[1] ** 2)
                   for v, g, ref in cases)

    return float(minimize_scalar(total_error, bounds=(lo, hi), method="bounded",
                                 options={"xatol": 1e-6}).x)
