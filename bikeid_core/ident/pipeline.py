"""One run in, identified rider gains out: the book's whole identification chain as one call.

:func:`identify` takes any BicycleDataProcessor export (a path, whatever its file name or
run id, or a loaded :class:`bikeid_core.data.runs.Run`) and runs, with the package's own
functions and the settings of the parametric-fitting chapter:

1. validation of what the chain needs (:func:`check_run`, also for a run built in memory):
   200 Hz (``data.loader.SAMPLE_RATE``), finite required signals, pull-force pulses, a mean
   speed of at least ``data.loader.MIN_SPEED`` (0.5 m/s);
2. pre-processing (``data.preprocess.preprocess``, RiderID's ``prefilter.m``) and the FIR
   estimate (``fir.identify_run``);
3. the output-error criterion of eq 4-40 (``ident.problem.problem_from_fir``: the run's own
   bicycle parameters, ``H_fw`` of eq 3-1, ``rider.ZETA``, first-order hold) and full
   eight-gain fits from seeded, stability-filtered random starts
   (``output_error.initial_gains``, ``output_error.fit_gains``);
4. for ``delay="pade"``/``"exact"`` the delayed model started from the delay-free optimum
   (as the chapter does);
5. for ``model="reduced"`` the greedy reduction (``reduction.reduction_sequence``) and the
   selected step (``reduction.select_step``); ``model="full"`` keeps the eight gains; a tuple of
   gain names fits exactly that structure from seeded starts;
6. standard errors from the Jacobian (``uncertainty.covariance_jacobian``) and from the remnant
   block bootstrap (``uncertainty.block_bootstrap``), the VAF (eq 4-23) and the closed-loop
   poles.

The result is an :class:`Identification` (frozen, picklable, ``to_dict()`` JSON-ready).
``bikeid identify`` (:mod:`bikeid_core.cli`) prints it and writes its JSON and figure.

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
from bikeid_core.ident import fir, output_error, reduction, uncertainty
from bikeid_core.ident.problem import DELAYS, problem_from_fir
from bikeid_core.models import rider, systems
from bikeid_core.models.rider import GAIN_NAMES
from bikeid_core.results import to_jsonable

__all__ = [
    "MODELS",
    "SCHEMA_VERSION",
    "N_STARTS",
    "BOOT_SEED_OFFSET",
    "IMPULSE_SECONDS",
    "Identification",
    "check_run",
    "identify",
]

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
        Mean forward speed over the kept samples (m/s).
    gains : dict
        The selected model's free gains, name -> value (units of ``rider.RiderGains``).
    free : tuple of str
        Names of the free gains (``GAIN_NAMES`` order).
    stderr_jacobian, stderr_bootstrap : dict
        Standard error per free gain: Gauss-Newton (eq 4-24 corrected, Appendix D) and
        remnant block bootstrap (None when ``n_boot`` is 0 or fewer than two replicates
        were stable).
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
    settings : dict
        ``model``, ``delay``, ``tau_d`` (s), ``H_fw`` (m), ``zeta``, ``omega_c`` (rad/s),
        ``hold``, ``seeds``, ``n_boot``, ``block_length``, ``boot_seed``, ``fs`` (Hz),
        ``package_version``.
    metadata : dict
        The run's metadata (size, rate, speed, rider, bicycle, maneuver, environment, date,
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
    gains: dict
    free: tuple
    stderr_jacobian: dict
    stderr_bootstrap: dict
    ci95_jacobian: dict
    ci95_bootstrap: dict
    vaf: float
    vaf_measured: float
    vaf_fir: dict
    poles: np.ndarray
    stable: bool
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
            "speed": self.speed, "gains": self.gains, "all_gains": self.all_gains,
            "free": list(self.free),
            "stderr_jacobian": self.stderr_jacobian, "stderr_bootstrap": self.stderr_bootstrap,
            "ci95_jacobian": self.ci95_jacobian, "ci95_bootstrap": self.ci95_bootstrap,
            "vaf": self.vaf, "vaf_measured": self.vaf_measured, "vaf_fir": self.vaf_fir,
            "poles": [[float(p.real), float(p.imag)] for p in self.poles], "stable": self.stable,
            "settings": self.settings, "metadata": self.metadata, "sequence": self.sequence,
            "selected": self.selected, "bootstrap": self.bootstrap, "timings": self.timings,
        }
        return to_jsonable(out)

    def closed_loop(self, outputs=("phi", "delta")):
        """The identified closed loop as a ``control.StateSpace`` (``models.systems.identified_loop``).

        Parameters
        ----------
        outputs : sequence of str, optional
            Among ``phi``, ``delta`` (rad) and ``T_delta_u`` (N m).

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
    pulses = fir.detect_pulses(run.pull_force, run.fs)
    if len(pulses) == 0:
        raise ValueError(f"{label}: no pull-force pulse (no sample with |PullForce| > 50 N, "
                         f"largest |PullForce| {float(np.max(np.abs(run.pull_force))):.3g} N): "
                         "the identification needs a lateral-perturbation run")
    if not run.mean_speed >= MIN_SPEED:
        raise ValueError(f"{label}: mean forward speed {run.mean_speed:.3g} m/s is below "
                         f"{MIN_SPEED} m/s: the bicycle model does not describe such a run")


