"""Tests of the output-error fit, the reduction and the uncertainty (bikeid_core.ident; synthetic problems, fast)."""
import numpy as np
import pytest
from scipy import signal

from bikeid_core.ident import analysis as an
from bikeid_core.ident import chain, fir
from bikeid_core.ident import metrics
from bikeid_core.ident import synthetic as kt
from bikeid_core.ident import output_error as oe
from bikeid_core.ident import problem as pr
from bikeid_core.ident import reduction as red
from bikeid_core.ident import threads
from bikeid_core.models import statespace as ss
from bikeid_core.report import covariance as rcov
from bikeid_core.thesis import printed
from bikeid_core.models import loop
from bikeid_core.models import rider
from bikeid_core.ident import uncertainty
from bikeid_core.models import whipple
from bikeid_core.models.rider import FOUR_GAINS

FS = 200.0
TRUE = np.array([10.0, 0.0, 25.0, 0.0, 0.0, 10.0, -6.0, 0.0])
IDX4 = [rider.GAIN_NAMES.index(n) for n in FOUR_GAINS]


@pytest.fixture(scope="module")
def bike():
    return whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())


@pytest.fixture(scope="module")
def pulses():
    rng = np.random.default_rng(7)
    w = np.zeros(4000)
    for start in range(200, 3500, 450):
        w[start:start + 30] = rng.uniform(-250, 250) * np.hanning(30)
    return w


@pytest.fixture(scope="module")
def base(bike, pulses):
    return pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses, np.zeros(pulses.size), FS)


def _coloured_noise(n, scale, seed):
    rng = np.random.default_rng(seed)
    b, a = signal.butter(2, 2.0 / (FS / 2))
    v = signal.lfilter(b, a, rng.standard_normal(n))
    return scale * v / v.std()


# --- model -----------------------------------------------------------------------

def test_poles_match_loop_module(bike):
    p = pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, np.zeros(4), np.zeros(4), FS)
    gains = np.array([printed.TABLE_4_1[105]["tau0"][0][0][n] for n in rider.GAIN_NAMES])   # full model
    ours = np.sort_complex(oe.loop_poles(p, gains))
    theirs = np.sort_complex(loop.closed_loop_poles(bike, 3.0, rider.RiderModel(rider.RiderGains.from_array(gains)),
                                                    printed.H_FW_EQ_3_1))
    assert ours.size == theirs.size == 7       # one integrator state for both integral gains
    assert np.allclose(ours, theirs, atol=1e-8)


def test_zoh_simulation_matches_loop_module(base):
    p = base.with_(hold="zoh")
    y = oe.loop_response(p, TRUE)[0]
    G = loop.closed_loop(p.bike, p.v, rider.RiderModel(rider.RiderGains.from_array(TRUE)), p.H_fw)
    y_loop = loop.simulate(G, p.w, FS)
    assert np.allclose(y[:, :2], y_loop[:, :2], atol=1e-10 * np.abs(y_loop[:, :2]).max())


def test_fft_response_equals_time_recursion(base):
    w = np.tile(base.w, 3)              # long enough for the slow decay of the delayed loops
    for delay in pr.DELAYS:
        p = base.with_(delay=delay, tau_d=0.005, w=w, target=np.zeros(w.size))   # 5 ms: stable
        Phi, g0, g1, C, D = oe._discrete(p, TRUE)
        y_fast = ss.filter_response(Phi, g0, g1, C, D, p.w, FS)[0]
        y_rec = ss.filter_recursive(Phi, g0, g1, C, D, p.w, FS)[0]
        assert np.allclose(y_fast, y_rec, atol=1e-10 * np.abs(y_rec).max()), delay


def test_exact_delay_consistent_with_pade_and_none(base):
    # 1 sample (5 ms): exact delay ~ Pade of the same delay
    y_ex = oe.simulate_steer(base.with_(delay="exact", tau_d=1 / FS), TRUE)
    y_pa = oe.simulate_steer(base.with_(delay="pade", tau_d=1 / FS), TRUE)
    assert np.max(np.abs(y_ex - y_pa)) < 0.02 * np.abs(y_pa).max()
    # 0 samples with first-order hold: the delay-free loop to O(dt^2)
    y0 = oe.simulate_steer(base.with_(delay="exact", tau_d=0.0), TRUE)
    yn = oe.simulate_steer(base, TRUE)
    assert np.max(np.abs(y0 - yn)) < 0.01 * np.abs(yn).max()


