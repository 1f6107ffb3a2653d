"""Perturbation signals: crested multisines and the Appendix B comparison signals.

The experiment of thesis chapter 5 perturbs the rider--bicycle loop with a
periodic multisine: ``n_sines`` sines of equal amplitude on the DFT grid
``k / T`` (``T = N / f_s``), equally spaced over a frequency band, with phases
optimised for a low crest factor (peak over rms, eq B-8) and the whole signal
scaled to a given peak, ``max |w| = 40 N m`` in the thesis (section 5-5-4).

Because every sine sits on the DFT grid, one period of ``N`` samples is
exactly periodic and its DFT is zero except at the excited lines: this is
what makes the frequency-domain estimators of chapter 5 (eqs 5-1, 5-2) leak-free.

Crest factor minimisation is done in two stages: the clipping algorithm of
Van der Ouderaa, Schoukens & Renneboog (1988) and a refinement that minimises
the L_p norm of the sampled signal for increasing ``p`` (an approximation of the
L_inf norm, Guillaume et al. 1991), with the gradient with respect to all phases
computed by one FFT. Both keep the amplitude spectrum exactly.

Appendix B compares four signals (Table B-1): white noise, a swept sine
(eq B-5), a random-phase multisine with a flat band spectrum (eqs B-6, B-7)
and the same multisine crested; :func:`white_noise`, :func:`swept_sine`,
:func:`band_multisine` and :func:`signal_properties` provide them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize

from bikeid_core import validate

__all__ = [
    "DEFAULT_SEED",
    "MAX_SAMPLES",
    "Multisine",
    "design_multisine",
    "multisine_lines",
    "multisine_from_phases",
    "crest_factor",
    "schroeder_phases",
    "phase_crest_factors",
    "minimize_crest_factor",
    "white_noise",
    "swept_sine",
    "band_multisine",
    "signal_properties",
    "table_b_1",
]

#: Seed of the book's multisine phases (any fixed value; chosen once, never tuned).
DEFAULT_SEED = 20110905

#: Largest signal length accepted (samples): 2**27 float64 samples are 1 GiB per signal, and the
#: FFTs need several such arrays. Longer requests are refused with a message, not a MemoryError.
MAX_SAMPLES = 2**27


@dataclass(frozen=True)
class Multisine:
    """One period of a multisine and how it was made.

    Attributes
    ----------
    fs : float
        Sampling frequency (Hz).
    N : int
        Number of samples in one period.
    T : float
        Period ``N / fs`` (s).
    t : ndarray, shape (N,)
        Sample times (s).
    w : ndarray, shape (N,)
        Signal (N m for the book's roll-torque perturbation).
    frequencies_hz : ndarray, shape (n_sines,)
        Excited frequencies ``lines / T`` (Hz).
    lines : ndarray of int, shape (n_sines,)
        Excited DFT lines ``k``.
    amplitudes : ndarray, shape (n_sines,)
        Amplitude of each sine (same unit as ``w``).
    phases : ndarray, shape (n_sines,)
        Phase of each cosine (rad): ``w = sum a_j cos(2 pi k_j t / T + phases_j)``.
    crest_factor : float
        ``max |w| / rms(w)`` (eq B-8).
    """

    fs: float
    N: int
    T: float
    t: np.ndarray
    w: np.ndarray
    frequencies_hz: np.ndarray
    lines: np.ndarray
    amplitudes: np.ndarray
    phases: np.ndarray
    crest_factor: float

    @property
    def rms(self) -> float:
        """Root mean square of ``w`` (same unit as ``w``)."""
        return float(np.sqrt(np.mean(self.w**2)))

    def spectrum(self) -> np.ndarray:
        """One-sided DFT ``W_k = sum_n w_n exp(-2 pi i k n / N)``, shape (N // 2 + 1,)."""
        return np.fft.rfft(self.w)


def design_multisine(
    fs: float = 200.0,
    N: int = 2**15,
    f_band: tuple[float, float] = (0.2, 4.0),
    n_sines: int = 10,
    max_abs: float = 40.0,
    seed: int = DEFAULT_SEED,
    n_starts: int = 8,
    amplitudes: np.ndarray | None = None,
    lines: np.ndarray | None = None,
) -> Multisine:
    """Design the crested, equal-power multisine of thesis section 5-5.

    Parameters
    ----------
    fs : float
        Sampling frequency (Hz); the thesis sets 200 Hz (section 5-4).
    N : int
        Samples per period; the thesis sets ``2**15`` (T = 163.84 s).
    f_band : (float, float)
        Band (Hz) over which the sines are equally spaced (eq 5-9: 0.2--4 Hz).
    n_sines : int
        Number of sines (section 5-5-1: 10).
    max_abs : float
        Peak of the signal after scaling, ``max |w|`` (N m; section 5-5-4: 40).
    seed : int
        Seed of ``numpy.random.default_rng`` for the random starting phases.
    n_starts : int
        Number of starting phase sets (Schroeder phases plus ``n_starts - 1``
        random ones); the best crest factor after optimisation is kept.
    amplitudes : array_like, shape (n_sines,), optional
        Relative sine amplitudes (default: equal power). The overall scale is
        set by ``max_abs``.
    lines : array_like of int, optional
        Excited DFT lines; default :func:`multisine_lines`.

    Returns
    -------
    Multisine
        One period, scaled so that ``max |w| == max_abs``.

    References
    ----------
    Thesis section 5-5 and eqs 5-9, 5-10, B-8; Pintelon & Schoukens (2012), ch. 5.

    Examples
    --------
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=2)
    >>> len(ms.lines), round(float(abs(ms.w).max()), 6)
    (10, 40.0)
    >>> bool(ms.crest_factor < 2.0)
    True
    """
    fs, N = _check_fs_N(fs, N)
    if max_abs <= 0 or not np.isfinite(max_abs):
        raise ValueError(f"max_abs must be a positive peak value (N m), got {max_abs!r}")
    if int(n_starts) < 1:
        raise ValueError(f"n_starts must be >= 1, got {n_starts!r}")
    if lines is None:
        lines = multisine_lines(fs, N, f_band, n_sines)
    else:
        lines = np.asarray(lines, dtype=int)
        if lines.ndim != 1 or np.any(lines < 1) or np.any(lines >= N // 2):
            raise ValueError(f"lines must be DFT lines in 1..N/2-1 = {N // 2 - 1}, got {lines!r}")
        if len(np.unique(lines)) != len(lines):
            raise ValueError("lines must be distinct")
    n = len(lines)
    if amplitudes is None:
        amp = np.ones(n)
    else:
        amp = np.asarray(amplitudes, dtype=float)
        if amp.shape != (n,) or np.any(amp < 0) or not np.all(np.isfinite(amp)):
            raise ValueError(
                f"amplitudes must be {n} finite non-negative values (one per line), got shape {amp.shape}"
            )
    rng = np.random.default_rng(seed)
    starts = [schroeder_phases(n)] + [rng.uniform(0, 2 * np.pi, n) for _ in range(int(n_starts) - 1)]
    # the phases are optimised on a coarser time grid (>= 16 samples per period of the
    # highest sine: the same periodic signal, sampled less densely), then judged on all N
    N_opt = min(N, int(2 ** np.ceil(np.log2(16 * lines.max()))))
    best = None
    for phi0 in starts:
        phi = minimize_crest_factor(lines, amp, phi0, N_opt, n_clip=50)
        cf = crest_factor(multisine_from_phases(lines, amp, phi, N))
        if best is None or cf < best[0]:
            best = (cf, phi)
    cf, phi = best
    x = multisine_from_phases(lines, amp, phi, N)
    scale = max_abs / np.max(np.abs(x))
    w = scale * x
    return Multisine(
        fs=fs,
        N=N,
        T=N / fs,
        t=np.arange(N) / fs,
        w=w,
        frequencies_hz=lines / (N / fs),
        lines=lines,
        amplitudes=scale * amp,
        phases=np.mod(phi, 2 * np.pi),
        crest_factor=float(crest_factor(w)),
    )


def multisine_lines(fs: float, N: int, f_band: tuple[float, float], n_sines: int) -> np.ndarray:
    """DFT lines of ``n_sines`` equally spaced sines inside ``f_band``.

    The first line is the first grid line ``k / T`` at or above ``f_band[0]``;
    the spacing is the largest integer number of lines that keeps the last
    sine at or below ``f_band[1]``, so the spacing is exactly equal.

    Parameters
    ----------
    fs : float
        Sampling frequency (Hz).
    N : int
        Samples per period.
    f_band : (float, float)
        Band edges (Hz), ``0 < f_lo < f_hi < fs / 2``.
    n_sines : int
        Number of sines (>= 1).

    Returns
    -------
    ndarray of int, shape (n_sines,)

    References
    ----------
    Thesis eqs 5-9, 5-10 (see the errata on eq 5-10 in the experiment-design chapter).

    Examples
    --------
    >>> multisine_lines(200.0, 2**15, (0.2, 4.0), 10)
    array([ 33, 102, 171, 240, 309, 378, 447, 516, 585, 654])
    """
    fs, N = _check_fs_N(fs, N)
    T = N / fs
    try:
        f_lo, f_hi = (float(f) for f in f_band)
    except (TypeError, ValueError):
        raise ValueError(f"f_band must be a pair (f_lo, f_hi) in Hz, got {f_band!r}") from None
    if not (0 < f_lo < f_hi < fs / 2):
        raise ValueError(f"f_band must satisfy 0 < f_lo < f_hi < fs/2 = {fs / 2} Hz, got {f_band!r}")
    n_sines = int(n_sines)
    if n_sines < 1:
        raise ValueError(f"n_sines must be >= 1, got {n_sines}")
    k_lo = int(np.ceil(f_lo * T - 1e-9))
    k_hi = int(np.floor(f_hi * T + 1e-9))
    if n_sines == 1:
        return np.array([k_lo])
    dk = (k_hi - k_lo) // (n_sines - 1)
    if dk < 1:
        raise ValueError(
            f"{n_sines} sines do not fit on the grid 1/T = {1 / T:.4g} Hz inside {f_band} Hz: "
            "lengthen N or widen the band"
        )
    return k_lo + dk * np.arange(n_sines)


def multisine_from_phases(lines, amplitudes, phases, N: int) -> np.ndarray:
    """One period ``x_n = sum_j a_j cos(2 pi k_j n / N + phi_j)``, n = 0..N-1.

    Parameters
    ----------
    lines : array_like of int, shape (m,)
        DFT lines, ``1 <= k < N / 2``.
    amplitudes : array_like, shape (m,)
        Sine amplitudes.
    phases : array_like, shape (m,)
        Cosine phases (rad).
    N : int
        Samples per period.

    Returns
    -------
    ndarray, shape (N,)

    Examples
    --------
    >>> x = multisine_from_phases([1], [2.0], [0.0], 8)
    >>> np.round(x, 6) + 0.0
    array([ 2.      ,  1.414214,  0.      , -1.414214, -2.      , -1.414214,
            0.      ,  1.414214])
    """
    _check_fs_N(1.0, N)
    X = np.zeros(N // 2 + 1, dtype=complex)
    X[np.asarray(lines, dtype=int)] = 0.5 * N * np.asarray(amplitudes) * np.exp(1j * np.asarray(phases))
    return np.fft.irfft(X, n=N)


def crest_factor(x) -> float:
    """Crest factor ``max |x| / rms(x)`` (eq B-8, with the absolute peak).

    Parameters
    ----------
    x : array_like, shape (N,)
        Signal (any unit).

    Returns
    -------
    float

    References
    ----------
    Thesis eq B-8 (printed with ``max(u)``; for zero-mean signals the absolute
    peak is the meaningful one).

    Examples
    --------
    >>> round(crest_factor(np.sin(2 * np.pi * np.arange(1000) / 100)), 4)
    1.4142
    """
    x = validate.finite_array("x", x)
    if x.size == 0:
        raise ValueError("crest_factor needs a non-empty signal")
    rms = np.sqrt(np.mean(x**2))
    if rms == 0:
        raise ValueError("crest_factor of an all-zero signal is undefined")
    return float(np.max(np.abs(x)) / rms)


def schroeder_phases(n: int) -> np.ndarray:
    """Schroeder (1970) phases ``phi_j = -pi j (j - 1) / n`` for equal amplitudes.

    Parameters
    ----------
    n : int
        Number of sines.

    Returns
    -------
    ndarray, shape (n,)
        Phases (rad), j = 1..n.

    Examples
    --------
    >>> np.round(schroeder_phases(3), 4)
    array([ 0.    , -2.0944, -6.2832])
    """
    j = np.arange(1, int(n) + 1)
    return -np.pi * j * (j - 1) / n + 0.0  # + 0.0 turns -0.0 into 0.0


def phase_crest_factors(ms: "Multisine", n_random: int = 200, seed: int = DEFAULT_SEED) -> dict:
    """Crest factor of a multisine's lines and amplitudes with its own, Schroeder's and random phases.

    Parameters
    ----------
    ms : Multisine
        The design (its lines and amplitudes are kept, only the phases change).
    n_random : int, optional
        Random-phase draws (``numpy.random.default_rng(seed)``, uniform on [0, 2 pi)), >= 1.
    seed : int, optional
        Seed of the random phases.

    Returns
    -------
    dict
        ``optimised`` (``ms.crest_factor``), ``schroeder`` (:func:`schroeder_phases`) and
        ``random_median`` (the median over the ``n_random`` draws); dimensionless.

    Examples
    --------
    >>> c = phase_crest_factors(design_multisine(N=2**12, fs=25.0, n_starts=1), n_random=5)
    >>> bool(c["optimised"] < c["schroeder"] < c["random_median"])
    True
    """
    n_random = validate.integer("n_random", n_random, lo=1)
    n = ms.lines.size
    rng = np.random.default_rng(seed)
    random = [crest_factor(multisine_from_phases(ms.lines, ms.amplitudes, rng.uniform(0, 2 * np.pi, n), ms.N))
              for _ in range(n_random)]
    return {"optimised": ms.crest_factor,
            "schroeder": crest_factor(multisine_from_phases(ms.lines, ms.amplitudes, schroeder_phases(n),
                                                            ms.N)),
            "random_median": float(np.median(random))}


def minimize_crest_factor(
    lines, amplitudes, phases0, N: int, n_clip: int = 200, p_sequence=(8, 32, 128, 512), maxiter: int = 300
) -> np.ndarray:
    """Minimise the crest factor of a multisine over its phases.

    Stage 1: clipping (Van der Ouderaa et al. 1988): clip the signal at a level
    slightly below its peak, keep only the phases of the excited lines, repeat.
    Stage 2: minimise ``sum |x_n / max|x||**p`` for increasing ``p`` with
    L-BFGS (gradient of all phases by one FFT). The amplitudes never change.

    Parameters
    ----------
    lines : array_like of int, shape (m,)
        Excited DFT lines.
    amplitudes : array_like, shape (m,)
        Sine amplitudes (kept).
    phases0 : array_like, shape (m,)
        Starting phases (rad).
    N : int
        Samples per period.
    n_clip : int
        Clipping iterations.
    p_sequence : sequence of int
        Exponents of the L_p refinement.
    maxiter : int
        Iterations per exponent of the refinement.

    Returns
    -------
    ndarray, shape (m,)
        Optimised phases (rad); never worse than ``phases0``.

    References
    ----------
    Pintelon & Schoukens (2012), section 5.4 (crest factor minimisation).

    Examples
    --------
    >>> k, a = np.arange(1, 11), np.ones(10)
    >>> phi0 = schroeder_phases(10)
    >>> phi = minimize_crest_factor(k, a, phi0, 256)
    >>> cf0 = crest_factor(multisine_from_phases(k, a, phi0, 256))
    >>> cf1 = crest_factor(multisine_from_phases(k, a, phi, 256))
    >>> round(cf0, 2), bool(cf1 < 0.8 * cf0)
    (1.92, True)
    """
    lines = np.asarray(lines, dtype=int)
    amp = np.asarray(amplitudes, dtype=float)
    phi = np.asarray(phases0, dtype=float).copy()
    if not (lines.shape == amp.shape == phi.shape):
        raise ValueError(
            f"lines, amplitudes and phases0 must have the same shape, got {lines.shape}, {amp.shape}, {phi.shape}"
        )

    def cf_of(ph):
        return crest_factor(multisine_from_phases(lines, amp, ph, N))

    best_phi, best_cf = phi.copy(), cf_of(phi)
    # stage 1: clipping
    for i in range(int(n_clip)):
        x = multisine_from_phases(lines, amp, phi, N)
        peak = np.max(np.abs(x))
        level = peak * (0.8 + 0.15 * i / max(n_clip - 1, 1))
        X = np.fft.rfft(np.clip(x, -level, level))[lines]
        phi = np.angle(X)
        cf = cf_of(phi)
        if cf < best_cf:
            best_phi, best_cf = phi.copy(), cf
    phi = best_phi.copy()
    # stage 2: L_p refinement
    for p in p_sequence:
        # BFGS for few phases (scipy's L-BFGS-B has a large per-iteration overhead), L-BFGS-B for many
        method = "BFGS" if phi.size <= 200 else "L-BFGS-B"
        res = optimize.minimize(
            _lp_objective, phi, args=(lines, amp, N, float(p)), jac=True, method=method,
            options={"maxiter": int(maxiter)},
        )
        phi = res.x
        cf = cf_of(phi)
        if cf < best_cf:
            best_phi, best_cf = phi.copy(), cf
    return best_phi


def white_noise(fs: float, N: int, seed: int, f_band: tuple[float, float] | None = None) -> np.ndarray:
    """Gaussian white noise of unit variance (Appendix B-1), optionally band-limited.

    Parameters
    ----------
    fs : float
        Sampling frequency (Hz).
    N : int
        Number of samples.
    seed : int
        Seed of ``numpy.random.default_rng``.
    f_band : (float, float), optional
        If given, the DFT is zeroed outside the band (an ideal, periodic band-pass)
        and the result rescaled to unit variance.

    Returns
    -------
    ndarray, shape (N,)

    References
    ----------
    Thesis eqs B-1 -- B-3.

    Examples
    --------
    >>> x = white_noise(100.0, 4096, seed=1)
    >>> abs(float(x.mean())) < 0.05, round(float(x.std()), 1)
    (True, 1.0)
    """
    fs, N = _check_fs_N(fs, N)
    if f_band is not None:
        f_band = validate.band("f_band", f_band, 0.0, fs / 2)
    x = np.random.default_rng(seed).standard_normal(N)
    if f_band is not None:
        X = np.fft.rfft(x)
        f = np.fft.rfftfreq(N, 1 / fs)
        outside = (f < f_band[0]) | (f > f_band[1])
        if np.all(outside | (f == 0)):
            raise ValueError(f"f_band = {f_band} Hz holds no DFT line of the grid 1/T = {fs / N:.4g} Hz "
                             "(other than DC): the band-limited noise would be zero; widen the band or lengthen N")
        X[outside] = 0.0
        x = np.fft.irfft(X, n=N)
    x = x - x.mean()
    return x / x.std()


def swept_sine(t, f_min: float, f_max: float, A: float = 0.5) -> np.ndarray:
    """Linear swept sine of eq B-5, ``u = 2 A sin([pi (f_max - f_min) t / T + 2 pi f_min] t)``.

    The instantaneous frequency rises linearly from ``f_min`` at ``t = 0`` to
    ``f_max`` at ``t = T`` (``T`` = the span of ``t``).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times (s), starting at 0.
    f_min, f_max : float
        Start and end frequency (Hz).
    A : float
        Half the amplitude, as printed in eq B-5.

    Returns
    -------
    ndarray, shape (N,)

    References
    ----------
    Thesis eq B-5.

    Examples
    --------
    >>> t = np.arange(2000) / 100.0
    >>> u = swept_sine(t, 0.5, 2.0)
    >>> round(float(np.abs(u).max()), 3)
    1.0
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ValueError("t must be a 1-D array of at least two times (s)")
    if not (0 <= f_min < f_max):
        raise ValueError(f"need 0 <= f_min < f_max (Hz), got f_min={f_min}, f_max={f_max}")
    T = t[-1] - t[0] + (t[1] - t[0])
    return 2 * A * np.sin((np.pi * (f_max - f_min) * t / T + 2 * np.pi * f_min) * t)


def band_multisine(
    fs: float, N: int, f_band: tuple[float, float], seed: int, crested: bool = False
) -> np.ndarray:
    """Flat-spectrum multisine on every DFT line in ``f_band`` (eqs B-6, B-7), unit rms.

    Parameters
    ----------
    fs : float
        Sampling frequency (Hz).
    N : int
        Samples per period.
    f_band : (float, float)
        Band (Hz); every line ``k / T`` in it is excited with unit amplitude.
    seed : int
        Seed of ``numpy.random.default_rng`` for the uniform random phases (eq B-7).
    crested : bool
        If True, the phases are then optimised with :func:`minimize_crest_factor`
        (Appendix B-4).

    Returns
    -------
    ndarray, shape (N,)
        Zero mean, unit rms.

    References
    ----------
    Thesis Appendix B-3, B-4.

    Examples
    --------
    >>> x = band_multisine(20.0, 1024, (0.5, 4.0), seed=3)
    >>> round(float(np.sqrt(np.mean(x**2))), 6)
    1.0
    """
    fs, N = _check_fs_N(fs, N)
    f_band = validate.band("f_band", f_band, 0.0, fs / 2)
    T = N / fs
    k = np.arange(max(1, int(np.ceil(f_band[0] * T))), int(np.floor(f_band[1] * T)) + 1)
    k = k[k < N // 2]
    if k.size == 0:
        raise ValueError(f"no DFT line of the grid 1/T = {1 / T:.4g} Hz falls inside {f_band} Hz")
    amp = np.ones(k.size)
    phi = np.random.default_rng(seed).uniform(0, 2 * np.pi, k.size)
    if crested:
        phi = minimize_crest_factor(k, amp, phi, N, n_clip=100, p_sequence=(16, 64), maxiter=60)
    x = multisine_from_phases(k, amp, phi, N)
    return x / np.sqrt(np.mean(x**2))


def signal_properties(x, fs: float, f_band: tuple[float, float]) -> dict:
    """Table B-1 columns of one signal: mean, in-band spectral density, crest factor.

    The signal is first scaled to unit rms; the spectral density is the
    two-sided periodogram ``|X_k|**2 / N`` averaged over the DFT lines inside
    the band. A unit-variance white noise gives 1; a signal with all its power
    in the band gives ``f_s / (2 (f_hi - f_lo))`` (the inverse of the fraction
    of the two-sided spectrum the band occupies).

    Parameters
    ----------
    x : array_like, shape (N,)
        Signal.
    fs : float
        Sampling frequency (Hz).
    f_band : (float, float)
        Band (Hz).

    Returns
    -------
    dict
        ``mean`` (of the unit-rms signal), ``spectral_density``, ``band_power_fraction``
        (share of the power inside the band), ``crest_factor``.

    References
    ----------
    Thesis Table B-1.

    Examples
    --------
    >>> p = signal_properties(white_noise(100.0, 2**14, seed=0), 100.0, (1.0, 10.0))
    >>> round(p["spectral_density"], 1)
    1.0
    """
    x = validate.finite_array("x", x, ndim=1, min_len=2)
    fs = validate.positive("fs", fs, unit="Hz")
    f_band = validate.band("f_band", f_band, 0.0, fs / 2)
    N = x.size
    if not np.any(x):
        raise ValueError("x is all zero: its properties (unit-rms scaling, crest factor) are undefined")
    xn = x / np.sqrt(np.mean(x**2))
    X = np.fft.rfft(xn)
    f = np.fft.rfftfreq(N, 1 / fs)
    band = (f >= f_band[0]) & (f <= f_band[1])
    if not band.any():
        raise ValueError(f"no DFT line inside f_band={f_band} Hz")
    P = np.abs(X) ** 2 / N  # two-sided periodogram at the positive-frequency lines
    weight = np.where((f == 0) | ((N % 2 == 0) & (f == fs / 2)), 1.0, 2.0)
    return {
        "mean": float(xn.mean()),
        "spectral_density": float(P[band].mean()),
        "band_power_fraction": float(np.sum(weight[band] * P[band]) / N),
        "crest_factor": crest_factor(xn),
    }


def table_b_1(fs: float = 200.0, N: int = 2**15, f_band: tuple[float, float] = (0.2, 4.0),
              seed: int = DEFAULT_SEED) -> dict:
    """The four signals of Appendix B and their Table B-1 properties.

    Signals (each scaled to unit rms): Gaussian white noise (not band-limited,
    as Table B-1's spectral density of 1 implies); the swept sine of eq B-5 from
    ``f_band[0]`` to ``f_band[1]`` over ``T = N / fs``; the random-phase
    multisine on every DFT line in ``f_band`` (eqs B-6, B-7); the same
    multisine crested (B-4).

    Parameters
    ----------
    fs : float
        Sampling frequency (Hz).
    N : int
        Number of samples.
    f_band : (float, float)
        Band (Hz).
    seed : int
        Seed for the noise and the random phases.

    Returns
    -------
    dict
        ``t`` (N,), ``signals`` (name -> ndarray (N,)), ``properties``
        (name -> :func:`signal_properties` dict). Predictability (the last row of
        Table B-1) is a judgement about what a human can anticipate, not a
        property computed here.

    References
    ----------
    Thesis Appendix B, Table B-1, Fig B-1.

    Examples
    --------
    >>> tb = table_b_1(fs=20.0, N=2**11, f_band=(0.05, 4.0), seed=1)
    >>> sorted(tb["properties"])
    ['crested multisine', 'random-phase multisine', 'swept sine', 'white noise']
    """
    fs, N = _check_fs_N(fs, N)
    t = np.arange(N) / fs
    sw = swept_sine(t, f_band[0], f_band[1])
    sigs = {
        "white noise": white_noise(fs, N, seed=seed),
        "swept sine": sw / np.sqrt(np.mean(sw**2)),
        "random-phase multisine": band_multisine(fs, N, f_band, seed=seed),
        "crested multisine": band_multisine(fs, N, f_band, seed=seed, crested=True),
    }
    props = {}
    for name, x in sigs.items():
        props[name] = signal_properties(x, fs, f_band)
    return {"t": t, "signals": sigs, "properties": props}


# --------------------------------------------------------------------------- private


def _check_fs_N(fs, N):
    """``fs`` as a positive float (Hz), ``N`` as an int in ``[4, MAX_SAMPLES]``."""
    fs = validate.positive("fs", fs, unit="Hz")
    N = validate.integer("N", N, lo=4)
    if N > MAX_SAMPLES:
        raise ValueError(f"N = {N} samples ({N * 8 / 2**30:.1f} GiB per float64 signal) exceeds the limit "
                         f"MAX_SAMPLES = {MAX_SAMPLES} ({MAX_SAMPLES * 8 / 2**30:.1f} GiB); use a shorter period")
    return fs, N


def _lp_objective(phi, lines, amp, N, p):
    """``sum |x/s|**p`` (s = rms, fixed by the amplitudes) and its gradient over the phases."""
    x = multisine_from_phases(lines, amp, phi, N)
    s = np.sqrt(0.5 * np.sum(amp**2))
    y = x / s
    ay = np.abs(y)
    m = ay.max()
    # scale by m**p to avoid overflow; the minimiser is unchanged, log makes it well conditioned
    r = (ay / m) ** p
    S = r.sum()
    f = np.log(S) / p + np.log(m)
    # d f / d x_n = (1/S) * r_n / y_n / s  (for y_n != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(ay > 0, r / y, 0.0) / (S * s)
    # dx_n/dphi_j = -a_j sin(2 pi k_j n / N + phi_j);  sum_n g_n sin(theta_j n + phi_j) = Im(e^{i phi} conj(G_k))
    G = np.fft.rfft(g)[lines]
    grad = -amp * np.imag(np.exp(1j * phi) * np.conj(G))
    return f, grad
