"""Heading and path of the bicycle from its steer angle (thesis eq 2-3 to 2-6, 4-44 to 4-46).

:func:`pull_response` follows the closed loop through a short lateral pull and splits the
lateral acceleration of eq 2-6 into its steer-angle and steer-rate terms, with the heading and
the rear-contact path (eq 2-3 to 2-5): the rider steers into the fall.
:func:`heading_integral_error` measures how well the steer integral stands for the heading
(eq 4-44 to 4-46), the reason the thesis gives for the steer-integral gain.

Examples
--------
>>> from bikeid_core.models.whipple import benchmark_parameters
>>> delta = np.r_[np.zeros(10), 0.01 * np.ones(190)]
>>> bool(heading_integral_error(delta, 200.0, 3.0, benchmark_parameters()) < 0.1)
True
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate
from bikeid_core.models import loop, whipple
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.models.whipple import WhippleModel

__all__ = ["pull_response", "heading_integral_error"]


def pull_response(bike: WhippleModel, gains: RiderGains, H_fw, v: float = 3.2, fs: float = 200.0,
                  duration: float = 4.0, pull: float = 50.0, pull_duration: float = 0.1) -> dict:
    """Response to a short lateral pull: eq 2-6 terms, heading and rear-contact path.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle; its geometry (``w, c, lam``) is used, the benchmark's when it has no parameters.
    gains : RiderGains
        Rider gains at speed ``v`` (tau_d = 0).
    H_fw : array_like, shape (2,)
        Force map (m).
    v : float, default 3.2
        Forward speed (m/s), > 0.
    fs : float, default 200.0
        Sample rate (Hz).
    duration : float, default 4.0
        Simulated time (s).
    pull : float, default 50.0
        Lateral force (N) during the first ``pull_duration`` seconds.
    pull_duration : float, default 0.1
        Length of the pull (s).

    Returns
    -------
    dict
        ``t`` (s), ``phi``, ``delta`` (rad), ``a_steer``, ``a_rate`` (m/s^2, the two terms of
        eq 2-6), ``psi`` (rad), ``x``, ``y`` (m, eq 2-3 to 2-5), all shape (n,); ``geometry``
        (``w, c, lam``), ``geometry_source``, ``i_peak`` (index of the roll peak),
        ``steer_energy`` (share of the steer-angle term in the energy of the sum).

    Examples
    --------
    >>> from bikeid_core.thesis import printed
    >>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    >>> d = pull_response(whipple.thesis_model(), g, printed.H_FW_EQ_3_1, duration=1.0)
    >>> d["t"].shape, d["geometry_source"]
    ((200,), 'benchmark (run 105 not available)')
    """
    v = validate.positive("v", v, unit="m/s")
    fs = validate.positive("fs", fs, unit="Hz")
    duration = validate.positive("duration", duration, unit="s")
    pull = validate.real("pull", pull, unit="N")
    pull_duration = validate.positive("pull_duration", pull_duration, unit="s")
    geom = bike.params if bike.params is not None else whipple.benchmark_parameters()
    source = "run 105" if bike.params is not None else "benchmark (run 105 not available)"
    w_base, c_trail, lam = geom["w"], geom["c"], geom["lam"]
    t = np.arange(0.0, duration, 1 / fs)
    w = np.where(t < pull_duration, pull, 0.0)
    y = loop.simulate(loop.closed_loop(bike, v, RiderModel(gains), H_fw), w, fs)
    phi, delta = y[:, 0], y[:, 1]
    delta_dot = np.gradient(delta, t)
    a_steer = whipple.lateral_acceleration(delta, 0.0, v, w_base, c_trail, lam)
    a_rate = whipple.lateral_acceleration(0.0, delta_dot, v, w_base, c_trail, lam)
    psi, x_p, y_p = whipple.heading_and_path(t, delta, v, w_base, c_trail, lam, delta_dot)
    return {"t": t, "phi": phi, "delta": delta, "a_steer": a_steer, "a_rate": a_rate, "psi": psi,
            "x": x_p, "y": y_p, "geometry": {"w": w_base, "c": c_trail, "lam": lam},
            "geometry_source": source, "i_peak": int(np.argmax(phi)),
            "steer_energy": float(np.sum(a_steer**2) / np.sum((a_steer + a_rate) ** 2))}


def heading_integral_error(delta, fs: float, v: float, par: dict) -> float:
    """Relative RMS error of the heading approximation ``psi ~ (v/w) cos(lam) int delta dt``.

    Eq 4-44..4-46: the steer integral acts on a quantity proportional to the heading.
    The heading ``psi`` of eq 2-3 (:func:`bikeid_core.models.whipple.heading_and_path`) of the
    steer angle ``delta`` is compared with the approximation, which neglects the
    ``c delta_dot`` term.

    Parameters
    ----------
    delta : array_like, shape (n,)
        Steer angle (rad), e.g. the steer impulse response of a closed loop, from ``t = 0``.
    fs : float
        Sample rate (Hz).
    v : float
        Forward speed (m/s).
    par : dict
        Bicycle parameters with ``w`` (m), ``c`` (m), ``lam`` (rad).

    Returns
    -------
    float
        ``rms(psi - psi_approx) / rms(psi)`` (-).

    References
    ----------
    de Lange (2011), eq 2-3 and 4-44 to 4-46.

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> heading_integral_error(np.zeros(50) + 0.01, 200.0, 3.0, benchmark_parameters()) < 0.2
    True
    """
    delta = np.asarray(delta, dtype=float)
    t_i = np.arange(delta.shape[0]) / fs
    psi, _, _ = whipple.heading_and_path(t_i, delta, v, par["w"], par["c"], par["lam"])
    psi_int = v / par["w"] * np.cos(par["lam"]) * np.cumsum(delta) / fs
    return float(np.sqrt(np.mean((psi - psi_int) ** 2)) / np.sqrt(np.mean(psi ** 2)))
