"""Stability of rider-bicycle loops: closed-loop modes, delay margins and gain margins.

* :func:`stand_in` -- run 105's bicycle and a criterion template at any speed: the bicycle the
  published runs are analysed on (their own measurements are not in this repository);
* :func:`closed_loops` -- the closed loop of each run of a gain table (e.g. the fifteen runs of
  Schwab et al. 2013) on one bicycle at the run's speed: poles, dominant mode and the delay
  margin ``tau_max = min_i PM_i / omega_gc,i`` (:func:`bikeid_core.ident.output_error.delay_margin`);
* :func:`delay_margin_check` -- that margin checked against the poles of the loop with a Padé
  delay just below and just above it;
* :func:`stability_summary` -- how many loops are stable and the range of their margins;
* :func:`loop_margins` -- the gain and phase margins of an identified loop cut at the rider's
  torque (python-control's ``stability_margins`` of
  :func:`bikeid_core.models.systems.loop_transfer`), checked with the closed-loop poles.

References
----------
de Lange (2011), thesis eq 2-18, 4-42 and section 4-2-2; Schwab, de Lange, Happee & Moore (2013).
"""
from __future__ import annotations

import numpy as np

from bikeid_core import validate
from bikeid_core.ident import output_error
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models import systems, whipple
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES
from bikeid_core.thesis import printed
from bikeid_core.unavailable import needs_data

__all__ = ["stand_in", "closed_loops", "delay_margin_check", "stability_summary", "loop_margins"]


@needs_data
def stand_in(run) -> dict:
    """Run 105's bicycle and a criterion template at any speed (the stand-in of chapter 7).

    Parameters
    ----------
    run : bikeid_core.data.loader.Run or Unavailable
        Run 105 (a missing run's stand-in is passed through).

    Returns
    -------
    dict
        ``bike`` (:class:`~bikeid_core.models.whipple.WhippleModel` of the run's parameters),
        ``H_fw`` (eq 3-1, m) and ``template``: a :class:`~bikeid_core.ident.problem.FitProblem`
        at the run's mean speed (m/s) with a 16-sample zero record, for the loops of
        :func:`closed_loops` (``template.with_(v=...)``).

    Examples
    --------
    >>> from bikeid_core.unavailable import Unavailable
    >>> stand_in(Unavailable([105]))
    n/a (needs run 105)
    """
    bike = whipple.WhippleModel.from_parameters(run.parameters)
    w = np.zeros(16)
    template = FitProblem(bike, run.mean_speed, printed.H_FW_EQ_3_1, w, w, run.fs)
    return {"bike": bike, "H_fw": printed.H_FW_EQ_3_1, "template": template}


def _gain_vector(gains: dict) -> np.ndarray:
    k = np.zeros(len(GAIN_NAMES))
    for g, val in gains.items():
        k[GAIN_NAMES.index(g)] = val
    return k


