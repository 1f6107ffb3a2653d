"""Tests of bikeid_core.models.loop: generalized plant, closed loop (eq 2-25 to 2-34), simulation."""
import time

import control
import numpy as np
import pytest
import scipy.signal

from bikeid_core.models import loop
from bikeid_core.models import rider
from bikeid_core.models import whipple
from bikeid_core.models.rider import RiderGains, RiderModel
from bikeid_core.thesis import printed

# thesis section 3-1-2 matrices (printed) and Table 4-1/4-2 (tau_d = 0, selected reduced models)
M_T, C1_T, K0_T, K2_T = (printed.MATRICES_3_1_2[k] for k in ("M", "C1", "K0", "K2"))
GAINS_T41 = {
    printed.SPEED[run]: RiderGains(**printed.free_gains(printed.selected_row(run)[0]))
    for run in (105, 282, 285)
}
POLES_T42 = {printed.SPEED[run]: p for run, p in printed.TABLE_4_2_PRINTED.items()}
FULL = RiderGains(12.0, -3.0, 40.0, 0.8, -5.0, 90.0, -3.0, -0.12)


@pytest.fixture(scope="module")
def davis():
    return whipple.WhippleModel(M_T, C1_T, K0_T, K2_T, g=9.81)


@pytest.fixture(scope="module")
def bench():
    return whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())


def _fr(A, B, C, om, z=None):
    pts = 1j * om if z is None else z
    return np.array([C @ np.linalg.solve(p * np.eye(A.shape[0]) - A, B) for p in pts])[:, :, 0]


@pytest.mark.parametrize("rm", [
    RiderModel(FULL),
    RiderModel(FULL, zeta=1.3, omega_c=9.0),
    RiderModel(FULL, tau_d=0.03, delay="pade"),
    RiderModel(FULL, tau_d=0.05, delay="pade", pade_order=4),
])
def test_state_space_equals_eq_2_34(davis, rm):
    # state-space interconnection vs the transfer-function formula of eq 2-34 evaluated pointwise
    A, B, C, D = loop.closed_loop_matrices(davis, 3.2, rm, printed.H_FW_EQ_3_1)
    om = np.logspace(-1, 2, 40)
    np.testing.assert_allclose(_fr(A, B, C, om), loop.closed_loop_frequency_response(
        davis, 3.2, rm, printed.H_FW_EQ_3_1, om), rtol=1e-9, atol=1e-14)


def test_state_dimension_and_names(davis):
    G = loop.closed_loop(davis, 3.2, RiderModel(FULL), printed.H_FW_EQ_3_1)
    # one integrator state xi = int (k_phi_i phi + k_delta_i delta) dt for both integral gains
    assert G.nstates == 7 and G.output_labels == ["phi", "delta", "T_delta_u"]
    assert G.state_labels[4] == "xi"
    G = loop.closed_loop(davis, 3.2, RiderModel(GAINS_T41[3.2]), printed.H_FW_EQ_3_1)
    assert G.nstates == 7  # Table 4-2 lists 7 eigenvalues
    G = loop.closed_loop(davis, 3.2, RiderModel(FULL, tau_d=0.03, delay="pade"), printed.H_FW_EQ_3_1)
    assert G.nstates == 9


def test_zero_gains_poles_are_bicycle_and_lag(bench):
    rm = RiderModel(RiderGains())
    p = loop.closed_loop_poles(bench, 5.0, rm, printed.H_FW_EQ_3_1)
    expected = np.concatenate([bench.eigenvalues(5.0)[0],
                               control.poles(rider.neuromuscular_lag(rm.omega_c, rm.zeta))])
    for e in expected:
        assert np.min(np.abs(p - e)) < 1e-9