def identify(run, *, model="reduced", delay: str = "none", seed: int = 0, n_boot: int = 20,
             block_length: int = 400, tau_d: float | None = None, n_starts: int = N_STARTS,
             keep_traces: bool = True, describe=None) -> Identification:
    """Identify the rider gains of one run (the whole chain; see the module docstring).

    Parameters
    ----------
    run : Run or str or Path
        A loaded run, or a run file: a BicycleDataProcessor ``.mat`` export (any name, any run
        id) or a ``.csv``/``.parquet`` table with its TOML description (``data.table``).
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
        Bootstrap replicates (0: no bootstrap).
    block_length : int, optional
        Bootstrap block length (samples).
    tau_d : float, optional
        Time delay (s) for ``"pade"`` and ``"exact"``; default ``rider.TAU_D_PRINTED``.
    n_starts : int, optional
        Number of seeded starts of the full (or fixed-structure) fit.
    keep_traces : bool, optional
        Keep the arrays for the figure (``Identification.traces``).
    describe : str or Path, optional
        TOML description of a table run (default: the ``.toml`` beside it;
        ``data.table.load_any``).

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
    >>> res = identify(run, model=tuple(true), n_boot=0, n_starts=1)
    >>> {k: round(v, 1) for k, v in res.gains.items()}        # doctest: +SKIP
    {'k_phi_p': 10.0, 'k_phi_d': 25.0, 'k_delta_i': 10.0, 'k_delta_d': -6.0}
    """
    free_fixed = _check_model(model)
    validate.choice("delay", delay, DELAYS)
    seed = validate.integer("seed", seed, lo=0)
    n_boot = validate.integer("n_boot", n_boot, lo=0)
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
    except ValueError as exc:
        raise ValueError(f"{label}: {exc}") from None
    if not pre.mean_speed >= MIN_SPEED:
        raise ValueError(f"{label}: mean forward speed {pre.mean_speed:.3g} m/s over the kept "
                         f"samples is below {MIN_SPEED} m/s")
    res_fir = fir.identify_run(pre)
    problem = problem_from_fir(res_fir, run.parameters, speed=pre.mean_speed, tau_d=tau_d,
                               H_fw="thesis" if getattr(run, "H_fw", None) is None else run.H_fw)
    timings["load_fir"] = time.perf_counter() - t0

    seeds = tuple(range(seed, seed + n_starts))
    t = time.perf_counter()
    first_free = GAIN_NAMES if free_fixed is None else free_fixed
    best = _best_of_starts(problem, seeds, first_free)
    if delay != "none":
        best = _delayed(problem, best, delay, seeds)
        problem = problem.with_(delay=delay)
    timings["fit"] = time.perf_counter() - t
    t = time.perf_counter()
    if model == "reduced":
        sequence = reduction.reduction_sequence(problem, best, seed=seed)
        selected = reduction.select_step(sequence)
    else:
        sequence, selected = [best], 0
    chosen = sequence[selected]
    timings["reduction"] = time.perf_counter() - t
    if not chosen.stable:
        raise ValueError(f"{label}: no stable rider model found (seeds {seeds})")

    free = tuple(chosen.free)
    theta = chosen.theta
    P = uncertainty.covariance_jacobian(chosen.residual, chosen.jacobian)
    se_j = uncertainty.standard_errors(P)
    t = time.perf_counter()
    boot_seed = seed + BOOT_SEED_OFFSET
    if n_boot > 0:
        boot = uncertainty.block_bootstrap(problem, {"selected": chosen}, problem.measured - problem.target,
                                           n_boot=n_boot, block_length=block_length, seed=boot_seed)["selected"]
        idx = [GAIN_NAMES.index(n) for n in free]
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

    poles = output_error.closed_loop_poles(problem, chosen.gains)
    traces = {}
    if keep_traces:
        n_imp = int(round(IMPULSE_SECONDS * problem.fs))
        lags = res_fir.model.lags
        keep = (lags >= 0) & (lags < n_imp)
        traces = {"t": res_fir.t, "steer": res_fir.steer, "steer_fir": res_fir.steer_fir,
                  "steer_model": output_error.simulate_steer(problem, chosen.gains),
                  "tau": lags[keep] / problem.fs, "g_fir": res_fir.model.g[keep],
                  "g_model": output_error.impulse_response(problem, chosen.gains, int(keep.sum()))[:, :2]}
    metadata = {"n_samples": run.n_samples, "fs": run.fs, "duration": run.duration,
                "mean_speed": run.mean_speed, "rider": run.rider, "bicycle": run.bicycle,
                "maneuver": run.maneuver, "environment": run.environment,
                "datetime": run.datetime.isoformat(),
                "nan_repaired": {k: int(np.size(v)) for k, v in run.repaired.items()},
                "kept_samples": [pre.i_start, pre.i_stop],
                "n_pulses": int(len(fir.detect_pulses(run.pull_force, run.fs))),
                **run_provenance(run)}
    if true_meta and "true_gains" in true_meta:
        metadata["true_gains"] = dict(true_meta["true_gains"])
        metadata["synthetic"] = {k: v for k, v in true_meta.items() if k not in ("true_gains", "pulses")}
    settings = {"model": model if free_fixed is None else list(free_fixed), "delay": delay,
                "tau_d": tau_d if delay != "none" else 0.0, "H_fw": [float(h) for h in problem.H_fw],
                "zeta": problem.zeta, "omega_c": problem.omega_c, "hold": problem.hold,
                "seeds": list(seeds), "n_boot": n_boot, "block_length": block_length,
                "boot_seed": boot_seed, "fs": problem.fs, "select_vaf_drop": reduction.SELECT_VAF_DROP,
                "package_version": __version__}
    timings["total"] = time.perf_counter() - t0
    return Identification(
        name=name, source=str(source) if source is not None else None, run_id=int(run.run_id),
        rider=str(run.rider), speed=float(pre.mean_speed),
        gains={n: float(g) for n, g in zip(free, theta)}, free=free,
        stderr_jacobian=dict(zip(free, map(float, se_j))),
        stderr_bootstrap=dict(zip(free, map(_num, se_b))),
        ci95_jacobian={n: (float(g - 1.96 * s), float(g + 1.96 * s)) for n, g, s in zip(free, theta, se_j)},
        ci95_bootstrap={n: (_num(a), _num(b)) for n, a, b in zip(free, lo, hi)},
        vaf=float(chosen.vaf_fir), vaf_measured=_num(chosen.vaf_measured),
        vaf_fir={"roll": float(res_fir.vaf_roll), "steer": float(res_fir.vaf_steer)},
        poles=np.asarray(poles), stable=bool(chosen.stable), settings=settings, metadata=metadata,
        sequence=[s.as_step() for s in sequence], selected=int(selected), bootstrap=boot_info,
        timings=timings, traces=traces)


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
    return tuple(n for n in GAIN_NAMES if n in names)


