"""Pre-processing of a measured run as in the companion code (RiderID ``prefilter.m``).

:func:`preprocess` truncates the record at the pulses, removes the output means and removes a
linear drift of the pull force; the result is a :class:`Preprocessed` record that the
identification (:mod:`bikeid_core.ident`) takes as its input. The thesis text (section 4-2-1)
mentions none of these steps.

Examples
--------
>>> from bikeid_core.data.loader import Run
>>> n = 6000; w = np.zeros(n); w[3000:3030] = -200.0
>>> preprocess(Run.from_arrays(w)).y.shape
(6000, 2)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bikeid_core import validate
from bikeid_core.data.loader import Run, RunFileError

__all__ = ["MAX_PULL_FORCE", "MAX_PULSE_FRACTION", "Preprocessed", "check_pull_force", "preprocess"]

#: Largest credible lateral pull force (N): a person pulling a rope by hand stays well below it;
#: a force beyond it is a wrong unit (mN written as N is 1000 times too large) or a corrupt sample.
MAX_PULL_FORCE = 5000.0
#: Largest fraction of the samples above the pulse threshold in a run of short pulses (the
#: protocol's pulses last a fraction of a second, seconds apart).
MAX_PULSE_FRACTION = 0.5


def check_pull_force(run: Run, w: np.ndarray, threshold: float) -> None:
    """Refuse a pull force of implausible magnitude, saying what is wrong with it.

    Two checks, before the pulses are used: no sample beyond :data:`MAX_PULL_FORCE` (a wrong
    unit, told apart from a few absurd samples), and at most :data:`MAX_PULSE_FRACTION` of the
    samples above the pulse threshold (a force that is not a train of short pulses: an offset,
    a wrong unit or another signal).

    Parameters
    ----------
    run : Run
        The run (for its path and id in the message).
    w : ndarray, shape (n,)
        Its pull force (N), finite.
    threshold : float
        The pulse threshold on ``|w|`` (N).

    Raises
    ------
    RunFileError
        Naming ``PullForce``, the largest value, where it is and how many samples are affected.

    Examples
    --------
    >>> w = np.zeros(6000); w[3000:3030] = -200.0
    >>> check_pull_force(Run.from_arrays(w), w, 50.0)
    >>> try:                                    # the force in mN, written as N
    ...     check_pull_force(Run.from_arrays(1000 * w), 1000 * w, 50.0)
    ... except RunFileError as exc:
    ...     print(exc.variable, "reaches 2e+05 N" in str(exc), "in mN" in str(exc))
    PullForce True True
    """
    a = np.abs(w)
    n = a.size
    if not n:
        return
    i = int(np.argmax(a))
    over = int(np.count_nonzero(a > MAX_PULL_FORCE))
    where = f"at sample {i} (t = {i / run.fs:.2f} s)"
    if over and over <= max(3, n // 1000):
        raise RunFileError(
            run.path, "PullForce",
            f"run {run.run_id}: PullForce reaches {a[i]:.4g} N {where}, and {over} sample(s) exceed "
            f"{MAX_PULL_FORCE:g} N while the median |force| is {np.median(a):.3g} N: a corrupt sample, not a "
            "pull by hand; repair or remove it")
    if over:
        raise RunFileError(
            run.path, "PullForce",
            f"run {run.run_id}: PullForce reaches {a[i]:.4g} N {where}; {100 * over / n:.1f} % of the samples "
            f"exceed {MAX_PULL_FORCE:g} N (median |force| {np.median(a):.3g} N): not a pull by hand in newtons "
            "-- is the force in another unit (in mN it would be 1000 times too large)?")
    frac = float(np.count_nonzero(a > threshold)) / n
    if frac > MAX_PULSE_FRACTION:
        raise RunFileError(
            run.path, "PullForce",
            f"run {run.run_id}: {100 * frac:.1f} % of the PullForce samples exceed the pulse threshold "
            f"{threshold:g} N (median |force| {np.median(a):.3g} N): the force is not a train of short pulses "
            "-- an offset, a wrong unit or another signal in its place?")


@dataclass(frozen=True)
class Preprocessed:
    """A run after the RiderID pre-processing (:func:`preprocess`).

    Attributes
    ----------
    run_id : int
        UC Davis run number.
    fs : float
        Sample rate (Hz).
    t : ndarray, shape (n,)
        Time from the first kept sample (s).
    w : ndarray, shape (n,)
        Pull force with its linear drift removed (N).
    roll, steer : ndarray, shape (n,)
        Roll and steer angle with their means removed (rad).
    i_start, i_stop : int
        Kept samples of the raw record, ``raw[i_start:i_stop]`` (0-based, stop exclusive).
    roll_mean, steer_mean : float
        Removed output means (rad).
    drift : tuple of float
        Removed force line ``w1 + (w2 - w1) * (k - 1) / (n - 1)``, k = 1..n, as
        ``(w1, w2)`` (N): the means of the first and of the last force samples.
    mean_speed : float
        Mean forward speed over the kept samples (m/s).
    pulse_threshold : float
        ``|w|`` threshold used to find the pulses (N).
    """

    run_id: int
    fs: float
    t: np.ndarray
    w: np.ndarray
    roll: np.ndarray
    steer: np.ndarray
    i_start: int
    i_stop: int
    roll_mean: float
    steer_mean: float
    drift: tuple
    mean_speed: float
    pulse_threshold: float

    @property
    def n_samples(self) -> int:
        """Number of kept samples n."""
        return int(self.t.size)

    @property
    def y(self) -> np.ndarray:
        """Outputs ``[roll, steer]`` as an array of shape (n, 2) (rad)."""
        return np.column_stack([self.roll, self.steer])


def preprocess(run: Run, threshold: float = 50.0, margin: int = 100,
               n_drift: int = 1024) -> Preprocessed:
    """Pre-process a run as the companion code did (RiderID ``prefilter.m``).

    1. Pulses are the samples with ``|w| > threshold``. If the first pulse lies within
       ``n_drift`` samples of the record start, the record starts ``margin`` samples
       after it; if the last pulse lies within ``n_drift`` samples of the record end,
       the record stops ``margin`` samples before it (in run 105 this drops the last,
       incomplete pulse response).
    2. The means of roll and steer angle over the kept samples are removed.
    3. A linear drift is removed from w: the line through the mean of the first
       ``n_drift`` samples (at the first sample) and the mean of the last
       ``n_drift + 1`` samples (at the last sample). The ``+ 1`` reproduces MATLAB's
       ``w(end-m:end)``; the mean of w itself is not removed.

    Parameters
    ----------
    run : Run
        A loaded run (:func:`bikeid_core.data.loader.load_run`).
    threshold : float, default 50.0
        Pulse detection threshold on ``|w|`` (N).
    margin : int, default 100
        Samples kept clear of the first/last pulse.
    n_drift : int, default 1024
        Window for the drift line and for the edge test (samples).

    Returns
    -------
    Preprocessed

    Raises
    ------
    TypeError
        If ``run`` is not a :class:`~bikeid_core.data.loader.Run`.
    ValueError
        If a signal is not finite or of another length than the force.
    RunFileError
        If no sample exceeds the threshold (a run without pull-force pulses), the force's
        magnitude is implausible (:func:`check_pull_force`), or fewer than ``2 * n_drift + 2``
        samples remain.

    References
    ----------
    RiderID (Moore & de Lange 2011), ``functions/prefilter.m``; thesis section 4-2-1.

    Examples
    --------
    >>> n = 6000; w = np.zeros(n); w[3000:3030] = -200.0; w += 0.001 * np.arange(n)
    >>> pre = preprocess(Run.from_arrays(w, fs=200.0))
    >>> pre.n_samples, round(float(pre.w[0]), 4)  # the line starts at a window mean
    (6000, -0.5115)
    >>> preprocess(Run.from_arrays(np.ones(n)))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    bikeid_core.data.loader.RunFileError: <synthetic>: run 0 has no pull-force pulse: ...
    """
    if not isinstance(run, Run):
        raise TypeError(f"run must be a bikeid_core.data.loader.Run (load_run, load_file), got "
                        f"{validate.describe(run)}")
    threshold = validate.positive("threshold", threshold, unit="N")
    margin = validate.integer("margin", margin, lo=0)
    n_drift = validate.integer("n_drift", n_drift, lo=1)
    w = validate.finite_array("run.pull_force", run.pull_force, ndim=1)
    n = w.size
    roll_all = validate.finite_array("run.roll_angle", run.roll_angle, shape=(n,))
    steer_all = validate.finite_array("run.steer_angle", run.steer_angle, shape=(n,))
    speed_all = validate.finite_array("run.forward_speed", run.forward_speed, shape=(n,))
    check_pull_force(run, w, threshold)
    pulses = np.flatnonzero(np.abs(w) > threshold)
    if pulses.size == 0:
        peak = float(np.max(np.abs(w))) if n else 0.0
        raise RunFileError(
            run.path, "PullForce",
            f"run {run.run_id} has no pull-force pulse: no sample of PullForce exceeds "
            f"|w| > {threshold:g} N (largest |w| is {peak:.4g} N). The identification needs a "
            "lateral-perturbation run; if the pulses are smaller, pass a lower threshold=.")
    first, last = int(pulses[0]), int(pulses[-1])
    # MATLAB (1-based): if min(ii) - m <= 1 -> i1 = min(ii) + 100, else i1 = 1
    i_start = first + margin if first + 1 - n_drift <= 1 else 0
    # if max(ii) + m >= N -> i2 = max(ii) - 100 (inclusive), else i2 = N
    i_stop = (last - margin + 1) if last + 1 + n_drift >= n else n
    n_kept = i_stop - i_start
    if n_kept < 2 * n_drift + 2:
        raise RunFileError(
            run.path, "PullForce",
            f"run {run.run_id}: only {max(n_kept, 0)} samples remain after truncation at the "
            f"pulses (first at sample {first}, last at {last} of {n}); need at least "
            f"{2 * n_drift + 2}: the record is too short or the pulses are at its ends.")
    sl = slice(i_start, i_stop)
    roll = roll_all[sl]
    steer = steer_all[sl]
    roll_mean, steer_mean = float(roll.mean()), float(steer.mean())
    wk = w[sl]
    w1 = float(wk[:n_drift].mean())
    w2 = float(wk[-(n_drift + 1):].mean())
    line = w1 + (w2 - w1) * np.arange(n_kept) / (n_kept - 1)
    return Preprocessed(
        run_id=run.run_id,
        fs=run.fs,
        t=np.arange(n_kept) / run.fs,
        w=wk - line,
        roll=roll - roll_mean,
        steer=steer - steer_mean,
        i_start=i_start,
        i_stop=i_stop,
        roll_mean=roll_mean,
        steer_mean=steer_mean,
        drift=(w1, w2),
        mean_speed=float(np.mean(speed_all[sl])),
        pulse_threshold=float(threshold),
    )
