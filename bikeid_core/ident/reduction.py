"""Parameter reduction of the rider model (thesis section 4-2-2 "Parameter reduction", 4-3-2, 7-3).

* :func:`reduction_sequence` -- the greedy reduction: drop the gain with the largest
  normalised variance (eq 4-43), refit, until the VAF falls below a floor (Table 4-1);
* :func:`select_step` -- the selection rule for the reduced model;
* :func:`orthogonal_reduction` -- reduction in the eigenvector basis of the normalised
  covariance (no gain set to zero; one combination of gains removed per step);
* reading a sequence: the step with a given number of free gains (:func:`step_with`), whether
  it removed the gains in a given order (:func:`follows`), the VAF of both reductions by model
  size (:func:`vaf_by_size`).

Both reductions refit with a *method* (``ident.methods``; default the two-stage one); the
seeded starts that begin a sequence are :func:`bikeid_core.ident.chain.best_of_starts`.

References
----------
de Lange (2011), thesis eq 4-24, 4-43, Table 4-1, sections 4-2-2, 4-3-2, 7-3, 8-2.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from bikeid_core import validate
from bikeid_core.ident.methods import TWO_STAGE, get_method
from bikeid_core.ident.output_error import fit_gains, simulate_steer  # noqa: F401 (examples)
from bikeid_core.ident.problem import GAIN_INDEX, FitProblem, FitResult
from bikeid_core.ident.threads import single_threaded
from bikeid_core.ident.uncertainty import covariance_jacobian, normalised_covariance
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES  # noqa: F401 (FOUR_GAINS: examples)

__all__ = [
    "SELECT_VAF_DROP",
    "reduction_sequence",
    "orthogonal_reduction",
    "select_step",
    "step_with",
    "follows",
    "vaf_by_size",
]


@single_threaded
def reduction_sequence(problem: FitProblem, first: FitResult, *, vaf_floor: float = 50.0,
                       n_restarts: int = 3, seed: int = 0, warm=None, method=TWO_STAGE) -> list[FitResult]:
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
    method : ident.methods.Method or str, optional
        The method whose ``fit_gains`` refits (default the two-stage one).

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
    >>> r = fit_gains(p, true * 1.1, free=FOUR_GAINS)
    >>> seq = reduction_sequence(p, r)
    >>> [len(s.free) for s in seq][0], seq[-1].vaf_fir < 50 or len(seq[-1].free) == 1
    (4, True)
    """
    method = get_method(method)
    seq = [first]
    current = first
    while len(current.free) > 1 and current.vaf_fir >= vaf_floor and current.stable:
        P = covariance_jacobian(current.residual, current.jacobian)
        Pn = normalised_covariance(P, current.theta)
        drop = current.free[int(np.argmax(np.diag(Pn)))]
        free = tuple(n for n in current.free if n != drop)
        nxt = None
        for cand in (warm or []):
            if cand.free == free and cand.stable and method.is_stable(problem, cand.gains):
                nxt = method.fit_gains(problem, cand.gains, free)
                break
        if nxt is None:
            nxt = _refit_without(method, problem, current, drop, free, n_restarts, seed)
        seq.append(nxt)
        current = nxt
    return seq


