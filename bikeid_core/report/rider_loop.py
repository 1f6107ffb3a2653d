"""Chapter 2 (system description): the rider's closed loop in time and with a delay.

The impulse responses of the three selected models of Table 4-1 from the lateral force, and the
remark of §4-2-2 that even a tiny delay destabilised the loop, checked with Padé and exact
delays (:func:`bikeid_core.models.pole_analysis.delay_growth_rates`). Gains are keyed by speed
label (``"3.2"``), as in :mod:`bikeid_core.report.system_description`.

Examples
--------
>>> g = {"3.2": RiderGains(**printed.free_gains(printed.selected_row(105)[0]))}
>>> delay_stability(whipple.thesis_model(), g, [1e-6])[1]
{'tiny_stable': True, 'unstable_at': {'3.2': None}}
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.models import loop, pole_analysis, whipple  # whipple: the examples
from bikeid_core.models.rider import RiderGains, RiderModel  # RiderGains: the examples
from bikeid_core.models.whipple import WhippleModel
from bikeid_core.thesis import printed

__all__ = ["delay_stability", "impulse_responses", "impulse_peaks"]

#: Scale of the impulse-response outputs for the figures: rad -> mrad, rad -> mrad, N m.
_IMPULSE_SCALE = np.array([1e3, 1e3, 1.0])


def delay_stability(bike: WhippleModel, gains: dict, taus, fs_exact: float = 1000.0,
                    H_fw=printed.H_FW_EQ_3_1, tiny: float = 1e-6) -> tuple[pd.DataFrame, dict]:
    """Largest real part of the closed-loop poles with Padé 2, Padé 6 and exact delays, and what it says.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    gains : dict of str to RiderGains
        Gains by speed (m/s, as str).
    taus : sequence of float
        Delays (s), > 0.
    fs_exact : float, default 1000.0
        Sample rate of the exact-delay loop (Hz), > 0.
    H_fw : array_like, shape (2,)
        Force map (m).
    tiny : float, default 1e-6
        The delay (s) of the thesis's remark, one of ``taus``.

    Returns
    -------
    table : pandas.DataFrame
        Index ``(v (m/s), tau_d (s))``; columns ``max Re, Padé 2 (1/s)``,
        ``max Re, Padé 6 (1/s)``, ``max Re, exact at <f> kHz (1/s)`` and ``delay samples
        at <f> kHz`` (``<f>`` = ``fs_exact / 1000``, e.g. ``1``).
    summary : dict
        ``tiny_stable`` (both Padé loops stable at ``tiny`` at every speed) and ``unstable_at``
        (speed -> smallest delay with an unstable Padé 6 loop, or None).
    """
    khz = f"{validate.positive('fs_exact', fs_exact, unit='Hz') / 1000.0:g} kHz"
    taus = list(taus)
    rates = {s: pole_analysis.delay_growth_rates(bike, float(s), g, taus, H_fw, fs_exact, pade_orders=(2, 6))
             for s, g in gains.items()}
    if tiny not in taus:
        raise ValueError(f"tiny must be one of the delays {taus}, got {tiny!r}")
    rows, tiny_stable, unstable_at = [], True, {}
    for s, r in rates.items():
        rows += [{"v (m/s)": s, "tau_d (s)": tau, "max Re, Padé 2 (1/s)": r["pade"][i, 0],
                  "max Re, Padé 6 (1/s)": r["pade"][i, 1], f"max Re, exact at {khz} (1/s)": r["exact"][i],
                  f"delay samples at {khz}": int(r["samples"][i])} for i, tau in enumerate(taus)]
        tiny_stable &= bool((r["pade"][taus.index(tiny)] < 0).all())
        unstable_at[s] = min([t for t, p6 in zip(taus, r["pade"][:, 1]) if p6 > 0], default=None)
    table = pd.DataFrame(rows).set_index(["v (m/s)", "tau_d (s)"])
    return table, {"tiny_stable": tiny_stable, "unstable_at": unstable_at}


def impulse_responses(bike: WhippleModel, gains: dict, fs: float = 200.0, duration: float = 4.0,
                      H_fw=printed.H_FW_EQ_3_1) -> tuple[np.ndarray, dict]:
    """Closed-loop impulse responses from the lateral force for the selected models, scaled for the figure.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    gains : dict of str to RiderGains
        Gains by speed (m/s, as str), tau_d = 0, zeta of :class:`RiderModel`'s default.
    fs : float, default 200.0
        Sample rate (Hz).
    duration : float, default 4.0
        Length (s).
    H_fw : array_like, shape (2,)
        Force map (m).

    Returns
    -------
    t : ndarray, shape (n,)
        Time (s).
    h : dict of str to ndarray, shape (n, 3)
        Per speed: roll and steer (mrad/(N s)) and rider torque (N m/(N s)).

    Examples
    --------
    >>> g = {"3.2": RiderGains(**printed.free_gains(printed.selected_row(105)[0]))}
    >>> t, h = impulse_responses(whipple.thesis_model(), g)
    >>> t.shape, h["3.2"].shape
    ((801,), (801, 3))
    """
    fs = validate.positive("fs", fs, unit="Hz")
    duration = validate.positive("duration", duration, unit="s")
    out, t = {}, None
    for s, g in gains.items():
        t, h = loop.impulse_response(loop.closed_loop(bike, float(s), RiderModel(g), H_fw), fs, duration)
        out[s] = h[:, :, 0] * _IMPULSE_SCALE
    return t, out


def impulse_peaks(t, impulse: dict) -> pd.DataFrame:
    """Peaks of the impulse responses of :func:`impulse_responses`.

    Parameters
    ----------
    t : array_like, shape (n,)
        Time (s).
    impulse : dict of str to ndarray, shape (n, 3)
        Scaled responses.

    Returns
    -------
    pandas.DataFrame
        Index ``v (m/s)``; peak roll (mrad/(N s)) and its time (s), largest steer (mrad/(N s))
        and largest rider torque (N m/(N s)), signed.

    Examples
    --------
    >>> impulse_peaks([0.0, 1.0], {"3.2": np.array([[0.0, 1, -2], [3.0, -4, 1]])}).iloc[0].tolist()
    [3.0, 1.0, -4.0, -2.0]
    """
    t = np.asarray(t, dtype=float)
    return pd.DataFrame({
        "peak phi (mrad/(N s))": [h[:, 0].max() for h in impulse.values()],
        "t of peak phi (s)": [t[h[:, 0].argmax()] for h in impulse.values()],
        "peak delta (mrad/(N s))": [h[np.abs(h[:, 1]).argmax(), 1] for h in impulse.values()],
        "peak T_delta_u (N m/(N s))": [h[np.abs(h[:, 2]).argmax(), 2] for h in impulse.values()],
    }, index=pd.Index(list(impulse), name="v (m/s)"))