def test_generalized_plant(davis):
    P = loop.generalized_plant(davis, 3.2, printed.H_FW_EQ_3_1)
    om = np.array([1.0, 5.0])
    H = davis.frequency_response(3.2, om)
    Pj = np.moveaxis(P(1j * om), -1, 0)  # (n, 3, 2)
    np.testing.assert_allclose(Pj[:, 1:, 0], H @ printed.H_FW_EQ_3_1, rtol=1e-10)
    np.testing.assert_allclose(Pj[:, 1:, 1], H @ loop.H_FU, rtol=1e-10)
    np.testing.assert_allclose(Pj[:, 0, :], -Pj[:, 1, :], rtol=1e-12)


@pytest.mark.parametrize("v", sorted(POLES_T42))
def test_table_4_2_with_printed_matrices(davis, v):
    # printed matrices of section 3-1-2 + Table 4-1 gains + zeta = 1/sqrt(2): Table 4-2 within 4 %
    p = loop.closed_loop_poles(davis, v, RiderModel(GAINS_T41[v], zeta=rider.ZETA), printed.H_FW_EQ_3_1)
    assert p.size == 7
    for ref in POLES_T42[v]:
        assert np.min(np.abs(p - ref)) / abs(ref) < 0.04


def test_table_4_2_not_reproduced_with_printed_zeta(davis):
    p = loop.closed_loop_poles(davis, 3.2, RiderModel(GAINS_T41[3.2], zeta=printed.NEUROMUSCULAR_EQ_2_17["zeta"]),
                               printed.H_FW_EQ_3_1)
    assert p.real.max() > 0  # zeta = sqrt(2) makes the 3.2 m/s loop unstable


@pytest.mark.filterwarnings("ignore::bikeid_core.models.loop.UnstableSimulationWarning")  # FULL grows slowly
def test_simulate_matches_dlsim_and_forced_response(davis):
    rm = RiderModel(FULL)
    fs = 200.0
    w = np.random.default_rng(1).normal(size=2000)
    G = loop.closed_loop(davis, 3.2, rm, printed.H_FW_EQ_3_1)
    y = loop.simulate(G, w, fs)
    Gd = loop.closed_loop_discrete(davis, 3.2, rm, printed.H_FW_EQ_3_1, fs)
    _, yd, _ = scipy.signal.dlsim((Gd.A, Gd.B, Gd.C, Gd.D, 1 / fs), w)
    np.testing.assert_allclose(y, yd, atol=1e-12 * np.abs(yd).max())
    np.testing.assert_allclose(loop.simulate(Gd, w, fs), y, atol=1e-12 * np.abs(yd).max())
    mats = loop.closed_loop_matrices(davis, 3.2, rm, printed.H_FW_EQ_3_1, fs=fs)
    np.testing.assert_allclose(loop.simulate(mats, w, fs), y, atol=1e-12 * np.abs(yd).max())
    # python-control's ZOH discretisation agrees
    Gc = control.c2d(G, 1 / fs, "zoh")
    resp = control.forced_response(Gc, np.arange(w.size) / fs, w)
    np.testing.assert_allclose(resp.outputs.T, y, atol=1e-9 * np.abs(yd).max())


def test_simulate_is_fast(davis):
    mats = loop.closed_loop_matrices(davis, 3.2, RiderModel(GAINS_T41[3.2]), printed.H_FW_EQ_3_1, fs=200.0)
    w = np.random.default_rng(2).normal(size=12000)
    loop.simulate_matrices(*mats, w)
    t0 = time.perf_counter()
    for _ in range(20):
        loop.simulate_matrices(*mats, w)
    per_call = (time.perf_counter() - t0) / 20
    assert per_call < 0.02  # target ~2 ms; generous bound for a shared machine


def test_exact_delay_structure_and_equivalence(davis):
    fs = 200.0
    base = RiderModel(GAINS_T41[3.2])
    d0 = base.replace(delay="exact")
    Gd = loop.closed_loop_discrete(davis, 3.2, d0.replace(tau_d=0.03), printed.H_FW_EQ_3_1, fs)
    assert Gd.nstates == 7 + 6
    assert Gd.state_labels[-1] == "T_delta_u_delay_6"
    # d = 0: the undelayed loop
    for a, b in zip(loop.closed_loop_matrices(davis, 3.2, d0, printed.H_FW_EQ_3_1, fs=fs),
                    loop.closed_loop_matrices(davis, 3.2, base, printed.H_FW_EQ_3_1, fs=fs)):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("tau_d", [0.005, 0.01, 0.03])
