"""The Cramér–Rao bound (ident.crb): exact vs dense, closed forms, Whittle limit, Monte Carlo."""
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from bikeid_core.ident import crb, direct
from bikeid_core.models.whipple import WhippleModel, benchmark_parameters

FS = 200.0
TRUE = np.array([1.0, 0.0, 20.0, 0.0, 0.0, 2.0, -4.0, 0.0])
FREE = ("k_phi_p", "k_phi_d", "k_delta_d")


@pytest.fixture(scope="module")
def bike():
    return WhippleModel.from_parameters(benchmark_parameters())


def _problem(bike, n, starts=(40,)):
    w = np.zeros(n)
    for s in starts:
        w[s:s + 50] = -200.0 * np.hanning(50)
    return direct.DirectProblem(bike, 3.0, [0.9, 0.01], w, np.zeros(n), np.zeros(n), FS)


def _coloured_psd(scale=1e-6):
    """A coloured, correlated one-sided spectrum (rad^2/Hz): low-pass, coherence 0.8 at low f."""
    f = np.linspace(0.0, FS / 2, 2001)
    a = scale / (1.0 + (f / 0.7) ** 2) + 1e-3 * scale
    b = 0.3 * scale / (1.0 + (f / 1.5) ** 2) + 1e-3 * scale
    c = 0.8 * np.sqrt(a * b) * np.exp(-f / 3.0) * np.exp(-1j * 0.3 * f)
    S = np.zeros((f.size, 2, 2), complex)
    S[:, 0, 0], S[:, 1, 1], S[:, 0, 1], S[:, 1, 0] = a, b, c, np.conj(c)
    return f, S


def _dense_sigma(psd, n, n_fft):
    """Sigma (2n x 2n) from the autocovariance of the spectrum on the n_fft grid (formed densely)."""
    lam = crb.bin_spectrum(psd, n_fft, FS)
    R = np.fft.irfft(lam, n=n_fft, axis=0)          # R[l, i, j] = E[v_i[k + l] v_j[k]]
    idx = np.arange(n)
    lag = (idx[:, None] - idx[None, :]) % n_fft
    Sig = np.empty((2 * n, 2 * n))
    for i in range(2):
        for j in range(2):
            Sig[i * n:(i + 1) * n, j * n:(j + 1) * n] = R[lag, i, j]
    return 0.5 * (Sig + Sig.T)


def _dense_information(X, Sig):
    n, _, p = X.shape
    J = X.transpose(1, 0, 2).reshape(2 * n, p)
    U = np.zeros((2 * n, 2))
    U[:n, 0] = U[n:, 1] = 1.0
    A = np.column_stack([J, U])
    G = A.T @ np.linalg.solve(Sig, A)
    return G[:p, :p] - G[:p, p:] @ np.linalg.solve(G[p:, p:], G[p:, :p])


def test_exact_matches_the_dense_covariance(bike):
    n = 500
    p = _problem(bike, n)
    psd = _coloured_psd()
    F, info = crb.exact_information(p, TRUE, psd, FREE, return_info=True)
    Fd = _dense_information(crb.sensitivities(p, TRUE, FREE), _dense_sigma(psd, n, info["n_fft"]))
    np.testing.assert_allclose(F, Fd, rtol=1e-7)
    assert info["cg_iterations"] < 200


def test_white_remnant_has_the_least_squares_closed_form(bike):
    n = 600
    p = _problem(bike, n)
    s2 = np.array([2e-6, 5e-7])                     # one-sided PSD (rad^2/Hz), white
    psd = (np.array([0.0, FS / 2]), np.tile(np.diag(s2), (2, 1, 1)).astype(complex))
    var = s2 * FS / 2                               # per-sample variance (rad^2)
    X = crb.sensitivities(p, TRUE, FREE)
    closed = sum(X[:, c].T @ X[:, c] / var[c] for c in range(2))
    np.testing.assert_allclose(crb.whittle_information(p, TRUE, psd, FREE), closed, rtol=1e-9)
    np.testing.assert_allclose(crb.exact_information(p, TRUE, psd, FREE), closed, rtol=1e-7)
    # the means are removed: the centred sensitivities
    assert np.allclose(X.mean(axis=0), 0.0, atol=1e-10 * np.abs(X).max())