@single_threaded
def orthogonal_reduction(problem: FitProblem, first: FitResult, *, vaf_floor: float = 50.0,
                         min_params: int = 1, method=TWO_STAGE) -> list[dict]:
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
    method : ident.methods.Method or str, optional
        The method; its module's ``fit_gains`` must accept ``basis=`` and ``beta0=``
        (the two-stage one does).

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
    >>> r = fit_gains(p, true * 1.1, free=FOUR_GAINS)
    >>> steps = orthogonal_reduction(p, r, min_params=3)
    >>> [s["n_params"] for s in steps]
    [4, 3]
    """
    method = get_method(method)
    ref = first.gains.copy()
    idx = [GAIN_INDEX[n] for n in first.free]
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
            nxt = method.module.fit_gains(problem, ref, basis=T_new, beta0=T_new.T @ theta_n)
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
    sequence = list(sequence)
    if not sequence:
        raise ValueError("sequence must hold at least one reduction step (the full model), got an empty sequence")
    max_drop = validate.real("max_drop", max_drop, 0.0, None, unit="percentage points")
    v0 = get(sequence[0], "vaf_fir")
    best = 0
    for i, s in enumerate(sequence):
        if get(s, "stable") and get(s, "vaf_fir") >= v0 - max_drop:
            best = i
    return best


def step_with(sequence, n_free: int) -> FitResult:
    """The step of a reduction sequence with ``n_free`` free gains (named access, no magic index).

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence (:func:`reduction_sequence`).
    n_free : int
        Number of free gains.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        When no step has that many free gains.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0,
    ...               "none")
    >>> step_with([r], 8) is r
    True
    """
    for s in sequence:
        if len(s.free) == n_free:
            return s
    raise ValueError(f"no step with {n_free} free gains; the sequence has {[len(s.free) for s in sequence]}")


def follows(sequence, free_sets) -> bool:
    """Whether the leading steps of a reduction sequence keep the given free gains, step by step.

    Parameters
    ----------
    sequence : list of FitResult
        A reduction sequence, full model first.
    free_sets : sequence of iterable of str
        The free gains of each leading step (e.g. the kept gains of Table 4-1's rows,
        ``printed.free_gains``); as many steps are compared as there are sets.

    Returns
    -------
    bool
        False also when the sequence is shorter than ``free_sets``.

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0,
    ...               "none")
    >>> follows([r], [GAIN_NAMES]), follows([r], [GAIN_NAMES, GAIN_NAMES[:7]])
    (True, False)
    """
    free_sets = [set(f) for f in free_sets]
    return len(sequence) >= len(free_sets) and all(set(s.free) == f for s, f in zip(sequence, free_sets))


def vaf_by_size(sequence, orthogonal) -> pd.DataFrame:
    """VAF of the orthogonal and the greedy reduction for each model size.

    Parameters
    ----------
    sequence : list of FitResult
        The greedy reduction sequence (:func:`reduction_sequence`).
    orthogonal : list of dict
        :func:`orthogonal_reduction` (its ``n_params`` and ``vaf_fir``).

    Returns
    -------
    pandas.DataFrame
        One row per step of the orthogonal reduction: columns ``n`` (free parameters),
        ``VAF orthogonal (%)`` and ``VAF greedy (%)`` (NaN where the greedy sequence has no
        model of that size).

    Examples
    --------
    >>> r = FitResult(np.ones(8), GAIN_NAMES, 0.0, 97.0, 90.0, True, np.zeros(1), np.zeros((1, 8)), 0, 0.0,
    ...               "none")
    >>> vaf_by_size([r], [{"n_params": 8, "vaf_fir": 97.5}, {"n_params": 7, "vaf_fir": 90.0}]).shape
    (2, 3)
    """
    table = pd.DataFrame({"n": [s["n_params"] for s in orthogonal],
                          "VAF orthogonal (%)": [s["vaf_fir"] for s in orthogonal]})
    greedy = pd.DataFrame({"n": [len(s.free) for s in sequence],
                           "VAF greedy (%)": [s.vaf_fir for s in sequence]})
    return table.merge(greedy, on="n", how="left")


# --------------------------------------------------------------------- private
def _refit_without(method, problem, current, drop, free, n_restarts, seed):
    g0 = current.gains.copy()
    dropped = g0[GAIN_INDEX[drop]]
    g0[GAIN_INDEX[drop]] = 0.0
    if method.is_stable(problem, g0):
        return method.fit_gains(problem, g0, free)
    # continuation: shrink the dropped gain in halves, refitting the others
    g = current.gains.copy()
    for frac in (0.5, 0.25, 0.125, 0.0625):
        trial = g.copy()
        trial[GAIN_INDEX[drop]] = frac * dropped
        if not method.is_stable(problem, trial):
            break
        g = method.fit_gains(problem, trial, free, fixed={drop: frac * dropped}).gains
    g[GAIN_INDEX[drop]] = 0.0
    if method.is_stable(problem, g):
        return method.fit_gains(problem, g, free)
    for r in range(n_restarts):
        try:
            g = method.initial_gains(problem, seed + r, free, n_evaluate=20)
        except ValueError:
            continue
        return method.fit_gains(problem, g, free)
    g_fail = np.where(np.isin(GAIN_NAMES, free), g0, 0.0)
    return method.failed_fit(problem, g_fail, free)


def _ortho_step(res, removed, n_params):
    return {"n_params": int(n_params), "gains": res.gains.copy(), "vaf_fir": float(res.vaf_fir),
            "vaf_measured": float(res.vaf_measured), "cost": float(res.cost),
            "stable": bool(res.stable), "removed_direction": removed}
