"""The one identification chain: best of seeded starts, the delay cascade, the reductions, any method."""
import numpy as np
import pytest

from bikeid_core.ident import chain, methods, reduction
from bikeid_core.ident.synthetic import KNOWN_TRUTH_GAINS, hann_pulses, synthetic_problem
from bikeid_core.models.rider import FOUR_GAINS



@pytest.fixture(scope="module")
def problem():
    return synthetic_problem(KNOWN_TRUTH_GAINS, noise="white", noise_level=0.02, noise_seed=3,
                             w=hann_pulses(1600, starts=(10, 500, 1000)))


def test_best_of_starts_keeps_the_best_stable_fit(problem):
    best, fits = chain.best_of_starts(problem, (0, 1), FOUR_GAINS, n_candidates=1000, n_evaluate=10)
    assert len(fits) == 2 and best.cost == min(f.cost for f in fits if f.stable)
    assert best.free == FOUR_GAINS


def test_delay_cascade_starts_each_model_from_the_previous(problem):
    first = methods.TWO_STAGE.fit_gains(problem, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    cascade = chain.delay_cascade(problem, first, "exact", seeds=(0,))
    assert list(cascade) == ["none", "pade", "exact"]
    for d, (p, fit) in cascade.items():
        assert p.delay == d == fit.delay and fit.free == FOUR_GAINS and fit.stable


def test_fit_chain_reduces_every_model_and_matches_its_parts(problem):
    c = chain.fit_chain(problem, seeds=(0,), free=FOUR_GAINS, delay="pade", reduce="all", orthogonal=True)
    assert set(c.sequences) == {"none", "pade"} and c.delay == "pade" and c.problem.delay == "pade"
    assert c.sequences["none"][0] is c.fits["none"]
    assert c.selected["none"] == reduction.select_step(c.sequences["none"])
    assert c.chosen is c.sequences["pade"][c.selected["pade"]]
    assert c.orthogonal[0]["n_params"] == 4


def test_identify_reduced_is_the_chain(problem):
    seq, sel = chain.identify_reduced(problem, seeds=(0,))
    c = chain.fit_chain(problem, seeds=(0,), reduce="final")
    assert len(seq[0].free) == 8 and sel == c.selected["none"]
    assert [s.free for s in seq] == [s.free for s in c.sequences["none"]]
    np.testing.assert_array_equal(seq[sel].gains, c.chosen.gains)


def test_fit_chain_refuses_a_delayed_problem_and_bad_choices(problem):
    with pytest.raises(ValueError, match="delay-free"):
        chain.fit_chain(problem.with_(delay="pade"))
    with pytest.raises(ValueError, match="reduce"):
        chain.fit_chain(problem, reduce="some")
    with pytest.raises(ValueError, match="method"):
        chain.fit_chain(problem, method="one-stage")
    with pytest.raises(ValueError, match="orthogonal"):
        chain.fit_chain(problem, seeds=(0,), free=FOUR_GAINS, reduce=None, orthogonal=True)


def test_methods_expose_the_chain_interface():
    assert set(methods.METHODS) == {"direct", "two-stage", "whittle"}
    for name in methods.METHODS:
        m = methods.get_method(name)
        for attr in ("initial_gains", "fit_gains", "loop_poles"):
            assert callable(getattr(m.module, attr)), (name, attr)
    assert methods.get_method(methods.DIRECT) is methods.DIRECT
    # only the Whittle method has a prefit (the direct method's starts) and refines its criterion
    assert methods.WHITTLE.module.PREFIT_METHOD == "direct"
    assert methods.DIRECT.refine("p", None) == "p" and methods.TWO_STAGE.prefit("p") is None


def test_warm_start_falls_back_to_seeded_starts(problem):
    good = methods.TWO_STAGE.fit_gains(problem, KNOWN_TRUTH_GAINS, FOUR_GAINS)
    # kept: a stable warm start is the fit from the other optimum
    kept = chain.warm_start(problem.with_(hold="zoh"), good, seeds=(0,))
    np.testing.assert_array_equal(kept.gains, methods.TWO_STAGE.fit_gains(problem.with_(hold="zoh"), good.gains,
                                                                           FOUR_GAINS).gains)
    # fallback: these delay-free gains destabilise the loop with a 30 ms Pade delay
    p_pade = problem.with_(delay="pade")
    with pytest.raises(ValueError, match="unstable"):
        methods.TWO_STAGE.fit_gains(p_pade, good.gains, FOUR_GAINS)
    fallback = chain.warm_start(p_pade, good, seeds=(0,))
    ref, _ = chain.best_of_starts(p_pade, (0,), FOUR_GAINS)
    assert fallback.stable and fallback.free == FOUR_GAINS and fallback.delay == "pade"
    np.testing.assert_array_equal(fallback.gains, ref.gains)