def test_exact_and_whittle_agree_for_a_long_record_not_a_short_one(bike):
    psd = _coloured_psd()
    long_p = _problem(bike, 12000, starts=range(600, 11000, 1200))
    e = crb.bound(long_p, TRUE, psd, FREE, kind="exact")
    w = crb.bound(long_p, TRUE, psd, FREE, kind="whittle")
    ratio = np.array([w["sd"][g] / e["sd"][g] for g in FREE])
    assert np.all(np.abs(ratio - 1) < 0.03), ratio
    short_p = _problem(bike, 400, starts=(20,))
    e = crb.bound(short_p, TRUE, psd, FREE, kind="exact")
    w = crb.bound(short_p, TRUE, psd, FREE, kind="whittle")
    ratio_short = np.array([w["sd"][g] / e["sd"][g] for g in FREE])
    assert np.max(np.abs(ratio_short - 1)) > np.max(np.abs(ratio - 1))


def test_the_bound_scales_with_the_remnant(bike):
    p = _problem(bike, 1000)
    f, S = _coloured_psd()
    b1 = crb.bound(p, TRUE, (f, S), FREE)
    b4 = crb.bound(p, TRUE, (f, 4 * S), FREE)
    for g in FREE:
        assert b4["sd"][g] == pytest.approx(2 * b1["sd"][g], rel=1e-6)
        assert b1["sd_pct"][g] == pytest.approx(100 * b1["sd"][g] / abs(TRUE[direct.GAIN_INDEX[g]]))


def test_monte_carlo_of_the_maximum_likelihood_estimator_meets_the_bound(bike):
    """The exact Gaussian ML estimator (known Sigma, offsets estimated) on 150 seeded records:
    its covariance is the exact bound within the Monte-Carlo error (sd of a variance ~ 12 %)."""
    n = 800
    p = _problem(bike, n, starts=(40, 420)).with_(remove_mean=False)
    f, S = _coloured_psd(scale=4e-6)
    n_fft = 4096
    Sig = _dense_sigma((f, S), n, n_fft)
    L = np.linalg.cholesky(Sig)
    y0 = direct.simulate_angles(p, TRUE)
    idx = [direct.GAIN_INDEX[g] for g in FREE]

    def model(x):
        g = TRUE.copy()
        g[idx] = x[:3]
        y = direct.simulate_angles(p, g)
        return np.concatenate([y[:, 0] + x[3], y[:, 1] + x[4]]), g

    rng = np.random.default_rng(20261224)
    est = []
    for _ in range(150):
        data = np.concatenate([y0[:, 0], y0[:, 1]]) + L @ rng.standard_normal(2 * n)

        def res(x):
            return scipy.linalg.solve_triangular(L, data - model(x)[0], lower=True)

        def jac(x):
            g = model(x)[1]
            J = -direct.jacobian(p.with_(noise_std=(1.0, 1.0)), g, FREE)
            U = np.zeros((2 * n, 2))
            U[:n, 0] = U[n:, 1] = 1.0
            return -scipy.linalg.solve_triangular(L, np.column_stack([J, U]), lower=True)

        sol = scipy.optimize.least_squares(res, np.r_[TRUE[idx], 0.0, 0.0], jac=jac, method="lm", xtol=1e-10)
        est.append(sol.x[:3])
    est = np.array(est)
    b = crb.bound(p.with_(remove_mean=True), TRUE, (f, S), FREE, n_fft=n_fft)
    sd_mc = est.std(axis=0, ddof=1)
    sd_crb = np.array([b["sd"][g] for g in FREE])
    assert np.all(np.abs(sd_mc / sd_crb - 1) < 0.2), (sd_mc, sd_crb)
    # the noise is large enough to matter: the spread is 0.1-15 % of the gains
    assert np.all(sd_crb / np.abs(TRUE[idx]) > 1e-3)
    assert np.all(np.abs(est.mean(axis=0) - TRUE[idx]) < 4 * sd_crb / np.sqrt(150) + 1e-12)


def test_bad_input(bike):
    p = _problem(bike, 400)
    f, S = _coloured_psd()
    with pytest.raises(ValueError, match="pair"):
        crb.bound(p, TRUE, S, FREE)
    with pytest.raises(ValueError, match="shape"):
        crb.bound(p, TRUE, (f, S[:, :1]), FREE)
    S0 = S.copy()
    S0[f > 5.0] = 0.0
    with pytest.raises(ValueError, match="not positive definite"):
        crb.bound(p, TRUE, (f, S0), FREE)
    Sx = S.copy()
    Sx[:, 0, 1] += 1.0
    with pytest.raises(ValueError, match="Hermitian"):
        crb.bound(p, TRUE, (f, Sx), FREE)
    with pytest.raises(ValueError, match="kind"):
        crb.bound(p, TRUE, (f, S), FREE, kind="asymptotic")
    with pytest.raises(TypeError, match="DirectProblem"):
        crb.sensitivities(p.model, TRUE, FREE)
    with pytest.raises(ValueError, match="n_fft"):
        crb.exact_information(p, TRUE, (f, S), FREE, n_fft=100)
