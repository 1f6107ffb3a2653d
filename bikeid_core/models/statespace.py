"""Closed loop of bicycle and rider as plain matrices: the one implementation (eq 2-34, 4-38).

Everything that builds, discretises, differentiates or filters the state-space model
of bicycle + rider lives here; :mod:`bikeid_core.models.loop` (the public model API),
the output-error fit (:mod:`bikeid_core.ident.output_error`), the experiment design and
the appendices all call it.

The open system ``S`` (bicycle, rider integrator, neuromuscular lag) has the state::

    x = [phi_dot, delta_dot, phi, delta,    # bicycle (eq 2-7)
         xi,                                # int (k_phi_i phi + k_delta_i delta) dt, only
                                            # when an integral gain is (or may become) non-zero
         T, T_dot]                          # neuromuscular lag G_nm (eq 2-17), T = T_delta_u

and the inputs ``[w, T_a]``: the lateral force (N) and the steer torque the bicycle
receives (N m). The rider signal ``r = k_p y + k_d y_dot + k_dd y_ddot + xi`` drives
``G_nm``; the second derivatives come from the bicycle's state derivative, which is free
of algebraic loops because ``G_nm`` is strictly proper. Every matrix is *affine in the
gains*, so derivatives with respect to a gain are exact differences.

Closing the loop:

* ``delay="none"``: ``T_a = T``;
* ``delay="pade"``: ``T_a`` is ``T`` through the Pade approximation of eq 4-42
  (:func:`bikeid_core.models.rider.pade_matrices`), states appended after ``T_dot``;
* exact delay (discrete time only), an integer ``d`` of samples: :func:`exact_delay_torque`
  delays the applied torque ``T`` through a line of sample delays (:func:`close_delay_line`),
  the delayed samples driving the bicycle through a first-order (linear-interpolation) hold
  or a zero-order hold; the force has its own hold (the fit: first-order for both;
  :func:`bikeid_core.models.loop.closed_loop_matrices`: zero-order on ``w``).

Discretisation (:func:`discretise`) is exact for a zero- or first-order hold on the input
(one block matrix exponential); :func:`discretisation_derivative` is its exact
(Frechet) derivative. :func:`filter_response` filters a force record through the
discrete loop with optional exact sensitivities (FFT on a grid long enough for the
slowest pole, complex Schur form, no Python time loop); :func:`filter_recursive` is the
time-domain fallback for very slowly decaying loops.

References
----------
de Lange (2011), thesis eq 2-14..2-19, 2-24..2-34, 4-38, 4-42; Skogestad & Postlethwaite (2005).
Al-Mohy & Higham (2009), Computing the Frechet derivative of the matrix exponential.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.signal

from bikeid_core.models.rider import neuromuscular_matrices, pade_matrices

__all__ = [
    "HOLDS",
    "UnstableLoopError",
    "OpenLoop",
    "open_loop",
    "closed_loop_continuous",
    "discretise",
    "discretisation_derivative",
    "close_delay_line",
    "exact_delay_torque",
    "close_torque_delay",
    "lag_matrices",
    "filter_response",
    "filter_recursive",
    "growth_rate",
]

#: Inter-sample assumptions of :func:`discretise`.
HOLDS = ("zoh", "foh")

#: Impulse-response tail left out of the FFT period of :func:`filter_response` (relative).
_DECAY_TOL = 1e-13


class UnstableLoopError(ValueError):
    """The closed loop is unstable (or its simulation overflowed): no bounded response to report.

    Attributes
    ----------
    growth_rate : float
        ``fs ln max|z|`` (1/s) of the most unstable mode (inf when the computation overflowed).
    """

    def __init__(self, message: str, growth_rate: float):
        super().__init__(message)
        self.growth_rate = float(growth_rate)


@dataclass(frozen=True, eq=False)
class OpenLoop:
    """Pieces of the open system S of bicycle and rider (see module docstring).

    Attributes
    ----------
    A0 : ndarray, shape (n, n)
        Bicycle, integrator and ``G_nm`` dynamics without the rider signal and without
        the torque input (n = 7 with the integrator, 6 without).
    b_w : ndarray, shape (n,)
        Input column of the lateral force w (N).
    b_u : ndarray, shape (n,)
        Input column of the steer torque the bicycle receives (N m).
    b_r : ndarray, shape (n,)
        Input column of ``G_nm`` (``omega_c^2`` on the ``T_dot`` row).
    r_x : ndarray, shape (n,)
        Rider signal ``r = r_x x + r_u [w, T_a]`` (N m).
    r_u : ndarray, shape (2,)
        Direct terms of the rider signal (from the acceleration gains).
    iT : int
        Index of the state ``T``.
    """

    A0: np.ndarray
    b_w: np.ndarray
    b_u: np.ndarray
    b_r: np.ndarray
    r_x: np.ndarray
    r_u: np.ndarray
    iT: int

    @property
    def n(self) -> int:
        """Number of states of S."""
        return self.A0.shape[0]

    def S(self) -> tuple[np.ndarray, np.ndarray]:
        """The open system with the rider closed inside: ``A_S`` (n, n), ``B_S`` (n, 2).

        Inputs ``[w, T_a]``: ``G_nm`` is driven by the rider signal, the bicycle by ``T_a``.
        """
        A = self.A0.copy()
        A[self.iT + 1] += self.b_r[self.iT + 1] * self.r_x
        B = np.column_stack([self.b_w, self.b_u])
        B[self.iT + 1] = self.b_r[self.iT + 1] * self.r_u
        return A, B


def open_loop(A_b, B_b, H_fw, gains, omega_c: float, zeta: float, has_int=None) -> OpenLoop:
    """Build the open system S of bicycle and rider (affine in the gains).

    Parameters
    ----------
    A_b : array_like, shape (4, 4)
        Bicycle state matrix at the speed of interest (``WhippleModel.A(v)``), 1/s and 1/s^2.
    B_b : array_like, shape (4, 2)
        Bicycle input matrix (``WhippleModel.B()``) for ``f = [T_phi, T_delta]``.
    H_fw : array_like, shape (2,)
        Lateral force map (m), eq 2-24 / 3-1.
    gains : array_like, shape (8,)
        Rider gains in :data:`bikeid_core.models.rider.GAIN_NAMES` order (SI).
    omega_c : float
        Neuromuscular cut-off frequency (rad/s).
    zeta : float
        Neuromuscular damping ratio (-).
    has_int : bool, optional
        Keep the integrator state ``xi``; default: when an integral gain is non-zero
        (an integrator with zero gain would be an unobservable pole at 0).

    Returns
    -------
    OpenLoop

    References
    ----------
    Thesis eq 2-14..2-20, 2-24.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> ol = open_loop(bike.A(3.0), bike.B(), [0.9, 0.01], [1, 0, 20, 0, 0, 2, -4, 0], 13.6, 0.7)
    >>> ol.n, ol.iT
    (7, 5)
    """
    A_b = np.asarray(A_b, dtype=float)
    B_b = np.asarray(B_b, dtype=float)
    k = np.asarray(gains, dtype=float).reshape(-1)
    bw4 = B_b @ np.asarray(H_fw, dtype=float)
    bu4 = B_b[:, 1]                        # H_fu = [0, 1]: the rider only steers
    if has_int is None:
        has_int = (k[1] != 0.0) or (k[5] != 0.0)
    n = 7 if has_int else 6
    iT = n - 2
    A = np.zeros((n, n))
    A[:4, :4] = A_b
    b_w = np.zeros(n)
    b_u = np.zeros(n)
    b_w[:4] = bw4
    b_u[:4] = bu4
    r_x = np.zeros(n)
    kdd = np.array([k[3], k[7]])
    r_x[2] += k[0]
    r_x[3] += k[4]
    r_x[0] += k[2]
    r_x[1] += k[6]
    r_x[:4] += kdd @ A_b[:2]
    r_u = np.array([kdd @ bw4[:2], kdd @ bu4[:2]])
    if has_int:
        A[4, 2] = k[1]
        A[4, 3] = k[5]
        r_x[4] = 1.0
    w2 = omega_c**2
    A[iT, iT + 1] = 1.0
    A[iT + 1, iT] = -w2
    A[iT + 1, iT + 1] = -2.0 * zeta * omega_c
    b_r = np.zeros(n)
    b_r[iT + 1] = w2
    return OpenLoop(A0=A, b_w=b_w, b_u=b_u, b_r=b_r, r_x=r_x, r_u=r_u, iT=iT)


def closed_loop_continuous(ol: OpenLoop, delay: str = "none", tau_d: float = 0.0, pade_order: int = 2):
    """Continuous closed loop w -> [phi, delta, T_delta_u] (eq 2-34), delay none or Pade.

    Parameters
    ----------
    ol : OpenLoop
        From :func:`open_loop`.
    delay : {"none", "pade"}
        Delay model; ``"pade"`` puts the Pade approximation of ``exp(-tau_d s)``
        (eq 4-42) between ``G_nm`` and the bicycle.
    tau_d : float
        Delay (s), for ``"pade"``.
    pade_order : int
        Order of the Pade approximation (:func:`bikeid_core.models.rider.pade_matrices`).

    Returns
    -------
    A : ndarray, shape (n, n)
    B : ndarray, shape (n, 1)
    C : ndarray, shape (3, n)
    D : ndarray, shape (3, 1)
        Outputs phi (rad), delta (rad) and the applied steer torque (N m); D = 0.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> ol = open_loop(bike.A(3.0), bike.B(), [0.9, 0.01], [1, 0, 20, 0, 0, 2, -4, 0], 13.6, 0.7)
    >>> [m.shape for m in closed_loop_continuous(ol, "pade", 0.03)]
    [(9, 9), (9, 1), (3, 9), (3, 1)]
    """
    A_S, B_S = ol.S()
    n, iT = ol.n, ol.iT
    e_T = np.zeros(n)
    e_T[iT] = 1.0
    C_S = np.zeros((3, n))
    C_S[0, 2] = C_S[1, 3] = 1.0
    if delay == "none":
        A = A_S + np.outer(B_S[:, 1], e_T)
        B = B_S[:, :1].copy()
        C = C_S.copy()
        C[2, iT] = 1.0
        return A, B, C, np.zeros((3, 1))
    if delay != "pade":
        raise ValueError(f"delay must be 'none' or 'pade' in continuous time, got {delay!r}")
    Ap, Bp, Cp, Dp = pade_matrices(tau_d, pade_order)
    Bp, Cp, Dp = Bp[:, 0], Cp[0], float(Dp[0, 0])
    m = Ap.shape[0]
    A = np.zeros((n + m, n + m))
    A[:n, :n] = A_S + Dp * np.outer(B_S[:, 1], e_T)
    A[:n, n:] = np.outer(B_S[:, 1], Cp)
    A[n:, :n] = np.outer(Bp, e_T)
    A[n:, n:] = Ap
    B = np.zeros((n + m, 1))
    B[:n, 0] = B_S[:, 0]
    C = np.zeros((3, n + m))
    C[:, :n] = C_S
    C[2, iT] = Dp
    C[2, n:] = Cp
    return A, B, C, np.zeros((3, 1))


def lag_matrices(omega_c: float, zeta: float, delay: str = "none", tau_d: float = 0.0,
                 pade_order: int = 2):
    """``G_nm`` (eq 2-17), followed by the Pade delay when ``delay == "pade"``, as (A, B, C, D).

    Parameters
    ----------
    omega_c : float
        Cut-off frequency (rad/s).
    zeta : float
        Damping ratio (-).
    delay : {"none", "pade", "exact"}
        Only ``"pade"`` (with ``tau_d > 0``) adds states.
    tau_d : float
        Delay (s).
    pade_order : int
        Order of the Pade approximation (:func:`bikeid_core.models.rider.pade_matrices`).

    Returns
    -------
    A : ndarray, shape (m, m)
    B : ndarray, shape (m, 1)
    C : ndarray, shape (1, m)
    D : ndarray, shape (1, 1)
        ``D`` is zero (``G_nm`` is strictly proper).

    Examples
    --------
    >>> [m.shape for m in lag_matrices(13.6, 0.7, "pade", 0.03)]
    [(4, 4), (4, 1), (1, 4), (1, 1)]
    """
    A, B, C, _ = neuromuscular_matrices(omega_c, zeta)
    if delay == "pade" and tau_d > 0:
        Ap, Bp, Cp, Dp = pade_matrices(tau_d, pade_order)
        m = Ap.shape[0]
        A2 = np.zeros((2 + m, 2 + m))
        A2[:2, :2] = A
        A2[2:, :2] = np.outer(Bp[:, 0], C[0])
        A2[2:, 2:] = Ap
        B2 = np.vstack([B, np.zeros((m, 1))])
        C2 = np.concatenate([float(Dp[0, 0]) * C[0], Cp[0]])[None, :]
        return A2, B2, C2, np.zeros((1, 1))
    return A, B, C, np.zeros((1, 1))


def discretise(A, B, dt: float, hold: str = "zoh"):
    """Exact discretisation for a held input: ``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Continuous state matrix.
    B : array_like, shape (n, m)
        Continuous input matrix.
    dt : float
        Sample time (s), > 0.
    hold : {"zoh", "foh"}
        Zero-order hold (``G1 = 0``) or first-order hold (linear interpolation between
        samples, MATLAB ``lsim``'s choice for smooth inputs).

    Returns
    -------
    Phi : ndarray, shape (n, n)
    G0 : ndarray, shape (n, m)
    G1 : ndarray, shape (n, m)

    Examples
    --------
    >>> Phi, G0, G1 = discretise(np.array([[-1.0]]), np.array([[1.0]]), 0.1)
    >>> round(float(Phi[0, 0]), 6), round(float(G0[0, 0]), 6), float(G1[0, 0])
    (0.904837, 0.095163, 0.0)
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if hold not in HOLDS:
        raise ValueError(f"hold must be one of {HOLDS}, got {hold!r}")
    n, m = B.shape
    E = _hold_matrix(A, B, hold == "foh")
    F = scipy.linalg.expm(E * dt)
    return _hold_split(F, n, m, dt, hold == "foh")


def discretisation_derivative(A, B, dA, dB, dt: float, hold: str = "zoh"):
    """:func:`discretise` and its exact directional derivatives (Frechet derivative of expm).

    Parameters
    ----------
    A, B : array_like
        Continuous matrices, shapes (n, n) and (n, m).
    dA, dB : sequence of array_like
        Directions: ``dA[j]`` (n, n) and ``dB[j]`` (n, m) for each parameter j.
    dt : float
        Sample time (s).
    hold : {"zoh", "foh"}
        Inter-sample assumption.

    Returns
    -------
    (Phi, G0, G1) : tuple of ndarray
        As :func:`discretise`.
    derivatives : list of (dPhi, dG0, dG1)
        One triple per direction.

    Examples
    --------
    >>> (Phi, _, _), d = discretisation_derivative([[-1.0]], [[1.0]], [[[1.0]]], [[[0.0]]], 0.1)
    >>> round(float(d[0][0][0, 0]), 6)    # d exp(a dt) / da = dt exp(a dt)
    0.090484
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if hold not in HOLDS:
        raise ValueError(f"hold must be one of {HOLDS}, got {hold!r}")
    foh = hold == "foh"
    n, m = B.shape
    E = _hold_matrix(A, B, foh)
    F = scipy.linalg.expm(E * dt)
    out = []
    for a, b in zip(dA, dB):
        Ej = np.zeros_like(E)
        Ej[:n, :n] = a
        Ej[:n, n:n + m] = b
        _, dF = scipy.linalg.expm_frechet(E * dt, Ej * dt)
        out.append(_hold_split(dF, n, m, dt, foh))
    return _hold_split(F, n, m, dt, foh), out


def close_delay_line(d: int, Phi, G0, G1, c_out, d_out: float = 0.0, constants: bool = True):
    """Close a discretised system through a line of ``d >= 1`` sample delays.

    The open system ``x[k+1] = Phi x[k] + G0 [w[k], u[k]] + G1 [w[k+1], u[k+1]]`` has two
    inputs, the force w and the delayed signal ``u[k] = s[k - d]`` with
    ``s = c_out x + d_out w``. The delay line holds ``z_j[k] = s[k - j]``, j = 1..d
    (states ``n .. n + d - 1``); ``u[k+1] = z_{d-1}[k]`` (``s[k]`` itself for d = 1).
    Affine in (Phi, G0, G1); ``constants=False`` drops the constant delay-line entries,
    which gives the derivative of the assembly (``c_out``, ``d_out`` independent of the
    parameter).

    Parameters
    ----------
    d : int
        Number of sample delays, >= 1.
    Phi : ndarray, shape (n, n)
    G0, G1 : ndarray, shape (n, 2)
        Hold matrices of :func:`discretise` for the inputs ``[w, u]``.
    c_out : ndarray, shape (n,)
        Row giving the delayed signal from the state.
    d_out : float, optional
        Direct term of the delayed signal from w.
    constants : bool, optional
        Include the constant delay-line entries.

    Returns
    -------
    A : ndarray, shape (n + d, n + d)
    Bw : ndarray, shape (n + d, 1)
        Coefficient of ``w[k]``.
    B1 : ndarray, shape (n + d, 1)
        Coefficient of ``w[k+1]`` (zero for a zero-order hold on w).

    Examples
    --------
    >>> A, Bw, B1 = close_delay_line(2, np.eye(1) * 0.5, np.ones((1, 2)), np.zeros((1, 2)), np.ones(1))
    >>> A.tolist()
    [[0.5, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    """
    if int(d) < 1:
        raise ValueError(f"d (delay samples) must be >= 1, got {d!r}")
    n = Phi.shape[0]
    N = n + d
    A = np.zeros((N, N))
    Bw = np.zeros((N, 1))
    B1 = np.zeros((N, 1))
    A[:n, :n] = Phi
    Bw[:n, 0] = G0[:, 0]
    B1[:n, 0] = G1[:, 0]
    A[:n, N - 1] += G0[:, 1]                 # u[k] = z_d
    if d == 1:                               # u[k+1] = s[k]
        A[:n, :n] += np.outer(G1[:, 1], c_out)
        Bw[:n, 0] += G1[:, 1] * d_out
    else:                                    # u[k+1] = z_{d-1}
        A[:n, N - 2] += G1[:, 1]
    if constants:
        A[n, :n] = c_out
        Bw[n, 0] = d_out
        for j in range(1, d):
            A[n + j, n + j - 1] = 1.0
    return A, Bw, B1


def exact_delay_torque(ol: OpenLoop, fs: float, d: int, hold: str = "foh", hold_w: str | None = None):
    """Discrete closed loop with the applied torque delayed by ``d`` samples: THE exact delay.

    The open system S (inputs ``[w, T_a]``) is discretised exactly for a hold on each input
    and ``T_a[k] = T[k - d]`` (a line of ``d`` sample delays, :func:`close_delay_line`).
    With a first-order (linear-interpolation) hold on ``T_a`` the loop delay is ``d / fs``
    without the half-sample lag a zero-order hold would add; the error against a true
    continuous delay is O(1/fs^2) for smooth signals. The fit uses one first-order hold for
    both inputs; :func:`bikeid_core.models.loop.closed_loop_matrices` a zero-order hold on
    ``w`` (``hold_w="zoh"``). For ``d = 0`` the loop is closed implicitly (``T_a[k] = T[k]``,
    the first-order hold makes it an implicit equation).

    Parameters
    ----------
    ol : OpenLoop
        From :func:`open_loop`.
    fs : float
        Sample rate (Hz).
    d : int
        Delay (samples), >= 0.
    hold : {"foh", "zoh"}
        Inter-sample assumption for T_a (and for w unless ``hold_w`` is given).
    hold_w : {"foh", "zoh"}, optional
        Inter-sample assumption for w; default ``hold``.

    Returns
    -------
    A, Bw, C, D, B1 : ndarray
        ``x[k+1] = A x[k] + Bw w[k] + B1 w[k+1]``, ``y = C x + D w`` with outputs phi,
        delta, applied torque; shapes (N, N), (N, 1), (3, N), (3, 1), (N, 1); ``B1`` is
        zero for a zero-order hold on w.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> ol = open_loop(bike.A(3.0), bike.B(), [0.9, 0.01], [1, 0, 20, 0, 0, 2, -4, 0], 13.6, 0.7)
    >>> exact_delay_torque(ol, 200.0, 6)[0].shape
    (13, 13)
    """
    A_S, B_S = ol.S()
    hold_w = hold if hold_w is None else hold_w
    if hold_w == hold:
        Phi, G0, G1 = discretise(A_S, B_S, 1.0 / fs, hold)
    else:
        Phi, Gw0, Gw1 = discretise(A_S, B_S[:, :1], 1.0 / fs, hold_w)
        _, GT0, GT1 = discretise(A_S, B_S[:, 1:], 1.0 / fs, hold)
        G0, G1 = np.hstack([Gw0, GT0]), np.hstack([Gw1, GT1])
    return close_torque_delay(d, Phi, G0, G1, ol.iT)


def close_torque_delay(d: int, Phi, G0, G1, iT: int, constants: bool = True):
    """Close the discretised S (inputs ``[w, T_a]``) through ``d`` sample delays on the torque.

    ``T_a[k] = T[k - d]``; for ``d = 0`` the loop is closed implicitly. Affine in
    (Phi, G0, G1) for d >= 1; ``constants=False`` gives the derivative assembly.

    Parameters
    ----------
    d : int
        Delay (samples), >= 0.
    Phi, G0, G1 : ndarray
        :func:`discretise` of S, shapes (n, n), (n, 2), (n, 2).
    iT : int
        Index of the state T.
    constants : bool, optional
        Include the constant delay-line entries.

    Returns
    -------
    A, Bw, C, D, B1 : ndarray
        As :func:`exact_delay_torque`.

    Examples
    --------
    >>> A, Bw, C, D, B1 = close_torque_delay(1, np.eye(6) * 0.9, np.ones((6, 2)), np.zeros((6, 2)), 4)
    >>> A.shape, C[2].tolist()
    ((7, 7), [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    """
    n = Phi.shape[0]
    if d == 0:
        # T_a[k] = T[k] (implicit for FOH): (I - G1_T e_T^T) x[k+1] = (Phi + G0_T e_T^T) x[k] + ...
        e_T = np.zeros(n)
        e_T[iT] = 1.0
        Lhs = np.eye(n) - np.outer(G1[:, 1], e_T)
        A = np.linalg.solve(Lhs, Phi + np.outer(G0[:, 1], e_T))
        Bw = np.linalg.solve(Lhs, G0[:, :1])
        B1 = np.linalg.solve(Lhs, G1[:, :1])
        C = np.zeros((3, n))
        C[0, 2] = C[1, 3] = 1.0
        C[2, iT] = 1.0
        return A, Bw, C, np.zeros((3, 1)), B1
    e_T = np.zeros(n)
    e_T[iT] = 1.0
    A, Bw, B1 = close_delay_line(d, Phi, G0, G1, e_T, 0.0, constants=constants)
    C = np.zeros((3, n + d))
    C[0, 2] = C[1, 3] = 1.0
    C[2, n + d - 1] = 1.0
    return A, Bw, C, np.zeros((3, 1)), B1



def growth_rate(Phi, fs: float) -> float:
    """Growth rate ``fs ln max|z|`` (1/s) of the slowest-decaying mode of a discrete system.

    Parameters
    ----------
    Phi : array_like, shape (n, n)
        Discrete state matrix.
    fs : float
        Sample rate (Hz).

    Returns
    -------
    float
        Negative for a stable system, ``-inf`` for a nilpotent one, NaN when ``Phi`` is
        not finite.

    Examples
    --------
    >>> round(growth_rate([[0.5]], 10.0), 4)
    -6.9315
    """
    Phi = np.asarray(Phi, dtype=float)
    if not np.all(np.isfinite(Phi)):
        return float("nan")
    if Phi.size == 0:
        return float("-inf")
    rho = float(np.abs(np.linalg.eigvals(Phi)).max())
    return float(fs * np.log(rho)) if rho > 0 else float("-inf")


def filter_response(Phi, g0, g1, C, D, w, fs: float, dPhi=None, dg0=None, dg1=None, c_sens=None):
    """Exact response of ``x[k+1] = Phi x[k] + g0 w[k] + g1 w[k+1]``, ``y = C x + D w``, ``x[0] = 0``.

    Evaluated as ``y = IFFT( C (zI - Phi)^{-1} (g0 + g1 z) W(z) )`` on an FFT grid long
    enough (record + decay length of the slowest pole) that the circular wrap-around is
    below 1e-13 of the response; ``(zI - Phi)^{-1}`` is applied at all frequencies at once
    through the complex Schur form.

    Parameters
    ----------
    Phi : ndarray, shape (n, n)
    g0, g1 : ndarray, shape (n,)
    C : ndarray, shape (p, n)
    D : ndarray, shape (p, 1)
    w : ndarray, shape (N,)
        Input samples.
    fs : float
        Sample rate (Hz), for the growth rate.
    dPhi : ndarray, shape (m, n, n), optional
        Derivatives of ``Phi`` with respect to m parameters; with ``dg0``, ``dg1``
        (m, n) and the output row ``c_sens`` (n,), the sensitivities of that output are
        returned too (``c_sens`` of shape (q, n): those of q outputs).
    dg0, dg1, c_sens : ndarray, optional
        See ``dPhi``.

    Returns
    -------
    tuple or None
        ``(y (N, p), stable, sigma, S)``: ``sigma`` the growth rate (1/s), ``S`` (N, m) the
        sensitivities ((N, q, m) for a 2-D ``c_sens``; None without ``dPhi``). For an unstable system ``y`` is None (no
        bounded response). None when the decay is too slow for the FFT grid (use
        :func:`filter_recursive`).

    Examples
    --------
    >>> w = np.zeros(60); w[0] = 1.0
    >>> y, stable, sigma, _ = filter_response(np.array([[0.5]]), np.ones(1), np.zeros(1),
    ...                                       np.ones((1, 1)), np.zeros((1, 1)), w, 1.0)
    >>> y[:4].ravel().round(12).tolist(), stable
    ([0.0, 1.0, 0.5, 0.25], True)
    """
    T, Q = scipy.linalg.schur(Phi, output="complex")
    lam = np.diag(T)
    rho = float(np.abs(lam).max()) if lam.size else 0.0
    sigma = fs * np.log(rho) if rho > 0 else -np.inf
    N = w.size
    if not rho < 1.0:
        return None, False, float(sigma), None
    L = 1 if rho == 0 else int(np.ceil(np.log(_DECAY_TOL) / np.log(rho)))
    if L > 4 * N:
        return None
    nfft = scipy.fft.next_fast_len(N + L, real=True)
    W = scipy.fft.rfft(w, nfft)
    W1 = scipy.fft.rfft(w[1:], nfft)          # w[k+1] (zero beyond the record)
    z = np.exp(2j * np.pi * np.arange(W.size) / nfft)
    QH = Q.conj().T
    Xs = _tri_solve_freq(T, np.outer(QH @ g0, W) + np.outer(QH @ g1, W1), z)
    Y = scipy.fft.irfft((C @ Q) @ Xs, nfft, axis=-1)[:, :N].T + w[:, None] * D[:, 0][None, :]
    if dPhi is None:
        return Y, True, float(sigma), None
    m, n = dPhi.shape[0], Q.shape[0]
    F = W.size
    M = QH[None, :, :] @ dPhi @ Q[None, :, :]                    # (m, n, n), Schur coordinates
    Mt = np.ascontiguousarray(M.transpose(1, 0, 2)).reshape(n * m, n)
    R = (Mt @ Xs).reshape(n, m, F)                               # (n, m, F), contiguous
    R += (dg0 @ QH.T).T[:, :, None] * W[None, None, :] + (dg1 @ QH.T).T[:, :, None] * W1[None, None, :]
    Ss = _tri_solve_freq(T, R.reshape(n, m * F), np.tile(z, m))  # (n, m F)
    if np.ndim(c_sens) == 2:                                     # several outputs: (N, q, m)
        q = c_sens.shape[0]
        S = scipy.fft.irfft(((c_sens @ Q) @ Ss).reshape(q, m, F), nfft, axis=-1)[:, :, :N]
        return Y, True, float(sigma), np.ascontiguousarray(S.transpose(2, 0, 1))
    S = scipy.fft.irfft(((c_sens @ Q) @ Ss).reshape(m, F), nfft, axis=-1)[:, :N].T
    return Y, True, float(sigma), S


def filter_recursive(Phi, g0, g1, C, D, w, fs: float, keep_unstable: bool = False):
    """Time-domain response of the system of :func:`filter_response` (any decay rate).

    The complex Schur form ``Phi = Q T Q^H`` turns the recursion into a triangular
    cascade of first-order ``scipy.signal.lfilter`` calls (compiled code, exact).

    Parameters
    ----------
    Phi, g0, g1, C, D, w, fs
        As :func:`filter_response`.
    keep_unstable : bool, optional
        Also filter an unstable system (the response then grows; it is returned as
        computed, inf/NaN included).

    Returns
    -------
    y : ndarray, shape (N, p) or None
        None for an unstable system unless ``keep_unstable``.
    stable : bool
    sigma : float
        Growth rate (1/s).

    Examples
    --------
    >>> y, stable, _ = filter_recursive(np.array([[0.5]]), np.ones(1), np.zeros(1), np.ones((1, 1)),
    ...                                 np.zeros((1, 1)), np.array([1.0, 0, 0, 0]), 1.0)
    >>> y.ravel().round(12).tolist(), stable
    ([0.0, 1.0, 0.5, 0.25], True)
    """
    T, Q = scipy.linalg.schur(Phi, output="complex")
    lam = np.diag(T)
    rho = float(np.abs(lam).max()) if lam.size else 0.0
    sigma = fs * np.log(rho) if rho > 0 else -np.inf
    stable = rho < 1.0
    if not stable and not keep_unstable:
        return None, False, float(sigma)
    QH = Q.conj().T
    H = np.outer(QH @ g0, w)
    if np.any(g1):
        w_next = np.empty_like(w)
        w_next[:-1] = w[1:]
        w_next[-1] = w[-1]
        H += np.outer(QH @ g1, w_next)
    with np.errstate(over="ignore", invalid="ignore"):
        Z = _tri_solve(T, H)
        Y = ((C @ Q) @ Z).real.T + w[:, None] * D[:, 0][None, :]
    return Y, bool(stable), float(sigma)


# --------------------------------------------------------------------- private
def _hold_matrix(A, B, foh):
    n, m = B.shape
    if foh:
        E = np.zeros((n + 2 * m, n + 2 * m))
        E[:n, :n] = A
        E[:n, n:n + m] = B
        E[n:n + m, n + m:] = np.eye(m)
    else:
        E = np.zeros((n + m, n + m))
        E[:n, :n] = A
        E[:n, n:] = B
    return E


def _hold_split(F, n, m, dt, foh):
    if foh:
        G1 = F[:n, n + m:n + 2 * m] / dt
        return F[:n, :n], F[:n, n:n + m] - G1, G1
    return F[:n, :n], F[:n, n:n + m], np.zeros((n, m))


def _tri_solve(T, H):
    """Z with Z[:, k+1] = T Z[:, k] + H[:, k], Z[:, 0] = 0, T upper triangular."""
    n = H.shape[0]
    Z = np.zeros(H.shape, dtype=complex)
    lam = np.diag(T)
    for i in range(n - 1, -1, -1):
        f = H[i]
        if i < n - 1:
            f = f + np.tensordot(T[i, i + 1:], Z[i + 1:], axes=(0, 0))
        Z[i] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[i]], f, axis=-1)
    return Z


def _tri_solve_freq(T, Bz, z):
    """Solve (z I - T) X = Bz for every frequency; T upper triangular (n, n),
    Bz (n, F) and z (F,) (several right-hand sides: stack them along F)."""
    n = T.shape[0]
    X = np.empty_like(Bz)
    for i in range(n - 1, -1, -1):
        acc = Bz[i]
        if i < n - 1:
            acc = acc + T[i, i + 1:] @ X[i + 1:]
        X[i] = acc / (z - T[i, i])
    return X
