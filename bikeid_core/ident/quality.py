"""A quality verdict on one identification: is this run's answer to be trusted?

:func:`assess` checks what the identification chain (:func:`bikeid_core.ident.pipeline.identify`)
found and returns ``{"ok": bool, "flags": [{"code", "message"}, ...]}``; ``ok`` is True when
no flag is raised. The checks (thresholds are module constants):

``few_pulses``
    fewer than :data:`MIN_PULSES` pull-force pulses: too little excitation for eight, or
    even four, gains;
``low_vaf``
    the model explains less than :data:`MIN_VAF` % of its fit target, or less than
    :data:`MIN_VAF_MEASURED` % of the measured steer angle;
``gains_undetermined``
    a gain's relative standard error (Jacobian or bootstrap, robust) above
    :data:`MAX_RELATIVE_SE`, or a Jacobian whose normalised condition number exceeds
    :data:`MAX_CONDITION` (near-singular: the data cannot tell the gains apart);
``bootstrap_runaway``
    more than :data:`MAX_RUNAWAY_FRACTION` of the bootstrap replicates ran away (a gain
    beyond 10x its optimum) or ended unstable;
``speed_not_steady``
    the forward speed over the kept samples is not steady: the means of its
    :data:`SPEED_SEGMENTS` equal segments span more than :data:`MAX_SPEED_SPREAD` of the mean
    (the model assumes one constant speed);
``unstable_loop``
    the identified closed loop has a pole with a non-negative real part;
``loop_slower_than_window``
    (two-stage method) the slowest closed-loop mode still holds more than
    :data:`MAX_RESIDUAL_AT_WINDOW_END` of its amplitude at the end of the FIR window, so the
    FIR estimate cuts off part of the impulse response and biases the gains;
``not_stationary``, ``input_residual_correlation``, ``model_inadequate``
    a failed adequacy check (:mod:`bikeid_core.ident.adequacy`, ``checks``): the gains of the
    two parts of the run disagree, the residual is correlated with the pull force, or two
    consistent estimators disagree beyond their sampling error. The checks themselves are in
    the verdict's ``checks`` (name -> ``statistic``, ``threshold``, ``passed``).

Examples
--------
>>> v = assess(n_pulses=1, vaf=95.0, vaf_measured=0.2, gains={"k_phi_p": 27136.0},
...            stderr={"k_phi_p": 2.6e8}, jacobian=None, bootstrap=None,
...            poles=np.array([-1.0 + 2.0j, -1.0 - 2.0j]), speed=np.full(1000, 3.0), fs=200.0)
>>> v["ok"], [f["code"] for f in v["flags"]]
(False, ['few_pulses', 'low_vaf', 'gains_undetermined'])
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["MIN_PULSES", "MIN_VAF", "MIN_VAF_MEASURED", "MAX_RELATIVE_SE", "MAX_CONDITION",
           "MAX_RUNAWAY_FRACTION", "SPEED_SEGMENTS", "MAX_SPEED_SPREAD", "MAX_RESIDUAL_AT_WINDOW_END",
           "CODES", "CHECK_FLAGS", "assess", "residual_at", "summary"]

#: Fewest pull-force pulses for a trustworthy fit.
MIN_PULSES = 3
#: Smallest VAF (%) of the model against its fit target.
MIN_VAF = 50.0
#: Smallest VAF (%) of the model against the measured steer angle.
MIN_VAF_MEASURED = 20.0
#: Largest relative standard error (-) of a gain.
MAX_RELATIVE_SE = 0.5
#: Largest condition number of the column-normalised Jacobian (-).
MAX_CONDITION = 1e8
#: Largest fraction of bootstrap replicates that ran away or ended unstable (-).
MAX_RUNAWAY_FRACTION = 0.1
#: Number of equal segments of the kept samples whose mean speeds are compared.
SPEED_SEGMENTS = 10
#: Largest spread (max - min) of the segments' mean speeds, relative to the mean speed (-).
MAX_SPEED_SPREAD = 0.2
#: Largest amplitude (-) of the slowest closed-loop mode, relative to its start, at the end of
#: the FIR window.
MAX_RESIDUAL_AT_WINDOW_END = 0.05
#: The flag codes, in the order they are checked.
CODES = ("few_pulses", "low_vaf", "gains_undetermined", "bootstrap_runaway", "speed_not_steady",
         "unstable_loop", "loop_slower_than_window", "not_stationary", "input_residual_correlation",
         "model_inadequate")
#: The flag of each failed adequacy check (:data:`bikeid_core.ident.adequacy.CHECK_FLAGS`).
CHECK_FLAGS = {"halves": "not_stationary", "rider_parameters": "model_inadequate",
               "input_residual_roll": "input_residual_correlation",
               "input_residual_steer": "input_residual_correlation", "estimator_contrast": "model_inadequate"}


def residual_at(poles, t: float) -> float:
    """Amplitude of the slowest closed-loop mode after ``t`` seconds, relative to its start.

    Parameters
    ----------
    poles : array_like, complex
        Closed-loop poles (1/s).
    t : float
        Time (s).

    Returns
    -------
    float
        ``exp(max Re(p) t)`` (-); > 1 for an unstable loop.

    Examples
    --------
    >>> round(residual_at([-1.16 + 2.6j, -22.8], 3.52), 4)
    0.0169
    """
    sigma = float(np.max(np.real(np.asarray(poles, dtype=complex))))
    return float(math.exp(min(sigma * float(t), 700.0)))


def assess(*, n_pulses: int, vaf: float, vaf_measured, gains: dict, stderr: dict, jacobian, bootstrap,
           poles, speed, fs: float, fir_window_s: float | None = None, checks: dict | None = None) -> dict:
    """The quality verdict of one identification (see the module docstring for the checks).

    Parameters
    ----------
    n_pulses : int
        Pull-force pulses found in the run.
    vaf : float
        VAF (%) of the model against its fit target.
    vaf_measured : float or None
        VAF (%) against the measured steer angle (None when unknown).
    gains : dict of str -> float
        The identified free gains.
    stderr : dict of str -> float
        Their standard errors (the method's Jacobian ones), same units.
    jacobian : ndarray, shape (N, n_free), or None
        Jacobian of the residual at the optimum (None: not checked).
    bootstrap : dict or None
        ``n_boot``, ``n_unstable``, ``n_runaway`` and ``robust_std`` (gain -> robust standard
        error) of the bootstrap; None or ``n_boot`` 0: not checked.
    poles : array_like, complex
        Closed-loop poles (1/s).
    speed : array_like, shape (n,)
        Forward speed over the kept samples (m/s).
    fs : float
        Sample rate (Hz), for the speed segments' minimal length.
    fir_window_s : float, optional
        End of the FIR window (s) for the two-stage method (None: not checked).
    checks : dict, optional
        Adequacy checks, name -> ``{"statistic", "threshold", "passed", ...}``
        (:func:`bikeid_core.ident.adequacy.run_checks`); a check with ``passed`` False raises
        its flag (:data:`CHECK_FLAGS`), ``passed`` None (not computed) none.

    Returns
    -------
    dict
        ``{"ok": bool, "flags": [{"code": str, "message": str}, ...], "checks": {...}}``
        (``checks`` as given, ``{}`` when none).

    Examples
    --------
    >>> v = assess(n_pulses=12, vaf=94.0, vaf_measured=60.0, gains={"k_phi_p": 36.8},
    ...            stderr={"k_phi_p": 0.15}, jacobian=None, bootstrap=None,
    ...            poles=[-1.16 + 2.6j, -1.16 - 2.6j], speed=np.r_[np.full(600, 3.2), np.zeros(400)],
    ...            fs=200.0, fir_window_s=3.52)
    >>> [f["code"] for f in v["flags"]]
    ['speed_not_steady']
    """
    flags = []

    def flag(code, message):
        flags.append({"code": code, "message": message})

    if n_pulses < MIN_PULSES:
        flag("few_pulses", f"only {n_pulses} pull-force pulse(s) (fewer than {MIN_PULSES}): too little "
                           "excitation to determine the gains")
    low = []
    if not (vaf >= MIN_VAF):
        low.append(f"{vaf:.1f} % of its fit target (< {MIN_VAF:g} %)")
    if vaf_measured is not None and not (vaf_measured >= MIN_VAF_MEASURED):
        low.append(f"{vaf_measured:.1f} % of the measured steer angle (< {MIN_VAF_MEASURED:g} %)")
    if low:
        flag("low_vaf", "low VAF: the model explains " + " and ".join(low))
    rel = {}
    robust = (bootstrap or {}).get("robust_std") or {}
    for n, g in gains.items():
        for se in (stderr.get(n), robust.get(n)):
            if se is not None and math.isfinite(se):
                r = abs(se) / abs(g) if g != 0 else math.inf
                rel[n] = max(rel.get(n, 0.0), r)
    bad = {n: r for n, r in rel.items() if r > MAX_RELATIVE_SE}
    missing = [n for n in gains if stderr.get(n) is None or not math.isfinite(stderr[n])]
    cond = _condition(jacobian)
    if bad or missing or cond > MAX_CONDITION:
        parts = []
        if bad:
            parts.append("relative standard error " + ", ".join(f"{n} {100 * r:.3g} %" for n, r in bad.items())
                         + f" (> {100 * MAX_RELATIVE_SE:g} %)")
        if missing:
            parts.append(f"no standard error for {', '.join(missing)} (singular J^T J)")
        if cond > MAX_CONDITION:
            parts.append(f"near-singular Jacobian (condition number {cond:.2g})")
        flag("gains_undetermined", "gains not determined: " + "; ".join(parts))
    if bootstrap and bootstrap.get("n_boot"):
        n_b = int(bootstrap["n_boot"])
        n_bad = int(bootstrap.get("n_runaway", 0)) + int(bootstrap.get("n_unstable", 0))
        if n_bad > MAX_RUNAWAY_FRACTION * n_b:
            flag("bootstrap_runaway", f"{n_bad} of {n_b} bootstrap replicates ran away or ended unstable "
                                      f"(more than {100 * MAX_RUNAWAY_FRACTION:g} %): the intervals are unreliable")
    spread, seg_means = _speed_spread(speed)
    if spread > MAX_SPEED_SPREAD:
        flag("speed_not_steady", f"forward speed not steady: segment means from {min(seg_means):.2f} to "
                                 f"{max(seg_means):.2f} m/s ({100 * spread:.0f} % of the mean; the model assumes "
                                 "one constant speed)")
    sigma = float(np.max(np.real(np.asarray(poles, dtype=complex))))
    if not sigma < 0:
        flag("unstable_loop", f"the identified closed loop is unstable (largest pole real part {sigma:.3g} 1/s)")
    elif fir_window_s is not None:
        left = residual_at(poles, fir_window_s)
        if left > MAX_RESIDUAL_AT_WINDOW_END:
            flag("loop_slower_than_window",
                 f"the slowest closed-loop mode ({sigma:.2f} 1/s) keeps {100 * left:.0f} % of its amplitude at "
                 f"the end of the FIR window ({fir_window_s:.2f} s): the two-stage gains are biased "
                 "(try --fir-window auto or --method direct)")
    checks = dict(checks or {})
    failed = {}
    for name, c in checks.items():
        if c.get("passed") is False:
            failed.setdefault(CHECK_FLAGS.get(name, "model_inadequate"), []).append((name, c))
    for code in CODES:
        if code in failed:
            flag(code, _check_message(code, failed[code]))
    return {"ok": not flags, "flags": flags, "checks": checks}


def summary(verdict: dict) -> str:
    """The verdict in one cell of a table: ``"ok"`` or the flag codes joined by ``;``.

    Parameters
    ----------
    verdict : dict
        Output of :func:`assess`.

    Returns
    -------
    str

    Examples
    --------
    >>> summary({"ok": True, "flags": []}), summary({"ok": False, "flags": [{"code": "low_vaf", "message": ""}]})
    ('ok', 'low_vaf')
    """
    return "ok" if verdict["ok"] else ";".join(f["code"] for f in verdict["flags"])


# --------------------------------------------------------------------------- private

_CHECK_TEXT = {
    "not_stationary": "the gains fitted to the two parts of the run disagree",
    "input_residual_correlation": "the residual is correlated with the pull force",
    "model_inadequate": "the model does not fit the rider",
}
_CHECK_ADVICE = {
    "not_stationary": "the rider changes during the run, or the model's structure is wrong",
    "input_residual_correlation": "part of the response to the force is not modelled (wrong structure, "
                                  "swapped channels or a wrong sign of the force?)",
    "model_inadequate": "the rider's structure is wrong (two consistent estimators disagree, or freeing the "
                        "neuromuscular frequency or a delay would move the fit beyond its noise: try "
                        "--free ...,f_c,tau_d)",
}


def _check_message(code, items) -> str:
    parts = []
    for name, c in items:
        stat = c.get("statistic")
        txt = "not computed" if stat is None else f"{stat:.3g}"
        parts.append(f"{name} {txt} > {c.get('threshold', float('nan')):.3g}")
    return f"{_CHECK_TEXT[code]} ({'; '.join(parts)}): {_CHECK_ADVICE[code]}"



def _condition(J) -> float:
    """Condition number of the column-normalised Jacobian (0 when not given)."""
    if J is None:
        return 0.0
    J = np.asarray(J, dtype=float)
    if J.size == 0 or not np.all(np.isfinite(J)):
        return math.inf if J.size else 0.0
    norms = np.linalg.norm(J, axis=0)
    if np.any(norms == 0):
        return math.inf
    s = np.linalg.svd(J / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else math.inf


def _speed_spread(speed) -> tuple[float, list]:
    """Spread of the segment means of the speed relative to its mean, and the means."""
    v = np.asarray(speed, dtype=float)
    if v.size < SPEED_SEGMENTS:
        return 0.0, [float(np.mean(v))] if v.size else [0.0]
    means = [float(np.mean(s)) for s in np.array_split(v, SPEED_SEGMENTS)]
    mean = float(np.mean(v))
    return (max(means) - min(means)) / abs(mean) if mean else math.inf, means
