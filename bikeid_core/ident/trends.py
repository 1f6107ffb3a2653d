"""Rider gains against forward speed: power-law and constant models with stated uncertainty.

The fifteen runs of Schwab et al. (2013) give each gain at five speeds (three runs each).
For one gain ``k`` with a fixed sign the model is the power law

.. math:: \\lvert k(v)\\rvert = a\\,v^{b}, \\qquad \\ln\\lvert k\\rvert = \\ln a + b \\ln v + \\varepsilon,

fitted by ordinary least squares in log-log coordinates (a multiplicative error: the scatter
of the gains grows with their size). The exponent's 95 % interval uses Student's t with
``n - 2`` degrees of freedom; :func:`exponent_test` tests a given exponent (``b = 2`` for the
heading-control argument for ``k_delta_i``, ``b = 0`` for "no speed dependence").
Independently of any model, :func:`speed_anova` asks whether the five group means differ at
all (one-way analysis of variance on ``ln|k|``), and :func:`gain_trends` puts the tests
together and picks the model per gain: the power law when ``b = 0`` is rejected at level
``alpha``, else a constant (the mean with its standard error).

The optimal-control view of the same runs: :func:`inverse_lqr` fits each run's diagonal LQR
weights (:func:`bikeid_core.models.optimal.fit_weights`) and applies Kalman's optimality test to
its gains; :func:`lqr_summary` gives the errors, the test's outcome and the determined weights per
speed group.

References
----------
Schwab, de Lange, Happee & Moore (2013), the table of identified gains.
Montgomery & Runger, *Applied statistics and probability for engineers*, ch. 11 and 13
(regression and one-way ANOVA).
"""
from __future__ import annotations

import numpy as np
import scipy.stats

from bikeid_core import validate
from bikeid_core.data import published
from bikeid_core.models import optimal
from bikeid_core.models.rider import FOUR_GAINS

__all__ = [
    "power_law_fit",
    "exponent_test",
    "speed_anova",
    "gain_trends",
    "power_law",
    "within_group_scatter",
    "power_law_bands",
    "inverse_lqr",
    "lqr_summary",
]


def power_law_fit(v, k) -> dict:
    """Fit ``|k| = a v^b`` by least squares on ``ln|k|`` against ``ln v``.

    Parameters
    ----------
    v : array_like, shape (n,)
        Forward speeds (m/s), > 0, at least three distinct values.
    k : array_like, shape (n,)
        Gains (any unit), all non-zero and of one sign.

    Returns
    -------
    dict
        ``a`` (unit of k at 1 m/s, with the sign of k), ``b`` (-), ``se_b``, ``ci95_b``
        (lo, hi), ``se_ln_a``, ``ci95_a`` (lo, hi, with the sign of k), ``cov`` (2x2
        covariance of ``[ln|a|, b]``), ``s_ln`` (residual standard deviation of ln|k|),
        ``r2``, ``n``, ``dof``, ``sign`` (+1 or -1).

    Raises
    ------
    ValueError
        For non-positive speeds, zero gains or mixed signs, fewer than three distinct speeds.

    References
    ----------
    Least squares in log-log coordinates (Montgomery & Runger, ch. 11).

    Examples
    --------
    >>> v = np.array([1.0, 2.0, 4.0, 8.0])
    >>> fit = power_law_fit(v, 3.0 * v**2)
    >>> round(fit["a"], 6), round(fit["b"], 6)
    (3.0, 2.0)
    """
    v = validate.finite_array("v", v, ndim=1)
    k = validate.finite_array("k", k, ndim=1)
    if v.shape != k.shape:
        raise ValueError(f"v and k must have the same length, got {v.size} and {k.size}")
    if np.any(v <= 0):
        raise ValueError(f"v (m/s) must be > 0 for a power law, got min {v.min()}")
    if np.any(k == 0) or not (np.all(k > 0) or np.all(k < 0)):
        raise ValueError("k must be non-zero and of one sign for a power law, got "
                         f"{int(np.sum(k > 0))} positive, {int(np.sum(k < 0))} negative, "
                         f"{int(np.sum(k == 0))} zero")
    if np.unique(v).size < 3:
        raise ValueError(f"need at least three distinct speeds, got {np.unique(v).size}")
    sign = 1.0 if k[0] > 0 else -1.0
    x, y = np.log(v), np.log(np.abs(k))
    X = np.column_stack([np.ones_like(x), x])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    n = v.size
    dof = n - 2
    s2 = float(r @ r) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    t = scipy.stats.t.ppf(0.975, dof)
    se = np.sqrt(np.diag(cov))
    ln_a, b = coef
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return {"a": sign * float(np.exp(ln_a)), "b": float(b), "se_b": float(se[1]),
            "ci95_b": (float(b - t * se[1]), float(b + t * se[1])), "se_ln_a": float(se[0]),
            "ci95_a": tuple(sorted((sign * float(np.exp(ln_a - t * se[0])), sign * float(np.exp(ln_a + t * se[0]))))),
            "cov": cov, "s_ln": float(np.sqrt(s2)), "r2": 1.0 - float(r @ r) / ss_tot if ss_tot > 0 else 1.0,
            "n": int(n), "dof": int(dof), "sign": int(sign)}


