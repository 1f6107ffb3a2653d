"""Tests of bikeid_core.design (reduced, noise, fisher, simulation): Fisher information, SEM, simulation study,
optimal design."""
import numpy as np
import pytest

from bikeid_core.design import fisher, reduced, simulation
from bikeid_core.design import noise as noisemod
from bikeid_core.models import whipple
from bikeid_core.thesis import printed
from bikeid_core.models import loop
from bikeid_core.design import signals


def test_reduced_models_are_table_4_1_rows_matching_table_5_1(models):
    for v, m in models.items():
        run = next(r for r, speed in printed.SPEED.items() if speed == v)
        assert set(m.free) == set(printed.TABLE_5_1[run]), v
        assert m.rider.delay == "none" and m.rider.tau_d == 0.0
        np.testing.assert_allclose(m.theta, [reduced.published_gains(run)[k] for k in m.free])
    # Table 5-2's "true" gains are the 3.2 m/s row to within the printed rounding (0.5 %)
    t52 = printed.TABLE_5_2[105]["true"]
    np.testing.assert_allclose([t52[k] for k in models[3.2].free], models[3.2].theta, rtol=5e-3)


def test_thesis_bicycle_matches_run_105_parameters():
    from bikeid_core.data.loader import load_run
    from bikeid_core.models.whipple import WhippleModel

    run = load_run(105)  # ships with the repository (data/00105.mat)

    ours = WhippleModel.from_parameters(run.parameters)
    th = whipple.thesis_model()
    for name in ("M", "C1", "K0", "K2"):
        np.testing.assert_allclose(getattr(ours, name), getattr(th, name), rtol=2e-3, atol=1e-3)


def test_fisher_information_scalar_known_truth():
    # G = theta * b: Fisher = 2 |b|^2 |W|^2 / E|V|^2 summed over lines
    b = np.array([1.0 + 1.0j, 2.0])
    F = fisher.fisher_information(b[None, :], np.array([3.0, 1.0j]), np.array([2.0, 4.0]))
    assert F[0, 0] == pytest.approx(2 * (2 * 9 / 2 + 4 * 1 / 4))
    with pytest.raises(ValueError, match="one per line"):
        fisher.fisher_information(b[None, :], np.ones(3), np.ones(3))


def test_sem_conventions_and_offdiagonal():
    F = np.array([[4.0, 3.0], [3.0, 4.0]])
    r = fisher.sem(F, theta=[2.0, -4.0])
    t = fisher.sem(F, N=100, convention="thesis")
    np.testing.assert_allclose(t["sem"], r["sem"] / 10.0)
    # the marginal SEM (diag of the inverse) already includes the off-diagonal coupling
    assert np.all(r["sem"] >= r["sem_conditional"])
    np.testing.assert_allclose(r["sem_normalized"], r["sem"] / [2.0, 4.0])
    with pytest.raises(ValueError, match="convention"):
        fisher.sem(F, convention="ljung")
    with pytest.raises(ValueError, match="needs N"):
        fisher.sem(F, convention="thesis")


def test_noise_model_line_variance_white():
    nm = noisemod.white_noise_model(0.01, 0.02, fs=200.0)
    # a white noise of variance sigma^2: E|V_k|^2 = N sigma^2
    np.testing.assert_allclose(nm.line_variance([1, 100], 4096, 200.0, output=1), 4096 * 0.02**2)
    np.testing.assert_allclose(nm.line_variance([7], 4096, 200.0, output=0), 4096 * 0.01**2)


def test_simulated_noise_has_the_model_variance(small_ms):
    nm = noisemod.white_noise_model(0.01, 0.03, fs=small_ms.fs)
    _, y = simulation.simulate_periodic(np.zeros((2, 10)), small_ms, nm, np.random.default_rng(3))
    assert y[0].std() == pytest.approx(0.01, rel=0.05)
    assert y[1].std() == pytest.approx(0.03, rel=0.05)
    with pytest.raises(ValueError, match="rng"):
        simulation.simulate_periodic(np.zeros((2, 10)), small_ms, nm)


