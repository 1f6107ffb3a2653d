"""Tests of bikeid_core.models.symbolic: sympy closed loop and sensitivities vs numerics."""
import time

import numpy as np
import pytest
import sympy as sp

from bikeid_core.models import rider
from bikeid_core.models import symbolic
from bikeid_core.models import whipple
from bikeid_core.thesis import printed
from bikeid_core.models.rider import FOUR_GAINS

_T41 = printed.TABLE_4_1[105]
# Table 4-1, run 105 (3.2 m/s): the selected reduced row and the full first row (tau_d = 0)
GAINS_32 = rider.RiderGains(**printed.free_gains(printed.selected_row(105)[0]))
GAINS_FULL = rider.RiderGains(**_T41["tau0"][0][0])
F = np.array([0.05, 0.2, 0.7, 1.3, 2.9, 4.0, 9.5])


@pytest.fixture(scope="module")
def bike():
    return whipple.WhippleModel.from_parameters(whipple.benchmark_parameters())


def _numeric_G(bike, v, rm, H_fw, f, output=1):
    """Independent numeric closed loop: full 2x2 matrix inverse of eq 2-33 (no scalar trick)."""
    omega = 2 * np.pi * f
    H_yf = bike.frequency_response(v, omega)  # (n, 2, 2)
    K = rm.frequency_response(omega)  # (n, 2)
    P_yw = H_yf @ np.asarray(H_fw)
    P_yu = H_yf @ np.array([0.0, 1.0])
    out = []
    for i in range(omega.size):
        Ki = K[i][None, :]
        u = np.linalg.solve(np.eye(1) - Ki @ P_yu[i][:, None], Ki @ P_yw[i][:, None])
        out.append(P_yw[i] + P_yu[i] * u[0, 0])
    return np.array(out)[:, output]


def test_gain_basis_and_channel_cover_the_rider_gains():
    assert set(symbolic.GAIN_BASIS) == set(symbolic.GAIN_CHANNEL) == set(rider.GAIN_NAMES)


def test_symbolic_derivative_equals_closed_form():
    """sympy's dG/dk equals P_yu G_nm G_tau b_k G_c / (1 - K P_yu), at random points."""
    cl = symbolic.derive_closed_loop()
    rng = np.random.default_rng(0)
    sy = cl.symbols
    args = list(sy.values())
    vals = [complex(rng.normal(), rng.normal()) if name == "s" else float(rng.normal()) for name in sy]
    for name, d in zip(cl.free, cl.dG):
        a = complex(sp.lambdify(args, d, "numpy")(*vals))
        b = complex(sp.lambdify(args, cl.analytic_dG(name), "numpy")(*vals))
        assert a == pytest.approx(b, rel=1e-9), name
        assert abs(a) > 0, name


@pytest.mark.parametrize("output", ["delta", "phi"])
@pytest.mark.parametrize("v, gains", [(3.2, GAINS_32), (4.3, GAINS_FULL)])
def test_G_matches_independent_numeric_closed_loop(bike, v, gains, output):
    rm = rider.RiderModel(gains)
    H_fw = (0.91, 0.014408)
    G, _, _ = symbolic.closed_loop_sensitivities(bike, v, rm, F, output=output, H_fw=H_fw)
    G_num = _numeric_G(bike, v, rm, H_fw, F, output=1 if output == "delta" else 0)
    np.testing.assert_allclose(G, G_num, rtol=1e-10)