@pytest.mark.parametrize("gains", [GAINS_T41[3.2], FULL])
def test_exact_delay_matches_continuous_delay(davis, tau_d, gains):
    # discrete exact-delay loop vs eq 2-34 with exp(-j omega tau_d), times the half-sample
    # lag of the zero-order hold on w; O(1/fs^2) convergence without acceleration feedback,
    # O(1/fs) with it (k_dd feeds the held w through to the interpolated rider signal)
    om = np.linspace(1.0, 30.0, 30)
    rm = RiderModel(gains, tau_d=tau_d, delay="exact")
    Hc = loop.closed_loop_frequency_response(davis, 3.2, rm, printed.H_FW_EQ_3_1, om)
    errs = []
    for fs in (200.0, 1000.0):
        Hc_zoh = Hc * np.exp(-0.5j * om / fs)[:, None]
        A, B, C, _ = loop.closed_loop_matrices(davis, 3.2, rm, printed.H_FW_EQ_3_1, fs=fs)
        Hd = _fr(A, B, C, None, np.exp(1j * om / fs))
        errs.append(np.max(np.abs(Hd - Hc_zoh) / np.abs(Hc_zoh).max(axis=0)))
    assert errs[0] < 0.01
    assert errs[1] < errs[0] / (10 if gains.k_phi_dd == gains.k_delta_dd == 0 else 4)


@pytest.mark.parametrize("tau_d, fs", [(0.01, 200.0), (0.03, 200.0), (0.03, 1000.0)])
def test_one_exact_delay_construction_for_the_loop_and_the_fit(davis, tau_d, fs):
    """The model layer's exact-delay loop and the fit's are one construction: the same
    discrete poles (the hold on w does not move them)."""
    from bikeid_core.ident.output_error import loop_poles
    from bikeid_core.ident.problem import FitProblem

    g = GAINS_T41[3.2]
    A = loop.closed_loop_matrices(davis, 3.2, RiderModel(g, tau_d=tau_d, delay="exact"), printed.H_FW_EQ_3_1,
                                  fs=fs)[0]
    z = np.linalg.eigvals(A)
    lam = fs * np.log(z[np.abs(z) > 1e-12].astype(complex))
    p = FitProblem(davis, 3.2, printed.H_FW_EQ_3_1, np.zeros(10), np.zeros(10), fs, delay="exact", tau_d=tau_d,
                   zeta=rider.ZETA)
    ref = loop_poles(p, g.as_array())
    ref = ref[np.isfinite(ref)]
    assert lam.real.max() == pytest.approx(ref.real.max(), rel=1e-9)
    np.testing.assert_allclose(np.sort(np.abs(z[np.abs(z) > 1e-12])),
                               np.sort(np.abs(np.exp(ref / fs))), rtol=1e-9)


def test_exact_and_pade_agree_on_stability(davis):
    # thesis section 4-2: "even tau_d = 1e-6 destabilised" -- not so for a proper implementation:
    # the 3.2 m/s loop stays stable up to at least 10 ms and is unstable at 30 ms, for both
    for tau_d, stable in ((1e-6, True), (0.01, True), (0.03, False)):
        p = loop.closed_loop_poles(davis, 3.2, RiderModel(GAINS_T41[3.2], tau_d=tau_d, delay="pade",
                                                           pade_order=4), printed.H_FW_EQ_3_1)
        assert (p.real.max() < 0) == stable
        if tau_d >= 0.005:
            A = loop.closed_loop_matrices(davis, 3.2, RiderModel(GAINS_T41[3.2], tau_d=tau_d, delay="exact"),
                                          printed.H_FW_EQ_3_1, fs=1000.0)[0]
            assert (np.abs(np.linalg.eigvals(A)).max() < 1) == stable


