"""ident.problem.problem_from_run on a loaded run, ident.analysis.identify_runs and covariance_fits."""
import numpy as np

from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import analysis, chain, fir, synthetic
from bikeid_core.ident.problem import problem_from_fir, problem_from_run
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES
from bikeid_core.unavailable import Unavailable

TRUE = {"k_phi_p": 10.0, "k_phi_d": 25.0, "k_delta_i": 10.0, "k_delta_d": -6.0}   # stable at 3 m/s


def _run():
    return synthetic.simulate_run(3.0, TRUE, bicycle="benchmark", remnant_scale=0.5, duration=20.0, seed=3)


def test_problem_from_run_is_the_three_steps_on_a_loaded_run():
    run = _run()
    pre = preprocess(run)
    ref = problem_from_fir(fir.identify_run(pre), run.parameters, speed=pre.mean_speed, delay="pade")
    p = problem_from_run(run, delay="pade")
    assert p.v == ref.v and p.fs == ref.fs and p.delay == ref.delay == "pade"
    np.testing.assert_array_equal(p.w, ref.w)
    np.testing.assert_array_equal(p.target, ref.target)


def test_identify_runs_is_identify_reduced_of_each_run():
    run = _run()
    got = analysis.identify_runs({7: run}, seeds=(0,))
    seq, selected = chain.identify_reduced(problem_from_run(run), seeds=(0,), method="two-stage")
    assert list(got) == [7] and got[7][1] == selected
    np.testing.assert_array_equal(got[7][0][selected].gains, seq[selected].gains)


def test_covariance_fits_skips_a_missing_run_105():
    c = analysis.covariance_fits(Unavailable([105]), seeds=(0,), n_candidates=200)
    assert list(c["fits"]) == list(c["problems"]) == [analysis.SIMULATED]
    fit = c["fits"][analysis.SIMULATED]
    assert fit.free == FOUR_GAINS and fit.stable and fit.vaf_fir > 90.0


def test_identify_selected_is_the_selected_step_of_the_reduction():
    p = synthetic_problem(KNOWN_TRUTH_GAINS, w=hann_pulses(600, starts=(10,)))
    s = analysis.identify_selected(p)
    seq, sel = chain.identify_reduced(p, method="two-stage")
    assert s["free"] == list(seq[sel].free) and s["speed"] == p.v and s["vaf"] == seq[sel].vaf_fir
    assert s["gains"] == {n: seq[sel].gains[GAIN_NAMES.index(n)] for n in seq[sel].free}