@pytest.mark.parametrize("delay", ["none", "pade", "exact"])
def test_every_sensitivity_against_central_differences(bike, delay):
    tau = 0.0 if delay == "none" else 0.03
    rm = rider.RiderModel(GAINS_FULL, tau_d=tau, delay=delay)
    H_fw = (0.91, 0.014408)
    G, dG, free = symbolic.closed_loop_sensitivities(bike, 3.2, rm, F, free=rider.GAIN_NAMES, H_fw=H_fw)
    base = GAINS_FULL.as_array()
    for j, name in enumerate(free):
        h = 1e-5 * max(1.0, abs(base[j]))
        up, dn = base.copy(), base.copy()
        up[j] += h
        dn[j] -= h
        Gp = _numeric_G(bike, 3.2, rm.replace(gains=rider.RiderGains.from_array(up)), H_fw, F)
        Gm = _numeric_G(bike, 3.2, rm.replace(gains=rider.RiderGains.from_array(dn)), H_fw, F)
        fd = (Gp - Gm) / (2 * h)
        np.testing.assert_allclose(dG[j], fd, rtol=1e-5, atol=1e-9 * np.max(np.abs(fd))), name


def test_sensitivities_against_loop_closed_loop(bike):
    """Finite differences of ``loop.closed_loop``'s frequency response (the book's numeric loop)."""
    loop = pytest.importorskip("bikeid_core.models.loop")
    H_fw = printed.H_FW_EQ_3_1
    rm = rider.RiderModel(GAINS_32)
    free = FOUR_GAINS
    G, dG, _ = symbolic.closed_loop_sensitivities(bike, 3.2, rm, F, free=free, H_fw=H_fw)

    def G_loop(gains):
        sys = loop.closed_loop(bike, 3.2, rm.replace(gains=gains), H_fw)
        return np.array([sys(2j * np.pi * f)[1, 0] for f in F])

    np.testing.assert_allclose(G, G_loop(GAINS_32), rtol=1e-7)
    for j, name in enumerate(free):
        k0 = getattr(GAINS_32, name)
        h = 1e-4 * abs(k0)
        fd = (G_loop(GAINS_32.replace(**{name: k0 + h})) - G_loop(GAINS_32.replace(**{name: k0 - h}))) / (2 * h)
        np.testing.assert_allclose(dG[j], fd, rtol=1e-4), name


def test_normalized_is_gain_times_derivative(bike):
    G, dG, free = symbolic.closed_loop_sensitivities(bike, 3.2, GAINS_32, F)
    _, dGn, _ = symbolic.closed_loop_sensitivities(bike, 3.2, GAINS_32, F, normalized=True)
    k = np.array([getattr(GAINS_32, n) for n in free])
    np.testing.assert_allclose(dGn, dG * k[:, None])
    assert free == FOUR_GAINS


def test_derivation_and_evaluation_fast(bike):
    symbolic.derive_closed_loop.cache_clear()
    symbolic._closed_loop_parts.cache_clear()
    t0 = time.perf_counter()
    f = np.linspace(0.01, 20.0, 2**14)
    for g in (GAINS_32, GAINS_FULL):
        symbolic.closed_loop_sensitivities(bike, 3.2, g, f)
    assert time.perf_counter() - t0 < 10.0


def test_delay_response_pade_order2_is_eq_4_42():
    tau = 0.03
    s = 2j * np.pi * np.array([0.5, 3.0])
    z = -tau * s
    eq442 = (1 + z / 2 + z**2 / 12) / (1 - z / 2 + z**2 / 12)
    np.testing.assert_allclose(symbolic.delay_response(s, tau, "pade", 2), eq442)
    np.testing.assert_allclose(symbolic.delay_response(s, tau, "exact"), np.exp(-s * tau))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"f_hz": [0.0, 1.0]}, "f_hz"),
        ({"gains": np.ones(7)}, "gains"),
        ({"gains": {"k_roll": 1.0}}, "unknown gain"),
        ({"free": ("k_phi_x",)}, "free"),
        ({"output": "psi"}, "output"),
        ({"H_fw": (1.0,)}, "H_fw"),
        ({"gains": np.zeros(8)}, "all gains are zero"),
        ({"tau_d": -1.0, "delay": "pade"}, "tau_d"),
        ({"tau_d": 0.03, "delay": "pure"}, "delay"),
    ],
)
def test_bad_input(bike, kw, match):
    args = {"gains": GAINS_32, "f_hz": F}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        symbolic.closed_loop_sensitivities(bike, 3.2, **args)