def test_analytic_jacobian_matches_finite_differences(base):
    g = TRUE.copy()
    g[1], g[3], g[4], g[7] = -1.0, 0.5, -2.0, -0.1          # all eight gains active
    for delay in pr.DELAYS:
        p = base.with_(delay=delay, target=oe.simulate_steer(base, TRUE))
        J = oe.jacobian(p, g)
        J_fd = oe._central_differences(p, lambda x: x, g, rel_step=1e-5)
        err = np.abs(J - J_fd).max(axis=0) / np.abs(J_fd).max(axis=0)
        assert err.max() < 1e-4, (delay, err)


def test_gain_contributions_add_up(base):
    c = oe.gain_contributions(base, TRUE)
    parts = sum(v for k, v in c.items() if k != "total")
    assert set(c) == {*FOUR_GAINS, "total"}
    assert np.allclose(parts, c["total"], atol=1e-9 * np.abs(c["total"]).max())
    T_loop = oe.loop_response(base, TRUE)[0][:, 2]
    assert np.allclose(c["total"], T_loop, atol=1e-9 * np.abs(T_loop).max())


# --- instability -----------------------------------------------------------------

def test_unstable_candidate_is_penalised_not_crashing(base):
    p = base.with_(target=oe.simulate_steer(base, TRUE))
    bad = np.zeros(8)          # benchmark bicycle at 3 m/s: weave unstable without rider
    y, stable, sigma = oe.loop_response(p, bad)
    assert not stable and sigma > 0 and np.all(np.isnan(y))     # no bounded response: NaN, never zeros
    e = oe.residual(p, bad)
    assert np.all(np.isfinite(e))
    zero_model_cost = p.target @ p.target
    assert e @ e >= oe.PENALTY_FACTOR**2 * zero_model_cost
    with pytest.raises(ValueError, match="unstable"):
        oe.fit_gains(p, bad, FOUR_GAINS)


def test_fit_near_stability_boundary_stays_stable(base):
    # start close to instability: the optimiser must not step into (or be poisoned by) it
    p = base.with_(target=oe.simulate_steer(base, TRUE))
    unstable = np.array([30.0, 0, 10.0, 0, 0, 20.0, -6.0, 0])
    lo, hi = 0.0, 1.0                 # bisect along TRUE -> unstable for a growth rate ~ -0.05 1/s
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        sig = oe.loop_poles(p, TRUE + mid * (unstable - TRUE)).real.max()
        lo, hi = (mid, hi) if sig < -0.05 else (lo, mid)
    start = TRUE + lo * (unstable - TRUE)
    sig = oe.loop_poles(p, start).real.max()
    assert -0.1 < sig < 0            # stable, but only just
    r = oe.fit_gains(p, start, FOUR_GAINS)
    assert r.stable and np.all(np.isfinite(r.gains))
    assert np.allclose(r.gains[IDX4], TRUE[IDX4], rtol=1e-4)


# --- known truth -----------------------------------------------------------------

def test_known_truth_noise_free(base):
    p = base.with_(target=oe.simulate_steer(base, TRUE))
    g0 = oe.initial_gains(p, seed=0, free=FOUR_GAINS, n_candidates=1000, n_evaluate=10)
    r = oe.fit_gains(p, g0, FOUR_GAINS)
    assert np.allclose(r.gains, TRUE, rtol=1e-5, atol=1e-8)
    assert r.vaf_fir == pytest.approx(100.0, abs=1e-6)


def test_known_truth_with_remnant_noise(base):
    """Coloured remnant at 10 % of the response RMS: gains back within 10 %."""
    clean = oe.simulate_steer(base, TRUE)
    y = clean + _coloured_noise(clean.size, 0.1 * clean.std(), seed=11)
    p = base.with_(target=y, measured=y)
    # multi-start as in the chapter: best of three seeded random starts (single starts can
    # end in a local minimum with k_delta_i -> 0)
    fits = [oe.fit_gains(p, oe.initial_gains(p, seed=s, free=FOUR_GAINS, n_candidates=1000,
                                               n_evaluate=10), FOUR_GAINS) for s in (0, 1, 2)]
    r = min(fits, key=lambda f: f.cost)
    assert np.allclose(r.gains[IDX4], TRUE[IDX4], rtol=0.10)
    assert r.vaf_fir > 95.0


