"""The identification chain, written once: best of seeded starts, the delay cascade, the reduction.

Every chapter and the command fit rider gains through this module, for either method:

* :func:`best_of_starts` -- fits from seeded, stability-filtered random starts; the best
  stable fit wins (the thesis's "random search" before ``lsqnonlin``);
* :func:`warm_start` -- a fit started from another fit's optimum, with the seeded starts as
  the fallback;
* :func:`delay_cascade` -- the delayed models started from the delay-free optimum: Pade
  (eq 4-42) from the delay-free fit, the exact delay from the Pade fit; a warm start that
  fails or ends unstable falls back to :func:`best_of_starts`;
* :func:`fit_chain` -- the two in order, then the greedy reduction
  (``reduction.reduction_sequence`` and ``reduction.select_step``) of the final model or of
  every model of the cascade, and optionally the orthogonal reduction of the delay-free one;
* :func:`identify_reduced` -- the delay-free reduced model in one call (the sequence and its
  selected step);
* :func:`bootstrap` -- the remnant block bootstrap of one or more fits, refitting the
  method's whole chain.

The chain is generic over a *method* (``ident.methods.Method``: a module exposing
``initial_gains(problem, seed, free)``, ``fit_gains(problem, theta0, free, *, fixed=None)``
and ``loop_poles(problem, gains)``); ``methods.TWO_STAGE`` is the thesis's method
(``ident.output_error`` on the :class:`~bikeid_core.ident.problem.FitProblem` of the FIR
estimate), ``methods.get_method`` returns a method by name.

References
----------
de Lange (2011), thesis sections 4-2-1, 4-2-2, eq 4-42, 4-43, Table 4-1.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import reduction, uncertainty
from bikeid_core.ident.methods import METHODS, TWO_STAGE, Method, get_method  # noqa: F401 (re-exported)
from bikeid_core.ident.problem import DELAYS, check_free
from bikeid_core.ident.threads import single_threaded
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES  # noqa: F401 (FOUR_GAINS: examples)

__all__ = ["METHODS", "REDUCE", "Method", "TWO_STAGE", "get_method", "best_of_starts", "warm_start", "delay_cascade",
           "ChainFit", "fit_chain", "identify_reduced", "bootstrap"]

#: Reduction choices of :func:`fit_chain`: none, the final model of the cascade, every model.
REDUCE = (None, "final", "all")


@single_threaded
def best_of_starts(problem, seeds=(0, 1, 2), free=GAIN_NAMES, *, method=TWO_STAGE, starts=(), **start_kwargs):
    """Fit from given starts and several seeded random starts and keep the best stable fit.

    One fit per given start (e.g. the direct method started from the two-stage estimate), then
    one per seed, each from the method's ``initial_gains(problem, seed, free)``; the winner is
    the stable, non-degenerate (``Method.is_degenerate``) fit of lowest cost (the lowest-cost
    stable fit when all are degenerate, the lowest-cost fit when none is stable). A method with
    a prefit (``Method.prefit``, e.g. the Whittle method) fits the starts with the prefit's
    method and its own fit from that best one; ``fits`` are then the prefit's.

    Parameters
    ----------
    problem : FitProblem or the method's problem
        Criterion set-up (its delay model is respected).
    seeds : sequence of int, optional
        Seeds of the random starts.
    free : sequence of str, optional
        Gains to fit (the others are 0).
    method : Method or str, optional
        The method (default the two-stage one).
    starts : sequence of array_like, shape (8,), optional
        Starting gains fitted before the seeded random starts.
    **start_kwargs
        Passed to ``initial_gains`` (e.g. ``n_candidates``, ``n_evaluate``).

    Returns
    -------
    best : FitResult
    fits : list of FitResult
        One fit per given start, then one per seed, in the order of ``seeds``.

    Raises
    ------
    ValueError
        When ``seeds`` is empty, or no random start stabilises the structure.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import hann_pulses, synthetic_problem
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(600, starts=(10,)))
    >>> free = FOUR_GAINS
    >>> best, fits = best_of_starts(p, (1,), free, n_candidates=1000, n_evaluate=3)
    >>> len(fits), bool(best.vaf_fir > 99.9)
    (1, True)
    """
    method = get_method(method)
    seeds = validate.nonempty("seeds", seeds)
    free = check_free(free)
    pre = method.prefit(problem)
    if pre is not None:     # e.g. the Whittle method: the direct method's best start, then its own fit
        pre_method, pre_problem = pre
        pre_best, pre_fits = best_of_starts(pre_problem, seeds, free, method=pre_method, starts=starts,
                                            **start_kwargs)
        return method.fit_from_prefit(problem, pre_best), pre_fits
    given = [np.asarray(g, dtype=float) for g in starts]
    try:
        starts = given + [method.initial_gains(problem, s, free, **start_kwargs) for s in seeds]
    except ValueError as exc:  # no random candidate stabilises this structure with this delay
        raise ValueError(f"no stable start found for the gains {', '.join(free)} with delay model "
                         f"'{problem.delay}' ({exc})") from None
    fits = [method.fit_gains(problem, g0, free) for g0 in starts]
    stable = [r for r in fits if r.stable]
    usable = [r for r in stable if not method.is_degenerate(r)] or stable or fits
    return min(usable, key=lambda r: r.cost), fits


def warm_start(problem, start, *, seeds=(0, 1, 2), method=TWO_STAGE):
    """Fit ``problem`` from another fit's optimum (same free gains); fall back to seeded starts.

    The warm start is ``start.gains``; when that fit raises (e.g. an unstable start) or ends
    unstable, :func:`best_of_starts` on ``problem`` with ``seeds`` is returned instead.

    Parameters
    ----------
    problem : FitProblem or the method's problem
        The criterion to fit (e.g. a delayed or otherwise modified copy of ``start``'s).
    start : FitResult
        The fit whose gains and free set start this one.
    seeds : sequence of int, optional
        Seeds of the fallback starts.
    method : Method or str, optional

    Returns
    -------
    FitResult

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(600, starts=(10,)))
    >>> r = TWO_STAGE.fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> warm_start(p.with_(delay="pade"), r).delay
    'pade'
    """
    method = get_method(method)
    try:
        fit = method.fit_gains(problem, start.gains, start.free)
    except ValueError:
        fit = None
    if fit is None or not fit.stable:
        fit = best_of_starts(problem, seeds, start.free, method=method)[0]
    return fit


def delay_cascade(problem, first, delay: str = "exact", *, seeds=(0, 1, 2), method=TWO_STAGE) -> dict:
    """The delayed models, each started from the previous one's optimum.

    ``"pade"`` starts from the delay-free fit ``first``, ``"exact"`` from the Pade fit, with
    the same free gains (:func:`warm_start`: a warm start that raises or ends unstable is
    replaced by :func:`best_of_starts` on that delay model).

    Parameters
    ----------
    problem : FitProblem or the method's problem
        The delay-free criterion (its ``with_(delay=...)`` gives the others).
    first : FitResult
        The delay-free fit.
    delay : {"none", "pade", "exact"}, optional
        Last model of the cascade.
    seeds : sequence of int, optional
        Seeds of the fallback starts.
    method : Method or str, optional

    Returns
    -------
    dict
        ``{"none": (problem, first), "pade": (problem, fit), ...}`` up to ``delay``, in
        cascade order.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(600, starts=(10,)))
    >>> r = TWO_STAGE.fit_gains(p, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    >>> list(delay_cascade(p, r, "pade"))
    ['none', 'pade']
    """
    method = get_method(method)
    validate.choice("delay", delay, DELAYS)
    out = {"none": (problem, first)}
    prev = first
    for d in DELAYS[1:DELAYS.index(delay) + 1]:
        p_d = problem.with_(delay=d)
        nxt = warm_start(p_d, prev, seeds=seeds, method=method)
        out[d] = (p_d, nxt)
        prev = nxt
    return out


@dataclass(frozen=True, eq=False)
class ChainFit:
    """What :func:`fit_chain` found.

    Attributes
    ----------
    method : str
        Name of the method.
    delay : str
        Last delay model of the cascade (the model returned by :attr:`chosen`).
    problems : dict of str -> problem
        The criterion of each delay model of the cascade.
    seed_fits : list of FitResult
        The delay-free fits, one per seed.
    fits : dict of str -> FitResult
        The first (all free gains) fit of each delay model.
    sequences : dict of str -> list of FitResult
        The reduction sequence of each reduced delay model (first step = ``fits[delay]``).
    selected : dict of str -> int
        Index of the selected step (``reduction.select_step``) of each sequence.
    orthogonal : list of dict or None
        ``reduction.orthogonal_reduction`` of the delay-free fit.
    timings : dict
        Wall time per stage (s).
    """

    method: str
    delay: str
    problems: dict
    seed_fits: list
    fits: dict
    sequences: dict
    selected: dict
    orthogonal: list | None
    timings: dict

    @property
    def problem(self):
        """The criterion of the final delay model."""
        return self.problems[self.delay]

    def selected_fit(self, delay: str | None = None):
        """The selected model of ``delay`` (default the final one): its selected reduction step,
        or its first fit when it was not reduced.

        Parameters
        ----------
        delay : str, optional
            Delay model (a key of ``fits``, e.g. ``"none"`` or ``"pade"``); default the chain's
            final ``delay``.
        """
        d = self.delay if delay is None else delay
        if d in self.sequences:
            return self.sequences[d][self.selected[d]]
        return self.fits[d]

    @property
    def chosen(self):
        """The model the chain returns: :meth:`selected_fit` of the final delay model."""
        return self.selected_fit()


def fit_chain(problem, *, method=TWO_STAGE, seeds=(0, 1, 2), free=GAIN_NAMES, delay: str = "none",
              reduce: str | None = "final", orthogonal: bool = False, reduction_seed: int = 0,
              starts=()) -> ChainFit:
    """The identification chain: best of seeded starts, delay cascade, reduction.

    1. :func:`best_of_starts` on the delay-free criterion (gains ``free``);
    2. :func:`delay_cascade` up to ``delay``, on the criterion ``Method.refine`` makes of the
       best fit (the same criterion for the two-stage and direct methods; the Whittle method's
       with its weighting fixed at that fit's spectrum);
    3. ``reduce="final"``: the greedy reduction (``reduction.reduction_sequence``) of the last
       model and its selected step; ``"all"``: of every model of the cascade, the exact-delay
       sequence warm-started from the Pade one (Table 4-1's three sequences); ``None``: the
       fitted structure is kept;
    4. ``orthogonal=True``: ``reduction.orthogonal_reduction`` of the delay-free fit, down to
       the size of the last delay-free reduction step.

    Parameters
    ----------
    problem : FitProblem or the method's problem
        The delay-free criterion (``delay="none"``).
    method : Method or str, optional
        The method (default the two-stage one).
    seeds : sequence of int, optional
        Seeds of the random starts.
    free : sequence of str, optional
        Gains of the first fit.
    delay : {"none", "pade", "exact"}, optional
        Last delay model.
    reduce : {None, "final", "all"}, optional
        Which models are reduced.
    orthogonal : bool, optional
        Also the orthogonal reduction (needs ``reduce`` to include the delay-free model).
    reduction_seed : int, optional
        Seed of the reduction's random restarts.
    starts : sequence of array_like, shape (8,), optional
        Starting gains of the first fit besides the seeded ones (:func:`best_of_starts`).

    Returns
    -------
    ChainFit

    Raises
    ------
    ValueError
        A delayed ``problem``, unknown choices, no stable start.

    Examples
    --------
    >>> from bikeid_core.ident.synthetic import hann_pulses, synthetic_problem
    >>> p = synthetic_problem(noise_level=0.0, w=hann_pulses(600, starts=(10,)))
    >>> c = fit_chain(p, seeds=(1,), free=FOUR_GAINS, reduce=None)
    >>> c.chosen.free, bool(c.chosen.vaf_fir > 99.9)
    (('k_phi_p', 'k_phi_d', 'k_delta_i', 'k_delta_d'), True)
    """
    method = get_method(method)
    if problem.delay != "none":
        raise ValueError(f"fit_chain expects the delay-free problem (delay='none'), got delay={problem.delay!r}")
    validate.choice("delay", delay, DELAYS)
    if reduce not in REDUCE:
        raise ValueError(f"reduce must be one of {REDUCE}, got {reduce!r}")
    timings = {}
    t = time.perf_counter()
    best, seed_fits = best_of_starts(problem, seeds, free, method=method, starts=starts)
    timings["seed_fits"] = time.perf_counter() - t
    t = time.perf_counter()
    problem = method.refine(problem, best)      # e.g. the Whittle weighting fixed at the best fit's
    cascade = delay_cascade(problem, best, delay, seeds=seeds, method=method)
    timings["delay_cascade"] = time.perf_counter() - t
    problems = {d: p for d, (p, _) in cascade.items()}
    fits = {d: r for d, (_, r) in cascade.items()}
    to_reduce = () if reduce is None else (delay,) if reduce == "final" else tuple(cascade)
    sequences, selected = {}, {}
    for d in to_reduce:
        t = time.perf_counter()
        warm = sequences.get("pade") if d == "exact" else None
        sequences[d] = reduction.reduction_sequence(problems[d], fits[d], seed=reduction_seed, warm=warm,
                                                    method=method)
        selected[d] = reduction.select_step(sequences[d])
        timings[f"reduction_{d}"] = time.perf_counter() - t
    ortho = None
    if orthogonal:
        if "none" not in sequences:
            raise ValueError("orthogonal=True needs the delay-free reduction (reduce='all', or delay='none')")
        t = time.perf_counter()
        ortho = reduction.orthogonal_reduction(problem, best, min_params=max(1, len(sequences["none"][-1].free)),
                                               method=method)
        timings["orthogonal"] = time.perf_counter() - t
    timings["total"] = float(sum(timings.values()))
    return ChainFit(method=method.name, delay=delay, problems=problems, seed_fits=seed_fits, fits=fits,
                    sequences=sequences, selected=selected, orthogonal=ortho, timings=timings)


def identify_reduced(problem, *, seeds=(0, 1, 2), method=TWO_STAGE) -> tuple[list, int]:
    """The delay-free reduced model: :func:`fit_chain` with ``reduce="final"``, its sequence.

    Parameters
    ----------
    problem : FitProblem or the method's problem
        Delay-free criterion.
    seeds : sequence of int, optional
        Seeds of the random starts.
    method : Method or str, optional

    Returns
    -------
    sequence : list of FitResult
        The reduction sequence (the best seeded eight-gain fit first).
    selected : int
        Index of the selected model in ``sequence``.

    Raises
    ------
    ValueError
        When ``seeds`` is empty.

    Examples
    --------
    >>> seq, sel = identify_reduced(problem_from_run(105))   # doctest: +SKIP
    """
    c = fit_chain(problem, method=method, seeds=seeds, reduce="final")
    return c.sequences["none"], c.selected["none"]


def bootstrap(problem, fits: dict, *, method=TWO_STAGE, n_boot: int = 20, block_length: int = 400,
              seed: int = 2011) -> dict:
    """Remnant block bootstrap of the fits of one criterion, refitting the method's chain.

    Two-stage: ``uncertainty.block_bootstrap`` (the steer remnant resampled in blocks, the
    FIR model re-estimated, every fit refitted from its optimum; all fits share the draws).
    Other methods: the module's ``block_bootstrap(problem, fit, n_boot=, block_length=,
    seed=)`` per fit.

    Parameters
    ----------
    problem : FitProblem or the method's problem
        The criterion the fits belong to.
    fits : dict of str -> FitResult
        E.g. ``{"full": r8, "selected": r4}``.
    method : Method or str, optional
    n_boot : int, optional
        Replicates.
    block_length : int, optional
        Block length (samples).
    seed : int, optional
        Seed of the block draws.

    Returns
    -------
    dict
        Per fit name: ``gains`` (n_boot, 8), ``std`` (8,), ``robust_std`` (8,), ``n_unstable``,
        ``n_runaway``, ``n_boot`` (see ``uncertainty.block_bootstrap``).

    Examples
    --------
    >>> out = bootstrap(problem, {"selected": fit}, n_boot=5)   # doctest: +SKIP
    """
    method = get_method(method)
    if method is TWO_STAGE:
        return uncertainty.block_bootstrap(problem, fits, problem.measured - problem.target, n_boot=n_boot,
                                           block_length=block_length, seed=seed)
    return {name: method.module.block_bootstrap(problem, fit, n_boot=n_boot, block_length=block_length, seed=seed)
            for name, fit in fits.items()}
