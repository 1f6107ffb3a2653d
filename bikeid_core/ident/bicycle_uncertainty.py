"""The bicycle's share of the uncertainty: how the identified gains move with the bicycle parameters.

The rider's gains are identified *through* a bicycle model (the Whipple model of the 26 Meijaard
parameters ``p``); the sampling interval of a fit treats ``p`` as exact. This module measures
what ``p`` does to the gains.

Sensitivities by implicit differentiation through the fit. The fit minimises
``||r(theta, p)||^2`` (the weighted residual of the method at fixed weights); at its optimum
``J^T r = 0`` with ``J = dr/dtheta``. Differentiating and dropping the second-derivative terms
(Gauss-Newton),

.. math:: \\frac{d\\hat\\theta}{dp} = -(J^T J)^{-1} J^T \\frac{\\partial r}{\\partial p},

with ``dr/dp`` by central differences of the residual at the fitted gains (one bicycle model
per step, :func:`sensitivities`, ``kind="gauss_newton"``). Where the residual is not small (a
rider's remnant) the dropped terms matter at about 10 % of the change; ``kind="newton"`` keeps
them: with the gradient ``g = J^T r``,

.. math:: \\frac{d\\hat\\theta}{dp} = -\\Big(\\frac{\\partial g}{\\partial \\theta}\\Big)^{-1}
          \\frac{\\partial g}{\\partial p},

both by forward differences of ``g`` (exact Jacobians; about 5x the cost). :func:`refit_gains` re-identifies with changed parameters (from
the fitted gains, same weights) -- the check of the first-order result, and the Monte Carlo of
:func:`monte_carlo_gains`.

Elasticities (:attr:`Sensitivities.elasticity`): ``(dtheta_i / dp_j) p_j / theta_i``, the per cent
change of a gain per per cent change of a parameter; per one standard uncertainty
(:meth:`Sensitivities.per_sigma`): ``(dtheta_i / dp_j) sigma_j / theta_i``.

:func:`sensitivities` uses ``kind="newton"`` unless told otherwise. The total interval (:func:`total_interval`): independent parameter errors of standard uncertainty
``sigma_j`` add the variance ``sum_j (dtheta_i/dp_j sigma_j)^2`` to each side of the sampling
interval, ``half_total = sqrt(half_sampling^2 + (1.96 s_bicycle)^2)`` (first order, kind
:data:`TOTAL_KIND`).

The lateral-force map ``H_fw`` is held fixed (eq 3-1 is printed for the UC Davis bicycle; a table's
force-point map moves with the parameters, which this first-order model leaves out).

References
----------
Schwab, de Lange, Happee & Moore (2013); Moore (2012), PhD dissertation UC Davis (the parameters
and their measurement uncertainties, BicycleParameters); de Lange (2011), thesis ch. 4.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import chain
from bikeid_core.ident.methods import get_method
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.models.whipple import PARAMETER_NAMES, WhippleModel, validate_parameters

__all__ = [
    "TOTAL_KIND",
    "Z95",
    "SENSITIVITY_KINDS",
    "Sensitivities",
    "weighted_problem",
    "problem_with_parameters",
    "sensitivities",
    "total_interval",
    "refit_gains",
    "monte_carlo_gains",
    "draw_parameters",
    "RESTART_SEEDS",
    "REAR_FRAME_NAMES",
    "with_rear_frame",
    "difference_as_sigma",
]

#: The rear frame's parameters (with the rigid rider on it: mass, centre of mass, inertia).
REAR_FRAME_NAMES = ("mB", "xB", "zB", "IBxx", "IBxz", "IByy", "IBzz")

#: Name of the total interval's construction (``ci95_total_kind``).
TOTAL_KIND = "first_order_sensitivities"
#: z of a two-sided 95 % normal interval.
Z95 = 1.959963984540054
#: Relative step of the differences in the parameters (central for ``dr/dp``, forward for the
#: gradient of ``"newton"``).
REL_STEP = 1e-6
#: Seeds of the starts of a refit whose bicycle the fitted gains do not stabilise.
RESTART_SEEDS = (0, 1, 2)
#: Kinds of :func:`sensitivities`.
SENSITIVITY_KINDS = ("gauss_newton", "newton")


@dataclass(frozen=True)
class Sensitivities:
    """Sensitivities of a fit's gains to the bicycle parameters (:func:`sensitivities`).

    Attributes
    ----------
    free : tuple of str
        The fitted gains (rows).
    names : tuple of str
        The parameters (columns), Meijaard names.
    theta : ndarray, shape (n_free,)
        The fitted gains (their units, ``rider.GAIN_UNITS``).
    p : ndarray, shape (n_par,)
        The nominal parameters (SI units).
    dtheta_dp : ndarray, shape (n_free, n_par)
        ``d theta_i / d p_j`` (gain unit per parameter unit).
    time_s : float
        Wall time of the computation (s).
    kind : str
        ``"newton"`` or ``"gauss_newton"`` (:data:`SENSITIVITY_KINDS`).
    """

    free: tuple
    names: tuple
    theta: np.ndarray
    p: np.ndarray
    dtheta_dp: np.ndarray
    time_s: float = 0.0
    kind: str = "newton"

    @property
    def elasticity(self) -> np.ndarray:
        """``(d theta_i / d p_j) p_j / theta_i`` (% per %), shape (n_free, n_par).

        Examples
        --------
        >>> s = Sensitivities(("k",), ("c",), np.array([2.0]), np.array([0.1]), np.array([[10.0]]))
        >>> s.elasticity.tolist()
        [[0.5]]
        """
        return self.dtheta_dp * self.p[None, :] / self.theta[:, None]

    def per_sigma(self, sigma: dict) -> np.ndarray:
        """``(d theta_i / d p_j) sigma_j / theta_i`` (fraction of the gain per one standard
        uncertainty), shape (n_free, n_par); 0 where ``sigma`` gives none.

        Parameters
        ----------
        sigma : dict
            Parameter name -> standard uncertainty (SI units).

        Examples
        --------
        >>> s = Sensitivities(("k",), ("c",), np.array([2.0]), np.array([0.1]), np.array([[10.0]]))
        >>> s.per_sigma({"c": 0.01}).tolist()
        [[0.05]]
        """
        return self.dtheta_dp * self._sigma(sigma)[None, :] / self.theta[:, None]

    def stderr(self, sigma: dict) -> np.ndarray:
        """Standard error of each gain from independent parameter errors, shape (n_free,):
        ``sqrt(sum_j (d theta_i / d p_j sigma_j)^2)`` (gain units).

        Parameters
        ----------
        sigma : dict
            Parameter name -> standard uncertainty (SI units).

        Examples
        --------
        >>> s = Sensitivities(("k",), ("c", "w"), np.array([2.0]), np.array([0.1, 1.0]),
        ...                   np.array([[10.0, 1.0]]))
        >>> s.stderr({"c": 0.03, "w": 0.4}).round(6).tolist()
        [0.5]
        """
        return np.sqrt(np.sum((self.dtheta_dp * self._sigma(sigma)[None, :]) ** 2, axis=1))

    def predict(self, parameters: dict) -> dict:
        """First-order gains for other parameters: ``theta + dtheta/dp (p' - p)``.

        Parameters
        ----------
        parameters : dict
            Meijaard parameters (the columns' names are read; SI units).

        Returns
        -------
        dict
            Gain name -> predicted value.

        Examples
        --------
        >>> s = Sensitivities(("k",), ("c",), np.array([2.0]), np.array([0.1]), np.array([[10.0]]))
        >>> s.predict({"c": 0.11})
        {'k': 2.1}
        """
        dp = np.array([float(parameters[n]) for n in self.names]) - self.p
        return {n: float(round(v, 12)) for n, v in zip(self.free, self.theta + self.dtheta_dp @ dp)}

    def table(self, sigma: dict | None = None) -> list:
        """Rows ``{"parameter", "value", "sigma", <gain>: elasticity, <gain>_per_sigma: ...}``.

        Parameters
        ----------
        sigma : dict, optional
            Standard uncertainties; without them the ``*_per_sigma`` columns are left out.

        Returns
        -------
        list of dict
            One row per parameter, in :attr:`names` order.

        Examples
        --------
        >>> s = Sensitivities(("k",), ("c",), np.array([2.0]), np.array([0.1]), np.array([[10.0]]))
        >>> s.table({"c": 0.01})
        [{'parameter': 'c', 'value': 0.1, 'sigma': 0.01, 'k': 0.5, 'k_per_sigma': 0.05}]
        """
        E = self.elasticity
        S = None if sigma is None else self.per_sigma(sigma)
        rows = []
        for j, n in enumerate(self.names):
            row = {"parameter": n, "value": float(self.p[j])}
            if sigma is not None:
                row["sigma"] = float(sigma.get(n, 0.0))
            for i, g in enumerate(self.free):
                row[g] = float(E[i, j])
                if S is not None:
                    row[f"{g}_per_sigma"] = float(S[i, j])
            rows.append(row)
        return rows

    def _sigma(self, sigma):
        out = np.zeros(len(self.names))
        for j, n in enumerate(self.names):
            s = (sigma or {}).get(n, 0.0)
            out[j] = validate.real(f"sigma[{n!r}]", s, 0.0)
        return out


def weighted_problem(problem, fit):
    """The problem with the weights the fit ended with (the direct method's ``noise_std``; the
    Whittle method's ``noise_std`` and ``noise_spectrum``), so the residual of
    :func:`sensitivities` is the one the fit minimised.

    Parameters
    ----------
    problem : FitProblem or DirectProblem
        The fit's criterion.
    fit : FitResult
        Its fit.

    Returns
    -------
    FitProblem or DirectProblem

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import synthetic_problem
    >>> p = synthetic_problem(noise_level=0.0)
    >>> weighted_problem(p, None) is p
    True
    """
    kind = getattr(fit, "method", None)
    if kind == "direct":
        return problem.with_(noise_std=fit.noise_std)
    if kind == "whittle":
        return problem.with_(noise_std=fit.noise_std, noise_spectrum=fit.noise_spectrum)
    return problem


def problem_with_parameters(problem, parameters: dict):
    """The same criterion with the bicycle of other Meijaard parameters (``H_fw`` kept).

    Parameters
    ----------
    problem : FitProblem or DirectProblem
        A criterion.
    parameters : dict
        Meijaard parameters (SI units), validated.

    Returns
    -------
    FitProblem or DirectProblem

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import synthetic_problem
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> p = problem_with_parameters(synthetic_problem(), dict(benchmark_parameters(), c=0.09))
    >>> p.bike.params["c"]
    0.09
    """
    return problem.with_(bike=WhippleModel.from_parameters(validate_parameters(parameters)))


def sensitivities(problem, fit, parameters: dict, *, method="direct", names=PARAMETER_NAMES,
                  rel_step: float = REL_STEP, kind: str = "newton") -> Sensitivities:
    """``d theta / d p`` of a fit by implicit differentiation (see the module docstring).

    Parameters
    ----------
    problem : FitProblem or DirectProblem
        The fit's criterion (its bicycle is replaced by the one of each perturbed parameter set).
    fit : FitResult
        The fit at the nominal parameters (its ``free``, ``gains``, ``jacobian``; for the direct
        method also its weights).
    parameters : dict
        The nominal Meijaard parameters the fit used (SI units).
    method : ident.methods.Method or str, optional
        The fit's method (``"direct"``, ``"whittle"`` or ``"two-stage"``).
    names : sequence of str, optional
        Parameters to differentiate with respect to.
    rel_step : float, optional
        Central-difference step, relative to ``max(|p_j|, 1e-3)`` (and to ``max(|theta_i|,
        1e-3)`` for the gains of ``"newton"``).
    kind : {"newton", "gauss_newton"}, optional
        The full implicit derivative of the gradient (default: it agrees with refits; on run 105
        the Gauss-Newton formula misses a third of the gains' change with zB), or the Gauss-Newton
        formula (see the module docstring).

    Returns
    -------
    Sensitivities

    Raises
    ------
    ValueError
        A singular ``J^T J`` (gains not identifiable), an unknown parameter name.

    Examples
    --------
    >>> from bikeid_core.ident import direct
    >>> from bikeid_core.models.rider import FOUR_GAINS
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> par = benchmark_parameters()
    >>> bike = WhippleModel.from_parameters(par)
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = direct.DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = direct.simulate_angles(p0, true) + 1e-4 * np.random.default_rng(0).standard_normal((1200, 2))
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> fit = direct.fit_gains(p, true, free=FOUR_GAINS)
    >>> s = sensitivities(p, fit, par, names=("c", "mB"))
    >>> s.dtheta_dp.shape
    (4, 2)
    """
    t0 = time.perf_counter()
    m = get_method(method)
    if not (hasattr(m.module, "residual") and hasattr(m.module, "jacobian")):
        raise ValueError(f"the bicycle's sensitivities need the method's residual and Jacobian; method "
                         f"{m.name!r} ({m.module.__name__}) has no residual() and jacobian()")
    par = validate_parameters(parameters)
    names = tuple(names)
    unknown = [n for n in names if n not in PARAMETER_NAMES]
    if unknown:
        raise ValueError(f"unknown bicycle parameter(s) {unknown}; the Meijaard names are {PARAMETER_NAMES}")
    rel_step = validate.positive("rel_step", rel_step)
    validate.choice("kind", kind, SENSITIVITY_KINDS)
    base = weighted_problem(problem, fit)
    gains = np.asarray(fit.gains, dtype=float)
    idx = [GAIN_NAMES.index(g) for g in fit.free]
    if kind == "newton":
        dtheta = _newton_sensitivities(m, base, fit, par, names, rel_step)
        return Sensitivities(free=tuple(fit.free), names=names, theta=gains[idx],
                             p=np.array([par[n] for n in names]), dtheta_dp=dtheta,
                             time_s=time.perf_counter() - t0, kind=kind)
    J = np.asarray(fit.jacobian, dtype=float)
    d = np.sqrt(np.sum(J**2, axis=0))
    d = np.where(d > 0, d, 1.0)
    Js = J / d[None, :]
    A = Js.T @ Js
    if not np.linalg.cond(A) < 1e15:
        raise ValueError("J^T J is singular: the gains are not identifiable, so neither are their sensitivities")
    dr = np.empty((J.shape[0], len(names)))
    for j, n in enumerate(names):
        h = rel_step * max(abs(par[n]), 1e-3)
        plus = m.module.residual(problem_with_parameters(base, dict(par, **{n: par[n] + h})), gains)
        minus = m.module.residual(problem_with_parameters(base, dict(par, **{n: par[n] - h})), gains)
        dr[:, j] = (plus - minus) / (2.0 * h)
    dtheta = -np.linalg.solve(A, Js.T @ dr) / d[:, None]
    return Sensitivities(free=tuple(fit.free), names=names, theta=gains[idx],
                         p=np.array([par[n] for n in names]), dtheta_dp=dtheta,
                         time_s=time.perf_counter() - t0)


def total_interval(ci95: dict, theta: dict, bicycle_stderr: dict) -> dict:
    """The 95 % interval that also carries the bicycle's uncertainty (first order).

    Each side's half-width ``h`` of the sampling interval becomes ``sqrt(h^2 + (1.96 s)^2)``
    with ``s`` the gain's standard error from the parameters (:meth:`Sensitivities.stderr`);
    an asymmetric (bootstrap) sampling interval stays asymmetric.

    Parameters
    ----------
    ci95 : dict
        Gain -> ``(low, high)``, the sampling interval (``None`` ends stay ``None``).
    theta : dict
        Gain -> estimate.
    bicycle_stderr : dict
        Gain -> standard error from the bicycle parameters (gain units).

    Returns
    -------
    dict
        Gain -> ``(low, high)``.

    Examples
    --------
    >>> total_interval({"k": (9.0, 11.0)}, {"k": 10.0}, {"k": 1.0 / Z95})
    {'k': (8.585786437626904, 11.414213562373096)}
    """
    out = {}
    for n, (lo, hi) in ci95.items():
        g, s = float(theta[n]), Z95 * float(bicycle_stderr.get(n, 0.0))
        out[n] = (None if lo is None else g - float(np.hypot(g - lo, s)),
                  None if hi is None else g + float(np.hypot(hi - g, s)))
    return out


def refit_gains(problem, fit, parameters: dict, *, method="direct") -> dict:
    """Re-identify with another bicycle: the fit's structure and weights, started at its gains.

    Parameters
    ----------
    problem : FitProblem or DirectProblem
        The fit's criterion.
    fit : FitResult
        The fit at the nominal parameters.
    parameters : dict
        The other Meijaard parameters (SI units).
    method : ident.methods.Method or str, optional
        The fit's method.

    Returns
    -------
    dict
        ``gains`` (gain -> value), ``stable`` (bool), ``restarted`` (bool: the fitted gains gave an
        unstable loop with this bicycle, so the fit started from the seeded starts
        :data:`RESTART_SEEDS` instead, ``chain.best_of_starts``), ``time_s`` (s).

    Examples
    --------
    >>> from bikeid_core.ident import direct
    >>> from bikeid_core.models.rider import FOUR_GAINS
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> par = benchmark_parameters()
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = direct.DirectProblem(WhippleModel.from_parameters(par), 3.0, [0.9, 0.01], w,
    ...                           np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = direct.simulate_angles(p0, true)
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> fit = direct.fit_gains(p, true, free=FOUR_GAINS)
    >>> round(refit_gains(p, fit, par)["gains"]["k_phi_d"], 6)
    20.0
    """
    t0 = time.perf_counter()
    m = get_method(method)
    p = problem_with_parameters(weighted_problem(problem, fit), parameters)
    fixed = {n: float(g) for n, g in zip(GAIN_NAMES, fit.gains) if n not in fit.free and g != 0.0}
    restarted = False
    try:
        r = m.fit_gains(p, fit.gains, fit.free, fixed=fixed or None)
    except ValueError:   # the fitted gains do not stabilise the other bicycle: the seeded starts
        r = chain.best_of_starts(p, RESTART_SEEDS, fit.free, method=m)[0]
        restarted = True
    idx = [GAIN_NAMES.index(g) for g in fit.free]
    return {"gains": {n: float(v) for n, v in zip(fit.free, np.asarray(r.gains)[idx])},
            "stable": bool(r.stable), "restarted": restarted, "time_s": time.perf_counter() - t0}


def draw_parameters(parameters: dict, sigma: dict, n: int, seed: int) -> list:
    """Parameter sets drawn from independent normal errors of standard uncertainty ``sigma``.

    A draw that is not a physical bicycle (``whipple.validate_parameters`` refuses it) is drawn
    again (at most 100 times per set).

    Parameters
    ----------
    parameters : dict
        Nominal Meijaard parameters (SI units).
    sigma : dict
        Parameter name -> standard uncertainty (SI units); others are kept.
    n : int
        Number of sets.
    seed : int
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    list of dict
        ``n`` validated parameter sets.

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> d = draw_parameters(benchmark_parameters(), {"c": 0.001}, 2, seed=0)
    >>> [round(x["c"], 6) for x in d]
    [0.080126, 0.079868]
    """
    par = validate_parameters(parameters)
    n = validate.integer("n", n, lo=1)
    rng = np.random.default_rng(validate.integer("seed", seed, lo=0))
    names = [k for k in PARAMETER_NAMES if float(sigma.get(k, 0.0)) > 0]
    s = np.array([float(sigma[k]) for k in names])
    out = []
    for _ in range(n):
        for _attempt in range(100):
            cand = dict(par, **dict(zip(names, np.array([par[k] for k in names]) + s * rng.standard_normal(len(names)))))
            try:
                out.append(validate_parameters(cand))
                break
            except (TypeError, ValueError):
                continue
        else:
            raise ValueError("100 draws in a row were not a physical bicycle: the uncertainties are too large")
    return out


def monte_carlo_gains(problem, fit, parameters: dict, sigma: dict, *, n_draws: int, seed: int,
                      method="direct") -> dict:
    """Monte Carlo over the parameters with re-identification (:func:`refit_gains` per draw).

    Parameters
    ----------
    problem : FitProblem or DirectProblem
        The fit's criterion.
    fit : FitResult
        The fit at the nominal parameters.
    parameters : dict
        Nominal Meijaard parameters (SI units).
    sigma : dict
        Standard uncertainties (SI units).
    n_draws : int
        Number of draws.
    seed : int
        Seed of the draws (:func:`draw_parameters`).
    method : ident.methods.Method or str, optional
        The fit's method.

    Returns
    -------
    dict
        ``gains`` (ndarray (n_draws, n_free)), ``free``, ``std`` (gain -> sample standard
        deviation), ``n_unstable``, ``n_restarted`` (:func:`refit_gains`), ``time_s`` (s, all
        draws), ``seed``.

    Examples
    --------
    >>> from bikeid_core.ident import direct
    >>> from bikeid_core.models.rider import FOUR_GAINS
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> par = benchmark_parameters()
    >>> w = np.zeros(1200); w[10:40] = 50.0
    >>> p0 = direct.DirectProblem(WhippleModel.from_parameters(par), 3.0, [0.9, 0.01], w,
    ...                           np.zeros(1200), np.zeros(1200), 200.0)
    >>> true = np.array([1, 0, 20, 0, 0, 2, -4, 0.0])
    >>> y = direct.simulate_angles(p0, true)
    >>> p = p0.with_(roll=y[:, 0], steer=y[:, 1])
    >>> fit = direct.fit_gains(p, true, free=FOUR_GAINS)
    >>> mc = monte_carlo_gains(p, fit, par, {"c": 0.002}, n_draws=3, seed=0)
    >>> mc["gains"].shape
    (3, 4)
    """
    t0 = time.perf_counter()
    draws = draw_parameters(parameters, sigma, n_draws, seed)
    rows, n_unstable, n_restarted = [], 0, 0
    for d in draws:
        r = refit_gains(problem, fit, d, method=method)
        n_unstable += not r["stable"]
        n_restarted += r["restarted"]
        rows.append([r["gains"][g] for g in fit.free])
    G = np.array(rows)
    std = G.std(axis=0, ddof=1) if len(rows) > 1 else np.full(G.shape[1], np.nan)
    return {"gains": G, "free": tuple(fit.free), "std": dict(zip(fit.free, map(float, std))),
            "n_unstable": int(n_unstable), "n_restarted": int(n_restarted), "time_s": time.perf_counter() - t0,
            "seed": int(seed)}


def _newton_sensitivities(m, base, fit, par, names, rel_step):
    """``-(dg/dtheta)^{-1} dg/dp`` of the gradient ``g = J^T r``: forward differences of ``g``
    (1 + n_free + n_par gradients, each an exact Jacobian and a residual)."""
    free = tuple(fit.free)
    idx = [GAIN_NAMES.index(g) for g in free]
    gains = np.asarray(fit.gains, dtype=float)

    def grad(problem, k):
        return m.module.jacobian(problem, k, free).T @ m.module.residual(problem, k)

    g0 = grad(base, gains)
    H = np.empty((len(free), len(free)))
    for i, gi in enumerate(idx):
        h = rel_step * max(abs(gains[gi]), 1e-3)
        k = gains.copy()
        k[gi] += h
        H[:, i] = (grad(base, k) - g0) / h
    H = 0.5 * (H + H.T)
    dg = np.empty((len(free), len(names)))
    for j, n in enumerate(names):
        h = rel_step * max(abs(par[n]), 1e-3)
        dg[:, j] = (grad(problem_with_parameters(base, dict(par, **{n: par[n] + h})), gains) - g0) / h
    d = np.sqrt(np.abs(np.diag(H)))
    d = np.where(d > 0, d, 1.0)
    Hs = H / np.outer(d, d)
    if not np.linalg.cond(Hs) < 1e15:
        raise ValueError("the Hessian of the criterion is singular: the gains are not identifiable")
    return -np.linalg.solve(Hs, dg / d[:, None]) / d[:, None]


def with_rear_frame(bicycle: dict, rear_frame: dict) -> dict:
    """A bicycle's parameters with another set's rear frame (and the rider on it).

    For a bicycle file without its rider (BicycleParameters' ``RigidBenchmark.txt``) and a run's
    parameters with the rider (run 105's stored set): geometry, wheels and front assembly from the
    file, ``B`` (rear frame + rider, :data:`REAR_FRAME_NAMES`) from the run.

    Parameters
    ----------
    bicycle : dict
        Meijaard parameters of the bicycle (SI units).
    rear_frame : dict
        Meijaard parameters whose ``B`` is used.

    Returns
    -------
    dict
        Validated Meijaard parameters.

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> p = with_rear_frame(benchmark_parameters(), dict(benchmark_parameters(), mB=90.0))
    >>> p["mB"], p["w"]
    (90.0, 1.02)
    """
    return validate_parameters(dict(bicycle, **{k: rear_frame[k] for k in REAR_FRAME_NAMES}))


def difference_as_sigma(a: dict, b: dict) -> dict:
    """``|a_j - b_j|`` per parameter, for the parameters that differ: two sets of one bicycle read
    as one standard uncertainty (an assumption, a Type B evaluation of the spread between them).

    Parameters
    ----------
    a, b : dict
        Meijaard parameters (SI units).

    Returns
    -------
    dict
        Parameter -> ``|a - b|`` (SI units), only where it is above 0.

    Examples
    --------
    >>> from bikeid_core.models.whipple import benchmark_parameters
    >>> difference_as_sigma(benchmark_parameters(), dict(benchmark_parameters(), c=0.09))
    {'c': 0.009999999999999995}
    """
    pa, pb = validate_parameters(a), validate_parameters(b)
    return {k: abs(pa[k] - pb[k]) for k in PARAMETER_NAMES if pa[k] != pb[k]}
