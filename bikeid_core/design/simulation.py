"""The simulated frequency-domain experiment of thesis section 5-8.

One period of the periodic steady state driven by a multisine, plus noise drawn in the
frequency domain (:func:`simulate_periodic`); the nonparametric estimate at the excited lines
(eq 5-1, :func:`estimate_frf`); the noise power from the non-excited lines (eq 5-2,
:func:`noise_from_nonexcited`); the weighted frequency-domain fit (eq 5-3/5-4,
:func:`fit_frequency_domain`); one study (:func:`simulation_study`, Table 5-2) and its Monte
Carlo repetition (:func:`monte_carlo`).

Conventions: DFT ``X_k = sum_n x_n exp(-2 pi i k n / N)`` (``numpy.fft.rfft``); the noise model
is a one-sided PSD ``S_v(f)`` (rad^2/Hz), so that ``E|V_k|^2 = N f_s S_v(f_k) / 2``.

References
----------
de Lange (2011), MSc thesis TU Delft, sections 5-3 and 5-8; Pintelon & Schoukens (2012), ch. 2.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from bikeid_core.design.fisher import fisher_information, line_sensitivities, sem
from bikeid_core.design.noise import NoiseModel
from bikeid_core.design.reduced import H_FW_ROLL, ReducedModel
from bikeid_core.design.signals import Multisine
from bikeid_core.models import symbolic
from bikeid_core.models.rider import GAIN_NAMES

__all__ = [
    "fraction_within",
    "simulate_periodic",
    "estimate_frf",
    "noise_from_nonexcited",
    "fit_frequency_domain",
    "SimulationResult",
    "simulation_study",
    "monte_carlo",
    "line_noise",
]


def simulate_periodic(G_lines, ms: Multisine, noise: NoiseModel | None = None, rng=None,
                      time_domain: bool = True):
    """Periodic steady-state response to one period of a multisine, plus noise (via the FFT).

    The input is the continuous multisine (a finite sum of cosines on the DFT
    grid). For a stable loop, after the transient has died out, the response is
    exactly ``Y_k = G(j 2 pi k / T) W_k`` at the excited lines and zero
    elsewhere, so one period is obtained without time stepping. Noise is drawn
    in the frequency domain as independent circular complex Gaussian DFT
    coefficients with ``E|V_k|^2 = N f_s S_v(f_k) / 2`` on every line
    0 < k < N/2 (a period of stationary Gaussian noise with PSD ``S_v``).

    Parameters
    ----------
    G_lines : array_like, shape (n_out, n_lines), complex
        Closed-loop response at ``ms.lines`` for each output (rad/N m), output
        order ``[phi, delta]`` (or just the outputs wanted; noise uses output index).
    ms : Multisine
        The input period.
    noise : NoiseModel, optional
        Output noise; None for the noise-free response.
    rng : numpy.random.Generator, optional
        Required when ``noise`` is given.
    time_domain : bool
        Also return the time signals (one inverse FFT per output).

    Returns
    -------
    Y : ndarray, shape (n_out, N // 2 + 1), complex
        DFT of the outputs.
    y : ndarray, shape (n_out, N) or None
        Output time signals (rad).

    Examples
    --------
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**10, fs=20.0, f_band=(0.2, 4.0), n_starts=1)
    >>> Y, y = simulate_periodic(np.ones((1, 10)), ms)
    >>> bool(np.allclose(y[0], ms.w))
    True
    """
    G_lines = np.atleast_2d(np.asarray(G_lines, dtype=complex))
    n_out = G_lines.shape[0]
    if G_lines.shape[1] != ms.lines.size:
        raise ValueError(f"G_lines needs {ms.lines.size} columns (one per excited line), got {G_lines.shape}")
    W = np.fft.rfft(ms.w)
    Y = np.zeros((n_out, W.size), dtype=complex)
    Y[:, ms.lines] = G_lines * W[ms.lines]
    if noise is not None:
        if rng is None:
            raise ValueError("rng (numpy.random.default_rng(seed)) is required to draw noise")
        k = np.arange(1, ms.N // 2)
        for j in range(n_out):
            var = noise.line_variance(k, ms.N, ms.fs, output=j if n_out == 2 else 1)
            Y[j, k] += np.sqrt(var / 2) * (rng.standard_normal(k.size) + 1j * rng.standard_normal(k.size))
    y = np.fft.irfft(Y, n=ms.N, axis=1) if time_domain else None
    return Y, y


def estimate_frf(Y, W, lines) -> np.ndarray:
    """Nonparametric estimate at the excited lines, eq 5-1: ``G_hat = Phi_yw / Phi_w = Y_k / W_k``.

    Parameters
    ----------
    Y : array_like, shape (..., N // 2 + 1), complex
        Output DFT.
    W : array_like, shape (N // 2 + 1,), complex
        Input DFT.
    lines : array_like of int, shape (n,)
        Excited lines.

    Returns
    -------
    ndarray, shape (..., n), complex

    Examples
    --------
    >>> estimate_frf(np.array([0, 2j, 0]), np.array([0, 1.0, 0]), [1])
    array([0.+2.j])
    """
    Y = np.asarray(Y)
    W = np.asarray(W)
    return Y[..., lines] / W[lines]


def noise_from_nonexcited(Y, lines, n_neighbours: int = 8) -> np.ndarray:
    """Noise power ``E|V_k|^2`` at the excited lines from the non-excited neighbours (eq 5-2).

    At a non-excited line ``W_k = 0`` so eq 5-2 gives ``Phi_v = Phi_y``; the
    mean of ``|Y_j|^2`` over the ``n_neighbours`` nearest non-excited lines on
    each side is the estimate at an excited line (the thesis's "averaging and
    interpolation").

    Parameters
    ----------
    Y : array_like, shape (..., N // 2 + 1), complex
        Output DFT.
    lines : array_like of int, shape (n,)
        Excited lines.
    n_neighbours : int
        Non-excited lines used on each side.

    Returns
    -------
    ndarray, shape (..., n)
        Estimated ``E|V_k|^2`` (rad^2).

    Examples
    --------
    >>> Y = np.ones(64, complex); Y[10] = 100.0
    >>> noise_from_nonexcited(Y, [10], n_neighbours=2)
    array([1.])
    """
    Y = np.asarray(Y)
    lines = np.asarray(lines, dtype=int)
    n_bins = Y.shape[-1]
    excited = np.zeros(n_bins, bool)
    excited[lines] = True
    excited[0] = True  # DC carries the mean, not noise
    excited[-1] = True  # Nyquist line
    P = np.abs(Y) ** 2
    out = np.empty(Y.shape[:-1] + (lines.size,))
    for i, k in enumerate(lines):
        idx = []
        for step in (-1, 1):
            j, found = k + step, 0
            while 0 <= j < n_bins and found < n_neighbours:
                if not excited[j]:
                    idx.append(j)
                    found += 1
                j += step
        out[..., i] = P[..., idx].mean(axis=-1)
    return out


def fit_frequency_domain(G_hat, weights, bike, model: ReducedModel, f_lines, theta0=None,
                         H_fw=H_FW_ROLL, output: str = "delta"):
    """Weighted frequency-domain fit of the free gains, eq 5-3/5-4.

    Minimises ``sum_k weights_k |G_hat_k - G(j 2 pi f_k, theta)|^2`` with
    ``scipy.optimize.least_squares`` (trust region), the analytic Jacobian from
    :mod:`bikeid_core.models.symbolic`, and the gains scaled by ``theta0`` (eq 4-43).

    Parameters
    ----------
    G_hat : array_like, shape (n,), complex
        Nonparametric estimate at the lines.
    weights : array_like, shape (n,)
        ``|W_k|^2 / E|V_k|^2`` (eq 5-3's ``Phi_u / Phi_v``).
    bike : WhippleModel
        Bicycle (known a priori: the indirect approach, section 5-2).
    model : ReducedModel
        Structure (which gains are free) and the fixed lag/delay.
    f_lines : array_like, shape (n,)
        Line frequencies (Hz).
    theta0 : array_like, shape (p,), optional
        Start (default: the model's gains).
    H_fw : array_like, shape (2,)
        Input map.
    output : {"delta", "phi"}
        Output fitted (the thesis fits the steer angle).

    Returns
    -------
    dict
        ``theta`` (p,), ``cost`` (eq 5-3 sum), ``nfev``, ``success``, ``fisher`` (p, p)
        at the estimate with the given weights.

    Examples
    --------
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.models.whipple import thesis_model
    >>> m = reduced_models()[3.2]
    >>> bike = thesis_model()
    >>> f = np.linspace(0.2, 4.0, 10)
    >>> G, _ = line_sensitivities(bike, m, f)
    >>> r = fit_frequency_domain(G, np.ones(10), bike, m, f, theta0=0.8 * m.theta)
    >>> bool(np.allclose(r["theta"], m.theta, rtol=1e-6))
    True
    """
    G_hat = np.asarray(G_hat, dtype=complex)
    f_lines = np.asarray(f_lines, dtype=float)
    sw = np.sqrt(np.asarray(weights, dtype=float))
    if not (G_hat.shape == sw.shape == f_lines.shape):
        raise ValueError(f"G_hat, weights and f_lines must have the same shape, got "
                         f"{G_hat.shape}, {sw.shape}, {f_lines.shape}")
    scale = model.theta.copy()
    x0 = np.ones_like(scale) if theta0 is None else np.asarray(theta0, dtype=float) / scale
    base = model.rider.gains.as_array()
    idx = [GAIN_NAMES.index(k) for k in model.free]
    cl = symbolic.derive_closed_loop(model.free, output)
    s = 2j * np.pi * f_lines
    mats = [np.asarray(getattr(bike, n), dtype=float).ravel() for n in ("M", "C1", "K0", "K2")]
    fixed_args = [float(model.v), float(bike.g), *np.concatenate(mats), float(H_fw[0]), float(H_fw[1]),
                  model.rider.omega_c, model.rider.zeta]
    G_tau = symbolic.delay_response(s, model.rider.tau_d, model.rider.delay, model.rider.pade_order)
    cache = {}

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            k = base.copy()
            k[idx] = x * scale
            out = cl.numeric(s, *fixed_args, G_tau, *k)
            G = np.broadcast_to(np.asarray(out[0], dtype=complex), s.shape)
            dG = np.array([np.broadcast_to(np.asarray(d, dtype=complex), s.shape) for d in out[1:]])
            cache.clear()
            cache[key] = (G, dG * scale[:, None])
        return cache[key]

    def res(x):
        e = sw * (G_hat - evaluate(x)[0])
        return np.concatenate([e.real, e.imag])

    def jac(x):
        J = -(sw * evaluate(x)[1]).T
        return np.concatenate([J.real, J.imag])

    sol = optimize.least_squares(res, x0, jac=jac, method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12,
                                 gtol=1e-12, max_nfev=200)
    theta = sol.x * scale
    dG = evaluate(sol.x)[1] / scale[:, None]
    F = 2.0 * np.real((np.conj(dG) * sw**2) @ dG.T)
    return {"theta": theta, "cost": float(2 * sol.cost), "nfev": int(sol.nfev), "success": bool(sol.success),
            "fisher": F}


@dataclass
class SimulationResult:
    """One simulated experiment and its identification (section 5-8).

    Attributes
    ----------
    ms : Multisine
        Input.
    y : ndarray, shape (2, N)
        Simulated roll and steer angle (rad), noise included.
    y_det : ndarray, shape (2, N)
        Noise-free part (rad).
    v_noise : ndarray, shape (2, N)
        Noise part (rad).
    G_true : ndarray, shape (2, n_lines), complex
        True closed loop at the lines (phi, delta).
    G_hat : ndarray, shape (2, n_lines), complex
        Estimate (eq 5-1).
    var_V_hat : ndarray, shape (2, n_lines)
        Noise power estimate at the lines (eq 5-2).
    theta_true, theta_hat : ndarray, shape (p,)
        True and estimated free gains.
    free : tuple of str
        Gain names.
    fit : dict
        Output of :func:`fit_frequency_domain`.
    """

    ms: Multisine
    y: np.ndarray
    y_det: np.ndarray
    v_noise: np.ndarray
    G_true: np.ndarray
    G_hat: np.ndarray
    var_V_hat: np.ndarray
    theta_true: np.ndarray
    theta_hat: np.ndarray
    free: tuple
    fit: dict = field(repr=False)

    @property
    def relative_error(self) -> np.ndarray:
        """``(theta_0 - theta_hat) / theta_0`` as in Table 5-2."""
        return (self.theta_true - self.theta_hat) / self.theta_true


def simulation_study(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, seed: int,
                     H_fw=H_FW_ROLL, n_neighbours: int = 8, start_factor: float = 0.8) -> SimulationResult:
    """Simulate the designed experiment once and identify the gains (section 5-8).

    Steps: periodic steady state of the closed loop driven by ``ms`` plus noise
    from ``noise`` (:func:`simulate_periodic`); ``G_hat = Y/W`` at the excited
    lines (eq 5-1); noise power from the non-excited lines (eq 5-2,
    :func:`noise_from_nonexcited`); weighted fit of the steer response
    (eq 5-3) from ``start_factor * theta_0``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        The "true" rider (also the identified structure).
    ms : Multisine
        Input (N m).
    noise : NoiseModel
        Output noise.
    seed : int
        Seed of ``numpy.random.default_rng`` for the noise.
    H_fw : array_like, shape (2,)
        Input map (eq 5-8).
    n_neighbours : int
        Non-excited lines per side for the noise estimate.
    start_factor : float
        The fit starts at ``start_factor * theta_0``.

    Returns
    -------
    SimulationResult

    Examples
    --------
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.design.noise import white_noise_model
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> r = simulation_study(thesis_model(), reduced_models()[3.2], ms, white_noise_model(1e-4, 1e-4, 25.0), 1)
    >>> bool(np.all(np.abs(r.relative_error) < 0.05))
    True
    """
    rng = np.random.default_rng(seed)
    f = ms.frequencies_hz
    G_phi, _ = line_sensitivities(bike, model, f, H_fw=H_fw, output="phi")
    G_delta, _ = line_sensitivities(bike, model, f, H_fw=H_fw, output="delta")
    G_true = np.vstack([G_phi, G_delta])
    Y0, y_det = simulate_periodic(G_true, ms)
    Yn, v_noise = simulate_periodic(np.zeros_like(G_true), ms, noise, rng)
    Y = Y0 + Yn
    W = np.fft.rfft(ms.w)
    G_hat = estimate_frf(Y, W, ms.lines)
    var_V_hat = noise_from_nonexcited(Y, ms.lines, n_neighbours)
    weights = np.abs(W[ms.lines]) ** 2 / var_V_hat[1]
    fit = fit_frequency_domain(G_hat[1], weights, bike, model, f, theta0=start_factor * model.theta, H_fw=H_fw)
    return SimulationResult(ms=ms, y=y_det + v_noise, y_det=y_det, v_noise=v_noise, G_true=G_true, G_hat=G_hat,
                            var_V_hat=var_V_hat, theta_true=model.theta, theta_hat=fit["theta"],
                            free=model.free, fit=fit)


def monte_carlo(bike, model: ReducedModel, ms: Multisine, noise: NoiseModel, n_runs: int = 200,
                master_seed: int = 5, H_fw=H_FW_ROLL, n_neighbours: int = 8) -> dict:
    """Repeat the simulation study over ``n_runs`` noise realisations (frequency domain only).

    Only the DFT lines needed (excited lines and their neighbours) are drawn,
    with the same distribution as :func:`simulate_periodic`; the seeds of the
    runs are spawned from ``numpy.random.SeedSequence(master_seed)``.

    Parameters
    ----------
    bike : WhippleModel
        Bicycle.
    model : ReducedModel
        True rider and identified structure.
    ms : Multisine
        Input.
    noise : NoiseModel
        Output noise.
    n_runs : int
        Number of realisations (>= 2).
    master_seed : int
        Seed of the seed sequence.
    H_fw : array_like, shape (2,)
        Input map.
    n_neighbours : int
        Non-excited lines per side for the noise estimate.

    Returns
    -------
    dict
        ``theta_hat`` (n_runs, p); ``std`` (p,) empirical standard deviation;
        ``bias`` (p,); ``predicted_sem`` (p,) from the true noise model
        (:func:`fisher_information`); ``predicted_sem_thesis`` (p,) with eq 5-5
        as printed; ``sem_fit_mean`` (p,) mean of the per-run SEM from the
        estimated weights; ``cov_empirical`` (p, p); ``cov_predicted`` (p, p);
        ``converged`` (n_runs,) bool; ``elapsed`` (s).

    Examples
    --------
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.design.noise import white_noise_model
    >>> from bikeid_core.models.whipple import thesis_model
    >>> from bikeid_core.design.signals import design_multisine
    >>> ms = design_multisine(N=2**12, fs=25.0, n_starts=1)
    >>> r = monte_carlo(thesis_model(), reduced_models()[3.2], ms, white_noise_model(1e-3, 1e-3, 25.0), n_runs=5)
    >>> r["theta_hat"].shape
    (5, 4)
    """
    n_runs = int(n_runs)
    if n_runs < 2:
        raise ValueError(f"n_runs must be >= 2, got {n_runs}")
    t0 = time.perf_counter()
    f = ms.frequencies_hz
    G_true, dG = line_sensitivities(bike, model, f, H_fw=H_fw)
    W = np.fft.rfft(ms.w)
    Wl = W[ms.lines]
    # lines needed: excited lines and enough neighbours
    need = set(ms.lines.tolist())
    for k in ms.lines:
        need.update(range(max(1, k - 3 * n_neighbours), min(ms.N // 2, k + 3 * n_neighbours + 1)))
    need = np.array(sorted(need))
    var_need = noise.line_variance(need, ms.N, ms.fs, output=1)
    var_lines = noise.line_variance(ms.lines, ms.N, ms.fs, output=1)
    F_true = fisher_information(dG, Wl, var_lines)
    pred = sem(F_true, model.theta)
    pred_thesis = sem(F_true, model.theta, N=ms.N, convention="thesis")
    Y_full = np.zeros(ms.N // 2 + 1, dtype=complex)
    pos = np.searchsorted(need, ms.lines)
    seeds = np.random.SeedSequence(master_seed).spawn(n_runs)
    est, sems, ok = [], [], []
    for ss in seeds:
        rng = np.random.default_rng(ss)
        V = np.sqrt(var_need / 2) * (rng.standard_normal(need.size) + 1j * rng.standard_normal(need.size))
        Yn = V.copy()
        Yn[pos] += G_true * Wl
        Y_full[need] = Yn
        G_hat = Y_full[ms.lines] / Wl
        var_hat = noise_from_nonexcited(Y_full, ms.lines, n_neighbours)
        fit = fit_frequency_domain(G_hat, np.abs(Wl) ** 2 / var_hat, bike, model, f, H_fw=H_fw)
        est.append(fit["theta"])
        ok.append(fit["success"])
        try:
            sems.append(np.sqrt(np.diag(np.linalg.inv(fit["fisher"]))))
        except np.linalg.LinAlgError:
            sems.append(np.full(model.theta.size, np.nan))
        Y_full[need] = 0.0
    est = np.array(est)
    return {
        "theta_hat": est,
        "std": est.std(axis=0, ddof=1),
        "bias": est.mean(axis=0) - model.theta,
        "predicted_sem": pred["sem"],
        "predicted_sem_thesis": pred_thesis["sem"],
        "sem_fit_mean": np.nanmean(np.array(sems), axis=0),
        "cov_empirical": np.cov(est.T),
        "cov_predicted": pred["cov"],
        "converged": np.array(ok),
        "elapsed": time.perf_counter() - t0,
    }


def fraction_within(mc: dict, model: ReducedModel, tol: float = 0.03) -> float:
    """Share of the Monte Carlo runs in which every gain is within ``tol`` (relative) of the truth.

    Parameters
    ----------
    mc : dict
        :func:`monte_carlo`.
    model : ReducedModel
    tol : float, default 0.03

    Returns
    -------
    float
    """
    return float(np.mean(np.all(np.abs((mc["theta_hat"] - model.theta) / model.theta) < tol, axis=1)))


def line_noise(sim: SimulationResult, noise: NoiseModel) -> dict:
    """Signal-to-noise per excited line and eq 5-2 evaluated at the excited lines (steer angle).

    With one period and ``G_hat = Y/W``, eq 5-2 at the excited lines,
    ``(|Y_k|^2 - |G_hat_k|^2 |W_k|^2) / N``, is zero up to rounding; the noise must come
    from the non-excited lines (:func:`noise_from_nonexcited`, ``sim.var_V_hat``).

    Parameters
    ----------
    sim : SimulationResult
        A simulated experiment (:func:`simulation_study`).
    noise : NoiseModel
        Its noise model.

    Returns
    -------
    dict
        Per excited line: ``snr`` (``|G W|^2 / E|V|^2``, dimensionless), ``var_model``
        (``E|V_k|^2`` of the noise model, rad^2), ``eq_5_2`` (rad^2 per N); and ``eq_5_2_relative``
        (float): the largest ``|eq 5-2|`` relative to the largest ``|Y_k|^2 / N``.

    Examples
    --------
    >>> from bikeid_core.design.noise import white_noise_model
    >>> from bikeid_core.design.reduced import reduced_models
    >>> from bikeid_core.design.signals import design_multisine
    >>> from bikeid_core.models.whipple import thesis_model
    >>> ms, noise = design_multisine(N=2**12, fs=25.0, n_starts=1), white_noise_model(1e-4, 1e-4, 25.0)
    >>> r = line_noise(simulation_study(thesis_model(), reduced_models()[3.2], ms, noise, seed=1), noise)
    >>> r["snr"].shape, bool(r["eq_5_2_relative"] < 1e-8)
    ((10,), True)
    """
    ms = sim.ms
    W = np.fft.rfft(ms.w)
    Y = np.fft.rfft(sim.y, axis=1)
    eq52 = (np.abs(Y[1, ms.lines]) ** 2 - np.abs(sim.G_hat[1]) ** 2 * np.abs(W[ms.lines]) ** 2) / ms.N
    var_true = noise.line_variance(ms.lines, ms.N, ms.fs)
    return {"snr": np.abs(sim.G_true[1] * W[ms.lines]) ** 2 / var_true, "var_model": var_true, "eq_5_2": eq52,
            "eq_5_2_relative": float(np.max(np.abs(eq52)) / np.max(np.abs(Y[1, ms.lines]) ** 2 / ms.N))}
