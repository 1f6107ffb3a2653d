"""Checks of results/fir_identification.json written by notebooks/03_fir_identification.md."""
import numpy as np
import pytest

from bikeid_core import config
from bikeid_core.data.loader import load_run
from bikeid_core.data.preprocess import preprocess
from bikeid_core.ident import fir
from bikeid_core.ident import metrics
from bikeid_core.models.rider import FOUR_GAINS


def test_known_truth_recovery(chapter_results):
    r = chapter_results("fir_identification")
    err = r["known_truth"]["rel_error_smoothed_percent"]
    assert err["noise-free_roll"] < 3.0 and err["noise-free_steer"] < 3.0
    assert err["noisy_roll"] < 20.0 and err["noisy_steer"] < 20.0
    assert min(r["known_truth"]["vaf_percent"][k] for k in ("noise-free_roll", "noise-free_steer")) > 99.0


def test_fast_equals_dense(chapter_results):
    r = chapter_results("fir_identification")
    assert r["rel_diff_to_dense"]["exact"] <= 1e-8


def test_errata_structure(chapter_results):
    r = chapter_results("fir_identification")
    ids = {e["id"] for e in r["errata"]}
    assert {"sec-4-2-1-butterworth-order", "figs-4-2-to-4-5-roll-symbol"} <= ids
    for e in r["errata"]:
        assert set(e) == {"id", "location", "printed", "used", "confirmed", "status", "evidence", "numbers",
                          "chapter"}
        assert e["chapter"] == "fir_identification"


def _run105(r):
    if "105" not in r:
        pytest.skip("run 105 was not available when the notebook ran")
    return r["105"]


def test_run105_fields(chapter_results):
    r = _run105(chapter_results("fir_identification"))
    assert r["lags"] == [-256, 768] and r["fs"] == 200.0 and r["n_samples"] == 11747
    assert r["causal_lags"] == [0, 768]
    g_roll, g_steer = np.array(r["g_roll"]), np.array(r["g_steer"])
    assert g_roll.shape == g_steer.shape == (769,)
    assert g_roll[0] == 0.0 and g_steer[0] == 0.0          # window is 0 at lag 0
    assert np.all(g_steer[704:] == 0.0)                   # and beyond lag 704
    assert 0.0 < r["vaf_steer"] < 100.0 and 0.0 < r["vaf_roll"] < 100.0
    # the FIR model explains most of the force-related response: well above chance
    assert r["vaf_steer"] > 50.0 and r["vaf_roll"] > 50.0
    # steer response: first lobe positive (force to the left gives a negative first
    # steer peak, as in Fig 4-16), about 0.3-0.45 s after the pulse
    lob = fir.lobes(g_steer, np.arange(769), 200.0)
    assert lob[0][1] > 0 and 0.25 < lob[0][0] < 0.5


def test_run105_vaf_recomputed_from_stored_coefficients(chapter_results):
    """The stored g and VAF agree with a fresh simulation on the measured data."""
    r = _run105(chapter_results("fir_identification"))
    try:
        pre = preprocess(load_run(105))
    except FileNotFoundError:
        if config.require_data():
            raise
        pytest.skip("run 105 not available here")
    g = np.column_stack([r["g_roll"], r["g_steer"]])
    model = fir.FIRModel(lags=np.arange(0, 769), fs=200.0, g_raw=g)
    y_hat = fir.simulate_fir(model, pre.w, smoothed=False)
    v = metrics.vaf(pre.y, y_hat)
    assert v[0] == pytest.approx(r["vaf_roll"], abs=1e-8)
    assert v[1] == pytest.approx(r["vaf_steer"], abs=1e-8)


def test_window_trade(chapter_results):
    """The FIR window study: the thesis's window biases the slow loop (2.2 m/s) without noise,
    the window that follows the loop's decay removes most of it; the fast loop (7.4 m/s) is
    unbiased at every window."""
    r = chapter_results("fir_identification")
    if "by_speed" not in r.get("window_trade", {}):
        pytest.skip("run 105 was not available when the notebook ran")
    slow, fast = r["window_trade"]["by_speed"]["2.2"], r["window_trade"]["by_speed"]["7.4"]
    assert slow["true_decay_s"] > 10.0 and slow["true_energy_beyond_thesis"] > 0.1
    nf = {w: abs(e["k_delta_i"]["bias_noise_free_pct"]) for w, e in slow["windows"].items()}
    assert nf["thesis"] > 20.0 and nf["auto"] < 0.2 * nf["thesis"]
    assert slow["windows"]["auto"]["length_s"] > 10.0
    assert all(abs(e[g]["bias_noise_free_pct"]) < 1.0 for e in fast["windows"].values()
               for g in FOUR_GAINS)
    assert r["window_trade"]["settings"]["start"] == "true gains"
