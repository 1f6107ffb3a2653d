"""One run in, identified rider gains out: the book's whole identification chain as one call.

:func:`identify` takes any BicycleDataProcessor export (a path, whatever its file name or
run id, or a loaded :class:`bikeid_core.data.runs.Run`) and runs, with the package's own
functions and the settings of the parametric-fitting chapter:

1. validation of what the chain needs (:func:`check_run`, also for a run built in memory):
   200 Hz (``data.loader.SAMPLE_RATE``), finite required signals, pull-force pulses, a mean
   speed of at least ``data.loader.MIN_SPEED`` (0.5 m/s);
2. pre-processing (``data.preprocess.preprocess``, RiderID's ``prefilter.m``) and the FIR
   estimate (``fir.identify_run``, the thesis's window or, ``fir_window="auto"``, one that
   follows the identified loop's decay);
3. the criterion of the method (``method="two-stage"``: the output-error criterion of eq 4-40,
   ``ident.problem.problem_from_fir``; ``"direct"``: both measured angles,
   ``ident.direct.problem_from_preprocessed``; ``"whittle"``: the same in the frequency domain on
   the tapered record, ``ident.whittle.problem_from_preprocessed``; the run's own bicycle parameters, ``H_fw`` of
   eq 3-1, ``rider.ZETA``, first-order hold);
4. the one identification chain, :func:`bikeid_core.ident.chain.fit_chain`: the best of seeded,
   stability-filtered random starts, the delay cascade for ``delay="pade"``/``"exact"``, and for
   ``model="reduced"`` the greedy reduction and its selected step (``reduction.select_step``);
   ``model="full"`` keeps the eight gains; a tuple of gain names fits exactly that structure;
5. standard errors from the Jacobian (``uncertainty.covariance_jacobian``) and from the remnant
   block bootstrap of the method (:func:`bikeid_core.ident.chain.bootstrap`), the 95 % interval
   the method recommends (``ci95``, ``ci95_kind``), the VAF (eq 4-23), the closed-loop poles
   and the quality verdict (:func:`bikeid_core.ident.quality.assess`).

The result is an :class:`Identification` (frozen, picklable, ``to_dict()`` JSON-ready). One
name per quantity in it and in the JSON: ``speed`` is the mean forward speed over the kept
samples (m/s, the model's speed); ``metadata["record_mean_speed"]`` the mean over the whole
record. ``bikeid identify`` (:mod:`bikeid_core.cli`) prints it and writes its JSON and figure.

References
----------
de Lange (2011), thesis sections 4-2-1, 4-2-2, eq 4-23, 4-24, 4-38..4-43, Table 4-1.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bikeid_core import __version__, validate
from bikeid_core.ident import synthetic
from bikeid_core.data.loader import MIN_SPEED, SAMPLE_RATE
from bikeid_core.data.table import load_any, run_provenance
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import chain, direct, fir, output_error, quality, reduction, uncertainty, whittle
from bikeid_core.ident.methods import METHODS
from bikeid_core.ident.pulses import detect_pulses
from bikeid_core.ident.problem import DELAYS, FitProblem, problem_from_fir
from bikeid_core.models import rider, systems
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.results import to_jsonable

__all__ = [
    "METHODS",
    "DEFAULT_METHOD",
    "DEFAULT_N_BOOT",
    "FIR_WINDOWS",
    "MODELS",
    "SCHEMA_VERSION",
    "N_STARTS",
    "BOOT_SEED_OFFSET",
    "IMPULSE_SECONDS",
    "Identification",
    "check_run",
    "identify",
]

#: The method used when none is asked for.
DEFAULT_METHOD = "direct"
#: Bootstrap replicates of each method when none are asked for.
DEFAULT_N_BOOT = {"two-stage": 20, "direct": 0, "whittle": 0}
#: Starts of the direct and Whittle methods: with the two-stage estimate, or the seeded random starts alone.
DIRECT_STARTS = ("two-stage", "seeded")
#: FIR windows of the two-stage method: the thesis's, or one that follows the loop's decay.
FIR_WINDOWS = ("thesis", "auto")
#: Version of the JSON record of :meth:`Identification.to_dict` (schema in the book's API page).
SCHEMA_VERSION = 1
#: Model choices: the selected reduced model, all eight gains (or a tuple of gain names).
MODELS = ("reduced", "full")
#: Number of seeded random starts of the full fit (seeds ``seed, seed + 1, ...``).
N_STARTS = 3
#: The bootstrap seed is ``seed + BOOT_SEED_OFFSET`` (seed 0 gives the chapter's 2011).
BOOT_SEED_OFFSET = 2011
#: Length of the impulse responses kept for the figure (s).
IMPULSE_SECONDS = 4.0


@dataclass(frozen=True, eq=False)
class Identification:
    """The identified rider of one run.

    Attributes
    ----------
    name : str
        Name of the run for output files: the file stem, or ``run<id>`` for an in-memory run.
    source : str or None
        Path of the file read (None for an in-memory run).
    run_id : int
        ``RunID`` stored in the run.
    rider : str
        Rider stored in the run.
    speed : float
        Mean forward speed over the kept samples (m/s): the speed of the model. The mean over
        the whole record is ``metadata["record_mean_speed"]``.
    method : str
        ``"two-stage"``, ``"direct"`` or ``"whittle"`` (:data:`METHODS`).
    gains : dict
        The selected model's free gains, name -> value (units of ``rider.RiderGains``).
    free : tuple of str
        Names of the free gains (``GAIN_NAMES`` order).
    stderr_jacobian, stderr_bootstrap : dict
        Standard error per free gain: Gauss-Newton (eq 4-24 corrected, Appendix D; None when
        ``J^T J`` is singular, which the quality verdict flags) and remnant block bootstrap of
        the method (None when ``n_boot`` is 0 or fewer than two replicates were stable).
    ci95 : dict
        The 95 % interval the method recommends, gain -> ``(low, high)``; ``ci95_kind`` says
        how it was computed.
    ci95_kind : str
        How ``ci95`` was computed: ``"bootstrap_percentile"`` (two-stage with a bootstrap),
        ``"jacobian"`` (two-stage without), or the direct method's
        ``direct.RECOMMENDED_INTERVAL`` (e.g. ``"spectral"``), or the Whittle method's
        ``whittle.RECOMMENDED_INTERVAL`` (e.g. ``"fisher"``); ``settings["ci95_method"]``
        says it in a sentence.
    ci95_jacobian, ci95_bootstrap : dict
        95 % intervals per free gain: ``gain -/+ 1.96 se`` and the 2.5 / 97.5 percentiles
        of the bootstrap replicates.
    vaf : float
        VAF (%, eq 4-23) of the model's steer response against the FIR response.
    vaf_measured : float
        VAF (%) against the measured steer angle.
    vaf_fir : dict
        VAF (%) of the FIR model's ``roll`` and ``steer`` responses against the measurement.
    poles : ndarray, complex, shape (n,)
        Closed-loop poles (1/s), by decreasing real part.
    stable : bool
        Whether the closed loop is asymptotically stable.
    quality : dict
        The verdict of :func:`bikeid_core.ident.quality.assess`: ``{"ok": bool, "flags":
        [{"code", "message"}, ...]}``.
    settings : dict
        ``method``, ``model``, ``delay``, ``tau_d`` (s), ``H_fw`` (m), ``zeta``, ``omega_c`` (rad/s),
        ``hold``, ``seeds``, ``n_boot``, ``block_length``, ``boot_seed``, ``fs`` (Hz),
        ``fir_window`` (two-stage only: the direct method has no FIR window), ``fir_lags``,
        ``fir_taper`` (samples), ``package_version``.
    metadata : dict
        The run's metadata (size, rate, ``record_mean_speed`` (m/s, the whole record), rider, bicycle, maneuver, environment, date,
        repaired NaN samples per signal) plus the pre-processing extent, where the model inputs
        came from (``data.table.run_provenance``: ``bicycle_parameters``, ``H_fw_source``,
        ``force_point``, ``source_fs``, ``description``) and ``true_gains`` for a synthetic run.
    sequence : list of dict
        The reduction steps (``FitResult.as_step``); one entry for a fixed model.
    selected : int
        Index of the returned model in ``sequence``.
    bootstrap : dict
        ``n_boot``, ``n_unstable``, ``n_runaway`` and ``robust_std`` (per free gain).
    timings : dict
        Wall time per stage (s).
    traces : dict
        Arrays for the figure (not in ``to_dict``): ``t`` (s), ``steer`` measured,
        ``steer_fir``, ``steer_model`` (rad), ``tau`` (s), ``g_fir`` and ``g_model``
        (impulse responses of roll and steer, shape (m, 2), rad/(N s)).
    """

    name: str
    source: str | None
    run_id: int
    rider: str
    speed: float
    method: str
    gains: dict
    free: tuple
    stderr_jacobian: dict
    stderr_bootstrap: dict
    ci95: dict
    ci95_kind: str
    ci95_jacobian: dict
    ci95_bootstrap: dict
    vaf: float
    vaf_measured: float
    vaf_fir: dict
    poles: np.ndarray
    stable: bool
    quality: dict
    settings: dict
    metadata: dict
    sequence: list
    selected: int
    bootstrap: dict
    timings: dict
    traces: dict = field(default_factory=dict, repr=False)

    @property
    def all_gains(self) -> dict:
        """All eight gains, name -> value (0.0 for the gains the model fixes)."""
        return {n: float(self.gains.get(n, 0.0)) for n in GAIN_NAMES}

    def to_dict(self) -> dict:
        """JSON-ready record (complex poles as ``[re, im]``), without ``traces``.

        Returns
        -------
        dict
        """
        out = {
            "schema_version": SCHEMA_VERSION,
            "name": self.name, "source": self.source, "run_id": self.run_id, "rider": self.rider,
            "speed": self.speed, "method": self.method, "gains": self.gains, "all_gains": self.all_gains,
            "free": list(self.free),
            "stderr_jacobian": self.stderr_jacobian, "stderr_bootstrap": self.stderr_bootstrap,
            "ci95": self.ci95, "ci95_kind": self.ci95_kind,
            "ci95_jacobian": self.ci95_jacobian, "ci95_bootstrap": self.ci95_bootstrap,
            "vaf": self.vaf, "vaf_measured": self.vaf_measured, "vaf_fir": self.vaf_fir,
            "poles": [[float(p.real), float(p.imag)] for p in self.poles], "stable": self.stable,
            "quality": self.quality,
            "settings": self.settings, "metadata": self.metadata, "sequence": self.sequence,
            "selected": self.selected, "bootstrap": self.bootstrap, "timings": self.timings,
        }
        return to_jsonable(out)

    def closed_loop(self, outputs=("phi", "delta")):
        """The identified closed loop as a ``control.StateSpace`` (``models.systems.identified_loop``).

        Parameters
        ----------
        outputs : str or sequence of str, optional
            Among ``phi``, ``delta`` (rad) and ``T_delta_u`` (N m); one name is one output.

        Returns
        -------
        control.StateSpace
            Input ``w`` (pull force, N), named outputs and states; its poles are :attr:`poles`
            (for ``delay="exact"`` a discrete system, ``dt = 1/fs``).
        """
        s, md = self.settings, self.metadata
        if "bicycle_parameters" not in md:
            raise ValueError(f"{self.name}: the record has no bicycle_parameters (identified by an "
                             "older version): identify the run again")
        return systems.identified_loop(md["bicycle_parameters"], self.speed, self.all_gains, s["H_fw"],
                                       omega_c=s["omega_c"], zeta=s["zeta"], delay=s["delay"],
                                       tau_d=s["tau_d"], fs=s["fs"], outputs=outputs)

    def rider_controller(self):
        """The identified rider's controller K(s) as a ``control.StateSpace`` (``models.systems.rider_system``).

        (Not ``rider()``: :attr:`rider` is the rider's name.)

        Returns
        -------
        control.StateSpace
            Inputs ``phi``, ``delta`` (rad), output ``T_delta_u`` (N m), named states.
        """
        s = self.settings
        return systems.rider_system(self.all_gains, omega_c=s["omega_c"], zeta=s["zeta"],
                                    delay=s["delay"], tau_d=s["tau_d"])


def check_run(run, label: str | None = None) -> None:
    """Check that a loaded run can go through the identification chain.

    Parameters
    ----------
    run : bikeid_core.data.loader.Run
    label : str, optional
        How messages name the run (default ``"run <RunID>"``; :func:`identify` gives the file).

    Raises
    ------
    ValueError
        A sample rate other than ``data.loader.SAMPLE_RATE``, a non-finite value in the roll or
        steer angle, pull force or forward speed, no pull-force pulse (``|w| > 50 N``,
        the threshold of the pre-processing), or a mean speed below ``data.loader.MIN_SPEED``.

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> run = synthetic.simulate_run(3.0, {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0,
    ...     "k_delta_d": -6.0}, bicycle="benchmark", remnant_scale=0.0, duration=20.0, fs=100.0)
    >>> check_run(run)
    Traceback (most recent call last):
    ...
    ValueError: run 0: sample rate is 100.0 Hz; the identification needs 200.0 Hz (FIR lags, pre-processing windows and bootstrap blocks are set in samples at 200 Hz): resample the run first
    """
    label = f"run {run.run_id}" if label is None else label
    if not math.isclose(float(run.fs), SAMPLE_RATE, rel_tol=1e-9):
        raise ValueError(f"{label}: sample rate is {float(run.fs)} Hz; the identification needs "
                         f"{SAMPLE_RATE} Hz (FIR lags, pre-processing windows and bootstrap blocks "
                         "are set in samples at 200 Hz): resample the run first")
    for name in ("roll_angle", "steer_angle", "pull_force", "forward_speed"):
        validate.finite_array(f"{label}: {name}", getattr(run, name), ndim=1)
    pulses = detect_pulses(run.pull_force, run.fs)
    if len(pulses) == 0:
        raise ValueError(f"{label}: no pull-force pulse (no sample with |PullForce| > 50 N, "
                         f"largest |PullForce| {float(np.max(np.abs(run.pull_force))):.3g} N): "
                         "the identification needs a lateral-perturbation run")
    if not run.mean_speed >= MIN_SPEED:
        raise ValueError(f"{label}: mean forward speed {run.mean_speed:.3g} m/s is below "
                         f"{MIN_SPEED} m/s: the bicycle model does not describe such a run")


def identify(run, *, method: str = DEFAULT_METHOD, model="reduced", delay: str = "none", seed: int = 0,
             n_boot: int | None = None, block_length: int = 400, tau_d: float | None = None, n_starts: int = N_STARTS,
             fir_window: str = "thesis", keep_traces: bool = True, describe=None,
             direct_start: str = "two-stage") -> Identification:
    """Identify the rider gains of one run (the whole chain; see the module docstring).

    Parameters
    ----------
    run : Run or str or Path
        A loaded run, or a run file: a BicycleDataProcessor ``.mat`` export (any name, any run
        id) or a ``.csv``/``.parquet`` table with its TOML description (``data.table``).
    method : {"direct", "two-stage", "whittle"}, optional
        ``"two-stage"``: the thesis's method (FIR estimate, then the output-error fit of its
        steer response, eq 4-40); ``"direct"``: the closed loop fitted to the measured roll
        and steer angles with the pull force as input (``ident.direct``); ``"whittle"``: the
        same closed loop in the frequency domain on the tapered record, weighted by the inverse
        2 x 2 residual cross-spectrum (``ident.whittle``) (:data:`METHODS`).
    model : {"reduced", "full"} or sequence of str, optional
        ``"reduced"``: greedy reduction and the selected step (``reduction.select_step``: the
        smallest stable model within 5 VAF points of the full one); ``"full"``: all eight
        gains; a sequence of gain names: that structure.
    delay : {"none", "pade", "exact"}, optional
        Rider time-delay model (``tau_d`` seconds; eq 2-18, 4-42).
    seed : int, optional
        Seeds of the random starts are ``seed .. seed + n_starts - 1``; the bootstrap
        seed is ``seed + 2011``. Seed 0 reproduces the chapter.
    n_boot : int, optional
        Bootstrap replicates (0: no bootstrap); default :data:`DEFAULT_N_BOOT` of the method
        (two-stage 20: its recommended interval is the bootstrap's; direct and whittle 0: their
        recommended intervals need none).
    block_length : int, optional
        Bootstrap block length (samples).
    tau_d : float, optional
        Time delay (s) for ``"pade"`` and ``"exact"``; default ``rider.TAU_D_PRINTED``.
    n_starts : int, optional
        Number of seeded starts of the full (or fixed-structure) fit.
    fir_window : {"thesis", "auto"}, optional
        FIR window of the two-stage method: the thesis's lags (to 3.84 s, tapered from
        2.24 s; ``fir.LAGS``, ``fir.TAPER``) or ``"auto"``: a window that follows the
        identified loop's decay (``fir.adapt_window``: the slowest closed-loop pole decays to
        1 % where the taper ends; the FIR estimate and the whole fit are repeated with it until
        the last lag changes by at most ``fir.ADAPT_REL_CHANGE``, at most ``fir.ADAPT_ROUNDS``
        times; ``settings["fir_window_rounds"]`` records each window, ``settings["fir_window_rule"]``
        the stopping rule and whether it was met).
    keep_traces : bool, optional
        Keep the arrays for the figure (``Identification.traces``).
    describe : str or Path, optional
        TOML description of a table run (default: the ``.toml`` beside it;
        ``data.table.load_any``).
    direct_start : {"two-stage", "seeded"}, optional
        Starts of the direct and Whittle methods: the two-stage estimate of the same structure beside the
        seeded random starts (default), or the seeded random starts alone.

    Returns
    -------
    Identification

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        Not a run, or a run the chain cannot use (see :func:`check_run` and
        ``data.loader.load_file``), or bad arguments; no stable model found.

    References
    ----------
    Thesis sections 4-2-1 and 4-2-2, Table 4-1.

    Examples
    --------
    >>> from bikeid_core.ident import synthetic
    >>> true = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}
    >>> run = synthetic.simulate_run(3.0, true, bicycle="benchmark", remnant_scale=0.0,
    ...                              duration=30.0)
    >>> res = identify(run, method="two-stage", model=tuple(true), n_boot=0, n_starts=1)
    >>> {k: round(v, 1) for k, v in res.gains.items()}        # doctest: +SKIP
    {'k_phi_p': 10.0, 'k_phi_d': 25.0, 'k_delta_i': 10.0, 'k_delta_d': -6.0}
    """
    free_fixed = _check_model(model)
    validate.choice("method", method, METHODS)
    validate.choice("delay", delay, DELAYS)
    validate.choice("fir_window", fir_window, FIR_WINDOWS)
    validate.choice("direct_start", direct_start, DIRECT_STARTS)
    seed = validate.integer("seed", seed, lo=0)
    n_boot = DEFAULT_N_BOOT[method] if n_boot is None else validate.integer("n_boot", n_boot, lo=0)
    block_length = validate.integer("block_length", block_length, lo=1)
    n_starts = validate.integer("n_starts", n_starts, lo=1)
    tau_d = rider.TAU_D_PRINTED if tau_d is None else validate.real("tau_d", tau_d, 0.0, 0.5, unit="s")

    timings = {}
    t0 = time.perf_counter()
    source, name, true_meta = None, None, None
    if isinstance(run, (str, Path)):
        source = Path(run)
        name = source.stem
        run = load_any(source, describe)
        true_meta = synthetic.read_metadata(source) if source.suffix.lower() == ".mat" else None
    else:
        true_meta = getattr(run, "metadata", None) or None
        name = f"run{int(run.run_id):05d}"
    label = str(source) if source is not None else f"run {run.run_id}"
    check_run(run, label)
    try:
        pre = preprocess(run)
    except ValueError as exc:   # a RunFileError names the file already
        text = str(exc)
        raise ValueError(text if text.startswith(f"{label}: ") else f"{label}: {text}") from None
    if not pre.mean_speed >= MIN_SPEED:
        raise ValueError(f"{label}: mean forward speed {pre.mean_speed:.3g} m/s over the kept "
                         f"samples is below {MIN_SPEED} m/s")
    lags, taper = fir.LAGS, fir.TAPER
    res_fir = fir.identify_run(pre)
    H_run = "thesis" if getattr(run, "H_fw", None) is None else run.H_fw   # a table's force point
    problem = _problem(method, pre, res_fir, run.parameters, tau_d, label, H_fw=H_run)
    timings["load_fir"] = time.perf_counter() - t0

    seeds = tuple(range(seed, seed + n_starts))
    first_free = GAIN_NAMES if free_fixed is None else free_fixed
    reduce = "final" if model == "reduced" else None
    t = time.perf_counter()
    starts = _direct_starts(pre, res_fir, run.parameters, tau_d, label, H_run, seed, first_free) \
        if method in ("direct", "whittle") and direct_start == "two-stage" else ()
    fitted = chain.fit_chain(problem, method=method, seeds=seeds, free=first_free, delay=delay, reduce=reduce,
                             reduction_seed=seed, starts=starts)
    window_rounds, window_rule = [], {}
    if fir_window == "auto" and method == "two-stage":
        def fit_with(win, previous):   # the thesis's window is fitted above; each other one refits the chain
            if previous is None:
                r, f = res_fir, fitted
            else:
                r = fir.identify_run(pre, lags=win.lags, taper=win.taper)
                f = chain.fit_chain(_problem(method, pre, r, run.parameters, tau_d, label, H_fw=H_run),
                                    method=method, seeds=seeds, free=first_free, delay=delay, reduce=reduce,
                                    reduction_seed=seed)
            return (r, f), chain.get_method(method).loop_poles(f.problem, f.chosen.gains)

        adapted = fir.adapt_window(fit_with, problem.fs, problem.n_samples)
        (res_fir, fitted), lags, taper = adapted.result, adapted.window.lags, adapted.window.taper
        window_rounds = [{"slowest_pole_real": float(np.max(p.real)), "lags": list(w.lags),
                          "taper": list(w.taper)}
                         for p, w in zip(adapted.poles_by_window, adapted.windows[1:])]
        window_rule = {"rel_change": fir.ADAPT_REL_CHANGE, "max_rounds": fir.ADAPT_ROUNDS,
                       "converged": bool(adapted.converged)}
    timings["fit"] = time.perf_counter() - t
    problem = fitted.problem
    sequence = fitted.sequences.get(delay, [fitted.fits[delay]])
    selected = fitted.selected.get(delay, 0)
    chosen = fitted.chosen
    if not chosen.stable:
        raise ValueError(f"{label}: no stable rider model found (seeds {seeds})")

    free = tuple(chosen.free)
    theta = chosen.theta
    try:
        se_j = uncertainty.standard_errors(uncertainty.covariance_jacobian(chosen.residual, chosen.jacobian))
    except ValueError:   # singular J^T J: no Jacobian interval; the quality verdict says why
        se_j = np.full(len(free), np.nan)
    t = time.perf_counter()
    boot_seed = seed + BOOT_SEED_OFFSET
    idx = [GAIN_NAMES.index(n) for n in free]
    if n_boot > 0:
        boot = chain.bootstrap(problem, {"selected": chosen}, method=method, n_boot=n_boot,
                               block_length=block_length, seed=boot_seed)["selected"]
        G = boot["gains"][:, idx]
        ok = np.all(np.isfinite(G), axis=1)
        se_b = boot["std"][idx]
        lo, hi = (np.percentile(G[ok], [2.5, 97.5], axis=0) if ok.sum() > 1
                  else (np.full(len(free), np.nan), np.full(len(free), np.nan)))
        boot_info = {"n_boot": n_boot, "n_unstable": boot["n_unstable"], "n_runaway": boot["n_runaway"],
                     "robust_std": dict(zip(free, map(_num, boot["robust_std"][idx])))}
    else:
        se_b = lo = hi = np.full(len(free), np.nan)
        boot_info = {"n_boot": 0, "n_unstable": 0, "n_runaway": 0, "robust_std": {}}
    timings["bootstrap"] = time.perf_counter() - t
    ci95_jacobian = {n: (_num(g - 1.96 * s), _num(g + 1.96 * s)) for n, g, s in zip(free, theta, se_j)}
    ci95_bootstrap = {n: (_num(a), _num(b)) for n, a, b in zip(free, lo, hi)}
    intervals = _recommended_interval(method, problem, chosen, ci95_jacobian, ci95_bootstrap, n_boot)

    poles = chain.get_method(method).loop_poles(problem, chosen.gains)
    traces = {}
    if keep_traces:
        n_imp = int(round(IMPULSE_SECONDS * problem.fs))
        m_lags = res_fir.model.lags
        keep = (m_lags >= 0) & (m_lags < n_imp)
        traces = {"t": res_fir.t, "steer": res_fir.steer, "steer_fir": res_fir.steer_fir,
                  "steer_model": output_error.simulate_steer(_figure_problem(problem), chosen.gains),
                  "tau": m_lags[keep] / problem.fs, "g_fir": res_fir.model.g[keep],
                  "g_model": output_error.impulse_response(_figure_problem(problem), chosen.gains,
                                                           int(keep.sum()))[:, :2]}
    n_pulses = int(len(detect_pulses(run.pull_force, run.fs)))
    metadata = {"n_samples": run.n_samples, "fs": run.fs, "duration": run.duration,
                "record_mean_speed": run.mean_speed, "rider": run.rider, "bicycle": run.bicycle,
                "maneuver": run.maneuver, "environment": run.environment,
                "datetime": run.datetime.isoformat(),
                "nan_repaired": {k: int(np.size(v)) for k, v in run.repaired.items()},
                "kept_samples": [pre.i_start, pre.i_stop],
                "n_pulses": n_pulses,
                **run_provenance(run)}
    if true_meta and "true_gains" in true_meta:
        metadata["true_gains"] = dict(true_meta["true_gains"])
        metadata["synthetic"] = {k: v for k, v in true_meta.items() if k not in ("true_gains", "pulses")}
    settings = {"method": method, "model": model if free_fixed is None else list(free_fixed), "delay": delay,
                "tau_d": tau_d if delay != "none" else 0.0, "H_fw": [float(h) for h in problem.H_fw],
                "zeta": problem.zeta, "omega_c": problem.omega_c, "hold": problem.hold,
                "seeds": list(seeds), "starts": (["two-stage estimate"] if starts else []) + [f"seed {s}" for s in seeds], "n_boot": n_boot, "block_length": block_length,
                "boot_seed": boot_seed, "fs": problem.fs, "select_vaf_drop": reduction.SELECT_VAF_DROP,
                # the FIR window is the two-stage method's (the direct method's FIR only starts it)
                **({"fir_window": fir_window} if method == "two-stage" else {}),
                "fir_lags": list(lags), "fir_taper": list(taper),
                "ci95_method": intervals["how"],
                "package_version": __version__}
    if method == "whittle":
        ws = problem.settings()
        settings["whittle"] = {k: ws[k] for k in ("weighting", "taper", "taper_s", "taper_used_s", "quiet_s",
                                                  "spectrum_smoothing_hz", "spectrum_passes", "power_floor")}
    if window_rounds:
        settings["fir_window_rounds"] = window_rounds
    if window_rule:
        settings["fir_window_rule"] = window_rule
    verdict = quality.assess(
        n_pulses=n_pulses, vaf=float(chosen.vaf_fir), vaf_measured=_num(chosen.vaf_measured),
        gains=dict(zip(free, map(float, theta))), stderr=_worst_stderr(se_j, intervals.get("stderr"), free),
        jacobian=chosen.jacobian, bootstrap=boot_info, poles=poles,
        speed=run.forward_speed[pre.i_start:pre.i_stop],
        fs=problem.fs, fir_window_s=(taper[1] / problem.fs) if method == "two-stage" else None)
    timings["total"] = time.perf_counter() - t0
    return Identification(
        name=name, source=str(source) if source is not None else None, run_id=int(run.run_id),
        rider=str(run.rider), speed=float(pre.mean_speed), method=method,
        gains={n: float(g) for n, g in zip(free, theta)}, free=free,
        stderr_jacobian=dict(zip(free, map(_num, se_j))),
        stderr_bootstrap=dict(zip(free, map(_num, se_b))),
        ci95=intervals["ci95"], ci95_kind=intervals["kind"],
        ci95_jacobian=ci95_jacobian, ci95_bootstrap=ci95_bootstrap,
        vaf=float(chosen.vaf_fir), vaf_measured=_num(chosen.vaf_measured),
        vaf_fir={"roll": float(res_fir.vaf_roll), "steer": float(res_fir.vaf_steer)},
        poles=np.asarray(poles), stable=bool(chosen.stable), quality=verdict, settings=settings,
        metadata=metadata, sequence=[s.as_step() for s in sequence], selected=int(selected),
        bootstrap=boot_info, timings=timings, traces=traces)


# --------------------------------------------------------------------------- private


def _check_model(model):
    if isinstance(model, str):
        validate.choice("model", model, MODELS)
        return None
    names = validate.nonempty("model", model)
    unknown = [n for n in names if n not in GAIN_NAMES]
    if unknown:
        raise ValueError(f"model must be 'reduced', 'full' or gain names from {', '.join(GAIN_NAMES)}; "
                         f"unknown: {unknown}")
    repeated = sorted({n for n in names if list(names).count(n) > 1}, key=GAIN_NAMES.index)
    if repeated:
        raise ValueError("the free gains (model=, bikeid --free) name each gain once; repeated: "
                         f"{', '.join(repeated)}")
    return tuple(n for n in GAIN_NAMES if n in names)


def _problem(method, pre, res_fir, parameters, tau_d, label, H_fw="thesis"):
    """The delay-free criterion of ``method`` for a pre-processed, FIR-identified run (``H_fw``:
    eq 3-1 for a ``.mat`` export, the described force point's map for a table)."""
    if method == "two-stage":
        return problem_from_fir(res_fir, parameters, speed=pre.mean_speed, tau_d=tau_d, H_fw=H_fw)
    build = whittle.problem_from_preprocessed if method == "whittle" else direct.problem_from_preprocessed
    try:
        return build(pre, parameters, speed=pre.mean_speed, tau_d=tau_d, H_fw=H_fw)
    except ValueError as exc:   # e.g. a record that does not start at rest
        raise ValueError(f"{label}: {exc}") from None


def _figure_problem(problem):
    """A two-stage criterion with ``problem``'s model set-up (for the figure's steer response)."""
    return problem if isinstance(problem, FitProblem) else problem.model


def _recommended_interval(method, problem, fit, ci95_jacobian, ci95_bootstrap, n_boot) -> dict:
    """``{"ci95", "kind", "how"}`` (and ``"stderr"`` for the direct method): the 95 % interval the
    method recommends, its short name and a sentence saying how it was computed.

    Two-stage: the bootstrap percentile interval (the Jacobian one ignores the coloured
    remnant, see the parametric-fitting chapter) when a bootstrap ran, else the Jacobian one.
    Direct: ``direct.intervals`` of ``direct.RECOMMENDED_INTERVAL``; Whittle: ``whittle.intervals``
    of ``whittle.RECOMMENDED_INTERVAL``.
    """
    if method in ("direct", "whittle"):
        module = direct if method == "direct" else whittle
        try:
            ci = module.intervals(problem, fit, module.RECOMMENDED_INTERVAL)
        except ValueError as exc:   # singular J^T J: the quality verdict flags the gains
            return {"ci95": {n: (None, None) for n in fit.free}, "kind": "none", "how": str(exc)}
        return {"ci95": {n: (_num(a), _num(b)) for n, (a, b) in ci["ci95"].items()},
                "kind": ci["kind"], "how": ci["method"], "stderr": ci["stderr"]}
    if n_boot > 0 and all(a is not None and b is not None for a, b in ci95_bootstrap.values()):
        return {"ci95": dict(ci95_bootstrap), "kind": "bootstrap_percentile",
                "how": f"2.5 / 97.5 percentiles of {n_boot} remnant block-bootstrap refits"}
    return {"ci95": dict(ci95_jacobian), "kind": "jacobian",
            "how": "gain -/+ 1.96 Gauss-Newton standard errors (white residuals assumed)"}


def _direct_starts(pre, res_fir, parameters, tau_d, label, H_fw, seed, free) -> tuple:
    """The direct method's given start: the two-stage estimate of the same structure (one seeded
    start of the delay-free two-stage fit), or none when the two-stage fit finds no stable model."""
    two_stage = _problem("two-stage", pre, res_fir, parameters, tau_d, label, H_fw=H_fw)
    try:
        best, _ = chain.best_of_starts(two_stage, (seed,), free, method="two-stage")
    except ValueError:
        return ()
    return (best.gains,) if best.stable else ()


def _worst_stderr(se_j, se_recommended, free) -> dict:
    """Per gain the larger of the Jacobian and the recommended interval's standard error (None when
    either is missing), for the quality verdict."""
    out = {}
    for n, s in zip(free, se_j):
        vals = [_num(s)] + ([] if se_recommended is None else [_num(se_recommended.get(n, float("nan")))])
        out[n] = None if any(v is None for v in vals) else max(vals)
    return out


def _num(x):
    """A float, or None for NaN (JSON has no NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None