def test_initial_gains_deterministic_and_stable(base):
    a = oe.initial_gains(base, seed=3, free=FOUR_GAINS, n_candidates=1500, n_evaluate=5)
    b = oe.initial_gains(base, seed=3, free=FOUR_GAINS, n_candidates=1500, n_evaluate=5)
    assert np.array_equal(a, b)
    assert oe.loop_poles(base, a).real.max() < 0
    assert a[0] > 0 and a[2] > 0                 # steer-into-the-fall signs
    assert np.all(a[[1, 3, 4, 7]] == 0)


def test_reduction_sequence_on_known_truth(base):
    p = base.with_(target=oe.simulate_steer(base, TRUE))
    free6 = FOUR_GAINS + ("k_phi_dd", "k_delta_p")
    r = oe.fit_gains(p, TRUE + np.where(np.isin(rider.GAIN_NAMES, free6), 0.1, 0.0), free6)
    seq = red.reduction_sequence(p, r)
    sizes = [len(s.free) for s in seq]
    assert sizes == list(range(6, 6 - len(seq), -1))
    # the two spurious gains go first and the true model is recovered exactly
    four = next(s for s in seq if len(s.free) == 4)
    assert set(four.free) == set(FOUR_GAINS)
    assert np.allclose(four.gains, TRUE, rtol=1e-4, atol=1e-6)
    assert seq[-1].vaf_fir < 50 or len(seq[-1].free) == 1
    assert red.select_step(seq) >= sizes.index(4)


def test_delay_margin_brackets_instability(base):
    dm = oe.delay_margin(base, TRUE)["delay_margin_s"]
    assert 0 < dm < 1
    d_ok = int(np.floor(0.8 * dm * FS))
    d_bad = int(np.ceil(1.3 * dm * FS))
    assert oe.loop_poles(base.with_(delay="exact", tau_d=d_ok / FS), TRUE).real.max() < 0
    assert oe.loop_poles(base.with_(delay="exact", tau_d=d_bad / FS), TRUE).real.max() > 0


# --- input validation ------------------------------------------------------------

def test_bad_inputs_raise(bike, pulses):
    z = np.zeros(pulses.size)
    with pytest.raises(ValueError, match="H_fw"):
        pr.FitProblem(bike, 3.0, [1.0, 2.0, 3.0], pulses, z, FS)
    with pytest.raises(ValueError, match="target must have shape"):
        pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses, z[:-1], FS)
    with pytest.raises(ValueError, match="delay"):
        pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses, z, FS, delay="smith")
    with pytest.raises(ValueError, match="finite"):
        pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, np.full(pulses.size, np.nan), z, FS)
    p = pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses, z + 1e-3, FS)
    with pytest.raises(ValueError, match="free"):
        oe.fit_gains(p, TRUE, ("k_phi_q",))
    with pytest.raises(ValueError, match="8 numbers"):
        oe.loop_response(p, [1.0, 2.0])


# --- uncertainty -----------------------------------------------------------------

def test_covariance_jacobian_linear_regression():
    rng = np.random.default_rng(0)
    X = rng.standard_normal((2000, 3))
    e = 0.2 * rng.standard_normal(2000)
    P = uncertainty.covariance_jacobian(e, -X)
    assert np.allclose(P, (e @ e / e.size) * np.linalg.inv(X.T @ X))
    assert np.allclose(uncertainty.covariance_printed(e, -X), e.size * P)
    with pytest.raises(ValueError, match="singular"):
        uncertainty.covariance_jacobian(e, np.column_stack([X[:, 0], X[:, 0]]))


