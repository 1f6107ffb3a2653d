"""Appendix E (human sensors and muscles): the tables of the appendix page.

The models and their frequency responses are :mod:`bikeid_core.mechanics.sensors` (printed
§E-1-1 models and delay).

Examples
--------
>>> float(sensor_table().loc["otolith", "DC gain"])
45.0
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.mechanics import sensors

__all__ = ["ACTIVATION_TAUS", "sensor_table", "delay_phase_table", "activation_corner_table",
           "chapter_results"]

#: Activation time constants shown (s): this book's choice for orientation (the thesis gives none).
ACTIVATION_TAUS = (0.02, 0.04, 0.08)


def sensor_table() -> pd.DataFrame:
    """The §E-1-1 sensor models with DC gain, high-frequency gain, zeros and poles.

    Returns
    -------
    pandas.DataFrame
        Index the sensor names.
    """
    rows = []
    for m in sensors.SENSOR_MODELS.values():
        c = sensors.characteristics(m)
        rows.append({"sensor": m.name, "stimulus": m.stimulus, "numerator": list(m.num),
                     "denominator": list(m.den), "DC gain": c["dc_gain"], "high-frequency gain": c["hf_gain"],
                     "zeros [rad/s]": np.round(c["zeros"].real, 3).tolist(),
                     "poles [rad/s]": np.round(c["poles"].real, 3).tolist()})
    return pd.DataFrame(rows).set_index("sensor")


def delay_phase_table(tau: float = sensors.TAU_NEURAL) -> pd.DataFrame:
    """Phase of a pure delay at a few frequencies.

    Parameters
    ----------
    tau : float
        Delay [s], > 0.

    Returns
    -------
    pandas.DataFrame
        Columns ``omega [rad/s]``, ``f [Hz]``, ``phase of exp(-j omega tau) [deg]``.

    Examples
    --------
    >>> float(delay_phase_table(0.1).iloc[2, 2])
    -90.0
    """
    tau = validate.positive("tau", tau, unit="s")
    w = np.array([1.0, 2 * np.pi, np.pi / 2 / tau, 2 * np.pi * 5])
    return pd.DataFrame({"omega [rad/s]": w, "f [Hz]": w / 2 / np.pi,
                         "phase of exp(-j omega tau) [deg]": np.rad2deg(-w * tau)})


def activation_corner_table(taus=ACTIVATION_TAUS) -> pd.DataFrame:
    """Corner frequencies ``1/tau_ac`` of eq E-1.

    Parameters
    ----------
    taus : sequence of float
        Activation time constants [s].

    Returns
    -------
    pandas.DataFrame
        Columns ``tau_ac [s]``, ``corner 1/tau_ac [rad/s]``, ``corner [Hz]``.
    """
    taus = [validate.positive(f"taus[{i}]", t, unit="s")
            for i, t in enumerate(validate.nonempty("taus", taus))]
    return pd.DataFrame({"tau_ac [s]": taus, "corner 1/tau_ac [rad/s]": [1 / t for t in taus],
                         "corner [Hz]": [1 / t / 2 / np.pi for t in taus]})


def chapter_results(corners: pd.DataFrame, errata: list) -> dict:
    """The ``results/sensors.json`` content (keys as before, plus ``errata``).

    Parameters
    ----------
    corners : pandas.DataFrame
        :func:`activation_corner_table`.
    errata : list of dict
        ``errata.for_chapter("sensors")``.

    Returns
    -------
    dict
    """
    gains = {k: sensors.characteristics(m) for k, m in sensors.SENSOR_MODELS.items()}
    return {"sensors": {k: {"dc_gain": c["dc_gain"], "hf_gain": c["hf_gain"]} for k, c in gains.items()},
            "tau_neural": sensors.TAU_NEURAL,
            "activation_corners_rad_s": corners["corner 1/tau_ac [rad/s]"].to_numpy(),
            "errata": errata}
