"""Generalized plant and closed loop of bicycle and rider (thesis chapter 2-4).

The bicycle (:class:`bikeid_core.models.whipple.WhippleModel`) is driven by the
generalized force ``f = H_fw w + H_fu u`` (eq 2-24, 2-14, 2-28): an external
lateral force ``w`` (N) and the rider steer torque ``u = T_delta_u`` (N m).
The rider (:class:`bikeid_core.models.rider.RiderModel`) closes the loop ``u = K y``
with ``y = [phi, delta]``. The closed loop ``G`` (eq 2-34) maps ``w`` to
``[phi, delta, T_delta_u]``.

The closed loop is built as a *state-space interconnection* (never by
multiplying transfer-function polynomials), by :mod:`bikeid_core.models.statespace`
(the one implementation, shared with the output-error fit). Its state is::

    x = [phi_dot, delta_dot, phi, delta,     # bicycle (eq 2-7)
         xi,                                 # int (k_phi_i phi + k_delta_i delta) dt (if an
                                             # integral gain is non-zero)
         T_delta_u, T_delta_u_dot,           # neuromuscular lag G_nm (eq 2-17)
         x_pade...,                          # Padé delay states (delay == "pade")
         T[k-1], ..., T[k-d]]                # delay line (discrete, delay == "exact" only)

The second-derivative feedback (``k_phi_dd``, ``k_delta_dd``) uses the bicycle
state derivative ``A x + B f``; this is free of algebraic loops because G_nm is
strictly proper. An integrator whose gains are zero would add an uncontrollable
pole at 0 and is left out, so the state dimension is 6 + (1 with integral action)
+ (Padé order) (+ d delay samples); Table 4-2 of the thesis has 7 states.

:func:`simulate_matrices` filters a force history through discrete matrices
(impulse response by repeated squaring, then FFT convolution; no Python loop over
samples); an unstable system raises :class:`UnstableLoopError` with its growth rate.

References
----------
de Lange (2011), MSc thesis TU Delft, eq 2-14, 2-24 to 2-34, 3-1, 3-2;
Skogestad & Postlethwaite (2005).
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from bikeid_core.thesis import printed  # the examples use the printed H_fw of eq 3-1

from bikeid_core.models import statespace
from bikeid_core.models.rider import RiderModel, pade_matrices
from bikeid_core.models.statespace import UnstableLoopError
from bikeid_core.models.whipple import WhippleModel

__all__ = [
    "H_FU",
    "OUTPUT_NAMES",
    "generalized_plant",
    "closed_loop",
    "closed_loop_discrete",
    "closed_loop_matrices",
    "closed_loop_state_names",
    "closed_loop_poles",
    "closed_loop_frequency_response",
    "simulate",
    "simulate_matrices",
    "impulse_response",
    "UnstableSimulationWarning",
    "match_poles",
]

class UnstableSimulationWarning(RuntimeWarning):
    """A simulated system is not asymptotically stable; ``growth_rate`` per sample (ln|z|max)."""

    def __init__(self, message: str, growth_rate: float):
        super().__init__(message)
        self.growth_rate = float(growth_rate)


#: Rider torque to generalized force map (eq 2-14): the rider only steers.
H_FU = np.array([0.0, 1.0])
H_FU.setflags(write=False)
#: Outputs of the closed loop: roll (rad), steer (rad), rider steer torque (N m).
OUTPUT_NAMES = ("phi", "delta", "T_delta_u")


def generalized_plant(bike: WhippleModel, v: float, H_fw):
    """Generalized plant P of eq 2-25 to 2-30 (and eq 3-2).

    Parameters
    ----------
    bike : WhippleModel
        Bicycle (with rigid rider).
    v : float
        Forward speed (m/s), >= 0.
    H_fw : array_like, shape (2,)
        External force map (m): generalized force ``[T_phi, T_delta]`` per N of ``w``.

    Returns
    -------
    control.StateSpace
        Inputs ``[w, u]`` (N, N m), outputs ``[z, phi, delta]`` with
        ``z = -phi`` (rad); 4 bicycle states.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> P = generalized_plant(WhippleModel.from_parameters(benchmark_parameters()), 5.0, printed.H_FW_EQ_3_1)
    >>> P.ninputs, P.noutputs
    (2, 3)
    """
    import control

    bike, v, H_fw = _check_common(bike, v, H_fw)
    A, Bf = bike.A(v), bike.B()
    B = np.column_stack([Bf @ H_fw, Bf @ H_FU])
    C = np.vstack([-bike.C()[0], bike.C()])
    return control.ss(A, B, C, np.zeros((3, 2)), inputs=["w", "u"], outputs=["z", "phi", "delta"],
                      states=["phi_dot", "delta_dot", "phi", "delta"], name="P")


def closed_loop_matrices(bike: WhippleModel, v: float, rider: RiderModel, H_fw, fs: float | None = None):
    """Plain numpy (A, B, C, D) of the closed loop G (eq 2-34).

    Plain numpy, no ``control`` objects (see :mod:`bikeid_core.models.statespace`).

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s), >= 0.
    rider : RiderModel
        Rider controller.
    H_fw : array_like, shape (2,)
        External force map (m).
    fs : float or None, optional
        None: continuous time (``rider.delay`` must be "none" or "pade").
        A sampling frequency (Hz): discrete time with zero-order hold on ``w``;
        for ``rider.delay == "exact"`` the loop gets ``round(tau_d * fs)``
        sample delays between G_nm and the bicycle (see Notes).

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (3, n)
    D : ndarray, shape (3, 1)
        Input ``w`` (N); outputs ``[phi (rad), delta (rad), T_delta_u (N m)]``.
        D is zero.

    Notes
    -----
    Exact delay (:func:`bikeid_core.models.statespace.exact_delay_torque`, the
    construction the fit uses): the rider torque ``T_delta_u`` out of G_nm is
    sampled and passed through a delay line of ``d = round(tau_d fs)`` samples
    (``d`` extra states); the delayed samples drive the bicycle through a
    first-order (linear-interpolation) hold, so that the loop delay is ``d / fs``
    without the half-sample lag a zero-order hold would add. The bicycle,
    integrators and G_nm are discretised exactly for that hold, with a
    zero-order hold on ``w``. ``d = 0`` gives the undelayed loop. The residual
    error against a true continuous delay is O(1/fs^2) for smooth signals; the
    third output is the torque the bicycle receives (the delayed ``T_delta_u``).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> rider = RiderModel(RiderGains(k_phi_p=50.0, k_phi_d=40.0, k_delta_i=100.0))
    >>> A, B, C, D = closed_loop_matrices(bike, 3.0, rider, printed.H_FW_EQ_3_1)
    >>> A.shape, B.shape, C.shape
    ((7, 7), (7, 1), (3, 7))
    """
    bike, v, H_fw = _check_common(bike, v, H_fw)
    rider = _check_rider(rider)
    ol = statespace.open_loop(bike.A(v), bike.B(), H_fw, rider.gains.as_array(), rider.omega_c, rider.zeta)
    if fs is None:
        if rider.delay == "exact":
            raise ValueError(
                "rider.delay='exact' has no finite continuous-time state space: pass fs (Hz) "
                "for a discrete model, or use delay='pade'")
        return statespace.closed_loop_continuous(ol, rider.delay, rider.tau_d, rider.pade_order)
    fs = _check_fs(fs)
    d = int(round(rider.tau_d * fs)) if rider.delay == "exact" else 0
    if d == 0:  # no whole-sample delay: the continuous loop, exactly discretised
        A, B, C, D = statespace.closed_loop_continuous(ol, "none" if rider.delay == "exact" else rider.delay,
                                                       rider.tau_d, rider.pade_order)
        Ad, Bd, _ = statespace.discretise(A, B, 1.0 / fs, "zoh")
        return Ad, Bd, C, D
    A, Bw, C, D, _ = statespace.exact_delay_torque(ol, fs, d, hold="foh", hold_w="zoh")  # B1 = 0 (ZOH on w)
    return A, Bw, C, D


def closed_loop_state_names(rider: RiderModel, fs: float | None = None) -> list[str]:
    """State names of :func:`closed_loop_matrices` for this rider.

    Parameters
    ----------
    rider : RiderModel
        Rider controller.
    fs : float or None, optional
        Sampling frequency (Hz) for the exact-delay discrete model.

    Returns
    -------
    list of str

    Examples
    --------
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> closed_loop_state_names(RiderModel(RiderGains(k_delta_i=1.0)))
    ['phi_dot', 'delta_dot', 'phi', 'delta', 'xi', 'T_delta_u', 'T_delta_u_dot']

    ``xi`` is the rider's integral state ``int (k_phi_i phi + k_delta_i delta) dt`` (N m).
    """
    rider = _check_rider(rider)
    names = ["phi_dot", "delta_dot", "phi", "delta"]
    if rider.gains.k_phi_i != 0.0 or rider.gains.k_delta_i != 0.0:
        names.append("xi")
    names += ["T_delta_u", "T_delta_u_dot"]
    if rider.delay == "pade":
        names += [f"pade_{j}" for j in range(pade_matrices(rider.tau_d, rider.pade_order)[0].shape[0])]
    if rider.delay == "exact" and fs is not None:
        names += [f"T_delta_u_delay_{j + 1}" for j in range(int(round(rider.tau_d * _check_fs(fs))))]
    return names


def closed_loop(bike: WhippleModel, v: float, rider: RiderModel, H_fw):
    """Continuous closed loop G (eq 2-34) as a ``control.StateSpace``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s), >= 0.
    rider : RiderModel
        Rider; ``delay`` must be "none" or "pade".
    H_fw : array_like, shape (2,)
        External force map (m).

    Returns
    -------
    control.StateSpace
        Input ``w`` (N); outputs ``[phi (rad), delta (rad), T_delta_u (N m)]``.

    References
    ----------
    Thesis eq 2-31 to 2-34.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> G = closed_loop(bike, 3.0, RiderModel(RiderGains(k_phi_p=50.0, k_phi_d=40.0)), printed.H_FW_EQ_3_1)
    >>> G.output_labels
    ['phi', 'delta', 'T_delta_u']
    """
    import control

    A, B, C, D = closed_loop_matrices(bike, v, rider, H_fw)
    return control.ss(A, B, C, D, inputs=["w"], outputs=list(OUTPUT_NAMES),
                      states=closed_loop_state_names(rider), name="G")


def closed_loop_discrete(bike: WhippleModel, v: float, rider: RiderModel, H_fw, fs: float):
    """Discrete closed loop G (ZOH on w, dt = 1/fs) as a ``control.StateSpace``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s), >= 0.
    rider : RiderModel
        Rider; ``delay == "exact"`` inserts ``round(tau_d * fs)`` sample delays.
    H_fw : array_like, shape (2,)
        External force map (m).
    fs : float
        Sampling frequency (Hz), > 0.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = 1/fs``); input ``w`` (N); outputs
        ``[phi, delta, T_delta_u]``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> rider = RiderModel(RiderGains(k_phi_p=50.0, k_phi_d=40.0), tau_d=0.03, delay="exact")
    >>> Gd = closed_loop_discrete(bike, 3.0, rider, printed.H_FW_EQ_3_1, 200.0)
    >>> Gd.nstates, Gd.dt
    (12, 0.005)
    """
    import control

    A, B, C, D = closed_loop_matrices(bike, v, rider, H_fw, fs=fs)
    return control.ss(A, B, C, D, 1.0 / _check_fs(fs), inputs=["w"], outputs=list(OUTPUT_NAMES),
                      states=closed_loop_state_names(rider, fs), name="Gd")


def closed_loop_poles(bike: WhippleModel, v: float, rider: RiderModel, H_fw) -> np.ndarray:
    """Poles of the continuous closed loop (eigenvalues of its A), thesis Table 4-2.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s), >= 0.
    rider : RiderModel
        Rider; ``delay`` "none" or "pade".
    H_fw : array_like, shape (2,)
        External force map (m) (does not affect the poles; checked only).

    Returns
    -------
    ndarray, shape (n,), complex
        Poles (1/s), sorted by real part ascending, then imaginary part.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = closed_loop_poles(bike, 3.0, RiderModel(RiderGains(k_phi_p=50.0, k_phi_d=40.0)), printed.H_FW_EQ_3_1)
    >>> p.shape
    (6,)
    """
    A, _, _, _ = closed_loop_matrices(bike, v, rider, H_fw)
    ev = np.linalg.eigvals(A).astype(complex)
    return ev[np.lexsort((ev.imag, ev.real))]


def closed_loop_frequency_response(bike: WhippleModel, v: float, rider: RiderModel, H_fw, omega) -> np.ndarray:
    """G(j omega) from eq 2-34 evaluated pointwise in frequency.

    Unlike the state-space forms this handles ``delay="exact"`` exactly
    (``exp(-j omega tau_d)``).

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s), >= 0.
    rider : RiderModel
        Rider.
    H_fw : array_like, shape (2,)
        External force map (m).
    omega : array_like, shape (n,)
        Angular frequencies (rad/s), > 0 when integral gains are non-zero.

    Returns
    -------
    ndarray, shape (n, 3), complex
        ``[phi/w, delta/w, T_delta_u/w]`` (rad/N, rad/N, m).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> closed_loop_frequency_response(bike, 3.0, RiderModel(RiderGains(k_phi_p=50.0)), printed.H_FW_EQ_3_1, [1.0]).shape
    (1, 3)
    """
    bike, v, H_fw = _check_common(bike, v, H_fw)
    rider = _check_rider(rider)
    H = bike.frequency_response(v, omega)  # (n, 2, 2)
    P_yw = H @ H_fw  # (n, 2)
    P_yu = H @ H_FU  # (n, 2)
    K = rider.frequency_response(omega)  # (n, 2)
    KP_yu = np.sum(K * P_yu, axis=1)
    u = np.sum(K * P_yw, axis=1) / (1.0 - KP_yu)
    y = P_yw + P_yu * u[:, None]
    return np.column_stack([y, u])


def simulate(sys, w, fs: float) -> np.ndarray:
    """Response of a closed loop to a force history, zero initial state.

    Parameters
    ----------
    sys : control.StateSpace or tuple
        Continuous system (discretised here with a zero-order hold on ``w``),
        discrete system with ``dt == 1/fs``, or a tuple ``(Ad, Bd, Cd, Dd)``
        of *discrete* matrices (e.g. ``closed_loop_matrices(..., fs=fs)``).
    w : array_like, shape (n,) or (n, n_inputs)
        Input samples (N), held constant over each sample interval.
    fs : float
        Sampling frequency (Hz).

    Returns
    -------
    ndarray, shape (n, n_outputs)
        Output samples (for :func:`closed_loop`: phi, delta in rad and
        T_delta_u in N m).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> from bikeid_core.models.rider import RiderGains, RiderModel
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> G = closed_loop(bike, 5.0, RiderModel(RiderGains()), printed.H_FW_EQ_3_1)   # self-stable at 5 m/s
    >>> simulate(G, np.zeros(100), 200.0).shape
    (100, 3)
    """
    fs = _check_fs(fs)
    if isinstance(sys, tuple):
        if len(sys) != 4:
            raise ValueError("a matrix tuple must be (Ad, Bd, Cd, Dd) of a discrete system")
        Ad, Bd, Cd, Dd = sys
    else:
        A, B, C, D = (np.asarray(X, dtype=float) for X in (sys.A, sys.B, sys.C, sys.D))
        dt = sys.dt
        if dt is None or dt is True:
            raise ValueError("sys.dt must be 0 (continuous) or 1/fs (discrete)")
        if dt == 0:
            Ad, Bd, _ = statespace.discretise(A, B, 1.0 / fs, "zoh")
            Cd, Dd = C, D
        else:
            if not math.isclose(float(dt), 1.0 / fs, rel_tol=1e-9):
                raise ValueError(f"sys.dt = {dt} s does not match 1/fs = {1.0 / fs} s")
            Ad, Bd, Cd, Dd = A, B, C, D
    return simulate_matrices(Ad, Bd, Cd, Dd, w)


def simulate_matrices(Ad, Bd, Cd, Dd, w) -> np.ndarray:
    """Filter ``w`` through the discrete system (Ad, Bd, Cd, Dd), zero initial state.

    The Markov parameters ``Cd Ad^k Bd`` are computed by repeated squaring of
    ``Ad`` (log2(n) matrix products) and convolved with ``w`` by FFT. Cost:
    about 1 ms for n = 12000 samples and 10 states.

    Parameters
    ----------
    Ad : ndarray, shape (N, N)
    Bd : ndarray, shape (N, m)
    Cd : ndarray, shape (p, N)
    Dd : ndarray, shape (p, m)
    w : array_like, shape (n,) or (n, m)
        Input samples.

    Returns
    -------
    ndarray, shape (n, p)
        ``y[k] = Cd x[k] + Dd w[k]`` with ``x[k+1] = Ad x[k] + Bd w[k]``, ``x[0] = 0``.

    Warns
    -----
    UnstableSimulationWarning
        When ``Ad`` has an eigenvalue on or outside the unit circle (growth rate per
        sample in ``.growth_rate``); the growing response is returned as computed.

    Raises
    ------
    UnstableLoopError
        When the response overflows (a strongly unstable system or absurd gains): it is
        never reported as zeros.
    ValueError
        For inconsistent shapes or a non-finite ``w``.

    Examples
    --------
    >>> y = simulate_matrices(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]),
    ...                       np.array([[0.0]]), np.array([1.0, 0.0, 0.0, 0.0]))
    >>> y.ravel().round(12).tolist()
    [0.0, 1.0, 0.5, 0.25]
    """
    Ad = np.asarray(Ad, dtype=float)
    Bd = np.asarray(Bd, dtype=float)
    Cd = np.asarray(Cd, dtype=float)
    Dd = np.asarray(Dd, dtype=float)
    N = Ad.shape[0]
    if Ad.shape != (N, N) or Bd.ndim != 2 or Bd.shape[0] != N or Cd.ndim != 2 or Cd.shape[1] != N:
        raise ValueError(f"inconsistent shapes Ad {Ad.shape}, Bd {Bd.shape}, Cd {Cd.shape}")
    m, p = Bd.shape[1], Cd.shape[0]
    if Dd.shape != (p, m):
        raise ValueError(f"Dd must have shape {(p, m)}, got {Dd.shape}")
    w = np.asarray(w, dtype=float)
    if w.ndim == 1:
        w = w[:, None]
    if w.ndim != 2 or w.shape[1] != m:
        raise ValueError(f"w must have shape (n,) or (n, {m}), got {np.shape(w)}")
    if not np.all(np.isfinite(w)):
        raise ValueError("w must be finite")
    n = w.shape[0]
    if n == 0:
        return np.zeros((0, p))
    if not (np.all(np.isfinite(Ad)) and np.all(np.isfinite(Bd)) and np.all(np.isfinite(Cd))):
        raise UnstableLoopError("the system matrices are not finite (the discretisation overflowed): "
                                "no response to report", float("inf"))
    rho = float(np.abs(np.linalg.eigvals(Ad)).max()) if N else 0.0
    growth = float(np.log(rho)) if rho > 0 else float("-inf")
    with np.errstate(over="ignore", invalid="ignore"):
        h = _markov(Ad, Bd, Cd, n)  # (p, m, n), h[..., k] = C A^(k-1) B for k >= 1, h[..., 0] = 0
    if not np.all(np.isfinite(h)):
        raise UnstableLoopError(f"the response overflowed: the system grows by {growth:.3g} per sample "
                                f"(spectral radius {rho:.6g}) over {n} samples", growth)
    if rho >= 1.0:
        warnings.warn(UnstableSimulationWarning(
            f"simulating a system that is not asymptotically stable (spectral radius {rho:.6g}, "
            f"growth {growth:.3g} per sample): the response grows with time", growth), stacklevel=2)
    # drop the decayed tail of the impulse response (below 1e-15 of its peak)
    mag = np.abs(h).max(axis=(0, 1))
    peak = mag.max() if n else 0.0
    nz = np.nonzero(mag > 1e-15 * peak)[0] if peak > 0 else np.array([0])
    L = int(nz[-1]) + 1 if nz.size else 1
    h = h[..., :L]
    from scipy.fft import irfft, next_fast_len, rfft

    nfft = next_fast_len(n + L - 1, real=True)
    W = rfft(w.T, nfft, axis=-1)  # (m, F)
    Hf = rfft(h, nfft, axis=-1)  # (p, m, F)
    y = irfft(np.einsum("pmf,mf->pf", Hf, W), nfft, axis=-1)[:, :n].T + w @ Dd.T
    if not np.all(np.isfinite(y)):
        raise UnstableLoopError(f"the response overflowed (growth {growth:.3g} per sample)", growth)
    return y


def impulse_response(sys, fs: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    """Sampled impulse response of a continuous system, h(t_k) = C e^{A t_k} B.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous system with D = 0 (e.g. :func:`closed_loop`).
    fs : float
        Sampling frequency (Hz).
    duration : float
        Length (s), > 0.

    Returns
    -------
    t : ndarray, shape (n,)
        Times (s), ``n = round(duration * fs) + 1``.
    h : ndarray, shape (n, n_outputs, n_inputs)
        Impulse response (output units per input unit per s, e.g. rad/(N s)).

    Examples
    --------
    >>> import control
    >>> t, h = impulse_response(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), 10.0, 1.0)
    >>> round(float(h[-1, 0, 0]), 6)
    0.367879
    """
    from scipy.linalg import expm

    fs = _check_fs(fs)
    duration = float(duration)
    if not math.isfinite(duration) or duration <= 0:
        raise ValueError(f"duration (s) must be finite and > 0, got {duration}")
    if sys.dt not in (0, None) and sys.dt != 0:
        raise ValueError("impulse_response needs a continuous system (dt = 0)")
    A, B, C = (np.asarray(X, dtype=float) for X in (sys.A, sys.B, sys.C))
    n = int(round(duration * fs)) + 1
    Ad = expm(A / fs)
    # Markov parameters with B in place of Bd: C Ad^k B = C e^{A k T} B = h(kT)
    h = _markov(Ad, B, C, n + 1)[..., 1:]
    return np.arange(n) / fs, np.moveaxis(h, -1, 0)


def match_poles(computed, reference) -> tuple[np.ndarray, np.ndarray]:
    """Pair computed poles with reference poles (minimum total distance).

    Parameters
    ----------
    computed : array_like, shape (n,), complex
        Poles to be compared, e.g. from :func:`closed_loop_poles` (1/s).
    reference : array_like, shape (k,), complex
        Reference poles, k <= n (e.g. thesis Table 4-2).

    Returns
    -------
    matched : ndarray, shape (k,), complex
        ``matched[i]`` is the computed pole paired with ``reference[i]``.
    rel_err : ndarray, shape (k,)
        ``|matched - reference| / |reference|``.

    Examples
    --------
    >>> m, e = match_poles([-1 + 2j, -1 - 2j, -10], [-10.1, -1 + 2.1j])
    >>> m.tolist(), e.round(4).tolist()
    ([(-10+0j), (-1+2j)], [0.0099, 0.043])
    """
    from scipy.optimize import linear_sum_assignment

    comp = np.atleast_1d(np.asarray(computed, dtype=complex))
    ref = np.atleast_1d(np.asarray(reference, dtype=complex))
    if comp.ndim != 1 or ref.ndim != 1 or ref.size > comp.size:
        raise ValueError(f"need 1-D arrays with len(reference) <= len(computed), got {ref.shape}, {comp.shape}")
    if not (np.all(np.isfinite(comp)) and np.all(np.isfinite(ref))):
        raise ValueError("poles must be finite")
    cost = np.abs(ref[:, None] - comp[None, :])
    rows, cols = linear_sum_assignment(cost)
    matched = np.empty(ref.size, dtype=complex)
    matched[rows] = comp[cols]
    return matched, np.abs(matched - ref) / np.abs(ref)


# --------------------------------------------------------------------- private
def _markov(Ad, B, C, n):
    """h[..., k] = C Ad^(k-1) B for k = 1..n-1, h[..., 0] = 0; shape (p, m, n)."""
    N, m = B.shape
    p = C.shape[0]
    K = max(n - 1, 0)
    G = np.empty((N, m, max(K, 1)))  # G[:, :, k] = Ad^k B
    G[:, :, 0] = B
    filled = 1
    P = Ad.copy()
    while filled < K:
        step = min(filled, K - filled)
        G[:, :, filled:filled + step] = (P @ G[:, :, :step].reshape(N, m * step)).reshape(N, m, step)
        filled += step
        if filled < K:
            P = P @ P
            if np.abs(P).max() < 1e-17:  # Ad^filled has decayed: the rest of h is 0 to rounding
                G[:, :, filled:K] = 0.0
                break
    h = np.zeros((p, m, n))
    if K:
        h[..., 1:] = (C @ G[:, :, :K].reshape(N, m * K)).reshape(p, m, K)
    return h


def _check_common(bike, v, H_fw):
    if not isinstance(bike, WhippleModel):
        raise ValueError(f"bike must be a WhippleModel, got {type(bike).__name__}")
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"v (forward speed, m/s) must be a real scalar, got {v!r}") from None
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"v (forward speed, m/s) must be finite and >= 0, got {v}")
    H = np.asarray(H_fw, dtype=float)
    if H.shape in ((2, 1), (1, 2)):
        H = H.ravel()
    if H.shape != (2,):
        raise ValueError(f"H_fw must have shape (2,) ([T_phi, T_delta] per N), got {H.shape}")
    if not np.all(np.isfinite(H)):
        raise ValueError(f"H_fw must be finite, got {H.tolist()}")
    return bike, v, H


def _check_rider(rider):
    if not isinstance(rider, RiderModel):
        raise ValueError(f"rider must be a RiderModel, got {type(rider).__name__}")
    return rider


def _check_fs(fs):
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise ValueError(f"fs (sampling frequency, Hz) must be a real number, got {fs!r}") from None
    if not math.isfinite(fs) or fs <= 0:
        raise ValueError(f"fs (sampling frequency, Hz) must be finite and > 0, got {fs}")
    return fs