def test_hessian_equals_gauss_newton_at_zero_residual(base):
    p = base.with_(target=oe.simulate_steer(base, TRUE))
    r = oe.fit_gains(p, TRUE * 1.02, FOUR_GAINS)
    H = uncertainty.hessian(p, r)
    JTJ = r.jacobian.T @ r.jacobian
    assert np.allclose(H, JTJ, rtol=1e-3, atol=1e-6 * np.abs(JTJ).max())


def test_block_bootstrap_resampling():
    v = np.arange(100.0)
    b = uncertainty.circular_block_bootstrap(v, 3, 10, seed=5)
    assert b.shape == (100, 3)
    assert np.array_equal(b, uncertainty.circular_block_bootstrap(v, 3, 10, seed=5))
    d = np.diff(b[:10, 0]) % 100
    assert np.all(d == 1)
    with pytest.raises(ValueError):
        uncertainty.circular_block_bootstrap(v, 3, 0, seed=5)


def test_normalised_covariance_rejects_zero_gain():
    with pytest.raises(ValueError, match="non-zero"):
        uncertainty.normalised_covariance(np.eye(2), [1.0, 0.0])


# --- chapter analyses ---------------------------------------------------------------

def test_hann_pulses_are_the_known_truth_force(pulses):
    # the force the chapter and the appendix use is the fixture's explicit construction
    np.testing.assert_array_equal(kt.hann_pulses(), pulses)
    assert kt.hann_pulses(600, starts=(10,)).nonzero()[0].tolist() == list(range(11, 39))


def test_synthetic_problem_noise_models(base):
    clean = oe.simulate_steer(base, TRUE)
    for kind in ("lowpass", "white"):
        p = kt.synthetic_problem(TRUE, noise=kind, noise_level=0.1, noise_seed=3)
        v = p.target - clean
        assert p.measured is p.target or np.array_equal(p.measured, p.target)
        assert 0.05 * clean.std() < v.std() < 0.2 * clean.std(), kind
    lp = kt.synthetic_problem(TRUE, noise="lowpass", noise_level=0.1, noise_seed=3).target - clean
    assert lp.std() == pytest.approx(0.1 * clean.std(), rel=1e-12)   # normalised to the level
    # low-pass noise is correlated from sample to sample, white noise is not
    wh = kt.synthetic_problem(TRUE, noise="white", noise_level=0.1, noise_seed=3).target - clean
    assert np.corrcoef(lp[1:], lp[:-1])[0, 1] > 0.9 > 0.1 > abs(np.corrcoef(wh[1:], wh[:-1])[0, 1])
    with pytest.raises(ValueError, match="noise must be"):
        kt.synthetic_problem(TRUE, noise="pink")


def test_known_truth_table_and_best_of_starts():
    p = kt.synthetic_problem(TRUE, noise="lowpass", noise_level=0.1, noise_seed=11)
    best, fits = chain.best_of_starts(p, (0, 1), FOUR_GAINS, n_candidates=1000, n_evaluate=10)
    assert len(fits) == 2 and best.cost == min(f.cost for f in fits)
    t = an.recovery_errors(best, TRUE)
    assert list(t.index) == list(FOUR_GAINS)
    np.testing.assert_allclose(t["true"], TRUE[IDX4])
    assert np.all(np.abs(t["rel. error (%)"]) < 10.0)          # gains come back within a few %
    np.testing.assert_allclose(t["rel. error (%)"], 100 * (best.gains[IDX4] / TRUE[IDX4] - 1))


def _result(gains, vaf=97.0, free=rider.GAIN_NAMES, stable=True):
    return pr.FitResult(np.asarray(gains, float), tuple(free), 0.0, vaf, vaf - 1, stable,
                         np.zeros(1), np.zeros((1, len(free))), 0, 0.0, "none")


def test_gain_deviation_and_follows():
    row, vaf_t = printed.TABLE_4_1[105]["tau0"][0]
    ref = np.array([row[n] for n in rider.GAIN_NAMES])
    dev = an.gain_deviation({"exact": _result(ref, vaf_t), "10 % off": _result(ref * 1.1, 90.0)}, row)
    assert dev["exact"] == 0.0 and dev["10 % off"] == pytest.approx(10.0)
    assert dev.equals(an.gain_deviation({"exact": _result(ref, vaf_t), "10 % off": _result(ref * 1.1, 90.0)}, ref))
    thesis = printed.TABLE_4_1[105]["tau0"]
    kept = [printed.free_gains(g) for g, _ in thesis]
    seq = [_result(TRUE, 97.0, tuple(k)) for k in kept]
    assert red.follows(seq, kept) and red.follows(seq, kept[:5])
    assert not red.follows(seq[1:], kept[:5])                      # step 0 has only 7 gains
    assert not red.follows(seq[:1], kept[:2])                      # shorter than the sets compared


