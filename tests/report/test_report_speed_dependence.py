"""Speed-dependence chapter on run 105's stand-in bicycle: the Kalman optimality of the published gains and
the FIR stage's bias on a noise-free run."""
import numpy as np
import pytest

from bikeid_core.data import published
from bikeid_core.design import validation
from bikeid_core.models import optimal
from bikeid_core.models.rider import FOUR_GAINS, GAIN_NAMES
from bikeid_core.thesis import printed


@pytest.fixture(scope="module")
def stand_in():
    from bikeid_core.data import loader, registry
    from bikeid_core.report import speed_dependence as rep

    if 105 not in registry.available_runs():
        pytest.skip("run 105 not in the data directory")
    return rep.stand_in(loader.load_run(105))


def test_kalman_optimality_only_at_highest_speed(stand_in):
    table = published.read_schwab2013()
    bike = stand_in["bike"]
    optimal_groups = set()
    for _, r in table.iterrows():
        g = {n: r[n] for n in FOUR_GAINS}
        K = optimal.pid_to_state_feedback(g, r["speed_m_s"], bike)
        if optimal.return_difference(bike, r["speed_m_s"], K)["optimal"]:
            optimal_groups.add(r["speed_group"])
    assert optimal_groups == {7.4}


def test_noise_free_bias_is_the_fir_stage(stand_in):
    """A noise-free synthetic run: the fit to the steer angle is exact, the fit to the FIR
    response (what the pipeline does) is biased by several percent (the chapter says so)."""
    from bikeid_core.data import preprocess
    from bikeid_core.ident import synthetic
    from bikeid_core.ident import fir, output_error
    from bikeid_core.ident.problem import FitProblem
    from bikeid_core.models import loop

    t = validation.truth_by_speed(published.read_schwab2013())[3.2]
    pre = preprocess.preprocess(synthetic.simulate_run(t["speed"], t["gains"], remnant_scale=0.0, seed=0))
    truth = np.array([t["gains"].get(g, 0.0) for g in GAIN_NAMES])
    idx = [GAIN_NAMES.index(g) for g in FOUR_GAINS]
    direct = output_error.fit_gains(FitProblem(stand_in["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, pre.w,
                                               pre.steer, pre.fs), truth, FOUR_GAINS)
    assert np.allclose(direct.gains[idx], truth[idx], rtol=1e-4)
    idf = fir.identify_run(pre)
    via_fir = output_error.fit_gains(FitProblem(stand_in["bike"], pre.mean_speed, printed.H_FW_EQ_3_1, idf.w,
                                                idf.steer_fir, idf.fs), truth, FOUR_GAINS)
    assert np.max(np.abs(via_fir.gains[idx] / truth[idx] - 1)) > 0.02