def closed_loops(template, table, gains=FOUR_GAINS) -> list:
    """Closed-loop poles, dominant mode and delay margin of each run of a gain table.

    Parameters
    ----------
    template : bikeid_core.ident.problem.FitProblem
        The bicycle, ``H_fw`` and neuromuscular lag; its speed is replaced by each run's
        (``template.with_(v=...)``).
    table : pandas.DataFrame
        One row per run with columns ``run``, ``speed_m_s`` (m/s) and the gains
        (:func:`bikeid_core.data.published.read_schwab2013`).
    gains : sequence of str, optional
        The gain columns (``models.rider.GAIN_NAMES`` names; the others are zero).

    Returns
    -------
    list of dict
        Per run: ``run``, ``speed`` (m/s), ``gains``, ``poles`` (complex, 1/s, decreasing real
        part), ``stable``, ``dominant`` (the pole with the largest real part), ``omega_n``
        (rad/s), ``zeta`` (-), ``delay_margin_s`` (0 for an unstable loop) and
        ``phase_margin_deg`` (one per gain crossover).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from bikeid_core.ident.problem import FitProblem
    >>> from bikeid_core.models.whipple import WhippleModel, benchmark_parameters
    >>> p = FitProblem(WhippleModel.from_parameters(benchmark_parameters()), 3.0, [0.9, 0.01],
    ...                np.zeros(10), np.zeros(10), 200.0)
    >>> t = pd.DataFrame({"run": [1], "speed_m_s": [3.0], "k_phi_p": [1.0], "k_phi_d": [20.0],
    ...                   "k_delta_i": [2.0], "k_delta_d": [-4.0]})
    >>> cl = closed_loops(p, t)
    >>> cl[0]["stable"], round(cl[0]["delay_margin_s"], 3)
    (True, 0.035)
    """
    out = []
    for r in table.itertuples():
        p = template.with_(v=float(r.speed_m_s))
        g = {n: float(getattr(r, n)) for n in gains}
        k = _gain_vector(g)
        poles = output_error.loop_poles(p, k)
        dom = poles[0]
        stable = bool(poles.real.max() < 0)
        dm = output_error.delay_margin(p, k) if stable else {"delay_margin_s": 0.0, "phase_margin_deg": []}
        out.append({"run": int(r.run), "speed": float(r.speed_m_s), "gains": g,
                    "poles": poles, "stable": stable,
                    "dominant": complex(dom), "omega_n": float(abs(dom)),
                    "zeta": float(-dom.real / abs(dom)) if abs(dom) > 0 else 1.0,
                    "delay_margin_s": float(dm["delay_margin_s"]),
                    "phase_margin_deg": [float(x) for x in dm["phase_margin_deg"]]})
    return out


def delay_margin_check(template, loops: list, order: int = 6, factor: float = 0.03) -> dict:
    """Check each stable loop's delay margin against the poles of the loop with a Padé delay.

    For each stable loop the closed loop with a Padé delay (``order``) of ``(1 - factor)``
    times the margin must be stable and with ``(1 + factor)`` times unstable.

    Parameters
    ----------
    template : bikeid_core.ident.problem.FitProblem
        As given to :func:`closed_loops`.
    loops : list of dict
        :func:`closed_loops`.
    order : int, optional
        Padé order.
    factor : float, optional
        Relative bracket (-), in (0, 1).

    Returns
    -------
    dict
        ``agree`` (bool), ``n_checked``, ``failures`` (run ids), ``pade_order``, ``bracket``.

    Examples
    --------
    >>> delay_margin_check(None, [])
    {'agree': True, 'n_checked': 0, 'failures': [], 'pade_order': 6, 'bracket': 0.03}
    """
    order = validate.integer("order", order, lo=1)
    factor = validate.real("factor", factor, 0.0, 1.0, lo_open=True, hi_open=True)
    fails, n = [], 0
    for c in loops:
        if not c["stable"] or not np.isfinite(c["delay_margin_s"]):
            continue
        n += 1
        k = _gain_vector(c["gains"])
        p = template.with_(v=c["speed"], delay="pade", pade_order=order)
        tau = c["delay_margin_s"]
        lo = output_error.loop_poles(p.with_(tau_d=(1 - factor) * tau), k).real.max() < 0
        hi = output_error.loop_poles(p.with_(tau_d=(1 + factor) * tau), k).real.max() < 0
        if not (lo and not hi):
            fails.append(c["run"])
    return {"agree": not fails, "n_checked": n, "failures": fails, "pade_order": order, "bracket": factor}


def stability_summary(loops: list) -> dict:
    """How many loops are stable, and the range of the stable loops' delay margins.

    Parameters
    ----------
    loops : list of dict
        :func:`closed_loops`.

    Returns
    -------
    dict
        ``n_stable``, ``delay_margin_ms`` ([smallest, largest] over the stable loops, ms; None
        when none is stable).

    Examples
    --------
    >>> stability_summary([{"stable": True, "delay_margin_s": 0.05}, {"stable": False, "delay_margin_s": 0.0}])
    {'n_stable': 1, 'delay_margin_ms': [50.0, 50.0]}
    """
    dm = [1e3 * c["delay_margin_s"] for c in loops if c["stable"]]
    return {"n_stable": int(sum(c["stable"] for c in loops)), "delay_margin_ms": [min(dm), max(dm)] if dm else None}