def test_modelling_choices_variants(base):
    v = an.modelling_choices(base, [0.9, 0.02])
    assert list(v) == list(an.CHOICE_NAMES)
    assert v[an.CHOICE_NAMES[0]] is base
    np.testing.assert_array_equal(v[an.CHOICE_NAMES[1]].H_fw, [0.9, 0.02])
    assert v[an.CHOICE_NAMES[2]].zeta == printed.NEUROMUSCULAR_EQ_2_17["zeta"] and v[an.CHOICE_NAMES[3]].hold == "zoh"


def test_row_stable(base):
    assert an.row_stable(base, dict(zip(rider.GAIN_NAMES, TRUE)))
    assert not an.row_stable(base, {n: None for n in rider.GAIN_NAMES})   # uncontrolled weave at 3 m/s


def test_contribution_analysis_adds_up(base):
    c = an.contribution_analysis(base, TRUE, duration=2.0)
    parts = sum(v for k, v in c["contributions"].items() if k != "total")
    np.testing.assert_allclose(parts, c["contributions"]["total"], atol=1e-9)
    assert c["t"].shape == c["roll"].shape == (400,)
    assert 0 < c["peak_roll_t"] < 2.0
    assert set(c["early_max"]) == set(FOUR_GAINS)


def test_heading_integral_error_small_for_steer_integral(base):
    par = whipple.benchmark_parameters()
    e = an.heading_integral_error(base, TRUE, par, duration=8.0)
    assert 0.0 < e < 0.2


def test_delay_analysis_consistent(base):
    r = _result(TRUE, free=FOUR_GAINS)
    p = base.with_(tau_d=1 / FS)       # the known-truth gains tolerate one sample of delay
    ex = oe.fit_gains(p.with_(delay="exact", target=oe.simulate_steer(base, TRUE)), TRUE, FOUR_GAINS)
    d = an.delay_analysis(p, r, r, ex)
    assert d["delay_margin_full"] == d["delay_margin_selected"]
    assert d["table"]["value"].iloc[0] == pytest.approx(d["delay_margin_full"]["delay_margin_s"] * 1e3)
    assert d["max_re_tiny"] < 0 and d["max_re_exact"] < 0
    assert d["max_re_preview"] > 0          # the inverse of a delay (a preview) is unstable as a rational


def test_vaf_by_size_and_step_with():
    seq = [_result(TRUE, 97.0), _result(TRUE, 96.0, FOUR_GAINS)]
    ortho = [{"n_params": 8, "vaf_fir": 97.0}, {"n_params": 7, "vaf_fir": 95.0}]
    t = red.vaf_by_size(seq, ortho)
    assert t["n"].tolist() == [8, 7] and t["VAF orthogonal (%)"].tolist() == [97.0, 95.0]
    assert t["VAF greedy (%)"].iloc[0] == 97.0 and np.isnan(t["VAF greedy (%)"].iloc[1])
    assert red.step_with(seq, 4) is seq[1]
    with pytest.raises(ValueError, match="no step with 3 free gains"):
        red.step_with(seq, 3)