def test_periodic_steady_state_equals_time_stepping(bike, models):
    """FFT steady state == ZOH time stepping (loop.simulate) once the transient has died out."""
    ms = signals.design_multisine(fs=50.0, N=2**12, n_starts=1)  # T = 81.92 s
    m = models[3.2]
    sys_d = loop.closed_loop_discrete(bike, m.v, m.rider, reduced.H_FW_ROLL, ms.fs)
    y_ts = loop.simulate(sys_d, np.tile(ms.w, 3), ms.fs)[2 * ms.N:, 1]
    # the same discrete system's frequency response at the lines, through the FFT route
    z = np.exp(2j * np.pi * ms.lines / ms.N)
    Gd = np.array([sys_d(zi)[1, 0] for zi in z])
    _, y_fft = simulation.simulate_periodic(Gd[None, :], ms)
    np.testing.assert_allclose(y_fft[0], y_ts, atol=1e-6 * np.abs(y_ts).max())
    # the continuous-input response the book uses differs from the ZOH one by the hold's
    # half-sample delay (and its sinc gain): Gd ~ Gc exp(-j omega / (2 fs))
    Gc, _ = fisher.line_sensitivities(bike, m, ms.frequencies_hz)
    omega = 2 * np.pi * ms.frequencies_hz
    hold = np.exp(-0.5j * omega / ms.fs) * np.sinc(ms.frequencies_hz / ms.fs)
    assert np.max(np.abs(Gc * hold / Gd - 1)) < 0.01


def test_estimate_and_noise_from_nonexcited_unbiased(small_ms, bike, models):
    nm = noisemod.white_noise_model(0.01, 0.03, fs=small_ms.fs)
    G, _ = fisher.line_sensitivities(bike, models[3.2], small_ms.frequencies_hz)
    rng = np.random.default_rng(11)
    W = np.fft.rfft(small_ms.w)
    est = []
    for _ in range(200):
        Y, _ = simulation.simulate_periodic(G[None, :], small_ms, nm, rng, time_domain=False)
        est.append(simulation.noise_from_nonexcited(Y, small_ms.lines)[0])
    truth = nm.line_variance(small_ms.lines, small_ms.N, small_ms.fs)
    np.testing.assert_allclose(np.mean(est, axis=0), truth, rtol=0.06)
    Y0, _ = simulation.simulate_periodic(G[None, :], small_ms)
    np.testing.assert_allclose(simulation.estimate_frf(Y0, W, small_ms.lines)[0], G, rtol=1e-10)


@pytest.mark.parametrize("v", [3.2, 4.3, 7.4])
def test_noise_free_fit_recovers_gains(bike, models, v, small_ms):
    m = models[v]
    f = small_ms.frequencies_hz
    G, _ = fisher.line_sensitivities(bike, m, f)
    r = simulation.fit_frequency_domain(G, np.ones(f.size), bike, m, f, theta0=0.9 * m.theta)
    np.testing.assert_allclose(r["theta"], m.theta, rtol=1e-6)


def test_monte_carlo_spread_matches_predicted_sem(bike, models, small_ms):
    """Known truth: with the correct normalisation the SEM predicts the spread; eq 5-5 as printed does not."""
    nm = noisemod.white_noise_model(0.002, 0.01, fs=small_ms.fs)
    mc = simulation.monte_carlo(bike, models[3.2], small_ms, nm, n_runs=150, master_seed=2)
    assert mc["converged"].all()
    ratio = mc["std"] / mc["predicted_sem"]
    assert np.all((ratio > 0.8) & (ratio < 1.25)), ratio
    np.testing.assert_allclose(mc["predicted_sem"] / mc["predicted_sem_thesis"], np.sqrt(small_ms.N))
    # no bias beyond what 150 runs can resolve
    assert np.all(np.abs(mc["bias"]) < 4 * mc["predicted_sem"] / np.sqrt(150))
    with pytest.raises(ValueError, match="n_runs"):
        simulation.monte_carlo(bike, models[3.2], small_ms, nm, n_runs=1)