def test_impulse_response_matches_control(davis):
    G = loop.closed_loop(davis, 4.3, RiderModel(GAINS_T41[4.3]), printed.H_FW_EQ_3_1)
    t, h = loop.impulse_response(G, 100.0, 3.0)
    ref = control.impulse_response(G, t)
    np.testing.assert_allclose(h[:, :, 0], np.asarray(ref.outputs).reshape(3, -1).T, atol=1e-8 * np.abs(h).max())


def test_bad_inputs(davis):
    rm = RiderModel(FULL)
    with pytest.raises(ValueError, match="H_fw"):
        loop.closed_loop(davis, 3.2, rm, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="H_fw"):
        loop.closed_loop(davis, 3.2, rm, [np.nan, 0.0])
    with pytest.raises(ValueError, match="forward speed"):
        loop.closed_loop(davis, -3.2, rm, printed.H_FW_EQ_3_1)
    with pytest.raises(ValueError, match="exact"):
        loop.closed_loop(davis, 3.2, rm.replace(tau_d=0.03, delay="exact"), printed.H_FW_EQ_3_1)
    with pytest.raises(ValueError, match="fs"):
        loop.closed_loop_discrete(davis, 3.2, rm, printed.H_FW_EQ_3_1, 0.0)
    with pytest.raises(ValueError, match="WhippleModel"):
        loop.closed_loop("bike", 3.2, rm, printed.H_FW_EQ_3_1)
    with pytest.raises(ValueError, match="RiderModel"):
        loop.closed_loop(davis, 3.2, FULL, printed.H_FW_EQ_3_1)
    G = loop.closed_loop(davis, 3.2, rm, printed.H_FW_EQ_3_1)
    with pytest.raises(ValueError, match="w must"):
        loop.simulate(G, np.zeros((10, 2)), 200.0)
    with pytest.raises(ValueError, match="w must be finite"):
        loop.simulate(G, np.full(10, np.inf), 200.0)
    Gd = loop.closed_loop_discrete(davis, 3.2, rm, printed.H_FW_EQ_3_1, 100.0)
    with pytest.raises(ValueError, match="does not match"):
        loop.simulate(Gd, np.zeros(10), 200.0)


def test_h_fw_column_accepted(davis):
    rm = RiderModel(FULL)
    a = loop.closed_loop_matrices(davis, 3.2, rm, np.array([[0.91], [0.014408]]))
    b = loop.closed_loop_matrices(davis, 3.2, rm, printed.H_FW_EQ_3_1)
    np.testing.assert_array_equal(a[1], b[1])


def test_match_poles():
    comp = np.array([-22.0, -1.7 + 11.5j, -1.7 - 11.5j, -3.0])
    ref = np.array([-1.7 - 11.0j, -22.5])
    m, e = loop.match_poles(comp, ref)
    np.testing.assert_array_equal(m, [-1.7 - 11.5j, -22.0])
    np.testing.assert_allclose(e, [0.5 / abs(ref[0]), 0.5 / 22.5])
    with pytest.raises(ValueError, match="len"):
        loop.match_poles(ref, comp)


# ----------------------------------------------------------------- Table 4-1 / 4-2 analysis
def test_table_4_2_constant_structure():
    for p in printed.TABLE_4_2.values():
        assert p.shape == (7,)
        assert p.real.max() < 0  # published loops are stable
        np.testing.assert_allclose(np.sort_complex(p), np.sort_complex(p.conj()))  # conjugate pairs


def test_table_4_1_selected_rows():
    """The reduced rows used elsewhere in the tests are the thesis's selected rows of Table 4-1."""
    assert printed.selected_row(105) == printed.TABLE_4_1[105]["tau0"][4]
    assert GAINS_T41[3.2] == RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
    with pytest.raises(ValueError, match="run_id"):
        printed.selected_row(280)
    with pytest.raises(ValueError, match="model"):
        printed.selected_row(282, "pade")


