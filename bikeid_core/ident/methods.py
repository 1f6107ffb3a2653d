"""The identification methods the chain (:mod:`bikeid_core.ident.chain`) is generic over.

A method is a module exposing ``initial_gains(problem, seed, free)``, ``fit_gains(problem,
theta0, free, *, fixed=None) -> FitResult`` and ``loop_poles(problem, gains)``,
wrapped in a :class:`Method`:

* ``"two-stage"`` (:data:`TWO_STAGE`): the thesis's method -- the FIR estimate of the
  closed loop, then the output-error fit of its steer response (``ident.output_error`` on a
  :class:`~bikeid_core.ident.problem.FitProblem`, eq 4-40);
* ``"direct"`` (:data:`DIRECT`): the same closed loop fitted directly to the measured roll and
  steer angles with the pull force as input (``ident.direct`` on a
  :class:`~bikeid_core.ident.direct.DirectProblem`);
* ``"whittle"`` (:data:`WHITTLE`): the same closed loop fitted in the frequency domain to the
  tapered record, weighted by the inverse 2 x 2 residual cross-spectrum (``ident.whittle`` on a
  :class:`~bikeid_core.ident.whittle.WhittleProblem`).

A module may also expose ``refine_problem(problem, fit)``: the criterion the chain uses after
the best of the seeded starts (the Whittle method fixes its weighting there); and
``PREFIT_METHOD`` with ``prefit_problem(problem)`` and ``fit_from_prefit(problem, fit)``: the
method whose best of the seeded starts begins this one's (the Whittle method is started from the direct method's best fit, its
output-error estimate: consistent, and the first estimate of the remnant's spectrum).

References
----------
de Lange (2011), thesis sections 4-2-1, 4-2-2.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import direct, output_error, whittle
from bikeid_core.ident.problem import FitResult
from bikeid_core.models.rider import GAIN_NAMES

__all__ = ["METHODS", "Method", "TWO_STAGE", "DIRECT", "WHITTLE", "get_method"]


@dataclass(frozen=True)
class Method:
    """An identification method: the functions the chain calls on its problem.

    Attributes
    ----------
    name : str
        ``"two-stage"``, ``"direct"`` or ``"whittle"``.
    module : module
        Exposes ``initial_gains(problem, seed, free, **kw)``, ``fit_gains(problem, theta0,
        free, *, fixed=None)`` and ``loop_poles(problem, gains)``.

    Examples
    --------
    >>> TWO_STAGE.name, TWO_STAGE.module.__name__
    ('two-stage', 'bikeid_core.ident.output_error')
    """

    name: str
    module: object = field(repr=False)

    def initial_gains(self, problem, seed: int, free=GAIN_NAMES, **kwargs) -> np.ndarray:
        """Seeded stability-filtered random start, shape (8,) (the module's ``initial_gains``).

        Parameters
        ----------
        problem : FitProblem or DirectProblem
            Criterion set-up of this method.
        seed : int
            Seed of ``numpy.random.default_rng``.
        free : sequence of str, optional
            Gains to draw; the others are 0.
        **kwargs
            Passed to the module's ``initial_gains`` (e.g. ``n_candidates``, ``n_evaluate``).
        """
        return self.module.initial_gains(problem, seed, free, **kwargs)

    def fit_gains(self, problem, theta0, free=GAIN_NAMES, *, fixed=None):
        """Least-squares fit from ``theta0`` (the module's ``fit_gains``).

        Parameters
        ----------
        problem : FitProblem or DirectProblem
            Criterion set-up of this method.
        theta0 : array_like
            Start: shape (8,) (the free entries are used) or (n_free,).
        free : sequence of str, optional
            Gains to fit; the others are fixed.
        fixed : dict, optional
            Values of the fixed gains (default 0).
        """
        if fixed is None:
            return self.module.fit_gains(problem, theta0, free)
        return self.module.fit_gains(problem, theta0, free, fixed=fixed)

    def loop_poles(self, problem, gains) -> np.ndarray:
        """Closed-loop poles (1/s) by decreasing real part (the module's ``loop_poles``).

        Parameters
        ----------
        problem : FitProblem or DirectProblem
            Criterion set-up (bicycle, speed, delay model).
        gains : array_like, shape (8,)
            Rider gains in ``GAIN_NAMES`` order.
        """
        return self.module.loop_poles(problem, gains)

    def refine(self, problem, fit):
        """The criterion the chain continues with after its first fit (the module's
        ``refine_problem``; the problem itself for a module without one).

        Parameters
        ----------
        problem : FitProblem, DirectProblem or WhittleProblem
            The criterion of ``fit``.
        fit : FitResult
            The best of the seeded starts.
        """
        refine = getattr(self.module, "refine_problem", None)
        return problem if refine is None else refine(problem, fit)

    def prefit(self, problem):
        """``(method, problem)`` whose best of the seeded starts begins this method's fit, or None.

        Parameters
        ----------
        problem : FitProblem, DirectProblem or WhittleProblem
            The criterion of this method.
        """
        name = getattr(self.module, "PREFIT_METHOD", None)
        if name is None:
            return None
        return get_method(name), self.module.prefit_problem(problem)

    def fit_from_prefit(self, problem, fit):
        """This method's fit begun at the prefit method's best fit (the module's ``fit_from_prefit``).

        Parameters
        ----------
        problem : WhittleProblem
            The criterion of this method.
        fit : FitResult
            The prefit method's best fit (its gains and free set).
        """
        return self.module.fit_from_prefit(problem, fit)

    def is_stable(self, problem, gains) -> bool:
        """Whether the closed loop with ``gains`` is asymptotically stable.

        The two-stage method asks its own simulation (the discrete loop it fits); others the
        closed-loop poles.

        Parameters
        ----------
        problem : FitProblem or DirectProblem
            Criterion set-up (bicycle, speed, delay model).
        gains : array_like, shape (8,)
            Rider gains in ``GAIN_NAMES`` order.
        """
        if self.module is output_error:
            return bool(output_error.loop_response(problem, gains)[1])
        return bool(np.max(self.loop_poles(problem, gains).real) < 0)

    def is_degenerate(self, fit) -> bool:
        """Whether a direct fit is degenerate: ``J^T J`` near-singular (condition number >=
        :data:`DEGENERATE_CONDITION`, e.g. an integral gain driven to 0, whose state then
        vanishes). The two-stage method ranks its fits by cost alone (the thesis's choice).

        Parameters
        ----------
        fit : FitResult
            A fit of this method (its ``jacobian`` is used).
        """
        if self.module is output_error:
            return False
        J = np.asarray(fit.jacobian, dtype=float)
        return not bool(np.linalg.cond(J.T @ J) < DEGENERATE_CONDITION)

    def failed_fit(self, problem, gains, free):
        """The result reported for a reduction step with no stable model (VAF 0, unstable).

        Parameters
        ----------
        problem : FitProblem or DirectProblem
            Criterion set-up of this method.
        gains : array_like, shape (8,)
            Gains reported for the failed step, in ``GAIN_NAMES`` order.
        free : sequence of str
            Free gains of the step.
        """
        if self.module is output_error:
            return output_error.fit_result(problem, gains, free, np.zeros((problem.n_samples, len(free))))
        e = np.asarray(self.module.residual(problem, gains), dtype=float)
        return FitResult(gains=np.asarray(gains, dtype=float), free=tuple(free), cost=0.5 * float(e @ e),
                         vaf_fir=0.0, vaf_measured=0.0, stable=False, residual=e,
                         jacobian=np.zeros((e.size, len(free))), nfev=0, time_s=0.0, delay=problem.delay,
                         method=self.name)


#: Condition number of ``J^T J`` from which a direct fit counts as degenerate.
DEGENERATE_CONDITION = 1e12

#: The thesis's two-stage method: FIR estimate, then the output-error fit of eq 4-40.
TWO_STAGE = Method("two-stage", output_error)

#: The direct closed-loop method: both measured angles, the pull force as input.
DIRECT = Method("direct", direct)

#: The Whittle method: the closed loop in the frequency domain, weighted by the remnant's spectrum.
WHITTLE = Method("whittle", whittle)

_METHODS = {"direct": DIRECT, "two-stage": TWO_STAGE, "whittle": WHITTLE}
#: Names of the methods :func:`get_method` knows.
METHODS = tuple(_METHODS)


def get_method(method) -> Method:
    """The :class:`Method` of a name (a :class:`Method` passes through).

    Parameters
    ----------
    method : str or Method
        One of :data:`METHODS`.

    Returns
    -------
    Method

    Examples
    --------
    >>> get_method("two-stage") is TWO_STAGE
    True
    """
    if isinstance(method, Method):
        return method
    validate.choice("method", method, METHODS)
    return _METHODS[method]


