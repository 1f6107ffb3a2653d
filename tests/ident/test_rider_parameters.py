"""The rider's neuromuscular frequency and delay fitted with the gains (ident.rider_parameters)."""
import time

import numpy as np
import pytest

from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import direct, pipeline, rider_parameters, synthetic
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES, OMEGA_C

#: Mismatched truths like run 105 (design.adequacy.matched_truth: run 105's direct fit continued
#: to the truth's rider parameters), rounded: (f_c Hz or None, exact delay s or None, gains).
TRUTHS = [
    (1.7, None, (32.078, 32.352, 73.92, -4.277)),
    (2.8, None, (31.628, 30.537, 88.05, -2.289)),
    (None, 0.03, (22.473, 28.222, 62.463, -3.57)),
    (None, 0.045, (11.529, 24.496, 39.215, -3.65)),
]
SPEED, DURATION = 3.172, 40.0


def _run(f_c, tau_d, gains):
    return synthetic.simulate_run(SPEED, dict(zip(FOUR_GAINS, gains)), remnant_scale=0.0, seed=3,
                                  duration=DURATION, f_c=f_c, delay="none" if tau_d is None else "exact",
                                  tau_d=tau_d)


def test_split_refuses_unknown_and_repeated_names():
    assert rider_parameters.split(("tau_d", "k_phi_p")) == (("k_phi_p",), ("tau_d",))
    with pytest.raises(ValueError, match="given twice"):
        rider_parameters.split(("k_phi_p", "k_phi_p"))
    with pytest.raises(ValueError, match="unknown"):
        rider_parameters.split(("k_phi_p", "zeta_nm"))


@pytest.mark.parametrize("f_c,tau_d,gains", TRUTHS)
def test_mismatched_truth_recovered_noise_free_within_1_percent(f_c, tau_d, gains):
    """f_c and tau_d free (tau_d with a Pade delay) recover a truth simulated with another f_c or an
    exact (whole-sample) delay, from the biased four-gain fit, within 1 % (tau_d within 1 % of the
    truth, or below 1 ms when there is none)."""
    run = _run(f_c, tau_d, gains)
    pre = preprocess(run)
    p = direct.problem_from_preprocessed(pre, run.parameters, speed=pre.mean_speed)
    g_true = np.zeros(8)
    g_true[[GAIN_NAMES.index(n) for n in FOUR_GAINS]] = gains
    four = direct.fit_gains(p, g_true, FOUR_GAINS)       # the four-gain model: biased
    bias4 = np.abs(four.theta / np.asarray(gains) - 1).max()
    ext = rider_parameters.fit(p, four.gains, FOUR_GAINS, ("f_c", "tau_d"))
    v = ext.values
    assert np.abs(np.array([v[n] for n in FOUR_GAINS]) / np.asarray(gains) - 1).max() < 0.01
    assert v["f_c"] == pytest.approx(f_c or OMEGA_C / (2 * np.pi), rel=0.01)
    if tau_d is None:
        assert v["tau_d"] < 1e-3
    else:
        assert v["tau_d"] == pytest.approx(tau_d, rel=0.01)
    assert bias4 > 0.05          # what the four-gain model gets wrong


def test_identify_with_f_c_and_tau_d_free_records_them():
    f_c, tau_d, gains = TRUTHS[3]
    run = _run(f_c, tau_d, gains)
    t = time.perf_counter()
    four = pipeline.identify(run, model=FOUR_GAINS, n_boot=0, keep_traces=False, adequacy_checks=False)
    t4 = time.perf_counter() - t
    t = time.perf_counter()
    res = pipeline.identify(run, model=FOUR_GAINS + ("f_c", "tau_d"), n_boot=0, keep_traces=False,
                            adequacy_checks=False)
    t6 = time.perf_counter() - t
    assert res.free == FOUR_GAINS + ("f_c", "tau_d")
    assert res.gains["tau_d"] == pytest.approx(tau_d, rel=0.01)
    assert set(res.ci95) == set(res.free)
    lo, hi = res.ci95["tau_d"]
    assert lo < res.gains["tau_d"] < hi
    d = res.to_dict()
    assert d["settings"]["delay"] == "pade" and d["settings"]["free_rider_parameters"] == ["f_c", "tau_d"]
    assert d["settings"]["tau_d"] == pytest.approx(res.gains["tau_d"])
    assert t6 < 2.5 * t4 + 5.0    # the budget is 2x (measured 1.5x: 27.1 s against 18.1 s); slack for a loaded machine
    with pytest.raises(ValueError, match="need method 'direct'"):
        pipeline.identify(run, method="two-stage", model=FOUR_GAINS + ("f_c",), n_boot=0)
    assert four.free == FOUR_GAINS