def test_analyse_chain_reads_the_delay_free_fits():
    base = kt.synthetic_problem(TRUE, noise_level=0.05, w=kt.hann_pulses(1200, starts=(10, 600)))
    c = chain.fit_chain(base, seeds=(1,), free=FOUR_GAINS, delay="exact", reduce="all")
    fits = {"full": c.fits["none"], "selected": c.selected_fit("none")}
    boot = {k: {"std": np.ones(8), "robust_std": np.ones(8)} for k in fits}
    par = whipple.benchmark_parameters()
    a = an.analyse_chain(base, c, boot, par)
    assert a.full is c.fits["none"] and a.selected is c.selected_fit("none")
    assert list(a.variants) == list(an.CHOICE_NAMES) and a.variants[an.CHOICE_NAMES[0]] is a.full
    lam = oe.loop_poles(base, a.selected.gains)
    np.testing.assert_array_equal(np.sort_complex(a.eigenvalues), np.sort_complex(lam))
    assert np.all(np.diff(a.eigenvalues.real) >= 0)
    assert a.heading_error == an.heading_integral_error(base, a.selected.gains, par)
    assert a.signs_conserved                                        # one sign pattern along the sequence
    assert a.delays["vaf_exact"] == c.sequences["exact"][0].vaf_fir
    assert set(a.se_table.index.get_level_values(0)) == {"full", "selected"}


def test_the_fit_uses_the_one_vaf():
    assert oe.vaf is metrics.vaf
    assert metrics.vaf([1.0, -1.0, 2.0], [1.0, -1.0, 1.0]) == pytest.approx(100 * (1 - 1 / 6))


def test_covariance_forms_agree_for_correct_model():
    p = kt.synthetic_problem(TRUE, noise="white", noise_level=0.05, noise_seed=1)
    r = oe.fit_gains(p, TRUE, FOUR_GAINS)
    f = uncertainty.compare_covariances(p, r)
    np.testing.assert_allclose(f["P_J"], uncertainty.covariance_jacobian(r.residual, r.jacobian))
    np.testing.assert_allclose(f["se_hessian"], uncertainty.standard_errors(f["P_H"]))
    assert f["second_order"] < 0.05 and f["max_correlation_change"] < 0.05
    assert np.all(np.abs(f["se_hessian"] / f["se_jacobian"] - 1) < 0.05)
    assert 0 < f["relative_residual"] < 0.2
    c = rcov.compare_forms({"problems": {"sim": p}, "fits": {"sim": r}})
    np.testing.assert_array_equal(c["se"].loc["sim"]["SE Hessian, eq D-18"], f["se_hessian"])
    assert c["summary"].loc["‖H − JᵀJ‖₂ / ‖JᵀJ‖₂", "sim"] == f["second_order"]
    chk = rcov.printed_covariance_check(r.residual, r.jacobian)["value"].tolist()
    assert chk == pytest.approx([p.n_samples, p.n_samples, 4.0, 4.0])


def test_normalised_covariances_skip_unstable():
    p = kt.synthetic_problem(TRUE, noise="white", noise_level=0.05, noise_seed=1)
    r = oe.fit_gains(p, TRUE, FOUR_GAINS)
    bad = _result(TRUE, 0.0, FOUR_GAINS, stable=False)
    mats, names, titles = an.normalised_covariances([r, bad, r])
    assert len(mats) == 2 and titles[1].startswith("step 2: 4 gains")
    np.testing.assert_allclose(np.diag(mats[0]), (uncertainty.standard_errors(
        uncertainty.covariance_jacobian(r.residual, r.jacobian)) / r.theta) ** 2)


def test_standard_error_table_and_summary():
    p = kt.synthetic_problem(TRUE, noise="white", noise_level=0.05, noise_seed=1)
    r = oe.fit_gains(p, TRUE, FOUR_GAINS)
    std = np.arange(1.0, 9.0)
    boot = {"sel": {"std": std, "robust_std": 2 * std, "n_runaway": 0, "n_boot": 7}}
    t = an.standard_error_table(p, {"sel": r}, boot)
    se_j = uncertainty.standard_errors(uncertainty.covariance_jacobian(r.residual, r.jacobian))
    np.testing.assert_allclose(t["SE Jacobian (thesis)"].astype(float), se_j)
    # measured == target here, so the remnant-lambda column equals the Jacobian one
    np.testing.assert_allclose(t["SE Jacobian, remnant λ"].astype(float), se_j)
    np.testing.assert_allclose(t["SE bootstrap (robust)"].astype(float), 2 * std[IDX4])
    s = an.standard_error_summary({"sel": r}, boot)
    assert s["n_boot"] == 7 and s["block_length"] == 400
    np.testing.assert_allclose(s["sel"]["bootstrap_std"], std[IDX4])


