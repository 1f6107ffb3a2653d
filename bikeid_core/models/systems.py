"""The identified rider and closed loop as python-control systems, for the tools of the field.

An identification (``ident.pipeline.Identification``) is handed over as two
``control.StateSpace`` objects with named signals, ready for ``control.bode_plot``,
``control.stability_margins``, ``control.feedback``, ``control.forced_response``...:

* :func:`rider_system` -- the rider's controller ``K(s)`` of eq 2-19: inputs ``phi``, ``delta``
  (rad), output ``T_delta_u`` (N m); the gains of eq 2-20 through the neuromuscular lag ``G_nm``
  of eq 2-17 (and the Pade delay of eq 4-42 for ``delay="pade"``), in a minimal realisation;
* :func:`loop_transfer` -- the loop broken at the rider's steer torque, ``L = -K P_u`` (``P_u``: the
  bicycle from the rider torque to ``[phi, delta]``), in python-control's negative-feedback
  convention: ``control.feedback(L, 1)`` has the closed loop's poles, and
  ``control.stability_margins(L)`` gives the loop's gain and phase margins;
* :func:`identified_loop` -- the closed loop ``G`` of eq 2-34 from the pull force ``w`` (N) to the
  roll and steer angles ``phi``, ``delta`` (rad) (and, if asked, the rider torque ``T_delta_u``),
  built by :func:`bikeid_core.models.loop.closed_loop` (the one state-space implementation the fit
  uses), so its poles are the identified ones; its states are
  :func:`bikeid_core.models.loop.closed_loop_state_names`.

The rider's realisation. ``K_j(s) = (k_p + k_i / s + k_d s + k_dd s^2) G_nm(s)`` for
``j = phi, delta`` is proper (``G_nm`` is second order), with the common denominator
``s (s^2 + a_1 s + a_0)``, ``a_1 = 2 zeta omega_c``, ``a_0 = omega_c^2``. With the feedthrough
``D = a_0 k_dd`` (row over ``[phi, delta]``) and ``c_2 = a_0 (k_d - a_1 k_dd)`` the states

    nm_1 = T_nm - D y,   nm_2 = d(nm_1)/dt - c_2 y,   xi = int k_i y dt

(``y = [phi, delta]``, ``T_nm`` the torque after the lag) obey
``nm_1' = nm_2 + c_2 y``, ``nm_2' = -a_0 nm_1 - a_1 nm_2 + a_0 xi + (a_0 k_p - a_1 c_2 - a_0 D) y``:
three states (two without integral gains), no derivative of a measurement. Without rate and
acceleration gains ``nm_1`` and ``nm_2`` are the torque and its rate.

References
----------
de Lange (2011), thesis eq 2-17..2-20, 2-34, 4-42; python-control (Fuller et al. 2021).

Examples
--------
>>> from bikeid_core.models.whipple import benchmark_parameters
>>> gains = {"k_phi_p": 50.0, "k_phi_d": 40.0, "k_delta_i": 100.0}
>>> K = rider_system(gains)
>>> K.input_labels, K.output_labels, K.state_labels
(['phi', 'delta'], ['T_delta_u'], ['xi', 'nm_1', 'nm_2'])
>>> G = identified_loop(benchmark_parameters(), 3.0, gains, [0.91, 0.014408])
>>> G.input_labels, G.output_labels
(['w'], ['phi', 'delta'])
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate
from bikeid_core.models import loop
from bikeid_core.models.rider import (GAIN_NAMES, OMEGA_C, ZETA, RiderGains, RiderModel,
                                      pade_matrices)
from bikeid_core.models.whipple import WhippleModel

__all__ = ["rider_system", "identified_loop", "loop_transfer", "rider_gains"]


def rider_gains(gains) -> RiderGains:
    """Gains as :class:`~bikeid_core.models.rider.RiderGains` from a dict, an array or RiderGains.

    Parameters
    ----------
    gains : dict or array_like or RiderGains
        ``{name: value}`` (names of ``GAIN_NAMES``; missing gains are 0), eight numbers in
        ``GAIN_NAMES`` order, or RiderGains.

    Returns
    -------
    RiderGains

    Examples
    --------
    >>> rider_gains({"k_phi_p": 2.0}).k_phi_p
    2.0
    """
    if isinstance(gains, RiderGains):
        return gains
    if isinstance(gains, dict):
        unknown = sorted(set(gains) - set(GAIN_NAMES))
        if unknown:
            raise ValueError(f"unknown gain name(s) {unknown}; names: {', '.join(GAIN_NAMES)}")
        return RiderGains(**{n: validate.real(f"gains[{n!r}]", gains.get(n, 0.0)) for n in GAIN_NAMES})
    k = validate.finite_array("gains", gains, shape=(8,))
    return RiderGains.from_array(k)


def rider_system(gains, *, omega_c: float = OMEGA_C, zeta: float = ZETA, delay: str = "none",
                 tau_d: float = 0.0, pade_order: int = 2):
    """The rider's controller K(s) of eq 2-19 as a ``control.StateSpace``.

    Parameters
    ----------
    gains : dict or array_like or RiderGains
        The eight gains of eq 2-20 (N m/rad, N m/(rad s), N m s/rad, N m s^2/rad; see
        :func:`rider_gains`).
    omega_c : float, optional
        Neuromuscular cut-off frequency (rad/s), default ``rider.OMEGA_C``.
    zeta : float, optional
        Neuromuscular damping ratio (-), default ``rider.ZETA``.
    delay : {"none", "pade"}, optional
        ``"pade"`` adds the Pade approximation of ``exp(-tau_d s)`` (order ``pade_order``, the
        realisation of ``rider.pade_matrices``) at the output. An exact delay has no finite
        continuous state space.
    tau_d : float, optional
        Delay (s) for ``"pade"``.
    pade_order : int, optional
        Order of the Pade approximation.

    Returns
    -------
    control.StateSpace
        Inputs ``phi``, ``delta`` (rad); output ``T_delta_u`` (N m); states ``xi`` (with integral
        gains), ``nm_1``, ``nm_2`` (module docstring), ``pade_1..`` (with ``delay="pade"``).
        Its frequency response is ``RiderModel.frequency_response``.

    Raises
    ------
    ValueError
        ``delay="exact"`` (use ``"pade"``, or the discrete closed loop of
        :func:`identified_loop`), or invalid dynamics.

    Examples
    --------
    >>> K = rider_system({"k_phi_p": 50.0, "k_delta_d": -3.0})
    >>> K.nstates, round(float(K.dcgain()[0, 0]), 9), round(float(K.dcgain()[0, 1]), 9)
    (2, 50.0, 0.0)
    """
    import control  # deferred, as in models.loop: python-control is a heavy import

    g = rider_gains(gains)
    if delay == "exact":
        raise ValueError("delay='exact' has no finite continuous-time state space: use delay='pade' "
                         "for the rider, or identified_loop(..., fs=...) for the discrete loop")
    model = RiderModel(g, omega_c=omega_c, zeta=zeta, tau_d=tau_d if delay == "pade" else 0.0,
                       delay=delay, pade_order=pade_order)  # validates the dynamics
    k = g.as_array()
    Kp, Ki, Kd, Kdd = (np.array([k[j], k[4 + j]]) for j in range(4))
    a0, a1 = model.omega_c ** 2, 2.0 * model.zeta * model.omega_c
    D = a0 * Kdd
    c2 = a0 * (Kd - a1 * Kdd)
    integral = bool(np.any(Ki != 0.0))
    # states [xi?, nm_1, nm_2]
    A = np.array([[0.0, 1.0], [-a0, -a1]])
    B = np.vstack([c2, a0 * Kp - a1 * c2 - a0 * D])
    C = np.array([[1.0, 0.0]])
    names = ["nm_1", "nm_2"]
    if integral:
        A = np.block([[np.zeros((1, 1)), np.zeros((1, 2))], [np.array([[0.0], [a0]]), A]])
        B = np.vstack([Ki, B])
        C = np.hstack([np.zeros((1, 1)), C])
        names = ["xi", *names]
    D = D.reshape(1, 2)
    if delay == "pade" and model.tau_d > 0.0:
        pa, pb, pc, pd = pade_matrices(model.tau_d, model.pade_order)
        n, m = A.shape[0], pa.shape[0]
        A = np.block([[A, np.zeros((n, m))], [pb @ C, pa]])
        B = np.vstack([B, pb @ D])
        C, D = np.hstack([pd @ C, pc]), pd @ D
        names += [f"pade_{j + 1}" for j in range(m)]
    return control.ss(A, B, C, D, inputs=["phi", "delta"], outputs=["T_delta_u"], states=names,
                      name="K")


def identified_loop(parameters, speed: float, gains, H_fw, *, omega_c: float = OMEGA_C,
                    zeta: float = ZETA, delay: str = "none", tau_d: float = 0.0,
                    pade_order: int = 2, fs: float | None = None,
                    outputs=("phi", "delta")):
    """The closed loop of bicycle and identified rider (eq 2-34) as a ``control.StateSpace``.

    Parameters
    ----------
    parameters : dict
        Meijaard benchmark parameters of bicycle and rigid rider (SI units).
    speed : float
        Forward speed (m/s).
    gains : dict or array_like or RiderGains
        The rider gains (:func:`rider_gains`).
    H_fw : array_like, shape (2,)
        Pull-force map (m), eq 2-24 / 3-1.
    omega_c, zeta : float, optional
        Neuromuscular lag (rad/s, -).
    delay : {"none", "pade", "exact"}, optional
        Delay model of the fit; ``"exact"`` gives the discrete loop (needs ``fs``).
    tau_d : float, optional
        Delay (s); ignored for ``"none"``.
    pade_order : int, optional
        Order of the Pade approximation.
    fs : float, optional
        Sample rate (Hz) of the exact-delay discrete loop.
    outputs : str or sequence of str, optional
        Outputs among ``phi``, ``delta`` (rad) and ``T_delta_u`` (N m); one name is one output.

    Returns
    -------
    control.StateSpace
        Input ``w`` (N); the requested outputs; states named as in
        :func:`bikeid_core.models.loop.closed_loop_state_names`. Continuous, or discrete with
        ``dt = 1/fs`` for ``delay="exact"`` (its poles ``z`` map to the identified ``fs log z``).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> G = identified_loop(benchmark_parameters(), 5.0, {"k_phi_p": 50.0, "k_phi_d": 40.0},
    ...                     [0.91, 0.014408], outputs=("phi",))
    >>> G.output_labels, G.nstates
    (['phi'], 6)
    """
    import control  # deferred, as in models.loop

    outputs = (outputs,) if isinstance(outputs, str) else tuple(outputs)   # "phi": one output
    bad = [o for o in outputs if o not in loop.OUTPUT_NAMES]
    if bad or not outputs:
        raise ValueError(f"outputs must be one or more of {', '.join(loop.OUTPUT_NAMES)}, got "
                         f"{', '.join(map(repr, outputs)) if outputs else 'none'}")
    bike = WhippleModel.from_parameters(parameters)
    rider = RiderModel(rider_gains(gains), omega_c=omega_c, zeta=zeta,
                       tau_d=0.0 if delay == "none" else tau_d, delay=delay, pade_order=pade_order)
    if delay == "exact":
        if fs is None:
            raise ValueError("delay='exact' needs fs (Hz): the loop is discrete")
        G = loop.closed_loop_discrete(bike, speed, rider, H_fw, fs)
    else:
        G = loop.closed_loop(bike, speed, rider, H_fw)
    rows = [loop.OUTPUT_NAMES.index(o) for o in outputs]
    return control.ss(G.A, G.B, G.C[rows], G.D[rows], G.dt, inputs=["w"], outputs=list(outputs),
                      states=G.state_labels, name="G")


def loop_transfer(parameters, speed: float, gains, *, omega_c: float = OMEGA_C, zeta: float = ZETA,
                  delay: str = "none", tau_d: float = 0.0, pade_order: int = 2):
    """The bicycle-rider loop broken at the rider's steer torque, ``L(s) = -K(s) P_u(s)``.

    Parameters
    ----------
    parameters : dict
        Meijaard benchmark parameters of bicycle and rigid rider (SI units).
    speed : float
        Forward speed (m/s).
    gains : dict or array_like or RiderGains
        The rider gains (:func:`rider_gains`).
    omega_c, zeta, delay, tau_d, pade_order
        Rider dynamics, see :func:`rider_system` (``delay`` "none" or "pade").

    Returns
    -------
    control.StateSpace
        SISO, input ``u`` (N m, the rider torque where the loop is cut), output ``T_delta_u``
        (N m). The rider closes ``u = K y`` (positive feedback); ``L`` carries the minus sign, so
        ``control.feedback(L, 1)`` (negative feedback) is the closed loop and
        ``control.stability_margins(L)`` its margins. The open loop has the bicycle's unstable
        poles at low speed (weave): read the margins with the Nyquist criterion (a gain margin
        below 1 is the factor by which the rider may *lower* the gains).

    Examples
    --------
    >>> import control
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> g = {"k_phi_p": 50.0, "k_phi_d": 40.0, "k_delta_i": 100.0}
    >>> L = loop_transfer(benchmark_parameters(), 3.0, g)
    >>> G = identified_loop(benchmark_parameters(), 3.0, g, [0.91, 0.014408])
    >>> bool(np.allclose(np.sort_complex(control.feedback(L, 1).poles()), np.sort_complex(G.poles())))
    True
    """
    import control  # deferred, as in models.loop

    bike = WhippleModel.from_parameters(parameters)
    P = loop.generalized_plant(bike, speed, [0.0, 0.0])  # the force map does not enter L
    P_u = control.ss(P.A, P.B[:, 1:2], P.C[1:3], P.D[1:3, 1:2], inputs=["u"],
                     outputs=["phi", "delta"], states=P.state_labels, name="P_u")
    K = rider_system(gains, omega_c=omega_c, zeta=zeta, delay=delay, tau_d=tau_d, pade_order=pade_order)
    L = -control.series(P_u, K)
    return control.ss(L.A, L.B, L.C, L.D, inputs=["u"], outputs=["T_delta_u"], name="L")