def loop_margins(res, factors=(0.97, 1.03)) -> dict:
    """Gain and phase margins of an identified loop, checked against the closed-loop poles.

    The loop is cut at the rider's torque (:func:`bikeid_core.models.systems.loop_transfer`); the
    open loop is unstable at treadmill speeds (weave), so the loop is stable for a *band* of gain
    factors, from the lower to the upper gain margin. The check scales all gains by each margin
    times ``factors`` and reports the largest real part of the closed-loop poles: negative just
    inside the band, positive just outside.

    Parameters
    ----------
    res : bikeid_core.ident.pipeline.Identification
        An identification (its ``speed``, ``all_gains``, ``settings`` and the bicycle parameters
        of its ``metadata``).
    factors : tuple of float, optional
        Just inside / outside a margin (multiplied with the lower margin and the upper margin).

    Returns
    -------
    dict
        ``gain_margins`` (-, each crossing of -180 deg), ``gain_crossing`` (rad/s),
        ``lower_gain_margin``, ``upper_gain_margin`` (the band), ``phase_margins`` (deg, each unit-gain
        crossing), ``phase_crossing`` (rad/s), ``phase_margin`` and ``phase_margin_frequency``
        (python-control's ``stability_margins``: deg, rad/s), ``open_loop_unstable`` (number of
        open-loop poles with a positive real part), ``check`` (factor -> largest real part of the
        closed-loop poles, 1/s).

    Examples
    --------
    >>> from bikeid_core.ident import pipeline, synthetic
    >>> run = synthetic.simulate_run(3.2, {"k_phi_p": 20.0, "k_phi_d": 2.0, "k_delta_d": -4.0},
    ...                              remnant_scale=0.0, bicycle="benchmark", duration=20.0)  # doctest: +SKIP
    >>> m = loop_margins(pipeline.identify(run, n_boot=0))                                   # doctest: +SKIP
    >>> m["lower_gain_margin"] < 1 < m["upper_gain_margin"]                                  # doctest: +SKIP
    True
    """
    import control  # deferred: python-control is a heavy import

    s, md = res.settings, res.metadata
    L = systems.loop_transfer(md["bicycle_parameters"], res.speed, res.all_gains, omega_c=s["omega_c"],
                              zeta=s["zeta"], delay=s["delay"], tau_d=s["tau_d"])
    gm_min, pm_min, _, _, w_pm, _ = control.stability_margins(L)
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L, returnall=True)
    keep = np.isfinite(gm) & (gm < 1e6)
    gm, wpc = np.asarray(gm)[keep], np.asarray(wpc)[keep]
    lo = float(np.max(gm[gm < 1.0])) if np.any(gm < 1.0) else None
    hi = float(np.min(gm[gm > 1.0])) if np.any(gm > 1.0) else None
    check = {}
    for margin in (lo, hi):
        if margin is None:
            continue
        for f in factors:
            g = {k: v * margin * f for k, v in res.all_gains.items()}
            G = systems.identified_loop(md["bicycle_parameters"], res.speed, g, s["H_fw"],
                                        omega_c=s["omega_c"], zeta=s["zeta"])
            check[round(margin * f, 6)] = float(np.max(np.real(G.poles())))
    return {"gain_margins": [float(x) for x in gm], "gain_crossing": [float(x) for x in wpc],
            "lower_gain_margin": lo, "upper_gain_margin": hi,
            "phase_margins": [float(x) for x in pm], "phase_crossing": [float(x) for x in wgc],
            "phase_margin": float(pm_min), "phase_margin_frequency": float(w_pm),
            "open_loop_unstable": int(np.sum(np.real(L.poles()) > 1e-9)), "check": check}