# --- bad input: nothing lost, nothing silently wrong -------------------------------

def test_strongly_unstable_loop_is_reported_not_zeros(base):
    """Gains that destabilise the loop: flagged with the growth rate, outputs NaN, never zeros."""
    for gains in (-50.0 * np.abs(TRUE), np.full(8, 1e9)):
        y, stable, sigma = oe.loop_response(base, gains)
        assert not stable and sigma > 0
        assert np.all(np.isnan(y))
        with pytest.raises(oe.UnstableLoopError, match="unstable") as info:
            oe.simulate_steer(base, gains)
        assert info.value.growth_rate > 0
        with pytest.raises(oe.UnstableLoopError):
            oe.impulse_response(base, gains, 100)


def test_loop_simulate_overflow_raises_not_zeros(bike):
    """models.loop.simulate_matrices: an overflowing response raises; a growing one warns."""
    rm = rider.RiderModel(rider.RiderGains.from_array(-50.0 * np.abs(TRUE)))
    mats = loop.closed_loop_matrices(bike, 3.0, rm, printed.H_FW_EQ_3_1, fs=FS)
    w = np.zeros(20000)
    w[0] = 1.0
    with pytest.raises(loop.UnstableLoopError, match="overflow"):
        loop.simulate_matrices(*mats, w)
    mild = loop.closed_loop_matrices(bike, 3.0, rider.RiderModel(rider.RiderGains()), printed.H_FW_EQ_3_1, fs=FS)
    with pytest.warns(loop.UnstableSimulationWarning):
        y = loop.simulate_matrices(*mild, w[:400])
    assert np.all(np.isfinite(y)) and np.abs(y).max() > 0


def test_nan_force_is_an_error(base):
    w = base.w.copy()
    w[10] = np.nan
    with pytest.raises(ValueError, match="w must be finite"):
        oe.loop_response(base, TRUE, w)


def test_all_zero_target_cannot_be_fitted(base):
    with pytest.raises(ValueError, match="all zero"):
        oe.fit_gains(base, TRUE, FOUR_GAINS)


def test_fit_problem_type_errors_name_the_argument(bike, pulses):
    z = np.zeros(pulses.size)
    with pytest.raises(TypeError, match="fs"):
        pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses, z, "200")
    with pytest.raises(TypeError, match="v"):
        pr.FitProblem(bike, "3", printed.H_FW_EQ_3_1, pulses, z, FS)
    with pytest.raises(ValueError, match="v must be in"):
        pr.FitProblem(bike, 0.0, printed.H_FW_EQ_3_1, pulses, z, FS)     # standstill: say so
    with pytest.raises(ValueError, match="w must be 1-D"):
        pr.FitProblem(bike, 3.0, printed.H_FW_EQ_3_1, pulses[:, None], z, FS)


def test_empty_sequences_and_seeds_are_named_errors(base):
    with pytest.raises(ValueError, match="sequence"):
        red.select_step([])
    with pytest.raises(ValueError, match="seeds"):
        chain.identify_reduced(base, seeds=())
    with pytest.raises(ValueError, match="seeds"):
        chain.best_of_starts(base, seeds=())


def test_no_stabilising_gains_says_what_is_wrong(pulses):
    """An absurd bicycle (mass x 1e6) is diagnosed, not blamed on the random search."""
    par = dict(whipple.benchmark_parameters())
    for key in [k for k in par if k.startswith("m") or k.startswith("I")]:
        par[key] = par[key] * 1e6
    with pytest.raises(ValueError, match="parameter 'm.*mass, kg"):
        whipple.WhippleModel.from_parameters(par)  # refused at the boundary, naming the parameter
    # built from matrices instead (no parameter check), the fit still says what is wrong
    bench = whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())
    heavy = whipple.WhippleModel(bench.M * 1e6, bench.C1 * 1e6, bench.K0 * 1e6, bench.K2 * 1e6, g=bench.g)
    p = pr.FitProblem(heavy, 3.0, printed.H_FW_EQ_3_1, pulses, np.ones(pulses.size), FS)
    with pytest.raises(ValueError, match="mass and inertia"):
        oe.initial_gains(p, seed=0, free=FOUR_GAINS, n_candidates=200)