def power_law(fit: dict, v) -> np.ndarray:
    """Evaluate a fitted power law ``a v^b``.

    Parameters
    ----------
    fit : dict
        Output of :func:`power_law_fit` (keys ``a``, ``b``).
    v : array_like
        Speeds (m/s), > 0.

    Returns
    -------
    ndarray
        Gains, same shape as ``v`` (unit of the fitted gain).

    Examples
    --------
    >>> power_law({"a": 2.0, "b": 2.0}, [1.0, 3.0]).tolist()
    [2.0, 18.0]
    """
    v = np.asarray(v, dtype=float)
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise ValueError("v (m/s) must be finite and > 0")
    return fit["a"] * v ** fit["b"]


def exponent_test(fit: dict, b0: float) -> dict:
    """Two-sided t test of ``b = b0`` for a fitted power law.

    Parameters
    ----------
    fit : dict
        Output of :func:`power_law_fit`.
    b0 : float
        Hypothesised exponent (-).

    Returns
    -------
    dict
        ``b0``, ``t`` (-), ``p`` (two-sided p-value), ``dof``.

    Examples
    --------
    >>> exponent_test({"b": 2.5, "se_b": 0.25, "dof": 13}, 2.0)["t"]
    2.0
    """
    b0 = validate.real("b0", b0)
    t = (fit["b"] - b0) / fit["se_b"] if fit["se_b"] > 0 else (0.0 if fit["b"] == b0 else np.inf)
    p = 2.0 * scipy.stats.t.sf(abs(t), fit["dof"])
    return {"b0": b0, "t": float(t), "p": float(p), "dof": int(fit["dof"])}


def speed_anova(v, k, groups=None) -> dict:
    """One-way ANOVA of ``ln|k|`` across speed groups: do the group means differ at all?

    Parameters
    ----------
    v : array_like, shape (n,)
        Group label of each run (e.g. the nominal speed, m/s).
    k : array_like, shape (n,)
        Gains, non-zero, one sign.
    groups : sequence, optional
        Group labels to use (default: the distinct values of ``v``); each needs >= 2 runs.

    Returns
    -------
    dict
        ``F`` (-), ``p``, ``dof`` (between, within), ``group_mean`` (dict label -> mean of k),
        ``group_sd`` (dict label -> sample standard deviation of k).

    Examples
    --------
    >>> out = speed_anova([1, 1, 2, 2], [1.0, 1.1, 2.0, 2.1])
    >>> bool(out["p"] < 0.05)
    True
    """
    v = validate.finite_array("v", v, ndim=1)
    k = validate.finite_array("k", k, ndim=1)
    if v.shape != k.shape:
        raise ValueError(f"v and k must have the same length, got {v.size} and {k.size}")
    if np.any(k == 0) or not (np.all(k > 0) or np.all(k < 0)):
        raise ValueError("k must be non-zero and of one sign")
    labels = sorted(set(v.tolist())) if groups is None else list(groups)
    y = np.log(np.abs(k))
    samples = [y[v == g] for g in labels]
    if any(s.size < 2 for s in samples):
        raise ValueError(f"each group needs at least two runs, got sizes {[s.size for s in samples]}")
    F, p = scipy.stats.f_oneway(*samples)
    return {"F": float(F), "p": float(p), "dof": (len(samples) - 1, int(y.size - len(samples))),
            "group_mean": {float(g): float(np.mean(k[v == g])) for g in labels},
            "group_sd": {float(g): float(np.std(k[v == g], ddof=1)) for g in labels}}


