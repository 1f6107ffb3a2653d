"""The rider's own parameters fitted with the gains: neuromuscular frequency f_c and time delay tau_d.

The book's rider (eq 2-13..2-20) fixes the neuromuscular lag's cut-off frequency ``f_c`` at the
value printed below eq 2-17 and the delay ``tau_d`` at that of eq 2-18. Moore (2012) estimates
the neuromuscular frequency of each run with the gains; here either or both of ``f_c`` (Hz) and
``tau_d`` (s) join the free gains of the direct criterion (:mod:`bikeid_core.ident.direct`):

* **The parameter vector** is ``[free gains, f_c, tau_d]``; the residual is the direct
  method's (``direct.residual``) with the problem's ``omega_c = 2 pi f_c`` and ``tau_d``.
* **A smooth delay.** The exact delay of the discrete loop is a whole number of samples
  (5 ms at 200 Hz): the criterion is a staircase in ``tau_d`` and has no derivative. A free
  ``tau_d`` therefore uses the Pade approximation of eq 4-42 (``delay="pade"``) of order
  :data:`PADE_ORDER`, a rational function smooth in ``tau_d``: for 45 ms its phase error is
  9e-9 rad at 3 Hz (order 2: 6e-4 rad), far below what the data resolve.
* **The Jacobian**: the gains' columns exact (``direct.jacobian``), the ``f_c`` and ``tau_d``
  columns by central differences (relative step :data:`FD_REL_STEP`): two more simulations
  per parameter, cheaper than differentiating the matrix exponential in them.
* **Weights**: as ``direct.fit_gains``, each channel divided by its residual RMS, estimated
  at the start and once more at the first optimum (two passes).
* **Intervals**: the direct method's recommended sandwich (``direct.intervals``) on the
  joint Jacobian, so the gains' intervals include what f_c and tau_d leave undetermined.

References
----------
de Lange (2011), eq 2-17, 2-18, 4-42. Moore (2012), Human Control of a Bicycle, PhD thesis
UC Davis, chapter 7 (the neuromuscular frequency identified per run).

Examples
--------
>>> split(("k_phi_p", "tau_d", "k_delta_d", "f_c"))
(('k_phi_p', 'k_delta_d'), ('f_c', 'tau_d'))
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import scipy.optimize

from bikeid_core import validate
from bikeid_core.ident import direct
from bikeid_core.ident.metrics import vaf
from bikeid_core.ident.problem import GAIN_INDEX, FitResult, check_free
from bikeid_core.ident.threads import single_threaded
from bikeid_core.models.rider import GAIN_NAMES

__all__ = ["RIDER_PARAMETERS", "UNITS", "BOUNDS", "PADE_ORDER", "FD_REL_STEP", "SCORE_TAU_STEP", "ExtendedFit",
           "split", "problem_with", "fit", "intervals", "one_step"]

#: The rider parameters that can be fitted with the gains.
RIDER_PARAMETERS = ("f_c", "tau_d")
#: Their units.
UNITS = {"f_c": "Hz", "tau_d": "s"}
#: Search bounds (units of :data:`UNITS`).
BOUNDS = {"f_c": (0.3, 15.0), "tau_d": (1e-4, 0.3)}
#: Order of the Pade delay of a free ``tau_d``.
PADE_ORDER = 4
#: Relative step of the central differences in f_c and tau_d.
FD_REL_STEP = 1e-4
#: Step (s) of the one-sided difference in tau_d at a delay-free model (:func:`one_step`).
SCORE_TAU_STEP = 1e-3


@dataclass(frozen=True, eq=False)
class ExtendedFit:
    """A direct fit of gains plus rider parameters.

    Attributes
    ----------
    fit : FitResult
        The fit as the chain's results are (``free`` the gains; ``jacobian`` their columns).
    problem : DirectProblem
        The criterion at the fitted rider parameters (``omega_c``, ``tau_d``, ``delay``).
    names : tuple of str
        Free gains then rider parameters.
    theta : ndarray, shape (n,)
        Their values (SI gains, f_c in Hz, tau_d in s).
    residual : ndarray, shape (2N,)
        Weighted residual at the optimum.
    jacobian : ndarray, shape (2N, n)
        Its Jacobian in all of ``names``.
    nfev : int
        Residual evaluations.
    time_s : float
        Wall time (s).
    """

    fit: FitResult
    problem: object
    names: tuple
    theta: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    nfev: int
    time_s: float

    @property
    def values(self) -> dict:
        """Name -> value of every free parameter."""
        return {n: float(v) for n, v in zip(self.names, self.theta)}


def split(names) -> tuple[tuple, tuple]:
    """Split parameter names into gains (``GAIN_NAMES`` order) and rider parameters.

    Parameters
    ----------
    names : sequence of str
        Gain names and names of :data:`RIDER_PARAMETERS`.

    Returns
    -------
    (tuple, tuple)

    Raises
    ------
    ValueError
        An unknown or repeated name.
    """
    names = list(names)
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"parameter name(s) given twice: {', '.join(dup)}")
    unknown = [n for n in names if n not in GAIN_NAMES and n not in RIDER_PARAMETERS]
    if unknown:
        raise ValueError(f"unknown parameter name(s) {unknown}; known: {', '.join(GAIN_NAMES + RIDER_PARAMETERS)}")
    return (tuple(n for n in GAIN_NAMES if n in names), tuple(n for n in RIDER_PARAMETERS if n in names))


def problem_with(problem, values: dict):
    """The direct problem with rider parameters set: ``f_c`` (Hz) and/or ``tau_d`` (s, Pade delay).

    Parameters
    ----------
    problem : DirectProblem
    values : dict
        ``f_c`` and/or ``tau_d``.

    Returns
    -------
    DirectProblem
    """
    changes = {}
    if "f_c" in values:
        changes["omega_c"] = 2.0 * math.pi * float(values["f_c"])
    if "tau_d" in values:
        changes.update(tau_d=float(values["tau_d"]), delay="pade", pade_order=PADE_ORDER)
    return problem.with_(**changes) if changes else problem


@single_threaded
def fit(problem, gains0, free, extras, *, start: dict | None = None, fixed: dict | None = None,
        max_nfev: int = 100, xtol: float = 1e-8, ftol: float = 1e-10) -> ExtendedFit:
    """Fit gains and rider parameters to both measured angles (direct criterion, trust region).

    Parameters
    ----------
    problem : DirectProblem
        The criterion (its ``omega_c`` and ``tau_d`` are the start unless ``start``).
    gains0 : array_like, shape (8,)
        Start gains (e.g. the four-gain fit's optimum); the non-free non-zero ones stay fixed.
    free : sequence of str
        Free gains.
    extras : sequence of str
        Free rider parameters (:data:`RIDER_PARAMETERS`).
    start : dict, optional
        Start values of the rider parameters (default: the problem's ``omega_c / 2 pi``, ``tau_d``).
    fixed : dict, optional
        Values of fixed gains (default: those of ``gains0``).
    max_nfev, xtol, ftol : optional
        Of :func:`scipy.optimize.least_squares`, per pass.

    Returns
    -------
    ExtendedFit

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> w = np.zeros(2400); w[100:150] = -200 * np.hanning(50); w[1300:1350] = -180 * np.hanning(50)
    >>> p0 = direct.DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(2400), np.zeros(2400), 200.0)
    >>> g = np.array([10.0, 0, 25, 0, 0, 10, -6, 0])
    >>> y = direct.simulate_angles(problem_with(p0, {"f_c": 1.7}), g)
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> r = fit(p, g, ("k_phi_p", "k_phi_d", "k_delta_i", "k_delta_d"), ("f_c",))
    >>> round(r.values["f_c"], 3)
    1.7
    """
    t0 = time.perf_counter()
    free = check_free(free)
    _, extras = split(tuple(free) + tuple(extras))
    if not extras:
        raise ValueError(f"extras must name at least one of {', '.join(RIDER_PARAMETERS)}")
    g0 = np.asarray(gains0, dtype=float).copy()
    if fixed:
        for n, v in fixed.items():
            g0[GAIN_INDEX[n]] = float(v)
    idx = np.array([GAIN_INDEX[n] for n in free], dtype=int)
    ng = idx.size
    start = dict(start or {})
    x0 = list(g0[idx])
    for n in extras:
        v = start.get(n, problem.omega_c / (2.0 * math.pi) if n == "f_c" else problem.tau_d)
        lo, hi = BOUNDS[n]
        x0.append(float(np.clip(validate.real(f"start[{n!r}]", v), lo * 1.001, hi * 0.999)))
    x0 = np.asarray(x0)
    lower = np.r_[np.full(ng, -np.inf), [BOUNDS[n][0] for n in extras]]
    upper = np.r_[np.full(ng, np.inf), [BOUNDS[n][1] for n in extras]]

    def unpack(x, weights):
        g = g0.copy()
        g[idx] = x[:ng]
        p = problem_with(problem, dict(zip(extras, x[ng:]))).with_(noise_std=weights)
        return p, g

    nfev = 0
    x = x0
    for _ in range(2):   # channel weights at the start, then at the first optimum
        p, g = unpack(x, None)
        weights = _residual_rms(p, g)
        cache = {}

        def fun(x_, weights=weights):
            p_, g_ = unpack(x_, weights)
            return direct.residual(p_, g_)

        def jac(x_, weights=weights):
            p_, g_ = unpack(x_, weights)
            cols = [direct.jacobian(p_, g_, free)] if ng else []
            for j in range(ng, x_.size):
                h = FD_REL_STEP * abs(x_[j])
                xp, xm = x_.copy(), x_.copy()
                xp[j] = min(x_[j] + h, upper[j])
                xm[j] = max(x_[j] - h, lower[j])
                cols.append(((fun(xp) - fun(xm)) / (xp[j] - xm[j]))[:, None])
            cache["J"] = np.hstack(cols)
            return cache["J"]

        sol = scipy.optimize.least_squares(fun, x, jac=jac, bounds=(lower, upper), method="trf",
                                           x_scale="jac", max_nfev=max_nfev, xtol=xtol, ftol=ftol)
        nfev += int(sol.nfev)
        x = sol.x
    p, g = unpack(x, weights)
    e = direct.residual(p, g)
    J = jac(x)
    result = _fit_result(p, g, free, e, J[:, :ng], nfev, time.perf_counter() - t0)
    return ExtendedFit(fit=result, problem=p, names=tuple(free) + extras, theta=np.asarray(x, dtype=float),
                       residual=e, jacobian=J, nfev=nfev, time_s=time.perf_counter() - t0)


def intervals(ext: ExtendedFit, kind: str = direct.RECOMMENDED_INTERVAL) -> dict:
    """Standard errors and 95 % intervals of every free parameter (``direct.intervals`` on the
    joint Jacobian).

    Parameters
    ----------
    ext : ExtendedFit
    kind : str, optional
        One of ``direct.INTERVAL_KINDS``.

    Returns
    -------
    dict
        As ``direct.intervals``: ``kind``, ``method``, ``stderr``, ``ci95`` (name -> ...),
        ``covariance``.
    """
    joint = SimpleNamespace(method=direct.METHOD, residual=ext.residual, jacobian=ext.jacobian,
                            free=ext.names, theta=ext.theta)
    return direct.intervals(ext.problem, joint, kind)


# --------------------------------------------------------------------------- private


def _residual_rms(problem, gains):
    try:
        y = direct.simulate_angles(problem, gains)
    except ValueError:
        y = np.zeros_like(problem.measured)
    M = problem.measured
    s_m = np.sqrt(np.mean(M**2, axis=0))
    s_m = np.where(s_m > 0, s_m, 1.0)
    s = np.sqrt(np.mean((M - y) ** 2, axis=0))
    return tuple(float(v) for v in np.maximum(s, 1e-6 * s_m))


def _fit_result(problem, gains, free, e, J, nfev, elapsed):
    try:
        y = direct.simulate_angles(problem, gains)
        stable = True
        v_steer, v_roll = float(vaf(problem.steer, y[:, 1])), float(vaf(problem.roll, y[:, 0]))
    except ValueError:
        stable, v_steer, v_roll = False, 0.0, 0.0
    return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free),
                     cost=direct.comparable_cost(problem, gains), vaf_fir=v_steer, vaf_measured=v_steer,
                     stable=stable, residual=e, jacobian=J, nfev=int(nfev), time_s=float(elapsed),
                     delay=problem.delay, vaf_roll=v_roll, method=direct.METHOD,
                     noise_std=problem.noise_std)


def one_step(problem, fit, extras=RIDER_PARAMETERS) -> dict:
    """One Gauss-Newton step from a fit with fixed rider parameters towards freeing them.

    At the optimum of the gains (``J_g^T e = 0``) the step ``d = -(J^T J)^{-1} J^T e`` in all of
    ``[gains, f_c, tau_d]`` is the score (Lagrange-multiplier) direction: under a correct model its
    rider-parameter part is sampling noise with the sandwich covariance of ``direct.intervals``
    (coloured residual); a wrong ``f_c`` or an unmodelled delay makes it large. The ``f_c`` column is
    a central difference; the ``tau_d`` column a one-sided difference of :data:`SCORE_TAU_STEP`
    (Pade order :data:`PADE_ORDER`) when the fit has no delay, else a central one.

    Parameters
    ----------
    problem : DirectProblem
        The criterion of the fit (its weights are taken from ``fit.noise_std``).
    fit : FitResult
        A direct fit with ``f_c`` and ``tau_d`` fixed.
    extras : sequence of str, optional
        The rider parameters to test.

    Returns
    -------
    dict
        ``names`` (the tested parameters), ``step`` (name -> step, Hz or s), ``stderr`` (name ->
        its sandwich standard error), ``z`` (name -> step / stderr), ``wald`` (the quadratic form
        of the step in its covariance, chi-square with ``len(names)`` degrees of freedom under the
        null), ``covariance``.

    References
    ----------
    Engle (1984), Wald, likelihood ratio and Lagrange multiplier tests in econometrics, Handbook
    of Econometrics II, ch. 13; Ljung (1999), section 16.3 (model structure tests).
    """
    _, extras = split(tuple(fit.free) + tuple(extras))
    pw = problem.with_(noise_std=fit.noise_std)
    g = np.asarray(fit.gains, dtype=float)
    e = direct.residual(pw, g)
    cols = [direct.jacobian(pw, g, fit.free)]
    for n in extras:
        if n == "f_c":
            f0 = pw.omega_c / (2.0 * math.pi)
            h = FD_REL_STEP * f0
            rp = direct.residual(problem_with(pw, {"f_c": f0 + h}), g)
            rm = direct.residual(problem_with(pw, {"f_c": f0 - h}), g)
            cols.append(((rp - rm) / (2 * h))[:, None])
        elif pw.delay == "none":
            h = SCORE_TAU_STEP
            cols.append(((direct.residual(problem_with(pw, {"tau_d": h}), g) - e) / h)[:, None])
        else:
            h = FD_REL_STEP * pw.tau_d
            rp = direct.residual(problem_with(pw, {"tau_d": pw.tau_d + h}), g)
            rm = direct.residual(problem_with(pw, {"tau_d": pw.tau_d - h}), g)
            cols.append(((rp - rm) / (2 * h))[:, None])
    J = np.hstack(cols)
    d = np.sqrt(np.sum(J**2, axis=0))
    d = np.where(d > 0, d, 1.0)
    step = -np.linalg.lstsq(J / d, e, rcond=None)[0] / d
    names = tuple(fit.free) + extras
    joint = SimpleNamespace(method=direct.METHOD, residual=e, jacobian=J, free=names,
                            theta=np.r_[fit.theta, np.zeros(len(extras))])
    P = direct.intervals(pw, joint, direct.RECOMMENDED_INTERVAL)["covariance"]
    k = len(fit.free)
    Pe, de = P[k:, k:], step[k:]
    se = np.sqrt(np.maximum(np.diag(Pe), 0.0))
    wald = float(de @ np.linalg.solve(Pe, de))
    return {"names": list(extras), "step": dict(zip(extras, map(float, de))),
            "stderr": dict(zip(extras, map(float, se))), "z": dict(zip(extras, map(float, de / se))),
            "wald": wald, "covariance": Pe}
