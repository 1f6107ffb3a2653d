"""Parametric identification of the rider's feedback gains (thesis section 4-2-2).

The model structure is eq 4-38: the closed loop of the known bicycle
(:class:`bikeid_core.models.whipple.WhippleModel`), the lateral-force map ``H_fw`` and
the rider model of eq 2-19,

.. math:: K(s) = G_{nm}(s)\\,G_\\tau(s)\\,[K_\\phi(s),\\ K_\\delta(s)],
          \\quad K_x(s) = k_{xp} + k_{xi}/s + k_{xd}s + k_{xdd}s^2,

with the eight gains ``theta`` of :data:`bikeid_core.models.rider.GAIN_NAMES` (sign
convention ``u = +K y``: positive ``k_phi_p`` steers into the fall). The
criterion is the output error of eq 4-40: the FIR model's steer response minus
the parametric model's steer response, both driven by the pre-processed
measured force.

Speed comes from the structure: the closed-loop state matrix is affine in the
gains and is built directly (7 states: ``phi_dot, delta_dot, phi, delta, xi,
T, T_dot`` where ``xi`` integrates ``k_phi_i phi + k_delta_i delta`` and
``T, T_dot`` are the neuromuscular-lag states). It is discretised once per
evaluation (zero- or first-order hold, one matrix exponential) and filtered in
compiled code: a complex Schur form turns the state recursion into a
triangular cascade of first-order ``scipy.signal.lfilter`` calls, which is
exact, stable for defective eigenvalues and has no Python time loop.

The time delay ``G_tau`` is either absent (``"none"``), a Pade approximation
(``"pade"``, eq 4-42) or an exact delay of ``round(tau_d*fs)`` samples in
discrete time (``"exact"``).

An unstable candidate closed loop is scored, by definition, as ten times the
error of a model that gives *no* response, inflated by its growth rate:
``e = 10 (1 + sigma) target`` with ``sigma = fs ln(max |z|) >= 0`` (1/s, taken
per second). Its cost is at least 100 times that of a zero model, so a
trust-region step from any sensible stable point into the unstable region is
rejected; the reported VAF of an unstable model is 0 % (no usable response),
which is how Table 4-1 reports its failing reductions.

The last public section holds what the chapter shows beside the thesis: the
known-truth problem (:func:`pulse_train`, :func:`synthetic_problem`,
:func:`best_of_seeds`, :func:`known_truth_table`), the modelling-choice
variants (:func:`fit_modelling_choices`, :func:`choice_table`), Table 4-1
(:func:`sequence_table`, :func:`failing_step_check`), Table 4-2
(:func:`eigenvalue_table`), the delay checks (:func:`delay_analysis`), Fig 4-15
and the observations of section 4-3-2 (:func:`contribution_analysis`,
:func:`observation_checks`) and the results record (:func:`chapter_results`).
VAF is :func:`bikeid_core.ident.fir.vaf` (eq 4-23), re-exported here as ``vaf``.

References
----------
de Lange (2011), thesis eq 2-15..2-19, 2-34, 4-20, 4-23, 4-38..4-43, Table 4-1, 4-2.
Ljung (1987), System Identification, chapter 7.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import time
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.optimize
import scipy.signal
import pandas as pd

from bikeid_core.ident.fir import vaf  # VAF, eq 4-23 (re-exported: fit.vaf is fir.vaf)
from bikeid_core.models import loop as _loop
from bikeid_core.models.rider import GAIN_NAMES, OMEGA_C, TABLE_4_1, ZETA  # TABLE_4_1: thesis reference values only

__all__ = [
    "DELAYS",
    "PENALTY_FACTOR",
    "TABLE_4_1",
    "FitProblem",
    "FitResult",
    "problem_from_run",
    "closed_loop_matrices",
    "closed_loop_poles",
    "simulate",
    "simulate_steer",
    "residual",
    "vaf",
    "fit_gains",
    "jacobian",
    "initial_gains",
    "reduction_sequence",
    "orthogonal_reduction",
    "SELECT_VAF_DROP",
    "select_step",
    "fit_chapter",
    "bench_fit",
    "gain_contributions",
    "impulse_response",
    "delay_margin",
    "single_thread_blas",
    "KNOWN_TRUTH_GAINS",
    "REDUCED_FREE",
    "TABLE_4_2",
    "CHOICE_NAMES",
    "pulse_train",
    "synthetic_problem",
    "best_of_seeds",
    "known_truth_table",
    "modelling_choices",
    "fit_modelling_choices",
    "choice_table",
    "gain_deviation",
    "sequence_table",
    "same_reduction_order",
    "thesis_row_stable",
    "failing_step_check",
    "delay_analysis",
    "eigenvalue_table",
    "contribution_analysis",
    "heading_integral_error",
    "observation_checks",
    "reduction_vaf_curves",
    "reduction_vaf_table",
    "chapter_results",
]

#: Delay models: none, Pade (eq 4-42), exact (integer sample delay, discrete time).
DELAYS = ("none", "pade", "exact")
#: An unstable loop's residual is ``PENALTY_FACTOR (1 + sigma) target``: its cost is at
#: least 100x that of a model with no response (VAF 0 %).
PENALTY_FACTOR = 10.0

_IDX = {name: i for i, name in enumerate(GAIN_NAMES)}


@contextlib.contextmanager
def single_thread_blas():
    """Run the enclosed code with OpenBLAS limited to one thread (restored after).

    The fits do many small matrix operations; on a shared 2-core machine
    OpenBLAS worker threads spinning between calls make them 5-20x slower.
    The thread count is set through the OpenBLAS libraries bundled with numpy
    and scipy (found in ``/proc/self/maps``); where that is not possible this
    is a no-op.

    Examples
    --------
    >>> with single_thread_blas():
    ...     _ = np.ones((3, 3)) @ np.ones(3)
    """
    libs = _openblas_handles()
    old = []
    for get, set_ in libs:
        try:
            old.append(int(get()))
            set_(1)
        except Exception:  # pragma: no cover - defensive
            old.append(None)
    try:
        yield
    finally:
        for (get, set_), n in zip(libs, old):
            if n is not None:
                set_(n)


def _single_threaded(func):
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with single_thread_blas():
            return func(*args, **kwargs)
    return wrapper


_BLAS_HANDLES = None


def _openblas_handles():
    global _BLAS_HANDLES
    if _BLAS_HANDLES is None:
        handles = []
        try:
            paths = {line.split()[-1] for line in open("/proc/self/maps") if "openblas" in line.lower()}
        except OSError:
            paths = set()
        for path in sorted(paths):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            for suffix in ("64_", "", "_"):
                for stem in ("scipy_openblas", "openblas"):
                    s_name, g_name = f"{stem}_set_num_threads{suffix}", f"{stem}_get_num_threads{suffix}"
                    if hasattr(lib, s_name) and hasattr(lib, g_name):
                        set_, get = getattr(lib, s_name), getattr(lib, g_name)
                        set_.argtypes = [ctypes.c_int]
                        get.restype = ctypes.c_int
                        handles.append((get, set_))
                        break
                else:
                    continue
                break
        _BLAS_HANDLES = handles
    return _BLAS_HANDLES


@dataclass(frozen=True, eq=False)
class FitProblem:
    """Everything the output-error criterion of eq 4-40 needs.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle with passive rider (anything with ``A(v)`` (4x4) and ``B()``
        (4x2) for ``x = [phi_dot, delta_dot, phi, delta]``, ``f = [T_phi, T_delta]``).
    v : float
        Forward speed (m/s).
    H_fw : array_like, shape (2,)
        Map from the lateral force w (N) to the generalised forces
        ``[T_phi, T_delta]`` (m), eq 2-24 / 3-1.
    w : array_like, shape (N,)
        Pre-processed measured lateral force (N), sampled at ``fs``.
    target : array_like, shape (N,)
        Steer response of the FIR model to ``w`` (rad): the fit target.
    fs : float
        Sample rate (Hz).
    measured : array_like, shape (N,), optional
        Measured (pre-processed) steer angle (rad), for the second VAF.
    omega_c : float, optional
        Neuromuscular cut-off frequency (rad/s), default ``rider.OMEGA_C``.
    zeta : float, optional
        Neuromuscular damping ratio (-), default ``rider.ZETA``.
    delay : {"none", "pade", "exact"}, optional
        Time-delay model (see module docstring).
    tau_d : float, optional
        Time delay (s), used by ``"pade"`` and ``"exact"``; default 0.03.
    pade_order : int, optional
        Order of the Pade approximation, default 2 (eq 4-42).
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for ``w`` when discretising: first-order
        (linear interpolation, MATLAB ``lsim``'s choice for smooth inputs) or
        zero-order hold.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(200); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(200), 200.0)
    >>> p.n_samples, p.delay
    (200, 'none')
    """

    bike: object
    v: float
    H_fw: np.ndarray
    w: np.ndarray
    target: np.ndarray
    fs: float
    measured: np.ndarray | None = None
    omega_c: float = OMEGA_C
    zeta: float = ZETA
    delay: str = "none"
    tau_d: float = 0.03
    pade_order: int = 2
    hold: str = "foh"

    def __post_init__(self):
        H = np.asarray(self.H_fw, dtype=float).reshape(-1)
        if H.shape != (2,) or not np.all(np.isfinite(H)):
            raise ValueError(f"H_fw must be 2 finite numbers [T_phi/w, T_delta/w] (m), got {self.H_fw!r}")
        w = np.asarray(self.w, dtype=float).reshape(-1)
        target = np.asarray(self.target, dtype=float).reshape(-1)
        if w.size < 2 or target.shape != w.shape:
            raise ValueError(f"w and target must be 1-D of equal length >= 2, got {w.shape} and {target.shape}")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(target))):
            raise ValueError("w and target must be finite (remove NaNs in pre-processing)")
        measured = self.measured
        if measured is not None:
            measured = np.asarray(measured, dtype=float).reshape(-1)
            if measured.shape != w.shape:
                raise ValueError(f"measured must match w in length, got {measured.shape} vs {w.shape}")
        if not (np.isfinite(self.fs) and self.fs > 0):
            raise ValueError(f"fs must be a positive sample rate (Hz), got {self.fs!r}")
        if not (np.isfinite(self.v) and self.v >= 0):
            raise ValueError(f"v must be a forward speed >= 0 (m/s), got {self.v!r}")
        if self.delay not in DELAYS:
            raise ValueError(f"delay must be one of {DELAYS}, got {self.delay!r}")
        if self.hold not in ("foh", "zoh"):
            raise ValueError(f"hold must be 'foh' or 'zoh', got {self.hold!r}")
        if not (np.isfinite(self.tau_d) and self.tau_d >= 0):
            raise ValueError(f"tau_d must be >= 0 (s), got {self.tau_d!r}")
        if not (self.omega_c > 0 and self.zeta > 0):
            raise ValueError(f"omega_c and zeta must be > 0, got {self.omega_c!r}, {self.zeta!r}")
        for name, val in (("H_fw", H), ("w", w), ("target", target), ("measured", measured)):
            if val is not None:
                val.setflags(write=False)
            object.__setattr__(self, name, val)
        object.__setattr__(self, "v", float(self.v))
        object.__setattr__(self, "fs", float(self.fs))

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.w.size)

    @property
    def delay_samples(self) -> int:
        """Exact delay in samples, ``round(tau_d * fs)``."""
        return int(round(self.tau_d * self.fs))

    def with_(self, **changes) -> "FitProblem":
        """Return a copy with some fields changed (e.g. ``delay="pade"``)."""
        return replace(self, **changes)


@dataclass(frozen=True, eq=False)
class FitResult:
    """Outcome of one least-squares fit.

    Attributes
    ----------
    gains : ndarray, shape (8,)
        All eight gains in :data:`GAIN_NAMES` order (0 when fixed).
    free : tuple of str
        Names of the fitted gains.
    cost : float
        ``0.5 * sum(e**2)`` (rad^2) at the optimum (eq D-2).
    vaf_fir : float
        VAF (%, eq 4-23) of the model's steer response against the FIR response.
    vaf_measured : float
        VAF (%) against the measured steer angle (NaN when not given).
    stable : bool
        True when the closed loop is asymptotically stable.
    residual : ndarray, shape (N,)
        ``target - model`` (rad).
    jacobian : ndarray, shape (N, n_free)
        ``d residual / d theta_free`` (central differences) at the optimum.
    nfev : int
        Residual evaluations used by the optimiser.
    time_s : float
        Wall time of the fit (s).
    delay : str
        Delay model of the problem.
    basis : ndarray or None
        For fits in a reduced linear parameterisation ``theta = theta_ref * (T @ beta)``
        (orthogonal reduction), the matrix T (8, k); None for plain gain fits.
    """

    gains: np.ndarray
    free: tuple
    cost: float
    vaf_fir: float
    vaf_measured: float
    stable: bool
    residual: np.ndarray
    jacobian: np.ndarray
    nfev: int
    time_s: float
    delay: str
    basis: np.ndarray | None = field(default=None)

    @property
    def theta(self) -> np.ndarray:
        """Free gains, shape (n_free,)."""
        return np.array([self.gains[_IDX[n]] for n in self.free])

    def gains_dict(self) -> dict:
        """The eight gains as ``{name: value}`` (0.0 for fixed gains)."""
        return {n: float(g) for n, g in zip(GAIN_NAMES, self.gains)}

    def as_step(self) -> dict:
        """JSON-ready reduction step ``{free, gains, vaf_fir, vaf_measured, cost, stable}``."""
        return {
            "free": list(self.free),
            "gains": self.gains_dict(),
            "vaf_fir": float(self.vaf_fir),
            "vaf_measured": float(self.vaf_measured) if np.isfinite(self.vaf_measured) else None,
            "cost": float(self.cost),
            "stable": bool(self.stable),
        }


def problem_from_run(run_id: int = 105, *, delay: str = "none", H_fw="thesis", hold: str = "foh",
                     tau_d: float | None = None, data_dir=None, identified=None,
                     bike=None) -> FitProblem:
    """Build the criterion of eq 4-40 for a measured run.

    Loads the run, pre-processes it (``data.preprocess``, RiderID's
    ``prefilter.m``), identifies the FIR model (``fir.identify_run``) and
    takes the run's own bicycle+rider parameters for the Whipple model.

    Parameters
    ----------
    run_id : int, optional
        UC Davis run number (default 105).
    delay : {"none", "pade", "exact"}, optional
        Time-delay model.
    H_fw : {"thesis", "virtual_power"} or array_like, optional
        ``"thesis"``: eq 3-1 ``loop.H_FW_THESIS`` (Autolev, what RiderID used);
        ``"virtual_power"``: ``external.lateral_force_map(run.parameters)``
        (eq 2-24 at the default rope point); or two numbers (m).
    hold : {"foh", "zoh"}, optional
        Inter-sample assumption for the force.
    tau_d : float, optional
        Delay (s); default ``rider.TAU_D_PRINTED`` (0.03 s, eq 2-18).
    data_dir : path, optional
        Folder of the measured runs (default ``config.data_dir()``).
    identified : fir.RunFIR, optional
        Re-use an FIR identification of this run.
    bike : WhippleModel, optional
        Override the run's own bicycle model.

    Returns
    -------
    FitProblem

    Raises
    ------
    FileNotFoundError
        When the run is not available (see ``bikeid_core.data.runs``).

    Examples
    --------
    >>> p = problem_from_run(105)                       # doctest: +SKIP
    >>> p.n_samples, round(p.v, 2)                      # doctest: +SKIP
    (11747, 3.17)
    """
    from bikeid_core.data import runs as data
    from bikeid_core.models import external
    from bikeid_core.ident import fir
    from bikeid_core.models import loop
    from bikeid_core.models import rider
    from bikeid_core.models import whipple

    run = data.load_run(run_id, data_dir)
    pre = data.preprocess(run)
    if identified is None:
        identified = fir.identify_run(pre)
    if identified.w.size != pre.n_samples:
        raise ValueError(f"identified has {identified.w.size} samples but run {run_id} pre-processes "
                         f"to {pre.n_samples}: pass fir.identify_run(data.preprocess(run))")
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(run.parameters)
    if isinstance(H_fw, str):
        if H_fw == "thesis":
            H = loop.H_FW_THESIS
        elif H_fw == "virtual_power":
            H = external.lateral_force_map(run.parameters)
        else:
            raise ValueError(f"H_fw must be 'thesis', 'virtual_power' or two numbers, got {H_fw!r}")
    else:
        H = H_fw
    return FitProblem(bike=bike, v=pre.mean_speed, H_fw=H, w=identified.w, target=identified.steer_fir,
                      fs=identified.fs, measured=identified.steer, delay=delay,
                      tau_d=rider.TAU_D_PRINTED if tau_d is None else float(tau_d), hold=hold)


# ---------------------------------------------------------------------------
# model
# ---------------------------------------------------------------------------

def closed_loop_matrices(problem: FitProblem, gains, *, _has_int=None) -> tuple:
    """State-space matrices of the closed loop w -> [phi, delta, T_delta_u] (eq 2-34, 4-38).

    Parameters
    ----------
    problem : FitProblem
        Bicycle, speed, ``H_fw``, neuromuscular lag and delay model.
    gains : array_like, shape (8,)
        Rider gains in :data:`GAIN_NAMES` order (SI units, see ``rider.RiderGains``).

    Returns
    -------
    A, B, C, D : ndarray
        For ``delay in ("none", "pade")``: continuous time, ``A`` (n, n) with
        n = 7 (6 when both integral gains are 0, the integrator then being
        unobservable) plus the Pade order, ``B`` (n, 1), ``C`` (3, n), ``D`` (3, 1);
        outputs phi (rad), delta (rad), applied steer torque (N m).
        For ``delay == "exact"``: the discrete-time (dt = 1/fs) matrices of
        the loop with ``round(tau_d fs)`` sample delays, plus a fifth item
        ``B1`` so that ``x[k+1] = A x[k] + B w[k] + B1 w[k+1]`` (first-order
        hold; zero for zero-order hold).

    References
    ----------
    Thesis eq 2-14..2-19, 2-34, 4-38, 4-42.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> A, B, C, D = closed_loop_matrices(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> A.shape, B.shape, C.shape
    ((7, 7), (7, 1), (3, 7))
    """
    k = _check_gains(gains)
    A_S, B_S = _rider_bicycle_plant(problem, k, _has_int)
    n = A_S.shape[0]
    iT = n - 2
    e_T = np.zeros(n)
    e_T[iT] = 1.0
    C_S = np.zeros((3, n))
    C_S[0, 2] = C_S[1, 3] = 1.0
    if problem.delay == "none":
        A = A_S + np.outer(B_S[:, 1], e_T)
        B = B_S[:, :1].copy()
        C = C_S.copy()
        C[2, iT] = 1.0
        return A, B, C, np.zeros((3, 1))
    if problem.delay == "pade":
        Ap, Bp, Cp, Dp = _pade_ss(problem.tau_d, problem.pade_order)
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
    return _exact_delay_discrete(problem, A_S, B_S, iT)


def closed_loop_poles(problem: FitProblem, gains) -> np.ndarray:
    """Closed-loop poles: continuous eigenvalues (1/s), or for ``"exact"`` the
    discrete eigenvalues mapped to ``fs * log(z)`` (1/s).

    Parameters
    ----------
    problem : FitProblem
        The model set-up.
    gains : array_like, shape (8,)
        Rider gains.

    Returns
    -------
    ndarray, complex, shape (n,)
        Sorted by decreasing real part.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> bool(closed_loop_poles(p, np.zeros(8)).real.max() > 0)   # benchmark bike, 3 m/s: weave unstable
    True
    """
    mats = closed_loop_matrices(problem, gains)
    lam = np.linalg.eigvals(mats[0])
    if problem.delay == "exact":
        lam = problem.fs * np.log(lam.astype(complex) + 0j)
    return lam[np.argsort(-lam.real, kind="stable")]


def simulate(problem: FitProblem, gains, w=None) -> tuple[np.ndarray, bool, float]:
    """Simulate the closed loop from rest: outputs [phi, delta, T_delta_u].

    Parameters
    ----------
    problem : FitProblem
        Model set-up; its ``w`` is used unless ``w`` is given.
    gains : array_like, shape (8,)
        Rider gains.
    w : array_like, shape (N,), optional
        Lateral force (N) sampled at ``problem.fs``.

    Returns
    -------
    y : ndarray, shape (N, 3)
        phi (rad), delta (rad), applied steer torque (N m); zeros if unstable.
    stable : bool
        Whether the closed loop is asymptotically stable.
    sigma : float
        Growth rate (1/s) of the most unstable mode, ``fs ln max|z|`` (< 0 when stable).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> y, stable, sigma = simulate(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> y.shape, stable
    ((400, 3), True)
    """
    w = problem.w if w is None else np.asarray(w, dtype=float).reshape(-1)
    Phi, G0, G1, C, D = _discrete(problem, gains)
    out = _fast_filter(Phi, G0, G1, C, D, w, problem.fs)
    if out is None:
        return _filter(Phi, G0, G1, C, D, w, problem.fs)
    return out[:3]


def simulate_steer(problem: FitProblem, gains) -> np.ndarray:
    """Steer-angle response (rad) of the closed loop to ``problem.w``; shape (N,).

    Zeros when the closed loop is unstable (see module docstring).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> simulate_steer(p, [1, 0, 20, 0, 0, 2, -4, 0]).shape
    (400,)
    """
    y, _, _ = simulate(problem, gains)
    return y[:, 1]


def residual(problem: FitProblem, gains) -> np.ndarray:
    """Output error ``e = target - delta_model`` (rad) of eq 4-40, with the
    instability penalty ``e = PENALTY_FACTOR (1 + sigma) target`` for unstable
    loops (sigma: growth rate in 1/s, taken per second); shape (N,).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 2.0, [0.9, 0.01], w, np.ones(400), 200.0)
    >>> bool(np.all(residual(p, np.zeros(8)) >= PENALTY_FACTOR))   # uncontrolled bike at 2 m/s: unstable
    True
    """
    y, stable, sigma = simulate(problem, gains)
    if not stable:
        return problem.target * (PENALTY_FACTOR * (1.0 + max(sigma, 0.0)))
    return problem.target - y[:, 1]


# ---------------------------------------------------------------------------
# fitting
# ---------------------------------------------------------------------------

@_single_threaded
def fit_gains(problem: FitProblem, theta0, free=GAIN_NAMES, *, fixed=None, basis=None,
              beta0=None, max_nfev: int = 400, xtol: float = 1e-10, ftol: float = 1e-12) -> FitResult:
    """Least-squares fit of the rider gains (eq 4-40, 4-41) by trust-region reflective.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    theta0 : array_like
        Starting values: shape (8,) (all gains; the free ones are used) or
        (n_free,). With ``basis``: the reference gains ``theta_ref`` (8,).
    free : sequence of str, optional
        Names of the gains to fit; the others are fixed (to 0 unless ``fixed``).
    fixed : dict, optional
        Values for fixed gains (default 0), e.g. for continuation.
    basis : ndarray, shape (8, k), optional
        Fit ``theta = theta_ref * (basis @ beta)`` (element-wise scaling by the
        reference, i.e. normalised coordinates of eq 4-43) instead of
        individual gains; ``beta`` starts at ``beta0`` or else at the
        least-squares projection of 1.
    beta0 : array_like, shape (k,), optional
        Start of ``beta`` for basis fits.
    max_nfev, xtol, ftol : optional
        Passed to :func:`scipy.optimize.least_squares`.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        For unknown gain names or an unstable starting point (use
        :func:`initial_gains`).

    References
    ----------
    Thesis eq 4-40, 4-41 (``lsqnonlin``, trust region); Ljung (1987) ch. 7.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(600); w[10:30] = 50.0
    >>> p0 = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(600), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=simulate_steer(p0, true))
    >>> r = fit_gains(p, true * 1.2, free=("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"))
    >>> bool(np.allclose(r.gains, true, rtol=1e-4)), round(r.vaf_fir, 3)
    (True, 100.0)
    """
    t0 = time.perf_counter()
    free = _check_free(free)
    base = np.zeros(8)
    if fixed:
        for name, val in fixed.items():
            if name not in _IDX:
                raise ValueError(f"unknown gain {name!r} in fixed; names are {GAIN_NAMES}")
            base[_IDX[name]] = float(val)
    theta0 = np.asarray(theta0, dtype=float).reshape(-1)
    idx = np.array([_IDX[n] for n in free], dtype=int)
    if basis is not None:
        T = np.asarray(basis, dtype=float)
        if T.ndim != 2 or T.shape[0] != 8 or theta0.shape != (8,):
            raise ValueError("basis must have shape (8, k) and theta0 shape (8,) (the reference gains)")
        L = theta0[:, None] * T                      # gains = base + L beta
        x0 = np.linalg.lstsq(T, (theta0 != 0).astype(float), rcond=None)[0] if beta0 is None \
            else np.asarray(beta0, dtype=float)
        names = tuple(f"beta_{i}" for i in range(T.shape[1]))
    else:
        T = None
        L = np.zeros((8, idx.size))
        L[idx, np.arange(idx.size)] = 1.0
        if theta0.shape == (8,):
            x0 = theta0[idx].copy()
        elif theta0.shape == (len(free),):
            x0 = theta0.copy()
        else:
            raise ValueError(f"theta0 must have shape (8,) or ({len(free)},), got {theta0.shape}")
        names = free
    rows = np.flatnonzero(np.any(L != 0.0, axis=1))
    has_int = bool(np.any(L[[1, 5]] != 0.0) or base[1] != 0.0 or base[5] != 0.0)

    def to_gains(x):
        return base + L @ x

    def fun(x):
        return residual(problem, to_gains(x))

    def jac(x):
        S = _steer_sensitivities(problem, to_gains(x), rows, has_int)
        if S is not None:
            return -S @ L[rows]
        return _jacobian(problem, to_gains, x)

    _, stable0, sigma0 = simulate(problem, to_gains(x0))
    if not stable0:
        raise ValueError(
            f"starting gains give an unstable closed loop (growth rate {sigma0:.3g} 1/s); "
            "start from a stabilising point, e.g. bikeid_core.ident.fit.initial_gains(problem, seed)")
    sol = scipy.optimize.least_squares(fun, x0, method="trf", jac=jac, x_scale="jac",
                                       max_nfev=max_nfev, xtol=xtol, ftol=ftol, gtol=1e-15)
    J = jac(sol.x)
    return _result(problem, to_gains(sol.x), names, J, sol.nfev, time.perf_counter() - t0, basis=T)


@_single_threaded
def jacobian(problem: FitProblem, gains, free=GAIN_NAMES) -> np.ndarray:
    """Jacobian ``d e / d theta_free`` of the residual (eq D-9), shape (N, n_free).

    Exact derivative of the discretised model (Frechet derivative of the
    hold-equivalent matrix exponential) for delays "none" and "pade";
    central differences for "exact" or an unstable loop.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    gains : array_like, shape (8,)
        All eight gains (the point of evaluation).
    free : sequence of str, optional
        Gains to differentiate with respect to.

    Returns
    -------
    ndarray, shape (N, n_free)
        rad per gain unit; equals ``-psi`` of eq 4-26.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(300); w[10:30] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(300), 200.0)
    >>> g = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> J = jacobian(p, g, ("k_phi_p", "k_delta_i"))
    >>> J.shape
    (300, 2)
    """
    k = _check_gains(gains)
    free = _check_free(free)
    idx = [_IDX[n] for n in free]
    has_int = bool(k[1] != 0.0 or k[5] != 0.0 or "k_phi_i" in free or "k_delta_i" in free)
    S = _steer_sensitivities(problem, k, idx, has_int)
    if S is not None:
        return -S

    def to_gains(x):
        g = k.copy()
        g[idx] = x
        return g
    return _jacobian(problem, to_gains, k[idx])


@_single_threaded
def initial_gains(problem: FitProblem, seed: int, free=GAIN_NAMES, *, n_candidates: int = 4000,
                  n_evaluate: int = 40, magnitude=(0.1, 300.0), signs=None) -> np.ndarray:
    """Seeded, stability-filtered random search for a starting point (thesis: "random search").

    Draws ``n_candidates`` gain vectors with log-uniform magnitudes in
    ``magnitude`` (scaled per gain type: p x 1, i x 1, d x 0.3, dd x 0.01) and
    signs from ``signs`` (default: ``k_phi_p, k_phi_d > 0`` -- steer into the
    fall, the physical premise of the model -- all others random), keeps the
    ones with a stable closed loop (one batched eigenvalue call), evaluates the
    criterion for up to ``n_evaluate`` of them and returns the best. It never
    looks at published gains.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up (the delay model is respected).
    seed : int
        Seed of ``numpy.random.default_rng``.
    free : sequence of str, optional
        Gains to draw; the others are 0.
    n_candidates : int, optional
        Number of random draws.
    n_evaluate : int, optional
        Number of stable candidates whose criterion is evaluated.
    magnitude : (float, float), optional
        Log-uniform range of the gain magnitudes before per-type scaling.
    signs : dict, optional
        ``{name: +1 | -1 | 0}`` (0: random sign).

    Returns
    -------
    ndarray, shape (8,)

    Raises
    ------
    ValueError
        When no candidate stabilises the loop.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> free = ("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d")
    >>> g = initial_gains(p, seed=1, free=free, n_candidates=1000, n_evaluate=5)
    >>> bool(closed_loop_poles(p, g).real.max() < 0)
    True
    """
    free = _check_free(free)
    rng = np.random.default_rng(seed)
    sgn = {"k_phi_p": 1, "k_phi_d": 1}
    if signs:
        sgn.update(signs)
    scale = {"p": 1.0, "i": 1.0, "d": 0.3, "dd": 0.01}
    lo, hi = np.log(magnitude[0]), np.log(magnitude[1])
    G = np.zeros((n_candidates, 8))
    for name in free:
        kind = name.rsplit("_", 1)[1]
        mag = np.exp(rng.uniform(lo, hi, n_candidates)) * scale[kind]
        s = sgn.get(name, 0)
        sign = np.full(n_candidates, float(s)) if s else rng.choice([-1.0, 1.0], n_candidates)
        G[:, _IDX[name]] = sign * mag
    # batch stability screen on the continuous (delay-free or Pade) closed loop
    screen = problem if problem.delay != "exact" else problem.with_(delay="pade")
    has_int = ("k_phi_i" in free) or ("k_delta_i" in free)
    idx = [_IDX[n] for n in free]
    A0 = closed_loop_matrices(screen, np.zeros(8), _has_int=has_int)[0]
    dA = np.stack([closed_loop_matrices(screen, np.eye(8)[i], _has_int=has_int)[0] - A0 for i in idx])
    A = A0[None] + np.tensordot(G[:, idx], dA, axes=(1, 0))      # affine in the gains
    lam = np.linalg.eigvals(A)
    ok = np.flatnonzero(lam.real.max(axis=1) < -1e-3)
    if ok.size == 0:
        raise ValueError(
            f"none of {n_candidates} random gain vectors over {free} stabilises the closed loop; "
            "increase n_candidates or widen magnitude")
    best, best_cost = None, np.inf
    for i in ok[:n_evaluate]:
        r = residual(problem, G[i])
        c = float(r @ r)
        if c < best_cost:
            best, best_cost = G[i], c
    return best.copy()


@_single_threaded
def reduction_sequence(problem: FitProblem, first: FitResult, *, vaf_floor: float = 50.0,
                       n_restarts: int = 3, seed: int = 0, warm=None) -> list[FitResult]:
    """Greedy parameter reduction of section 4-2-2 ("Parameter reduction").

    Repeatedly drops the free gain with the largest normalised variance
    (eq 4-43: ``P_ii / theta_i^2``, from the Jacobian covariance of eq 4-24 /
    D-20), refits the others and stops after the first step whose VAF against
    the FIR response falls below ``vaf_floor`` (that failing step is kept, as
    in Table 4-1).

    Each refit starts from the previous optimum with the dropped gain set to
    zero; if that loop is unstable, a continuation shrinks the dropped gain to
    zero in halves (refitting at each stage), and if that also fails, seeded
    stability-filtered random starts (:func:`initial_gains`) are tried. A step
    for which no stable model is found is reported with VAF 0 % and
    ``stable=False``.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    first : FitResult
        The fit with all gains of interest free (start of the sequence).
    vaf_floor : float, optional
        VAF (%) below which the sequence stops.
    n_restarts : int, optional
        Random restarts when continuation fails.
    seed : int, optional
        Seed for the random restarts.
    warm : list of FitResult, optional
        Fits of a related problem (e.g. the Pade sequence when reducing the
        exact-delay model); a step whose free set matches one of them starts
        from its gains when that start is stable (the dropped gain is still
        chosen from this problem's covariance).

    Returns
    -------
    list of FitResult
        ``first`` followed by one result per reduction step.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(600); w[10:30] = 50.0
    >>> p0 = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(600), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=simulate_steer(p0, true))
    >>> r = fit_gains(p, true * 1.1, free=("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"))
    >>> seq = reduction_sequence(p, r)
    >>> [len(s.free) for s in seq][0], seq[-1].vaf_fir < 50 or len(seq[-1].free) == 1
    (4, True)
    """
    from bikeid_core.ident.uncertainty import covariance_jacobian, normalised_covariance

    seq = [first]
    current = first
    while len(current.free) > 1 and current.vaf_fir >= vaf_floor and current.stable:
        P = covariance_jacobian(current.residual, current.jacobian)
        Pn = normalised_covariance(P, current.theta)
        drop = current.free[int(np.argmax(np.diag(Pn)))]
        free = tuple(n for n in current.free if n != drop)
        nxt = None
        for cand in (warm or []):
            if cand.free == free and cand.stable and simulate(problem, cand.gains)[1]:
                nxt = fit_gains(problem, cand.gains, free)
                break
        if nxt is None:
            nxt = _refit_without(problem, current, drop, free, n_restarts, seed)
        seq.append(nxt)
        current = nxt
    return seq


@_single_threaded
def orthogonal_reduction(problem: FitProblem, first: FitResult, *, vaf_floor: float = 50.0,
                         min_params: int = 1) -> list[dict]:
    """Reduction in the eigenvector basis of the normalised covariance (thesis 4-3-2, 7-3, 8-2).

    In normalised coordinates ``theta_n = theta / theta_hat`` (eq 4-43) the
    model is parameterised as ``theta_n = T beta`` with orthonormal columns T
    (initially the identity over the free gains). At each step the normalised
    covariance of ``beta`` is diagonalised, the worst-determined eigen-direction
    (largest eigenvalue) is removed from T, and the remaining coordinates are
    refitted. Unlike the greedy sequence no gain is set to zero: the model
    loses one *combination* of gains per step.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    first : FitResult
        Full fit (all gains of interest free), the reference ``theta_hat``.
    vaf_floor : float, optional
        Stop after the first step below this VAF (%).
    min_params : int, optional
        Smallest number of coordinates to reach.

    Returns
    -------
    list of dict
        Per step: ``n_params``, ``gains`` (8,), ``vaf_fir``, ``vaf_measured``,
        ``cost``, ``stable``, ``removed_direction`` (8,) (None for the first).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(600); w[10:30] = 50.0
    >>> p0 = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(600), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> p = p0.with_(target=simulate_steer(p0, true))
    >>> r = fit_gains(p, true * 1.1, free=("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"))
    >>> steps = orthogonal_reduction(p, r, min_params=3)
    >>> [s["n_params"] for s in steps]
    [4, 3]
    """
    from bikeid_core.ident.uncertainty import covariance_jacobian

    ref = first.gains.copy()
    idx = [_IDX[n] for n in first.free]
    T = np.zeros((8, len(idx)))
    T[idx, np.arange(len(idx))] = 1.0
    steps = [_ortho_step(first, None, len(idx))]
    current = first
    while T.shape[1] > min_params and current.stable and current.vaf_fir >= vaf_floor:
        # Jacobian w.r.t. beta: J_beta = J_theta_free @ d theta_free / d beta
        if current.basis is None:
            J = current.jacobian * ref[idx][None, :]   # d e / d theta_n
            Jb = J @ T[idx, :]
        else:
            Jb = current.jacobian
        P = covariance_jacobian(current.residual, Jb)
        lam, V = np.linalg.eigh(P)
        u = V[:, -1]
        T_new = T @ V[:, :-1]
        removed = T @ u
        theta_n = np.divide(current.gains, ref, out=np.zeros(8), where=ref != 0)
        try:
            nxt = fit_gains(problem, ref, basis=T_new, beta0=T_new.T @ theta_n)
        except ValueError:
            nxt = None
        if nxt is None:
            steps.append({"n_params": T_new.shape[1], "gains": np.zeros(8), "vaf_fir": 0.0,
                          "vaf_measured": 0.0, "cost": float("nan"), "stable": False,
                          "removed_direction": removed})
            break
        steps.append(_ortho_step(nxt, removed, T_new.shape[1]))
        T = T_new
        current = nxt
    return steps


#: Selection rule for the "selected" reduced model: the smallest model whose VAF
#: (against the FIR response) is within this many points of the full model's.
SELECT_VAF_DROP = 5.0


def select_step(sequence, max_drop: float = SELECT_VAF_DROP) -> int:
    """Index of the selected reduced model in a reduction sequence.

    The last step (fewest gains) whose ``vaf_fir`` lies within ``max_drop``
    points of the first step's and whose closed loop is stable -- written
    down before looking at Table 4-1's marks.

    Parameters
    ----------
    sequence : list of FitResult or list of dict
        A reduction sequence (results or their ``as_step()`` dicts).
    max_drop : float, optional
        Allowed VAF drop (percentage points).

    Returns
    -------
    int

    Examples
    --------
    >>> select_step([{"vaf_fir": 97.5, "stable": True}, {"vaf_fir": 94.2, "stable": True},
    ...              {"vaf_fir": 60.0, "stable": True}])
    1
    """
    def get(s, key):
        return s[key] if isinstance(s, dict) else getattr(s, key)
    v0 = get(sequence[0], "vaf_fir")
    best = 0
    for i, s in enumerate(sequence):
        if get(s, "stable") and get(s, "vaf_fir") >= v0 - max_drop:
            best = i
    return best


@_single_threaded
def seeded_full_fits(problem: FitProblem, seeds=(0, 1, 2)) -> list[FitResult]:
    """Full eight-gain fits, one from each seeded random start of :func:`initial_gains`.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    seeds : sequence of int, optional
        Seeds of the random initialisation (never the published gains).

    Returns
    -------
    list of FitResult
        One fit per seed, in the order of ``seeds``.
    """
    return [fit_gains(problem, initial_gains(problem, seed)) for seed in seeds]


def identify_reduced(problem: FitProblem, *, seeds=(0, 1, 2)) -> tuple[list[FitResult], int]:
    """The chapter's delay-free identification in one call: best seeded full fit, greedy
    reduction (:func:`reduction_sequence`) and the selected step (:func:`select_step`).

    Used by the experiment-design chapter, which needs the selected reduced model
    without the delay variants and the bootstrap of :func:`fit_chapter`.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    seeds : sequence of int, optional
        Seeds of the random initialisation.

    Returns
    -------
    sequence : list of FitResult
        The reduction sequence (full model first).
    selected : int
        Index of the selected model in ``sequence``.
    """
    best = min(seeded_full_fits(problem, seeds), key=lambda r: r.cost)
    sequence = reduction_sequence(problem, best)
    return sequence, select_step(sequence)


def fit_chapter(problem: FitProblem, *, seeds=(0, 1, 2), n_boot: int = 20,
                block_length: int = 400, boot_seed: int = 2011) -> dict:
    """Everything the parametric-fitting chapter shows for one run.

    1. Delay-free full fits from the seeded random starts of
       :func:`initial_gains` (one per seed); the best starts the sequence.
    2. Greedy reduction sequences (:func:`reduction_sequence`) for the
       delay-free model, the Pade model (eq 4-42) and the exact delay; the
       Pade full fit starts from the delay-free optimum, the exact-delay fits
       from the Pade fits with the same free gains.
    3. The orthogonalised reduction (:func:`orthogonal_reduction`) of the
       delay-free full model.
    4. Remnant block bootstrap (:func:`bikeid_core.ident.uncertainty.block_bootstrap`)
       of the full and the selected delay-free models.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion (``delay="none"``); the other delay models are
        derived with ``problem.with_``.
    seeds : sequence of int, optional
        Seeds of the random initialisation.
    n_boot : int, optional
        Bootstrap replicates (0 to skip).
    block_length : int, optional
        Bootstrap block length (samples).
    boot_seed : int, optional
        Seed of the bootstrap.

    Returns
    -------
    dict
        ``seed_fits`` (list of FitResult), ``sequences`` (dict of lists of
        FitResult: ``tau0``, ``pade``, ``exact_delay``), ``selected`` (dict of
        indices), ``orthogonal`` (list of dict), ``bootstrap`` (dict or None),
        ``timings`` (dict of seconds).

    Examples
    --------
    >>> out = fit_chapter(problem_from_run(105))   # doctest: +SKIP
    """
    from bikeid_core.ident.uncertainty import block_bootstrap

    if problem.delay != "none":
        raise ValueError("fit_chapter expects the delay-free problem (delay='none')")
    timings = {}
    t = time.perf_counter()
    seed_fits = seeded_full_fits(problem, seeds)
    timings["seed_fits"] = time.perf_counter() - t
    best = min(seed_fits, key=lambda r: r.cost)
    seqs = {}
    t = time.perf_counter()
    seqs["tau0"] = reduction_sequence(problem, best)
    timings["tau0"] = time.perf_counter() - t
    prev, warm = best, None
    for key, delay in (("pade", "pade"), ("exact_delay", "exact")):
        t = time.perf_counter()
        p_delay = problem.with_(delay=delay)
        try:
            full = fit_gains(p_delay, prev.gains)
        except ValueError:
            full = fit_gains(p_delay, initial_gains(p_delay, seeds[0]))
        seqs[key] = reduction_sequence(p_delay, full, warm=warm)
        prev, warm = full, seqs[key]
        timings[key] = time.perf_counter() - t
    selected = {k: select_step(v) for k, v in seqs.items()}
    t = time.perf_counter()
    ortho = orthogonal_reduction(problem, best, min_params=max(1, len(seqs["tau0"][-1].free)))
    timings["orthogonal"] = time.perf_counter() - t
    boot = None
    if n_boot:
        t = time.perf_counter()
        v = problem.measured - problem.target
        boot = block_bootstrap(problem, {"full": best, "selected": seqs["tau0"][selected["tau0"]]},
                               v, n_boot=n_boot, block_length=block_length, seed=boot_seed)
        timings["bootstrap"] = time.perf_counter() - t
    timings["total"] = float(sum(timings.values()))
    return {"seed_fits": seed_fits, "sequences": seqs, "selected": selected,
            "orthogonal": ortho, "bootstrap": boot, "timings": timings}


def bench_fit(run_id: int = 105, n_boot: int = 20, print_result: bool = True) -> dict:
    """Time the whole chapter computation for a run and print the fit times.

    Parameters
    ----------
    run_id : int, optional
        Run to fit (needs the measured data).
    n_boot : int, optional
        Bootstrap replicates.
    print_result : bool, optional
        Print the timings.

    Returns
    -------
    dict
        Seconds per stage and ``total``.

    Examples
    --------
    >>> bench_fit()        # doctest: +SKIP
    """
    t = time.perf_counter()
    problem = problem_from_run(run_id)
    t_load = time.perf_counter() - t
    out = fit_chapter(problem, n_boot=n_boot)
    timings = dict(out["timings"], load=t_load)
    n_fits = len(out["seed_fits"]) + sum(len(s) for s in out["sequences"].values())
    if print_result:
        for key, val in timings.items():
            print(f"{key:>12s}: {val:6.2f} s")
        print(f"{'fits':>12s}: {n_fits} (+ {n_boot} x 2 bootstrap refits)")
    timings["n_fits"] = n_fits
    return timings


# ---------------------------------------------------------------------------
# analysis helpers
# ---------------------------------------------------------------------------

def impulse_response(problem: FitProblem, gains, n: int) -> np.ndarray:
    """Closed-loop response to a unit impulse of w (1 N s): shape (n, 3).

    The impulse is one sample of height ``fs`` (N, area 1 N s) held for one
    sample (zero-order hold), so the result is in rad/(N s) (and N m/(N s)),
    the units of the FIR coefficients of ``bikeid_core.ident.fir``.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (``fs``, delay model).
    gains : array_like, shape (8,)
        Rider gains.
    n : int
        Number of samples.

    Returns
    -------
    ndarray, shape (n, 3)
        phi, delta (rad/(N s)) and applied steer torque (N m/(N s)); zeros if unstable.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> impulse_response(p, [1, 0, 20, 0, 0, 2, -4, 0], 300).shape
    (300, 3)
    """
    w = np.zeros(int(n))
    w[0] = problem.fs
    y, stable, _ = simulate(problem.with_(hold="zoh"), gains, w)
    return y


@_single_threaded
def gain_contributions(problem: FitProblem, gains, w=None) -> dict:
    """Split the applied steer torque into each gain's contribution (Fig 4-15).

    ``T_delta_u = G_nm G_tau (sum_i k_i s_i)`` with ``s_i`` one of phi,
    int phi, phi_dot, phi_ddot, delta, ...; by linearity each ``k_i s_i`` is
    passed through the same lag (and delay), so the contributions add up to the
    torque.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (``delay`` "none" or "pade").
    gains : array_like, shape (8,)
        Rider gains.
    w : array_like, shape (N,), optional
        Force (N); default ``problem.w``.

    Returns
    -------
    dict
        ``{name: ndarray (N,)}`` for the non-zero gains (N m), plus ``"total"``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(400); w[10:20] = 50.0
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(400), 200.0)
    >>> c = gain_contributions(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> parts = sum(v for k, v in c.items() if k != "total")
    >>> bool(np.allclose(parts, c["total"], atol=1e-9))
    True
    """
    if problem.delay == "exact":
        raise ValueError("gain_contributions supports delay 'none' or 'pade'")
    k = _check_gains(gains)
    w = problem.w if w is None else np.asarray(w, dtype=float).reshape(-1)
    A, B, C, D = closed_loop_matrices(problem, k)
    n = A.shape[0]
    A_b = problem.bike.A(problem.v)
    Bb = problem.bike.B()
    bw = Bb @ problem.H_fw
    bu = Bb[:, 1]
    cT = C[2]                      # applied torque in closed-loop states
    # rider signals s = Cs x + Ds w, in GAIN_NAMES order, with int phi / int delta
    # as two extra integrator states (indices n, n + 1)
    m = n + 2
    Cs = np.zeros((8, m))
    Ds = np.zeros(8)
    Cs[0, 2] = 1.0                 # phi
    Cs[1, n] = 1.0                 # int phi
    Cs[2, 0] = 1.0                 # phi_dot
    Cs[3, :4] = A_b[0]             # phi_ddot
    Cs[3, :n] += bu[0] * cT
    Ds[3] = bw[0]
    Cs[4, 3] = 1.0                 # delta
    Cs[5, n + 1] = 1.0             # int delta
    Cs[6, 1] = 1.0                 # delta_dot
    Cs[7, :4] = A_b[1]             # delta_ddot
    Cs[7, :n] += bu[1] * cT
    Ds[7] = bw[1]
    Al, Bl, Cl, _ = _lag_ss(problem)
    nl = Al.shape[0]
    active = [i for i in range(8) if k[i] != 0.0]
    M = m + nl * len(active)
    Aa = np.zeros((M, M))
    Ba = np.zeros((M, 1))
    Aa[:n, :n] = A
    Ba[:n] = B
    Aa[n, 2] = 1.0
    Aa[n + 1, 3] = 1.0
    Ca = np.zeros((len(active) + 1, M))
    for j, i in enumerate(active):
        sl = slice(m + nl * j, m + nl * (j + 1))
        Aa[sl, sl] = Al
        Aa[sl, :m] += k[i] * np.outer(Bl[:, 0], Cs[i])
        Ba[sl, 0] += k[i] * Bl[:, 0] * Ds[i]
        Ca[j, sl] = Cl[0]
    Ca[-1, :n] = cT
    Phi, G0, G1 = _discretise(Aa, Ba, 1.0 / problem.fs, problem.hold)
    y, stable, _ = _filter(Phi, G0[:, 0], G1[:, 0], Ca, np.zeros((Ca.shape[0], 1)), w, problem.fs,
                           keep_unstable=True)
    out = {GAIN_NAMES[i]: y[:, j] for j, i in enumerate(active)}
    out["total"] = y[:, -1]
    return out


def delay_margin(problem: FitProblem, gains, omega=None) -> dict:
    """Phase margin and delay margin of the rider loop at the steer-torque input.

    The loop is broken at the applied steer torque (delay-free model):
    ``L(s) = K(s) P_yu(s)``. For a stable closed loop, any pure delay smaller
    than ``tau_max = PM / omega_gc`` keeps it stable (for the crossing with the
    smallest such ratio).

    Parameters
    ----------
    problem : FitProblem
        Model set-up (delay ignored).
    gains : array_like, shape (8,)
        Rider gains.
    omega : array_like, optional
        Frequency grid (rad/s); default ``logspace(-2, 3, 20000)``.

    Returns
    -------
    dict
        ``{"omega_gc": [rad/s], "phase_margin_deg": [...], "delay_margin_s": float}``.

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> p = FitProblem(bike, 3.0, [0.9, 0.01], np.zeros(10), np.zeros(10), 200.0)
    >>> dm = delay_margin(p, [1, 0, 20, 0, 0, 2, -4, 0])
    >>> dm["delay_margin_s"] > 0
    True
    """
    k = _check_gains(gains)
    prob = problem.with_(delay="none")
    A_S, B_S = _rider_bicycle_plant(prob, k)
    n = A_S.shape[0]
    iT = n - 2
    omega = np.logspace(-2, 3, 20000) if omega is None else np.asarray(omega, dtype=float)
    # open loop from T_a (input 1) to T (state iT): L = e_T (sI - A_S)^-1 b_T ; u = +K y => positive feedback
    I = np.eye(n)
    L = np.array([np.linalg.solve(1j * wk * I - A_S, B_S[:, 1])[iT] for wk in omega])
    mag = np.abs(L)
    cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0)
    # positive feedback: return difference 1 - L; critical point L = +1, phase margin from angle(L)
    pm, wgc, dms = [], [], []
    for c in cross:
        f = (1.0 - mag[c]) / (mag[c + 1] - mag[c])
        wc = omega[c] + f * (omega[c + 1] - omega[c])
        Lc = L[c] + f * (L[c + 1] - L[c])
        phase = np.angle(Lc)                     # distance from the critical angle 0
        margin = abs(phase)
        # a delay adds phase lag -omega tau; the critical angle is reached when omega tau = margin
        # in the direction of the lag: positive phase needs tau = phase/omega, negative: (2pi+phase)/omega
        lag_needed = phase if phase > 0 else 2 * np.pi + phase
        pm.append(np.degrees(margin))
        wgc.append(wc)
        dms.append(lag_needed / wc)
    return {"omega_gc": wgc, "phase_margin_deg": pm,
            "delay_margin_s": float(min(dms)) if dms else float("inf")}



# ---------------------------------------------------------------------------
# chapter analyses: known-truth problems, Table 4-1/4-2 comparisons, checks
# ---------------------------------------------------------------------------

#: Gains of the known-truth problem of chapter 4 and Appendix D (a stabilising
#: delay-free four-gain rider for the benchmark bicycle at 3 m/s), GAIN_NAMES order.
KNOWN_TRUTH_GAINS = np.array([10.0, 0.0, 25.0, 0.0, 0.0, 10.0, -6.0, 0.0])
#: The four gains of the thesis's selected delay-free model (Table 4-1, step 4).
REDUCED_FREE = ("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d")
#: Thesis Table 4-2: closed-loop eigenvalues (1/s) of the selected delay-free model of run 105.
TABLE_4_2 = _loop.TABLE_4_2["3.2"]
#: Names of the modelling-choice variants of :func:`fit_modelling_choices` (the first is the
#: choice the book uses).
CHOICE_NAMES = ("H_fw eq 3-1, ζ = 1/√2, FOH (used)", "H_fw virtual power (eq 2-24)",
                "ζ = √2 (printed eq 2-17)", "zero-order hold")


def pulse_train(n: int = 4000, seed: int = 7, starts=range(200, 3500, 450), width: int = 30,
                amplitude: float = 250.0) -> np.ndarray:
    """Synthetic lateral-force record: Hann-shaped pulses of random height.

    The force of the known-truth problems of chapter 4 and Appendix D: one pulse of
    ``width`` samples at each index of ``starts``, its height drawn uniformly from
    ``[-amplitude, amplitude]`` N with ``numpy.random.default_rng(seed)``, zero elsewhere.

    Parameters
    ----------
    n : int, optional
        Number of samples (4000 = 20 s at 200 Hz).
    seed : int, optional
        Seed of the pulse heights.
    starts : iterable of int, optional
        First sample of each pulse.
    width : int, optional
        Pulse length (samples).
    amplitude : float, optional
        Largest pulse height (N).

    Returns
    -------
    ndarray, shape (n,)
        Force (N).

    Examples
    --------
    >>> w = pulse_train()
    >>> w.shape, int(np.count_nonzero(w[:200]))
    ((4000,), 0)
    """
    rng = np.random.default_rng(seed)
    w = np.zeros(int(n))
    for start in starts:
        w[start:start + width] = rng.uniform(-amplitude, amplitude) * np.hanning(width)
    return w


def synthetic_problem(true_gains=KNOWN_TRUTH_GAINS, *, noise_level: float = 0.1, noise: str = "lowpass",
                      noise_seed: int = 11, bike=None, v: float = 3.0, w=None, fs: float = 200.0,
                      H_fw=None, f_noise: float = 2.0) -> FitProblem:
    """A known-truth criterion: the steer response of known gains plus seeded noise.

    The delay-free closed loop (benchmark bicycle by default, ``H_fw`` of eq 3-1) with
    ``true_gains`` is driven by ``w`` (default :func:`pulse_train`); noise is added to its
    steer response, which becomes both the target and the "measured" signal.

    Parameters
    ----------
    true_gains : array_like, shape (8,), optional
        The known answer (GAIN_NAMES order; units of :class:`bikeid_core.models.rider.RiderGains`).
    noise_level : float, optional
        Noise scale as a fraction of the RMS (std) of the noise-free steer response.
    noise : {"lowpass", "white"}, optional
        ``"lowpass"``: Gaussian noise through a 2nd-order Butterworth low-pass at ``f_noise``
        Hz, normalised to unit std, times ``noise_level * std(clean)`` (coloured, like a
        remnant); ``"white"``: ``noise_level * std(clean)`` times standard-normal draws.
    noise_seed : int, optional
        Seed of ``numpy.random.default_rng`` for the noise.
    bike : WhippleModel, optional
        Default: the Meijaard (2007) benchmark bicycle.
    v : float, optional
        Forward speed (m/s).
    w : array_like, shape (N,), optional
        Force (N); default :func:`pulse_train`.
    fs : float, optional
        Sample rate (Hz).
    H_fw : array_like, shape (2,), optional
        Force map (m); default ``loop.H_FW_THESIS`` (eq 3-1).
    f_noise : float, optional
        Cut-off of the low-pass noise filter (Hz).

    Returns
    -------
    FitProblem
        With ``target = measured =`` noisy steer response (rad).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0)
    >>> p.n_samples, bool(np.allclose(p.target, simulate_steer(p, KNOWN_TRUTH_GAINS)))
    (4000, True)
    """
    from bikeid_core.models import loop
    from bikeid_core.models import whipple

    if noise not in ("lowpass", "white"):
        raise ValueError(f"noise must be 'lowpass' or 'white', got {noise!r}")
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    w = pulse_train() if w is None else np.asarray(w, dtype=float)
    p = FitProblem(bike, v, loop.H_FW_THESIS if H_fw is None else H_fw, w, np.zeros(w.size), fs)
    clean = simulate_steer(p, true_gains)
    rng = np.random.default_rng(noise_seed)
    if noise == "white":
        noisy = clean + noise_level * clean.std() * rng.standard_normal(clean.size)
    else:
        b_n, a_n = scipy.signal.butter(2, f_noise / (fs / 2))
        v_n = scipy.signal.lfilter(b_n, a_n, rng.standard_normal(clean.size))
        noisy = clean + noise_level * clean.std() * v_n / v_n.std()
    return p.with_(target=noisy, measured=noisy)


def best_of_seeds(problem: FitProblem, free=GAIN_NAMES, seeds=(0, 1, 2),
                  **initial_kwargs) -> tuple[FitResult, list[FitResult]]:
    """Fit from several seeded random starts (:func:`initial_gains`) and keep the best.

    Parameters
    ----------
    problem : FitProblem
        Criterion set-up.
    free : sequence of str, optional
        Gains to fit (the others are 0).
    seeds : sequence of int, optional
        Seeds of the random starts.
    **initial_kwargs
        Passed to :func:`initial_gains` (e.g. ``n_candidates``, ``n_evaluate``).

    Returns
    -------
    best : FitResult
        The fit with the lowest cost.
    fits : list of FitResult
        One fit per seed, in the order of ``seeds``.

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(600, starts=(10,)))
    >>> best, fits = best_of_seeds(p, REDUCED_FREE, seeds=(1,), n_candidates=1000, n_evaluate=3)
    >>> len(fits), bool(best.vaf_fir > 99.9)
    (1, True)
    """
    fits = [fit_gains(problem, initial_gains(problem, seed=s, free=free, **initial_kwargs), free)
            for s in seeds]
    return min(fits, key=lambda r: r.cost), fits


def known_truth_table(result: FitResult, true_gains=KNOWN_TRUTH_GAINS) -> pd.DataFrame:
    """Fitted versus true gains of a known-truth problem, with errors in Jacobian SE.

    Parameters
    ----------
    result : FitResult
        The fit (its free gains are tabulated).
    true_gains : array_like, shape (8,), optional
        The known answer.

    Returns
    -------
    pandas.DataFrame
        Index: the free gains; columns ``true``, ``fitted``, ``rel. error (%)`` and
        ``error / Jacobian SE`` (error over the standard error of eq 4-24 / D-20, from
        :func:`bikeid_core.ident.uncertainty.covariance_jacobian`).

    Examples
    --------
    >>> p = synthetic_problem(w=pulse_train(600, starts=(10,)))
    >>> r = fit_gains(p, KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> list(known_truth_table(r).columns)
    ['true', 'fitted', 'rel. error (%)', 'error / Jacobian SE']
    """
    from bikeid_core.ident import uncertainty

    true_gains = _check_gains(true_gains)
    idx = [_IDX[n] for n in result.free]
    P = uncertainty.covariance_jacobian(result.residual, result.jacobian)
    return pd.DataFrame({"true": true_gains[idx], "fitted": result.gains[idx],
                         "rel. error (%)": 100 * (result.gains[idx] / true_gains[idx] - 1),
                         "error / Jacobian SE": (result.gains[idx] - true_gains[idx])
                         / uncertainty.standard_errors(P)},
                        index=result.free)


def modelling_choices(problem: FitProblem, H_fw_alternative) -> dict:
    """The modelling-choice variants of the chapter-4 criterion, keyed by :data:`CHOICE_NAMES`.

    Three choices the thesis text leaves open: ``H_fw`` (eq 3-1 or eq 2-24), ``zeta``
    (``1/sqrt 2`` of the code or ``sqrt 2`` printed in eq 2-17) and the hold (first- or
    zero-order). The first variant is ``problem`` itself.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used (eq 3-1, ``rider.ZETA``, first-order hold).
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m), e.g. ``external.lateral_force_map(run.parameters)``.

    Returns
    -------
    dict of str -> FitProblem

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> v = modelling_choices(p, [0.9, 0.02])
    >>> v[CHOICE_NAMES[0]] is p, v[CHOICE_NAMES[3]].hold
    (True, 'zoh')
    """
    from bikeid_core.models import rider

    return {CHOICE_NAMES[0]: problem,
            CHOICE_NAMES[1]: problem.with_(H_fw=np.asarray(H_fw_alternative, dtype=float)),
            CHOICE_NAMES[2]: problem.with_(zeta=rider.ZETA_PRINTED),
            CHOICE_NAMES[3]: problem.with_(hold="zoh")}


def fit_modelling_choices(problem: FitProblem, full: FitResult, H_fw_alternative) -> dict:
    """Full eight-gain fits of every variant of :func:`modelling_choices`.

    Each variant is warm-started from ``full`` (the optimum of ``problem``, which is
    returned unchanged for the first variant); when that start is unstable for a
    variant, from the seed-0 random start of :func:`initial_gains`.

    Parameters
    ----------
    problem : FitProblem
        The criterion as used.
    full : FitResult
        Its full eight-gain optimum.
    H_fw_alternative : array_like, shape (2,)
        The alternative force map (m).

    Returns
    -------
    dict of str -> FitResult
        Keyed by :data:`CHOICE_NAMES`.

    Examples
    --------
    >>> fits = fit_modelling_choices(problem, full, H_vp)   # doctest: +SKIP
    """
    out = {}
    for name, pv in modelling_choices(problem, H_fw_alternative).items():
        try:
            out[name] = full if pv is problem else fit_gains(pv, full.gains)
        except ValueError:
            out[name] = fit_gains(pv, initial_gains(pv, 0))
    return out


def choice_table(fits: dict, thesis=None) -> pd.DataFrame:
    """Table 4-1's full model beside the full fits of the modelling-choice variants.

    Parameters
    ----------
    fits : dict of str -> FitResult
        E.g. the output of :func:`fit_modelling_choices`.
    thesis : (dict, float), optional
        Reference row ``(gains, VAF %)``; default Table 4-1, run 105, tau_d = 0, full model.

    Returns
    -------
    pandas.DataFrame
        One row for ``"Table 4-1"`` and one per fit; columns the eight gains and ``VAF (%)``.

    Examples
    --------
    >>> r = fit_gains(synthetic_problem(w=pulse_train(600, starts=(10,))), KNOWN_TRUTH_GAINS, REDUCED_FREE)
    >>> choice_table({"known truth": r}).shape
    (2, 9)
    """
    thesis_gains, thesis_vaf = TABLE_4_1[105]["tau0"][0] if thesis is None else thesis
    rows = {"Table 4-1": [thesis_gains[n] for n in GAIN_NAMES] + [thesis_vaf]}
    for name, r in fits.items():
        rows[name] = list(r.gains) + [r.vaf_fir]
    return pd.DataFrame(rows, index=list(GAIN_NAMES) + ["VAF (%)"]).T


def gain_deviation(fits: dict, reference=None) -> pd.Series:
    """Largest relative gain deviation (%) of each fit from a reference gain vector.

    Parameters
    ----------
    fits : dict of str -> FitResult
        Full eight-gain fits.
    reference : dict or array_like, shape (8,), optional
        Reference gains (no zeros); default Table 4-1, run 105, tau_d = 0, full model.

    Returns
    -------
    pandas.Series
        ``max_i |k_i / k_ref,i - 1| * 100`` per fit, named
        ``"max |gain deviation| from Table 4-1 (%)"``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 100.0, 100.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> float(gain_deviation({"a": r}, np.full(8, 2.0))["a"])
    50.0
    """
    if reference is None:
        reference = TABLE_4_1[105]["tau0"][0][0]
    if isinstance(reference, dict):
        reference = [reference[n] for n in GAIN_NAMES]
    ref = np.array(reference, dtype=float)
    return pd.Series({name: float(np.max(np.abs(r.gains / ref - 1)) * 100) for name, r in fits.items()},
                     name="max |gain deviation| from Table 4-1 (%)")


def sequence_table(seq, thesis=None) -> pd.DataFrame:
    """A reduction sequence as in Table 4-1, optionally beside the thesis's rows.

    Parameters
    ----------
    seq : list of FitResult
        A reduction sequence (:func:`reduction_sequence`), full model first.
    thesis : list of (dict, float), optional
        The thesis's rows ``(gains or None for removed gains, VAF %)``, e.g.
        ``TABLE_4_1[105]["tau0"]``.

    Returns
    -------
    pandas.DataFrame
        Index (``step``, ``source``) with sources ``ours``, ``Table 4-1`` and
        ``difference (%)`` (relative gain difference in %, VAF difference in points);
        columns ``n``, the eight gains (NaN when removed), ``VAF (%)``, ``VAF meas. (%)``,
        ``stable``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> sequence_table([r], TABLE_4_1[105]["tau0"]).shape
    (3, 12)
    """
    rows = []
    for i, s in enumerate(seq):
        row = {"step": i, "source": "ours", "n": len(s.free)}
        for n in GAIN_NAMES:
            row[n] = s.gains[GAIN_NAMES.index(n)] if n in s.free else np.nan
        row["VAF (%)"] = s.vaf_fir
        row["VAF meas. (%)"] = s.vaf_measured
        row["stable"] = s.stable
        rows.append(row)
        if thesis is not None and i < len(thesis):
            tg, tv = thesis[i]
            trow = {"step": i, "source": "Table 4-1", "n": sum(v is not None for v in tg.values())}
            trow.update({n: (np.nan if tg[n] is None else tg[n]) for n in GAIN_NAMES})
            trow["VAF (%)"] = tv
            diff = {"step": i, "source": "difference (%)"}
            for n in GAIN_NAMES:
                diff[n] = 100 * (row[n] / trow[n] - 1) if np.isfinite(row[n]) and np.isfinite(trow[n]) else np.nan
            diff["VAF (%)"] = row["VAF (%)"] - tv
            rows += [trow, diff]
    return pd.DataFrame(rows).set_index(["step", "source"])


def same_reduction_order(seq, thesis, n_steps: int) -> bool:
    """True when the first ``n_steps`` steps of ``seq`` have the thesis's free-gain sets.

    Parameters
    ----------
    seq : list of FitResult
        Our reduction sequence.
    thesis : list of (dict, float)
        The thesis's rows (e.g. ``TABLE_4_1[105]["tau0"]``).
    n_steps : int
        Number of leading steps compared.

    Returns
    -------
    bool

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0, "none")
    >>> same_reduction_order([r], TABLE_4_1[105]["tau0"], 1)
    True
    """
    return [s.free for s in seq[:n_steps]] == [
        tuple(n for n in GAIN_NAMES if row[0][n] is not None) for row in thesis[:n_steps]]


def thesis_row_stable(problem: FitProblem, row_gains: dict, delay: str = "none") -> bool:
    """Whether a printed gain row (``None`` = removed) gives a stable closed loop.

    Parameters
    ----------
    problem : FitProblem
        Model set-up (bicycle, speed, ``H_fw``, rider lag); its delay is replaced.
    row_gains : dict of str -> float or None
        A row of :data:`TABLE_4_1`.
    delay : {"none", "pade", "exact"}, optional
        Delay model to test with.

    Returns
    -------
    bool

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> thesis_row_stable(p, dict(zip(GAIN_NAMES, KNOWN_TRUTH_GAINS)))
    True
    """
    g = np.array([0.0 if row_gains[n] is None else row_gains[n] for n in GAIN_NAMES])
    return bool(closed_loop_poles(problem.with_(delay=delay), g).real.max() < 0)


def failing_step_check(problem: FitProblem, sequences: dict, run_id: int = 105) -> pd.DataFrame:
    """The two reduction steps Table 4-1 reports as unstable (VAF 0.00), checked.

    For the last printed row of the tau_d = 0 and the Pade sequences: is the printed
    gain vector stable, and what does our refit with the same free gains (step 5 of
    ``tau0``, step 4 of ``pade``) reach?

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    sequences : dict
        ``{"tau0": [...], "pade": [...]}`` reduction sequences (:func:`fit_chapter`).
    run_id : int, optional
        Run of :data:`TABLE_4_1`.

    Returns
    -------
    pandas.DataFrame
        Index ``"τ = 0, 3 gains"``, ``"Padé, 4 gains"``; columns ``Table 4-1 gains
        stable?``, ``our refit, same free set: VAF (%)``, ``our refit stable?``.

    Examples
    --------
    >>> failing_step_check(problem, chapter["sequences"])   # doctest: +SKIP
    """
    t41 = TABLE_4_1[run_id]
    ours = [sequences["tau0"][5], sequences["pade"][4]]
    return pd.DataFrame({
        "Table 4-1 gains stable?": [thesis_row_stable(problem, t41["tau0"][-1][0], "none"),
                                    thesis_row_stable(problem, t41["pade"][-1][0], "pade")],
        "our refit, same free set: VAF (%)": [s.vaf_fir for s in ours],
        "our refit stable?": [s.stable for s in ours],
    }, index=["τ = 0, 3 gains", "Padé, 4 gains"])


def delay_analysis(problem: FitProblem, full: FitResult, selected: FitResult, exact_full: FitResult,
                   tau_tiny: float = 1e-6, tau_preview: float = 0.03) -> dict:
    """Was the time delay destabilising? The three computations of section 4-2-2, checked.

    1. delay margins (:func:`delay_margin`) of the delay-free full and selected fits;
    2. the largest real part of the closed-loop poles with the full delay-free gains and a
       Pade delay of ``tau_tiny`` s, and of the exact-delay full fit (``fs ln z``);
    3. the poles of the Pade approximation of the *inverse* delay ``e^{+tau s}`` (a
       preview), i.e. the zeros of Pade(``e^{-tau s}``) (eq 4-42).

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    full, selected : FitResult
        Delay-free full (eight-gain) and selected fits.
    exact_full : FitResult
        Full fit with the exact (sample) delay.
    tau_tiny : float, optional
        The "tiny" delay of section 4-2-2 (s).
    tau_preview : float, optional
        Delay of the preview check (s); eq 2-18's 0.03 s.

    Returns
    -------
    dict
        ``delay_margin_full``, ``delay_margin_selected`` (dicts of :func:`delay_margin`),
        ``max_re_tiny``, ``max_re_exact``, ``max_re_preview`` (1/s), ``vaf_exact`` (%),
        and ``table`` (pandas.DataFrame, one column ``value``; margins in ms).

    Examples
    --------
    >>> d = delay_analysis(problem, full, r_sel, seqs["exact_delay"][0])   # doctest: +SKIP
    """
    from bikeid_core.models import rider

    dm_full = delay_margin(problem, full.gains)
    dm_sel = delay_margin(problem, selected.gains)
    pole_exact = closed_loop_poles(problem.with_(delay="exact"), exact_full.gains)
    tiny = closed_loop_poles(problem.with_(delay="pade", tau_d=tau_tiny), full.gains)
    preview_poles = np.roots(rider.pade_delay(tau_preview).num[0][0])   # poles of 1/Pade(e^{-tau s})
    out = {"delay_margin_full": dm_full, "delay_margin_selected": dm_sel,
           "max_re_tiny": float(tiny.real.max()), "max_re_exact": float(pole_exact.real.max()),
           "vaf_exact": float(exact_full.vaf_fir), "max_re_preview": float(preview_poles.real.max())}
    out["table"] = pd.DataFrame({
        "value": [dm_full["delay_margin_s"] * 1e3, dm_sel["delay_margin_s"] * 1e3,
                  tiny.real.max(), pole_exact.real.max(), exact_full.vaf_fir,
                  preview_poles.real.max()],
    }, index=["delay margin, 8-gain τ=0 fit (ms)", "delay margin, selected 4-gain τ=0 fit (ms)",
              "max Re λ, 8-gain τ=0 gains with τ_d = 1e-6 s (Padé) (1/s)",
              "max Re λ, exact 6-sample delay, its own fit (1/s, via fs ln z)",
              "VAF of the exact-delay 8-gain fit (%)",
              "max Re of poles of Padé(e^{+0.03 s}) (1/s)"])
    return out


def eigenvalue_table(problem: FitProblem, gains, thesis=TABLE_4_2) -> tuple[np.ndarray, pd.DataFrame]:
    """Closed-loop eigenvalues beside Table 4-2.

    Both sets are sorted by real part, then imaginary part (``numpy.lexsort``).

    Parameters
    ----------
    problem : FitProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.
    thesis : array_like, complex, optional
        Reference eigenvalues (1/s); default :data:`TABLE_4_2`. Same count as the model's.

    Returns
    -------
    lam : ndarray, complex, shape (n,)
        Our eigenvalues (1/s), sorted.
    table : pandas.DataFrame
        Columns ``ours`` and ``Table 4-2`` (as ``"re +imi"`` strings, 2 decimals) and
        ``|difference|`` (1/s, rounded to 3 decimals).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> lam, t = eigenvalue_table(p, KNOWN_TRUTH_GAINS)
    >>> len(lam), list(t.columns)
    (7, ['ours', 'Table 4-2', '|difference|'])
    """
    lam = closed_loop_poles(problem, gains)
    lam = lam[np.lexsort((lam.imag, lam.real))]
    ref = np.asarray(thesis, dtype=complex)
    ref = ref[np.lexsort((ref.imag, ref.real))]
    if ref.shape != lam.shape:
        raise ValueError(f"the model has {lam.size} eigenvalues, the reference {ref.size}")
    table = pd.DataFrame({"ours": [f"{z.real:.2f} {z.imag:+.2f}i" for z in lam],
                          "Table 4-2": [f"{z.real:.2f} {z.imag:+.2f}i" for z in ref],
                          "|difference|": np.abs(lam - ref).round(3)})
    return lam, table


def contribution_analysis(problem: FitProblem, gains, duration: float = 3.0, early: float = 0.1) -> dict:
    """Impulse response and per-gain steer-torque contributions (Fig 4-15).

    Parameters
    ----------
    problem : FitProblem
        Model set-up (delay "none" or "pade").
    gains : array_like, shape (8,)
        Rider gains.
    duration : float, optional
        Length of the response (s).
    early : float, optional
        Window (s) over which the largest ``|contribution|`` of each gain is taken.

    Returns
    -------
    dict
        ``t`` (s, shape (n,)), ``roll``, ``steer`` (rad/(N s), shape (n,)),
        ``contributions`` (dict of N m/(N s) arrays, :func:`gain_contributions` with a
        zero-order hold, plus ``"total"``), ``peak_roll_t`` (s, time of the first local
        maximum of ``|roll|``, NaN if none) and ``early_max`` (dict: largest ``|contribution|`` of
        each gain within ``early`` s).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> c = contribution_analysis(p, KNOWN_TRUTH_GAINS, duration=1.0)
    >>> c["roll"].shape, sorted(c["early_max"])
    ((200,), ['k_delta_d', 'k_delta_i', 'k_phi_d', 'k_phi_p'])
    """
    n_c = int(duration * problem.fs)
    w_imp = np.zeros(n_c)
    w_imp[0] = problem.fs
    contrib = gain_contributions(problem.with_(hold="zoh"), gains, w_imp)
    y_imp = impulse_response(problem, gains, n_c)
    t_c = np.arange(n_c) / problem.fs
    peaks = scipy.signal.argrelextrema(np.abs(y_imp[:, 0]), np.greater)[0]
    n_early = int(early * problem.fs)
    return {"t": t_c, "roll": y_imp[:, 0], "steer": y_imp[:, 1], "contributions": contrib,
            "peak_roll_t": t_c[peaks[0]] if peaks.size else np.nan,
            "early_max": {k: float(np.abs(v[:n_early]).max()) for k, v in contrib.items() if k != "total"}}


def heading_integral_error(problem: FitProblem, gains, par: dict, duration: float = 8.0) -> float:
    """Relative RMS error of the heading approximation ``psi ~ (v/w) cos(lam) int delta dt``.

    Eq 4-44..4-46: the steer integral acts on a quantity proportional to the heading.
    The heading ``psi`` of eq 2-3 (``whipple.heading_and_path``) of the impulse response
    is compared with the approximation, which neglects the ``c delta_dot`` term.

    Parameters
    ----------
    problem : FitProblem
        Model set-up.
    gains : array_like, shape (8,)
        Rider gains.
    par : dict
        Bicycle parameters with ``w`` (m), ``c`` (m), ``lam`` (rad).
    duration : float, optional
        Length of the impulse response (s).

    Returns
    -------
    float
        ``rms(psi - psi_approx) / rms(psi)`` (-).

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> p = synthetic_problem(noise_level=0.0, w=pulse_train(100, starts=(10,)))
    >>> bool(heading_integral_error(p, KNOWN_TRUTH_GAINS, benchmark_parameters(), 2.0) < 0.5)
    True
    """
    from bikeid_core.models import whipple

    imp = impulse_response(problem, gains, int(duration * problem.fs))
    t_i = np.arange(imp.shape[0]) / problem.fs
    psi, _, _ = whipple.heading_and_path(t_i, imp[:, 1], problem.v, par["w"], par["c"], par["lam"])
    psi_int = problem.v / par["w"] * np.cos(par["lam"]) * np.cumsum(imp[:, 1]) / problem.fs
    return float(np.sqrt(np.mean((psi - psi_int) ** 2)) / np.sqrt(np.mean(psi ** 2)))


def observation_checks(problem: FitProblem, selected: FitResult, full: FitResult, sequence,
                       par: dict, contributions: dict) -> pd.DataFrame:
    """The observations of thesis section 4-3-2, each stated with our numbers.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion.
    selected, full : FitResult
        Selected reduced and full delay-free fits.
    sequence : list of FitResult
        The delay-free reduction sequence (sign conservation is checked on its stable steps).
    par : dict
        Bicycle parameters (``w``, ``c``, ``lam``) for :func:`heading_integral_error`.
    contributions : dict
        Output of :func:`contribution_analysis` for ``selected``.

    Returns
    -------
    pandas.DataFrame
        One column ``check`` with five sentences.

    Examples
    --------
    >>> obs = observation_checks(problem, r_sel, full, seqs["tau0"], par, contrib)   # doctest: +SKIP
    """
    heading_err = heading_integral_error(problem, selected.gains, par)
    g = selected.gains_dict()
    first = contributions["early_max"]
    return pd.DataFrame({"check": [
        f"k_phi_p = {g['k_phi_p']:.2f} > 0 and k_phi_d = {g['k_phi_d']:.2f} > 0 (steer into the fall)",
        f"largest torque contribution in the first 0.1 s: {max(first, key=first.get)} (roll-rate feedback first)",
        f"first roll-angle peak at t = {contributions['peak_roll_t']:.2f} s (thesis: 0.2 s)",
        f"k_delta_i = {g['k_delta_i']:.2f} > 0; heading ≈ (v/w) cos λ ∫δ dt (eq 4-46) within {100*heading_err:.1f} % RMS",
        "signs of all gains conserved along the τ = 0 sequence: "
        + str(all(np.all(np.sign(s.gains[s.gains != 0]) == np.sign(full.gains[s.gains != 0]))
                  for s in sequence if s.stable)),
    ]})


def reduction_vaf_curves(sequence, orthogonal) -> dict:
    """VAF versus number of free parameters for the greedy and the orthogonal reduction.

    Parameters
    ----------
    sequence : list of FitResult
        Greedy reduction sequence (:func:`reduction_sequence`).
    orthogonal : list of dict
        Output of :func:`orthogonal_reduction`.

    Returns
    -------
    dict
        ``{"greedy (Table 4-1)": (n, vaf), "eigenvector basis": (n, vaf)}`` with lists of
        parameter counts and VAFs (%), the input of
        ``plotting.fit.plot_reduction_vaf``.

    Examples
    --------
    >>> c = reduction_vaf_curves([], [{"n_params": 8, "vaf_fir": 97.0}])
    >>> c["eigenvector basis"]
    ([8], [97.0])
    """
    return {"greedy (Table 4-1)": ([len(s.free) for s in sequence], [s.vaf_fir for s in sequence]),
            "eigenvector basis": ([s["n_params"] for s in orthogonal], [s["vaf_fir"] for s in orthogonal])}


def reduction_vaf_table(curves: dict) -> pd.DataFrame:
    """The two curves of :func:`reduction_vaf_curves` side by side, one row per model size.

    Parameters
    ----------
    curves : dict
        Output of :func:`reduction_vaf_curves`.

    Returns
    -------
    pandas.DataFrame
        Columns ``n``, ``VAF orthogonal (%)``, ``VAF greedy (%)`` (NaN where the greedy
        sequence has no model of that size).

    Examples
    --------
    >>> reduction_vaf_table({"greedy (Table 4-1)": ([8], [97.0]),
    ...                      "eigenvector basis": ([8, 7], [97.0, 90.0])}).shape
    (2, 3)
    """
    n_o, v_o = curves["eigenvector basis"]
    n_g, v_g = curves["greedy (Table 4-1)"]
    table = pd.DataFrame({"n": n_o, "VAF orthogonal (%)": v_o})
    return table.merge(pd.DataFrame({"n": n_g, "VAF greedy (%)": v_g}), on="n", how="left")


def chapter_results(problem: FitProblem, chapter: dict, *, variants: dict, H_fw_virtual_power, eigenvalues,
                    delays: dict, known_truth: dict | None = None, timings: dict | None = None) -> dict:
    """JSON-ready headline numbers of the parametric-fitting chapter for one run.

    Parameters
    ----------
    problem : FitProblem
        Delay-free criterion of the run.
    chapter : dict
        Output of :func:`fit_chapter` (with its bootstrap).
    variants : dict of str -> FitResult
        Output of :func:`fit_modelling_choices`.
    H_fw_virtual_power : array_like, shape (2,)
        The eq 2-24 force map of the run (m).
    eigenvalues : array_like, complex
        Closed-loop eigenvalues (1/s) of the selected model (:func:`eigenvalue_table`).
    delays : dict
        Output of :func:`delay_analysis`.
    known_truth : dict, optional
        ``{"true": ..., "fitted": ...}`` of the known-truth check.
    timings : dict, optional
        Extra timings (s) merged into ``chapter["timings"]``.

    Returns
    -------
    dict
        Keys ``sequences``, ``selected``, ``selected_pade``, ``selected_exact_delay``,
        ``eigenvalues`` ([re, im] pairs), ``seed_fits``, ``variants``, ``H_fw_used``,
        ``H_fw_virtual_power``, ``zeta``, ``hold``, ``std_errors``
        (:func:`bikeid_core.ident.uncertainty.standard_error_summary`), ``delay_margin_s``,
        ``orthogonal``, ``timings_s`` and ``known_truth``.

    Examples
    --------
    >>> r = chapter_results(problem, chapter, variants=var_fits, H_fw_virtual_power=H_vp,
    ...                     eigenvalues=lam_sel, delays=delays)   # doctest: +SKIP
    """
    from bikeid_core.models import loop
    from bikeid_core.models import rider
    from bikeid_core.ident import uncertainty

    seqs, sel = chapter["sequences"], chapter["selected"]
    full, r_sel = seqs["tau0"][0], seqs["tau0"][sel["tau0"]]
    return {
        "sequences": {k: [s.as_step() for s in v] for k, v in seqs.items()},
        "selected": int(sel["tau0"]),
        "selected_pade": int(sel["pade"]),
        "selected_exact_delay": int(sel["exact_delay"]),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in eigenvalues],
        "seed_fits": [r.as_step() for r in chapter["seed_fits"]],
        "variants": {k: v.as_step() for k, v in variants.items()},
        "H_fw_used": loop.H_FW_THESIS, "H_fw_virtual_power": H_fw_virtual_power,
        "zeta": rider.ZETA, "hold": problem.hold,
        "std_errors": uncertainty.standard_error_summary({"full": full, "selected": r_sel},
                                                         chapter["bootstrap"]),
        "delay_margin_s": {"full": delays["delay_margin_full"]["delay_margin_s"],
                           "selected": delays["delay_margin_selected"]["delay_margin_s"]},
        "orthogonal": [{"n_params": s["n_params"], "vaf_fir": s["vaf_fir"], "stable": s["stable"]}
                       for s in chapter["orthogonal"]],
        "timings_s": dict(chapter["timings"], **(timings or {})),
        "known_truth": known_truth,
    }


# ---------------------------------------------------------------------------
# private helpers
# ---------------------------------------------------------------------------

def _check_gains(gains) -> np.ndarray:
    k = np.asarray(gains, dtype=float).reshape(-1)
    if k.shape != (8,):
        raise ValueError(f"gains must be 8 numbers in order {GAIN_NAMES}, got shape {k.shape}")
    if not np.all(np.isfinite(k)):
        raise ValueError(f"gains must be finite, got {k.tolist()}")
    return k


def _check_free(free) -> tuple:
    if isinstance(free, str):
        free = (free,)
    free = tuple(free)
    bad = [n for n in free if n not in _IDX]
    if bad or not free or len(set(free)) != len(free):
        raise ValueError(f"free must be distinct names from {GAIN_NAMES}, got {free}")
    return tuple(n for n in GAIN_NAMES if n in free)


def _rider_bicycle_plant(problem: FitProblem, k: np.ndarray, has_int=None):
    """Open system S: states [phi_dot, delta_dot, phi, delta, (xi), T, T_dot], inputs [w, T_a]."""
    A_b = problem.bike.A(problem.v)
    B_b = problem.bike.B()
    b_w = B_b @ problem.H_fw
    b_u = B_b[:, 1]                     # H_fu = [0, 1]
    if has_int is None:
        has_int = (k[1] != 0.0) or (k[5] != 0.0)
    n = 7 if has_int else 6
    iT = n - 2
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    A[:4, :4] = A_b
    B[:4, 0] = b_w
    B[:4, 1] = b_u
    r_x = np.zeros(n)
    kdd = np.array([k[3], k[7]])
    r_x[2] += k[0]
    r_x[3] += k[4]
    r_x[0] += k[2]
    r_x[1] += k[6]
    r_x[:4] += kdd @ A_b[:2]
    r_u = np.array([kdd @ b_w[:2], kdd @ b_u[:2]])
    if has_int:
        A[4, 2] = k[1]
        A[4, 3] = k[5]
        r_x[4] = 1.0
    w2 = problem.omega_c**2
    A[iT, iT + 1] = 1.0
    A[iT + 1] = w2 * r_x
    A[iT + 1, iT] -= w2
    A[iT + 1, iT + 1] -= 2.0 * problem.zeta * problem.omega_c
    B[iT + 1] = w2 * r_u
    return A, B


def _pade_ss(tau, order):
    """State space (A, B, C, D) of the Pade approximation of exp(-tau s) (eq 4-42)."""
    import control

    if tau == 0.0:
        return np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0
    num, den = control.pade(tau, order)
    A, B, C, D = scipy.signal.tf2ss(num, den)
    return A, B[:, 0], C[0], float(D[0, 0])


def _lag_ss(problem):
    """G_nm (and Pade delay) as a state space (A, B, C, D) with D shape (1,1)."""
    wc, z = problem.omega_c, problem.zeta
    A = np.array([[0.0, 1.0], [-wc**2, -2 * z * wc]])
    B = np.array([[0.0], [wc**2]])
    C = np.array([[1.0, 0.0]])
    if problem.delay == "pade" and problem.tau_d > 0:
        Ap, Bp, Cp, Dp = _pade_ss(problem.tau_d, problem.pade_order)
        m = Ap.shape[0]
        A2 = np.zeros((2 + m, 2 + m))
        A2[:2, :2] = A
        A2[2:, :2] = np.outer(Bp, C[0])
        A2[2:, 2:] = Ap
        B2 = np.vstack([B, np.zeros((m, 1))])
        C2 = np.concatenate([Dp * C[0], Cp])[None, :]
        return A2, B2, C2, np.zeros((1, 1))
    return A, B, C, np.zeros((1, 1))


def _discretise(A, B, dt, hold):
    """Phi, G0, G1 with x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1] (ZOH: G1 = 0)."""
    n, m = B.shape
    if hold == "zoh":
        E = np.zeros((n + m, n + m))
        E[:n, :n] = A
        E[:n, n:] = B
        F = scipy.linalg.expm(E * dt)
        return F[:n, :n], F[:n, n:], np.zeros((n, m))
    E = np.zeros((n + 2 * m, n + 2 * m))
    E[:n, :n] = A
    E[:n, n:n + m] = B
    E[n:n + m, n + m:] = np.eye(m)
    F = scipy.linalg.expm(E * dt)
    G1 = F[:n, n + m:] / dt
    return F[:n, :n], F[:n, n:n + m] - G1, G1


def _exact_delay_discrete(problem, A_S, B_S, iT):
    """Discrete closed loop with an exact delay of d samples on the applied torque."""
    Phi, G0, G1 = _discretise(A_S, B_S, 1.0 / problem.fs, problem.hold)
    return _assemble_exact(problem.delay_samples, Phi, G0, G1, iT)


def _assemble_exact(d, Phi, G0, G1, iT, constants=True):
    """Close the discretised S (Phi, G0, G1 with inputs [w, T_a]) through d sample delays.

    Affine in (Phi, G0, G1) for d >= 1; ``constants=False`` drops the constant
    (delay-line) entries, which gives the derivative assembly.
    """
    n = Phi.shape[0]
    N = n + d
    A = np.zeros((N, N))
    Bw = np.zeros((N, 1))
    B1 = np.zeros((N, 1))
    A[:n, :n] = Phi
    Bw[:n, 0] = G0[:, 0]
    B1[:n, 0] = G1[:, 0]
    C = np.zeros((3, N))
    C[0, 2] = C[1, 3] = 1.0
    if d == 0:
        # T_a[k] = T[k] (implicit for FOH): (I - G1_T e_T^T) x[k+1] = (Phi + G0_T e_T^T) x[k] + ...
        e_T = np.zeros(n)
        e_T[iT] = 1.0
        Lhs = np.eye(n) - np.outer(G1[:, 1], e_T)
        A = np.linalg.solve(Lhs, Phi + np.outer(G0[:, 1], e_T))
        Bw = np.linalg.solve(Lhs, G0[:, :1])
        B1 = np.linalg.solve(Lhs, G1[:, :1])
        C = C[:, :n]
        C[2, iT] = 1.0
        return A, Bw, C, np.zeros((3, 1)), B1

    def col(j):          # state index of D_j = T[k - j] (D_0 = T itself)
        return iT if j == 0 else n + j - 1
    A[:n, col(d)] += G0[:, 1]
    A[:n, col(d - 1)] += G1[:, 1]
    if constants:
        A[n, iT] = 1.0
        for j in range(2, d + 1):
            A[n + j - 1, n + j - 2] = 1.0
    C[2, col(d)] = 1.0
    return A, Bw, C, np.zeros((3, 1)), B1


def _discrete(problem, gains, has_int=None):
    mats = closed_loop_matrices(problem, gains, _has_int=has_int)
    if problem.delay == "exact":
        Phi, G0, C, D, G1 = mats
        return Phi, G0[:, 0], G1[:, 0], C, D
    A, B, C, D = mats
    Phi, G0, G1 = _discretise(A, B, 1.0 / problem.fs, problem.hold)
    return Phi, G0[:, 0], G1[:, 0], C, D


def _shifted(w):
    w_next = np.empty_like(w)
    w_next[:-1] = w[1:]
    w_next[-1] = w[-1]
    return w_next


def _tri_solve(T, H):
    """Z with Z[:, ..., k+1] = T Z[:, ..., k] + H[:, ..., k], Z[..., 0] = 0, T upper triangular.

    H has shape (n, N) or (n, m, N) (m right-hand sides filtered together).
    """
    n = H.shape[0]
    Z = np.zeros(H.shape, dtype=complex)
    lam = np.diag(T)
    for i in range(n - 1, -1, -1):
        f = H[i]
        if i < n - 1:
            f = f + np.tensordot(T[i, i + 1:], Z[i + 1:], axes=(0, 0))
        Z[i] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[i]], f, axis=-1)
    return Z


def _filter(Phi, g0, g1, C, D, w, fs, keep_unstable=False, _return_schur=False):
    """Outputs of x[k+1] = Phi x[k] + g0 w[k] + g1 w[k+1], y = C x + D w, x[0] = 0.

    Complex Schur form Phi = Q T Q^H; the triangular recursion is solved row by
    row from the bottom with first-order lfilter calls (compiled code).
    """
    T, Q = scipy.linalg.schur(Phi, output="complex")
    lam = np.diag(T)
    rho = float(np.abs(lam).max()) if lam.size else 0.0
    sigma = fs * np.log(rho) if rho > 0 else -np.inf
    stable = rho < 1.0
    N = w.size
    p = C.shape[0]
    if not stable and not keep_unstable:
        return np.zeros((N, p)), False, float(sigma)
    QH = Q.conj().T
    H = np.outer(QH @ g0, w)
    if np.any(g1):
        H += np.outer(QH @ g1, _shifted(w))
    Z = _tri_solve(T, H)
    Y = ((C @ Q) @ Z).real.T + w[:, None] * D[:, 0][None, :]
    if _return_schur:
        return Y, bool(stable), float(sigma), (T, Q, Z)
    return Y, bool(stable), float(sigma)


_DECAY_TOL = 1e-13      # impulse-response tail left out of the FFT period (relative)


def _fast_filter(Phi, g0, g1, C, D, w, fs, dPhi=None, dg0=None, dg1=None, c_sens=None):
    """Exact response of x[k+1] = Phi x[k] + g0 w[k] + g1 w[k+1], y = C x + D w, x[0] = 0.

    Evaluated as ``y = IFFT( C (zI - Phi)^{-1} (g0 + g1 z) W(z) )`` on an FFT
    grid long enough (record + decay length of the slowest pole) that the
    circular wrap-around is below 1e-13 of the response; ``(zI - Phi)^{-1}`` is
    applied at all frequencies at once through the complex Schur form. With
    ``dPhi`` (m, n, n), ``dg0``, ``dg1`` (m, n) and output row ``c_sens`` (n,)
    it also returns the sensitivities ``d y / d theta_j`` (N, m) of that output.
    Returns None when the decay is too slow for the FFT (caller falls back to
    the time-domain recursion).
    """
    T, Q = scipy.linalg.schur(Phi, output="complex")
    lam = np.diag(T)
    rho = float(np.abs(lam).max()) if lam.size else 0.0
    sigma = fs * np.log(rho) if rho > 0 else -np.inf
    N = w.size
    if rho >= 1.0:
        return np.zeros((N, C.shape[0])), False, float(sigma), None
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
    S = scipy.fft.irfft(((c_sens @ Q) @ Ss).reshape(m, F), nfft, axis=-1)[:, :N].T
    return Y, True, float(sigma), S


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


def _steer_sensitivities(problem, gains, idx, has_int):
    """d delta / d theta_j for j in idx (N, len(idx)), exact for the discretised model.

    The continuous matrices are affine in the gains, so dA_j, dB_j are exact
    differences; the derivative of the hold-equivalent discretisation is the
    Frechet derivative of the block matrix exponential (for "exact" that of
    the open system S, closed through the delay line afterwards). Returns None
    when the loop is unstable or the derivative is not available in closed
    form (exact delay of 0 samples).
    """
    k = _check_gains(gains)
    dt = 1.0 / problem.fs
    foh = problem.hold == "foh"
    if problem.delay == "exact":
        d = problem.delay_samples
        if d == 0:
            return None
        A, B = _rider_bicycle_plant(problem, k, has_int)
        n_in = 2
    else:
        A, B, C, _ = closed_loop_matrices(problem, k, _has_int=has_int)
        n_in = 1
    n = A.shape[0]
    E, F = _hold_exponential(A, B, dt, foh)
    Phi, G0, G1 = _hold_split(F, n, n_in, dt, foh)
    dPhis, dG0s, dG1s = [], [], []
    for j in idx:
        kj = k.copy()
        kj[j] += 1.0
        if problem.delay == "exact":
            Aj, Bj = _rider_bicycle_plant(problem, kj, has_int)
        else:
            Aj, Bj, _, _ = closed_loop_matrices(problem, kj, _has_int=has_int)
        Ej = np.zeros_like(E)
        Ej[:n, :n] = Aj - A
        Ej[:n, n:n + n_in] = Bj - B
        _, dF = scipy.linalg.expm_frechet(E * dt, Ej * dt)
        dPhis.append(dF[:n, :n])
        dG0, dG1 = _hold_split(dF, n, n_in, dt, foh)[1:]
        dG0s.append(dG0)
        dG1s.append(dG1)
    if problem.delay == "exact":
        iT = n - 2
        Phi_c, g0_c, C, _, g1_c = _assemble_exact(d, Phi, G0, G1, iT)
        dmats = [_assemble_exact(d, a, b, c, iT, constants=False)
                 for a, b, c in zip(dPhis, dG0s, dG1s)]
        dPhi = np.stack([m[0] for m in dmats])
        dg0 = np.stack([m[1][:, 0] for m in dmats])
        dg1 = np.stack([m[4][:, 0] for m in dmats])
        Phi, g0, g1 = Phi_c, g0_c[:, 0], g1_c[:, 0]
    else:
        dPhi = np.stack(dPhis)
        dg0 = np.stack([g[:, 0] for g in dG0s])
        dg1 = np.stack([g[:, 0] for g in dG1s])
        g0, g1 = G0[:, 0], G1[:, 0]
    out = _fast_filter(Phi, g0, g1, C, np.zeros((3, 1)), problem.w, problem.fs,
                       dPhi=dPhi, dg0=dg0, dg1=dg1, c_sens=C[1])
    if out is None or not out[1]:
        return None
    return out[3]


def _hold_exponential(A, B, dt, foh):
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
    return E, scipy.linalg.expm(E * dt)


def _hold_split(F, n, m, dt, foh):
    if foh:
        G1 = F[:n, n + m:n + 2 * m] / dt
        return F[:n, :n], F[:n, n:n + m] - G1, G1
    return F[:n, :n], F[:n, n:n + m], np.zeros((n, m))


def _jacobian(problem, to_gains, x, rel_step=1e-5):
    """Central-difference Jacobian of the residual w.r.t. x, shape (N, len(x))."""
    x = np.asarray(x, dtype=float)
    J = np.empty((problem.n_samples, x.size))
    for j in range(x.size):
        h = rel_step * max(abs(x[j]), 1e-3)
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        J[:, j] = (residual(problem, to_gains(xp)) - residual(problem, to_gains(xm))) / (2 * h)
    return J


def _result(problem, gains, free, jac, nfev, elapsed, basis=None):
    y, stable, _ = simulate(problem, gains)
    if stable:
        e = problem.target - y[:, 1]
        v_fir = vaf(problem.target, y[:, 1])
        v_meas = vaf(problem.measured, y[:, 1]) if problem.measured is not None else float("nan")
    else:
        e = problem.target.copy()
        v_fir, v_meas = 0.0, 0.0
    return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free), cost=0.5 * float(e @ e),
                     vaf_fir=v_fir, vaf_measured=v_meas, stable=stable, residual=e, jacobian=jac,
                     nfev=int(nfev), time_s=float(elapsed), delay=problem.delay, basis=basis)


def _unstable_result(problem, free, gains):
    return _result(problem, gains, free, np.zeros((problem.n_samples, len(free))), 0, 0.0)


def _refit_without(problem, current, drop, free, n_restarts, seed):
    g0 = current.gains.copy()
    dropped = g0[_IDX[drop]]
    g0[_IDX[drop]] = 0.0
    _, stable, _ = simulate(problem, g0)
    if stable:
        return fit_gains(problem, g0, free)
    # continuation: shrink the dropped gain in halves, refitting the others
    g = current.gains.copy()
    for frac in (0.5, 0.25, 0.125, 0.0625):
        trial = g.copy()
        trial[_IDX[drop]] = frac * dropped
        _, ok, _ = simulate(problem, trial)
        if not ok:
            break
        g = fit_gains(problem, trial, free, fixed={drop: frac * dropped}).gains
    g[_IDX[drop]] = 0.0
    _, stable, _ = simulate(problem, g)
    if stable:
        return fit_gains(problem, g, free)
    for r in range(n_restarts):
        try:
            g = initial_gains(problem, seed + r, free, n_evaluate=20)
        except ValueError:
            continue
        return fit_gains(problem, g, free)
    return _unstable_result(problem, free, np.where(np.isin(GAIN_NAMES, free), g0, 0.0))


def _ortho_step(res, removed, n_params):
    return {"n_params": int(n_params), "gains": res.gains.copy(), "vaf_fir": float(res.vaf_fir),
            "vaf_measured": float(res.vaf_measured), "cost": float(res.cost),
            "stable": bool(res.stable), "removed_direction": removed}