def gain_trends(table, gains=FOUR_GAINS, *, speed="speed_m_s",
                group="speed_group", alpha: float = 0.05, b_heading: float = 2.0) -> dict:
    """Speed models of each gain: power law, tests of ``b = 0`` and ``b = 2``, ANOVA, choice.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run, with the speed, group and gain columns
        (:func:`bikeid_core.data.published.read_schwab2013`).
    gains : sequence of str, optional
        Gain columns to model.
    speed, group : str, optional
        Column names of the measured speed (m/s) and the speed group.
    alpha : float, optional
        Test level (default 0.05).
    b_heading : float, optional
        Exponent of the heading-control argument, tested for every gain (default 2).

    Returns
    -------
    dict
        Per gain: ``power_law`` (:func:`power_law_fit` without ``cov``), ``test_b0``,
        ``test_heading`` (:func:`exponent_test`), ``anova`` (:func:`speed_anova`),
        ``constant`` (``mean``, ``se``, ``ci95``), ``model`` (``"power law"`` or
        ``"constant"``) and ``speed_dependent`` (bool: ``b = 0`` rejected at ``alpha``).

    Examples
    --------
    >>> from bikeid_core.data.published import read_schwab2013
    >>> tr = gain_trends(read_schwab2013())
    >>> tr["k_delta_i"]["model"]
    'power law'
    """
    alpha = validate.real("alpha", alpha, 0.0, 1.0, lo_open=True, hi_open=True)
    out = {}
    for name in gains:
        if name not in table.columns:
            raise ValueError(f"gain column {name!r} not in the table; columns: {list(table.columns)}")
        v = table[speed].to_numpy(float)
        k = table[name].to_numpy(float)
        fit = power_law_fit(v, k)
        t0 = exponent_test(fit, 0.0)
        th = exponent_test(fit, b_heading)
        an = speed_anova(table[group].to_numpy(float), k)
        n = k.size
        se = float(np.std(k, ddof=1) / np.sqrt(n))
        tq = scipy.stats.t.ppf(0.975, n - 1)
        dep = bool(t0["p"] < alpha)
        out[name] = {"power_law": {key: val for key, val in fit.items() if key != "cov"},
                     "cov_ln_a_b": fit["cov"].tolist(),
                     "test_b0": t0, "test_heading": th, "anova": an,
                     "constant": {"mean": float(np.mean(k)), "se": se,
                                  "ci95": (float(np.mean(k) - tq * se), float(np.mean(k) + tq * se))},
                     "model": "power law" if dep else "constant", "speed_dependent": dep}
    return out


def within_group_scatter(table, gains=FOUR_GAINS, *,
                         group="speed_group") -> dict:
    """Pooled within-speed-group standard deviation of ``ln|k|``: the run-to-run relative scatter.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run with the group and gain columns.
    gains : sequence of str, optional
        Gain columns.
    group : str, optional
        Group column.

    Returns
    -------
    dict
        Gain -> pooled standard deviation of ``ln|k|`` (-, about the relative scatter),
        ``sqrt(sum of within-group squared deviations / (n - n_groups))``.

    Examples
    --------
    >>> from bikeid_core.data.published import read_schwab2013
    >>> s = within_group_scatter(read_schwab2013())
    >>> 0.0 < s["k_delta_i"] < s["k_phi_p"]
    True
    """
    out = {}
    for name in gains:
        y = np.log(np.abs(table[name].to_numpy(float)))
        g = table[group].to_numpy(float)
        ss = sum(float(np.sum((y[g == u] - y[g == u].mean()) ** 2)) for u in np.unique(g))
        out[name] = float(np.sqrt(ss / (y.size - np.unique(g).size)))
    return out


def power_law_bands(tr: dict, v) -> dict:
    """Fitted curve and 95 % band of the mean curve for each power-law gain.

    Parameters
    ----------
    tr : dict
        :func:`gain_trends` output.
    v : array_like, shape (m,)
        Speeds (m/s), > 0.

    Returns
    -------
    dict
        Gain -> ``(curve, lower, upper)`` arrays of shape (m,); for a gain whose model is a
        constant, the mean and its 95 % interval.

    Examples
    --------
    >>> from bikeid_core.data.published import read_schwab2013
    >>> b = power_law_bands(gain_trends(read_schwab2013()), [3.0])
    >>> bool(b["k_delta_i"][1][0] < b["k_delta_i"][0][0] < b["k_delta_i"][2][0])
    True
    """
    v = np.asarray(v, dtype=float)
    if np.any(~np.isfinite(v)) or np.any(v <= 0):
        raise ValueError("v (m/s) must be finite and > 0")
    out = {}
    for name, d in tr.items():
        if d["model"] == "constant":
            c = d["constant"]
            out[name] = (np.full(v.shape, c["mean"]), np.full(v.shape, c["ci95"][0]), np.full(v.shape, c["ci95"][1]))
            continue
        pl = d["power_law"]
        cov = np.asarray(d["cov_ln_a_b"])
        X = np.column_stack([np.ones_like(v), np.log(v)])
        ln_k = np.log(abs(pl["a"])) + pl["b"] * np.log(v)
        se = np.sqrt(np.einsum("ij,jk,ik->i", X, cov, X))
        t = scipy.stats.t.ppf(0.975, pl["dof"])
        s = pl["sign"]
        lo, hi = s * np.exp(ln_k - t * se), s * np.exp(ln_k + t * se)
        out[name] = (s * np.exp(ln_k), np.minimum(lo, hi), np.maximum(lo, hi))
    return out


