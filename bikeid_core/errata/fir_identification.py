"""Errata of the thesis, chapter 4 (FIR identification): one registered check per erratum."""
from __future__ import annotations


import numpy as np

from bikeid_core import config
from bikeid_core.errata.registry import Evidence, erratum
import bikeid_core.errata._inputs as _inputs
from bikeid_core.data.preprocess import preprocess
from bikeid_core.design.reduced import reduced_models
from bikeid_core.ident import fir
from bikeid_core.ident import metrics
from bikeid_core.models import loop, whipple
from bikeid_core.thesis import printed



@erratum(id="sec-4-2-speed-3-1", location="§4-2 (first paragraph)", chapter="fir_identification",
         printed="forward velocities of v = 2.1, 3.1, 4.3 and 7.4 m/s",
         used="3.2 m/s (run 105, Table 3-2)", needs_data=True)
def _v_3_1():
    run = _inputs._run(105)
    v = float(run.mean_speed)
    return Evidence(abs(v - 3.2) < abs(v - 3.1),
                    f"the mean speed of run 105 is {v:.3f} m/s, which rounds to {v:.1f} m/s (Table 3-2 and the rest "
                    f"of the thesis: 3.2 m/s); |v - 3.1| = {abs(v - 3.1):.3f} > |v - 3.2| = {abs(v - 3.2):.3f}",
                    {"mean_speed": v})


@erratum(id="figs-4-2-to-4-5-roll-symbol", location="captions of Figs 4-2 to 4-5", chapter="fir_identification",
         printed="Impulse response model for the roll angle δ (top) and steering angle δ (bottom)",
         used="roll angle phi (top), steer angle delta (bottom)")
def _roll_angle_delta():
    m = reduced_models()[3.2]
    t, h = loop.impulse_response(loop.closed_loop(whipple.thesis_model(), m.v, m.rider, printed.H_FW_EQ_3_1),
                                 200.0, 4.0)
    pk = {name: float(h[np.abs(h[:, i, 0]).argmax(), i, 0]) for i, name in enumerate(("phi", "delta"))}
    nums = {"peak_model_rad_per_Ns": pk}
    text = (f"editorial: the top panel is the roll angle phi, a different signal from the steer angle delta "
            f"(3.2 m/s model impulse response peaks: phi {1e3 * pk['phi']:.2f}, delta {1e3 * pk['delta']:.2f} "
            "mrad/(N s))")
    try:
        from bikeid_core.data.preprocess import preprocess
        from bikeid_core.ident import fir

        rf = fir.identify_run(preprocess(_inputs._run(105)))
        g = rf.model.g if rf.model.g is not None else rf.model.g_raw
        nums["peak_fir_105"] = {"phi": float(np.abs(g[:, 0]).max()), "delta": float(np.abs(g[:, 1]).max())}
        text += (f"; run 105 FIR (output 0 = roll): |g_phi| peak {1e3 * nums['peak_fir_105']['phi']:.2f}, "
                 f"|g_delta| peak {1e3 * nums['peak_fir_105']['delta']:.2f} mrad/(N s)")
    except FileNotFoundError:
        if config.require_data():
            raise
        text += "; run 105 not available for the FIR peaks"
    return Evidence(True, text, nums)


@erratum(id="sec-4-2-1-noncausal-fir", location="section 4-2-1, eq 4-30 to 4-36", chapter="fir_identification",
         printed="causal FIR model, k = 1..m, m = 768 samples; no pre-processing mentioned",
         used="non-causal FIR, lags -256..768, divided by the sample period, window (0 at lags <= 0, taper "
              "448..704), causal part for simulation; truncation, output-mean and force-drift removal "
              "(RiderID prefilter.m, firestimation.m)", needs_data=True)
def _noncausal_fir():
    pre = preprocess(_inputs._run(105))
    res = fir.identify_run(pre)
    causal = fir.simulate_fir(fir.estimate_fir(pre.w, pre.y, pre.fs, lags=(0, 768)), pre.w)
    v_nc = np.array([res.vaf_roll, res.vaf_steer])
    v_c = np.asarray(metrics.vaf(pre.y, causal), dtype=float)
    neg = res.model.lags < 0
    share = float(np.sum(res.model.g_raw[neg, 1] ** 2) / np.sum(res.model.g_raw[:, 1] ** 2))
    return Evidence(bool(v_nc[1] >= v_c[1]),
                    f"run 105 VAF roll/steer: non-causal (lags {res.model.lags[0]}..{res.model.lags[-1]}) "
                    f"{v_nc[0]:.2f}/{v_nc[1]:.2f} %, causal-only estimate {v_c[0]:.2f}/{v_c[1]:.2f} %; the raw steer "
                    f"coefficients at negative lags carry {100 * share:.1f} % of their energy (closed-loop "
                    "correlation between w and the outputs), which a causal k = 1..m model cannot represent",
                    {"vaf_noncausal": v_nc, "vaf_causal": v_c, "negative_lag_energy_share_steer": share})


@erratum(id="sec-4-2-1-butterworth-order", location="section 4-2-1 (smoothing)", chapter="fir_identification",
         printed="low pass 8th order Butterworth filter with a cutoff frequency of 10 Hz",
         used="4th-order Butterworth (10 Hz) applied forward and backward (filtfilt): zero phase, 8th-order "
              "roll-off, -6 dB at 10 Hz")
def _butterworth_order():
    fs, lags = 200.0, np.arange(-2000, 2001)
    t = lags / fs
    gain = {}
    for f in (5.0, 8.97, 10.0, 20.0):
        x = np.cos(2 * np.pi * f * t)
        y = fir.smooth_and_window(x, lags, fs, cutoff_hz=fir.CUTOFF_HZ, apply_window=False)
        mid = slice(500, -500)
        gain[str(f)] = float(np.sqrt(np.mean(y[mid] ** 2) / np.mean(x[mid] ** 2)))
    return Evidence(abs(gain["10.0"] - 0.5) < 0.01,
                    f"the smoothing of fir.smooth_and_window (RiderID: butter(4) with filtfilt) has gain "
                    f"{gain['10.0']:.3f} (-6 dB) at 10 Hz, {gain['8.97']:.3f} at 8.97 Hz and {gain['20.0']:.4f} at "
                    "20 Hz: a zero-phase 4th-order filter applied twice, not an 8th-order Butterworth "
                    "(which would be -3 dB at 10 Hz)", {"gain": gain})


@erratum(id="sec-4-2-1-fir-length", location="§4-2-1 (after eq 4-36)", chapter="fir_identification",
         printed="m = 768 samples, which corresponds to finite response length of 3.84 seconds", used="as printed")
def _fir_length():
    m = fir.LAGS[1]
    T = m / 200.0
    return Evidence(abs(T - 3.84) > 0.005,
                    f"dismissed: the FIR models use {m} causal lags (fir.LAGS = {tuple(fir.LAGS)}), {m} / 200 Hz = "
                    f"{T:.2f} s", {"m": m, "length_s": T})
