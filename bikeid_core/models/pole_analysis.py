"""What the closed-loop poles say: agreement with reference poles, rounding shifts, delays.

The closed loop of bicycle and rider (:func:`bikeid_core.models.loop.closed_loop_poles`) is
compared with a set of reference poles (thesis Table 4-2, conjugates included) after
pairing them by :func:`bikeid_core.models.loop.match_poles`:

- :func:`matched_poles`: all poles of one loop, those paired with the reference and their
  relative errors;
- :func:`scan_zeta`: which of several gain sets and damping ratios of the neuromuscular lag
  (eq 2-17) reproduce their reference poles (the search behind Table 4-1 / Table 4-2 and
  erratum ``eq-2-17-zeta``);
- :func:`rounding_shift`: how far the paired poles move when the gains are perturbed within
  their printed rounding;
- :func:`delay_growth_rates`: the largest growth rate of the loop with a delay modelled as a
  Padé approximation (eq 4-42) or as an exact number of samples (§4-2-2).

A case is a ``(v, gains, reference poles)`` triple, as in
:func:`bikeid_core.models.neuromuscular.fit_zeta`.

Examples
--------
>>> from bikeid_core.models.whipple import thesis_model
>>> from bikeid_core.thesis import printed
>>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
>>> cases = [(3.2, g, printed.TABLE_4_2[105])]
>>> s = scan_zeta(thesis_model(), cases, [2 ** -0.5, 2 ** 0.5], printed.H_FW_EQ_3_1)
>>> s["max_rel_error"].round(2).tolist(), bool(s["max_real"][0, 0] < 0)
([[0.04, 0.69]], True)
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate
from bikeid_core.models import loop
from bikeid_core.models.rider import ZETA, RiderGains, RiderModel
from bikeid_core.models.whipple import WhippleModel

__all__ = ["matched_poles", "scan_zeta", "rounding_shift", "delay_growth_rates"]


def matched_poles(bike: WhippleModel, v: float, gains: RiderGains, reference, H_fw,
                  zeta: float = ZETA) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-loop poles (tau_d = 0) paired with reference poles.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s).
    gains : RiderGains
        Rider gains.
    reference : array_like, shape (k,), complex
        Reference poles (1/s), conjugates included.
    H_fw : array_like, shape (2,)
        Force map (m).
    zeta : float, default :data:`bikeid_core.models.rider.ZETA`
        Damping ratio of the neuromuscular lag (eq 2-17), > 0.

    Returns
    -------
    poles : ndarray, shape (n,), complex
        All closed-loop poles (1/s).
    matched : ndarray, shape (k,), complex
        The poles paired with ``reference`` (:func:`bikeid_core.models.loop.match_poles`);
        NaN when the loop has fewer than ``k`` poles.
    relative : ndarray, shape (k,)
        ``|matched - reference| / |reference|``; NaN when the loop has fewer than ``k`` poles.

    Examples
    --------
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.thesis import printed
    >>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    >>> p, m, e = matched_poles(thesis_model(), 3.2, g, printed.TABLE_4_2[105], printed.H_FW_EQ_3_1)
    >>> p.size, bool(e.max() < 0.05)
    (7, True)
    """
    reference = np.atleast_1d(np.asarray(reference, dtype=complex))
    poles = loop.closed_loop_poles(bike, float(v), RiderModel(gains, zeta=zeta), H_fw)
    if poles.size < reference.size:
        return poles, np.full(reference.size, np.nan + 0j), np.full(reference.size, np.nan)
    return (poles, *loop.match_poles(poles, reference))


def scan_zeta(bike: WhippleModel, cases, zetas, H_fw) -> dict:
    """Agreement of each case's closed loop with its reference poles, for several damping ratios.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    cases : iterable of (float, RiderGains, array_like)
        ``(v, gains, reference poles)``: forward speed (m/s), rider gains (tau_d = 0), the
        reference closed-loop poles (1/s, conjugates included).
    zetas : sequence of float
        Damping ratios of the neuromuscular lag (eq 2-17) to try, each > 0.
    H_fw : array_like, shape (2,)
        Force map (m).

    Returns
    -------
    dict of str to ndarray, each shape (n_cases, n_zetas)
        ``n_poles`` (number of closed-loop poles), ``max_rel_error`` (largest
        ``|p - p_ref| / |p_ref|`` after pairing; NaN when the loop has fewer poles than the
        reference) and ``max_real`` (largest real part, 1/s: the loop is stable when < 0).

    Raises
    ------
    ValueError
        No case, no damping ratio, or a damping ratio that is not > 0.

    References
    ----------
    de Lange (2011), eq 2-17 and Tables 4-1, 4-2.

    Examples
    --------
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.thesis import printed
    >>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    >>> scan_zeta(thesis_model(), [(3.2, g, printed.TABLE_4_2[105])], [1.0], printed.H_FW_EQ_3_1)["n_poles"]
    array([[7]])
    """
    zetas = [validate.positive(f"zetas[{i}]", z) for i, z in enumerate(validate.nonempty("zetas", zetas))]
    cases = list(cases)
    if not cases:
        raise ValueError("cases must hold at least one (v, gains, reference poles) triple")
    n = np.zeros((len(cases), len(zetas)), dtype=int)
    err, max_real = np.zeros(n.shape), np.zeros(n.shape)
    for i, (v, gains, reference) in enumerate(cases):
        for j, zeta in enumerate(zetas):
            poles, _, rel = matched_poles(bike, v, gains, reference, H_fw, zeta)
            n[i, j], err[i, j], max_real[i, j] = poles.size, rel.max(), poles.real.max()
    return {"n_poles": n, "max_rel_error": err, "max_real": max_real}


