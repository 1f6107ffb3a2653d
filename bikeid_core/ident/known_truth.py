"""Known-truth output-error problems: simulated runs whose gains are known (chapter 4, Appendix D).

:func:`synthetic_problem` drives the delay-free closed loop with known gains by a
seeded pulse train (:func:`pulse_train`) and adds seeded noise; the chain's
``ident.chain.best_of_starts`` fits it from several seeded random starts.
"""
from __future__ import annotations

import numpy as np
import scipy.signal

from bikeid_core.ident.output_error import simulate_steer
from bikeid_core.ident.problem import FitProblem
from bikeid_core.models import loop, whipple

__all__ = ["KNOWN_TRUTH_GAINS", "pulse_train", "synthetic_problem"]


#: Gains of the known-truth problem of chapter 4 and Appendix D (a stabilising
#: delay-free four-gain rider for the benchmark bicycle at 3 m/s), GAIN_NAMES order.
KNOWN_TRUTH_GAINS = np.array([10.0, 0.0, 25.0, 0.0, 0.0, 10.0, -6.0, 0.0])



def pulse_train(n: int = 4000, seed: int = 7, starts=range(200, 3500, 450), width: int = 30,
                amplitude: float = 250.0) -> np.ndarray:
    """Synthetic lateral-force record: Hann-shaped pulses of random height.

    The force of the known-truth problems of chapter 4 and Appendix D: one pulse of
    ``width`` samples at each index of ``starts``, its height drawn uniformly from
    ``[-amplitude, amplitude]`` N with ``numpy.random.default_rng(seed)``, zero elsewhere.

    Parameters
    ----------
    n : int, optional
        Number of samples (4000 = 20 s at 200 Hz).
    seed : int, optional
        Seed of the pulse heights.
    starts : iterable of int, optional
        First sample of each pulse.
    width : int, optional
        Pulse length (samples).
    amplitude : float, optional
        Largest pulse height (N).

    Returns
    -------
    ndarray, shape (n,)
        Force (N).

    Examples
    --------
    >>> w = pulse_train()
    >>> w.shape, int(np.count_nonzero(w[:200]))
    ((4000,), 0)
    """
    rng = np.random.default_rng(seed)
    w = np.zeros(int(n))
    for start in starts:
        w[start:start + width] = rng.uniform(-amplitude, amplitude) * np.hanning(width)
    return w



def synthetic_problem(true_gains=KNOWN_TRUTH_GAINS, *, noise_level: float = 0.1, noise: str = "lowpass",
                      noise_seed: int = 11, bike=None, v: float = 3.0, w=None, fs: float = 200.0,
                      H_fw=None, f_noise: float = 2.0) -> FitProblem:
    """A known-truth criterion: the steer response of known gains plus seeded noise.

    The delay-free closed loop (benchmark bicycle by default, ``H_fw`` of eq 3-1) with
    ``true_gains`` is driven by ``w`` (default :func:`pulse_train`); noise is added to its
    steer response, which becomes both the target and the "measured" signal.

    Parameters
    ----------
    true_gains : array_like, shape (8,), optional
        The known answer (GAIN_NAMES order; units of :class:`bikeid_core.models.rider.RiderGains`).
    noise_level : float, optional
        Noise scale as a fraction of the RMS (std) of the noise-free steer response.
    noise : {"lowpass", "white"}, optional
        ``"lowpass"``: Gaussian noise through a 2nd-order Butterworth low-pass at ``f_noise``
        Hz, normalised to unit std, times ``noise_level * std(clean)`` (coloured, like a
        remnant); ``"white"``: ``noise_level * std(clean)`` times standard-normal draws.
    noise_seed : int, optional
        Seed of ``numpy.random.default_rng`` for the noise.
    bike : WhippleModel, optional
        Default: the Meijaard (2007) benchmark bicycle.
    v : float, optional
        Forward speed (m/s).
    w : array_like, shape (N,), optional
        Force (N); default :func:`pulse_train`.
    fs : float, optional
        Sample rate (Hz).
    H_fw : array_like, shape (2,), optional
        Force map (m); default ``loop.H_FW_THESIS`` (eq 3-1).
    f_noise : float, optional
        Cut-off of the low-pass noise filter (Hz).

    Returns
    -------
    FitProblem
        With ``target = measured =`` noisy steer response (rad).

    Examples
    --------
    >>> p = synthetic_problem(noise_level=0.0)
    >>> p.n_samples, bool(np.allclose(p.target, simulate_steer(p, KNOWN_TRUTH_GAINS)))
    (4000, True)
    """
    if noise not in ("lowpass", "white"):
        raise ValueError(f"noise must be 'lowpass' or 'white', got {noise!r}")
    if bike is None:
        bike = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    w = pulse_train() if w is None else np.asarray(w, dtype=float)
    p = FitProblem(bike, v, loop.H_FW_THESIS if H_fw is None else H_fw, w, np.zeros(w.size), fs)
    clean = simulate_steer(p, true_gains)
    rng = np.random.default_rng(noise_seed)
    if noise == "white":
        noisy = clean + noise_level * clean.std() * rng.standard_normal(clean.size)
    else:
        b_n, a_n = scipy.signal.butter(2, f_noise / (fs / 2))
        v_n = scipy.signal.lfilter(b_n, a_n, rng.standard_normal(clean.size))
        noisy = clean + noise_level * clean.std() * v_n / v_n.std()
    return p.with_(target=noisy, measured=noisy)