def _best_of_starts(problem, seeds, free):
    """Best fit over seeded stability-filtered random starts (``output_error.initial_gains``)."""
    try:
        starts = [output_error.initial_gains(problem, s, free=free) for s in seeds]
    except ValueError as exc:  # no random candidate stabilises this structure with this delay
        raise ValueError(f"no stable start found for the gains {', '.join(free)} with delay model "
                         f"'{problem.delay}' ({exc})") from None
    fits = [output_error.fit_gains(problem, g0, free) for g0 in starts]
    stable = [r for r in fits if r.stable] or fits
    return min(stable, key=lambda r: r.cost)


def _delayed(problem, best, delay, seeds):
    """The delayed model's fit started from the delay-free optimum (as the parametric-fitting chapter)."""
    steps = ("pade",) if delay == "pade" else ("pade", "exact")
    prev = best
    for d in steps:
        p_d = problem.with_(delay=d)
        try:
            nxt = output_error.fit_gains(p_d, prev.gains, prev.free)
        except ValueError:
            nxt = None
        if nxt is None or not nxt.stable:
            nxt = _best_of_starts(p_d, seeds, prev.free)
        prev = nxt
    return prev


def _num(x):
    """A float, or None for NaN (JSON has no NaN)."""
    x = float(x)
    return x if math.isfinite(x) else None