def inverse_lqr(table, bike, sigma: dict, n_starts: int = 6, gains=FOUR_GAINS) -> list:
    """Inverse optimal control per run: diagonal-Q LQR fit and Kalman's optimality test.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per run: ``run``, ``speed_m_s`` (m/s) and the gains (:func:`read_schwab2013
        <bikeid_core.data.published.read_schwab2013>`).
    bike : bikeid_core.models.whipple.WhippleModel
        The bicycle (a stand-in for the runs').
    sigma : dict
        Relative uncertainty per gain (-), e.g. :func:`within_group_scatter`.
    n_starts : int, optional
        Seeded random starts of each fit (the seed is the run id).
    gains : sequence of str, optional
        The gains matched.

    Returns
    -------
    list of dict
        Per run: ``run``, ``speed`` (m/s), the :func:`bikeid_core.models.optimal.fit_weights` keys,
        ``kalman`` (:func:`bikeid_core.models.optimal.return_difference` of the identified
        gains with ``k_delta_p = 0``), ``passive_steer_stiffness`` (N m/rad).

    Examples
    --------
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> t = published.read_schwab2013().iloc[-1:]
    >>> bike = WhippleModel.from_parameters(benchmark_parameters())
    >>> f = inverse_lqr(t, bike, within_group_scatter(published.read_schwab2013()), n_starts=1)
    >>> sorted(f[0]["kalman"])[:2], len(f[0]["log10_q"])
    (['min', 'omega_min'], 5)
    """
    out = []
    for r in table.itertuples():
        v = float(r.speed_m_s)
        g = {n: float(getattr(r, n)) for n in gains}
        fw = optimal.fit_weights(bike, v, g, sigma=sigma, seed=int(r.run), n_starts=n_starts)
        kal = optimal.return_difference(bike, v, optimal.pid_to_state_feedback(g, v, bike))
        kdd = float(bike.g * bike.K0[1, 1] + v**2 * bike.K2[1, 1])
        out.append({"run": int(r.run), "speed": v, **fw, "kalman": kal, "passive_steer_stiffness": kdd})
    return out


def lqr_summary(fits: list) -> dict:
    """Headline numbers of :func:`inverse_lqr`.

    Parameters
    ----------
    fits : list of dict
        :func:`inverse_lqr`, one dict per run.

    Returns
    -------
    dict
        ``median_abs_error_pct``, ``max_abs_error_pct`` (over gains and runs, %),
        ``n_kalman_optimal``, ``kalman_speeds`` (speed groups of the optimal runs, m/s),
        ``k_delta_p_range`` ([min, max] of the LQR's steer-angle gain, N m/rad) and
        ``log10_q_by_speed`` (state -> speed group -> median determined ``log10 q``).

    Examples
    --------
    >>> f = [{"speed": 3.2, "rel_error": {"k": 0.1}, "kalman": {"optimal": False},
    ...       "lqr_gains": {"k_delta_p": 5.0}, "log10_q": {"psi": 2.0}, "determined": {"psi": True}}]
    >>> s = lqr_summary(f)
    >>> round(s["median_abs_error_pct"], 6), s["log10_q_by_speed"]["psi"]
    (10.0, {3.2: 2.0})
    """
    err = np.array([abs(e) for f in fits for e in f["rel_error"].values()]) * 100.0
    opt = [f for f in fits if f["kalman"]["optimal"]]
    kdp = [f["lqr_gains"]["k_delta_p"] for f in fits]
    weights = {}
    for s in fits[0]["log10_q"] if fits else ():
        groups = {}
        for f in fits:
            if f["determined"][s]:
                groups.setdefault(published.speed_group(f["speed"]), []).append(f["log10_q"][s])
        weights[s] = {v: float(np.median(q)) for v, q in sorted(groups.items())}
    return {"median_abs_error_pct": float(np.median(err)), "max_abs_error_pct": float(err.max()),
            "n_kalman_optimal": len(opt), "kalman_speeds": sorted({published.speed_group(f["speed"]) for f in opt}),
            "k_delta_p_range": [min(kdp), max(kdp)], "log10_q_by_speed": weights}