def test_simulation_study_runs(bike, models, small_ms):
    nm = noisemod.white_noise_model(0.002, 0.01, fs=small_ms.fs)
    r = simulation.simulation_study(bike, models[3.2], small_ms, nm, seed=4)
    assert r.y.shape == (2, small_ms.N)
    np.testing.assert_allclose(r.y, r.y_det + r.v_noise)
    assert np.all(np.abs(r.relative_error) < 0.1)


def test_d_optimal_power_is_optimal():
    rng = np.random.default_rng(0)
    dG = rng.normal(size=(3, 12)) + 1j * rng.normal(size=(3, 12))
    var = rng.uniform(0.5, 2.0, 12)
    p = fisher.d_optimal_power(dG, var, n_iter=20000, tol=1e-7)
    assert p.sum() == pytest.approx(1.0) and np.all(p >= 0)
    Mk = [2 * np.real(np.outer(np.conj(dG[:, k]), dG[:, k])) / var[k] for k in range(12)]
    F = sum(pk * M for pk, M in zip(p, Mk))
    # Kiefer-Wolfowitz: tr(F^-1 M_k) <= n_par for every candidate, with equality on the support
    d = np.array([np.trace(np.linalg.solve(F, M)) for M in Mk])
    assert d.max() <= 3 * (1 + 1e-4)
    F_eq = sum(M for M in Mk) / 12
    assert np.linalg.det(F) >= np.linalg.det(F_eq)


def test_band_fractions():
    f = np.linspace(0.01, 20, 4000)
    r = fisher.band_fractions(f, [np.where((f > 1) & (f < 2), 1.0, 0.0), np.ones_like(f)])
    assert r["fraction"][0] == pytest.approx(1.0)
    assert r["fraction"][1] == pytest.approx(3.8 / 19.99, rel=1e-3)


def test_band_summary(bike, models):
    sens = fisher.sensitivity_curves(bike, models, np.linspace(0.01, 20.0, 400))
    b = fisher.band_summary(sens)
    peaks = np.concatenate([s["band"]["f_peak"] for s in sens.values()])
    assert b["all_peaks_in_band"] == bool(np.all((peaks >= 0.2) & (peaks <= 4.0)))
    assert b["min_share_in_band"] == min(s["band"]["fraction"].min() for s in sens.values())
    assert b["f_low"] <= peaks.min() and b["f_high"] >= peaks.max()
    assert not fisher.band_summary(sens, band=(0.2, 0.3))["all_peaks_in_band"]


def test_line_noise_eq_5_2_vanishes_at_excited_lines(bike, models, small_ms):
    noise = noisemod.white_noise_model(1e-4, 1e-4, small_ms.fs)
    sim = simulation.simulation_study(bike, models[3.2], small_ms, noise, seed=1)
    r = simulation.line_noise(sim, noise)
    assert r["eq_5_2_relative"] < 1e-8
    assert r["snr"].shape == (10,) and np.all(r["snr"] > 0)
    np.testing.assert_allclose(r["var_model"], noise.line_variance(small_ms.lines, small_ms.N, small_ms.fs))


def test_bad_inputs(bike, models):
    with pytest.raises(ValueError, match="unknown gain"):
        reduced.reduced_models({"k_roll": 1.0})
    with pytest.raises(ValueError, match="same shape"):
        simulation.fit_frequency_domain(np.ones(3), np.ones(2), bike, models[3.2], np.ones(3))
    with pytest.raises(ValueError, match="shape"):
        noisemod.noise_model_from_signals(np.ones(100), np.ones((100, 3)), 200.0)
    with pytest.raises(ValueError, match="positive"):
        noisemod.noise_model_from_spectra([1.0, 2.0], -np.ones((2, 2)), "x")
    with pytest.raises(ValueError, match="columns"):
        simulation.simulate_periodic(np.ones((2, 3)), signals.design_multisine(fs=25.0, N=2**12, n_starts=1))