def rounding_shift(bike: WhippleModel, v: float, gains: RiderGains, reference, H_fw, rng,
                   n_draws: int = 100, half_width: float = 0.005, zeta: float = ZETA) -> float:
    """Largest shift of the paired closed-loop poles when the gains move within their rounding.

    Every non-zero gain is perturbed uniformly by up to ``±half_width`` (the rounding of gains
    printed with two decimals), ``n_draws`` times, from ``rng``; the removed (zero) gains
    stay zero.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s).
    gains : RiderGains
        The printed gains.
    reference : array_like, shape (k,), complex
        Reference poles (1/s) the poles are paired with.
    H_fw : array_like, shape (2,)
        Force map (m).
    rng : numpy.random.Generator
        Random stream (``numpy.random.default_rng(seed)``); ``n_draws`` vectors of 8 uniform
        numbers are drawn from it.
    n_draws : int, default 100
        Perturbed gain sets, >= 1.
    half_width : float, default 0.005
        Largest gain perturbation (gain units), >= 0.
    zeta : float, default :data:`bikeid_core.models.rider.ZETA`
        Damping ratio of the neuromuscular lag.

    Returns
    -------
    float
        ``max |p_perturbed - p|`` over the draws and the paired poles (1/s).

    Raises
    ------
    ValueError
        ``n_draws`` not an integer >= 1, or ``half_width`` < 0.

    Examples
    --------
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.thesis import printed
    >>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    >>> s = rounding_shift(thesis_model(), 3.2, g, printed.TABLE_4_2[105], printed.H_FW_EQ_3_1,
    ...                    np.random.default_rng(1), n_draws=3)
    >>> 0 < s < 0.1
    True
    """
    try:
        n_draws = validate.integer("n_draws", n_draws, 1)
    except TypeError as exc:
        raise ValueError(str(exc)) from None
    half_width = validate.real("half_width", half_width, 0.0)
    ours = matched_poles(bike, v, gains, reference, H_fw, zeta)[1]
    shifts = []
    for _ in range(n_draws):
        a = gains.as_array()
        a = a + np.where(a != 0, rng.uniform(-half_width, half_width, a.size), 0.0)
        shifts.append(np.abs(matched_poles(bike, v, RiderGains.from_array(a), reference, H_fw, zeta)[1]
                             - ours).max())
    return float(max(shifts))


def delay_growth_rates(bike: WhippleModel, v: float, gains: RiderGains, taus, H_fw,
                       fs_exact: float = 1000.0, pade_orders=(2, 6)) -> dict:
    """Largest growth rate of the closed loop with a delay, for Padé and exact delays.

    For each delay ``tau_d``: the largest real part of the continuous poles with a Padé
    approximation of each order (eq 4-42 for order 2), and an exact delay of
    ``round(tau_d * fs_exact)`` samples in the discrete loop, converted to a continuous
    growth rate ``fs_exact * ln(max |z|)``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    v : float
        Forward speed (m/s).
    gains : RiderGains
        Rider gains.
    taus : sequence of float
        Delays (s), each > 0.
    H_fw : array_like, shape (2,)
        Force map (m).
    fs_exact : float, default 1000.0
        Sample rate of the exact-delay loop (Hz), > 0.
    pade_orders : sequence of int, default (2, 6)
        Orders of the Padé approximations.

    Returns
    -------
    dict
        ``pade`` (ndarray, shape (n_taus, n_orders), 1/s), ``exact`` (ndarray, shape
        (n_taus,), 1/s) and ``samples`` (ndarray of int, shape (n_taus,): the delay in
        samples at ``fs_exact``). The loop is stable where the rate is < 0.

    Raises
    ------
    ValueError
        No delay, a delay that is not > 0, or ``fs_exact`` not > 0.

    References
    ----------
    de Lange (2011), section 4-2-2, eq 4-42.

    Examples
    --------
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.thesis import printed
    >>> g = RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    >>> r = delay_growth_rates(thesis_model(), 3.2, g, [1e-6, 0.01], printed.H_FW_EQ_3_1)
    >>> bool((r["pade"] < 0).all()), r["samples"].tolist()
    (True, [0, 10])
    """
    fs_exact = validate.positive("fs_exact", fs_exact, unit="Hz")
    taus = [validate.positive(f"taus[{i}]", t, unit="s")
            for i, t in enumerate(validate.nonempty("taus", taus))]
    v = float(v)

    def rider(tau, **delay):
        return RiderModel(gains, tau_d=tau, **delay)

    pade = np.array([[loop.closed_loop_poles(bike, v, rider(tau, delay="pade", pade_order=k), H_fw).real.max()
                      for k in pade_orders] for tau in taus])
    exact = [loop.closed_loop_matrices(bike, v, rider(tau, delay="exact"), H_fw, fs=fs_exact)[0]
             for tau in taus]
    rho = np.array([np.abs(np.linalg.eigvals(Ad)).max() for Ad in exact])
    return {"pade": pade, "exact": fs_exact * np.log(rho),
            "samples": np.array([int(round(tau * fs_exact)) for tau in taus])}
