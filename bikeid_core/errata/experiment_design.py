"""Errata of the thesis, chapter 5 (experiment design): one registered check per erratum."""
from __future__ import annotations

import math

import numpy as np

from bikeid_core.thesis import printed
from bikeid_core.errata.registry import Evidence, erratum
import bikeid_core.errata._inputs as _inputs
from bikeid_core.design import fisher, signals, simulation
from bikeid_core.design.fisher import design_information, sem
from bikeid_core.design.noise import white_noise_model
from bikeid_core.design.reduced import published_gains, reduced_models
from bikeid_core.design.simulation import monte_carlo
from bikeid_core.models.whipple import thesis_model



@erratum(id="eq-5-6-N-T-fs", location="eq 5-6", chapter="experiment_design",
         printed="N = T/F_s", used="N = T f_s")
def _eq_5_6():
    ms = _inputs._multisine()
    return Evidence(abs(ms.T * ms.fs - ms.N) < 1e-9 and abs(ms.T / ms.fs - ms.N) > 1,
                    f"the book's multisine has N = {ms.N} samples, T = {ms.T:g} s, f_s = {ms.fs:g} Hz: "
                    f"T f_s = {ms.T * ms.fs:g}, while the printed T/f_s = {ms.T / ms.fs:.4f}",
                    {"N": ms.N, "T": ms.T, "fs": ms.fs, "T_times_fs": ms.T * ms.fs, "T_over_fs": ms.T / ms.fs})


@erratum(id="sec-5-9-delta-t", location="§5-9 and §8-1-4", chapter="experiment_design",
         printed="200 Hz, which corresponds to a time resolution of Delta T = 0.05 s; T = N Delta T = 163.84 s",
         used="Delta T = 1/f_s = 0.005 s")
def _delta_t():
    ms = _inputs._multisine()
    dt = 1.0 / ms.fs
    dt_pr, T_pr = printed.SETTINGS_5_9["dt"], printed.SETTINGS_5_9["T"]
    return Evidence(abs(dt - dt_pr) > 1e-9 and abs(ms.N * dt - T_pr) < 1e-9,
                    f"1/f_s = {dt:g} s; N Delta T = {ms.N * dt:.2f} s with {dt:g} s (the printed {T_pr} s), "
                    f"but {ms.N * dt_pr:.1f} s with the printed {dt_pr} s", {"dt_from_fs_s": dt,
                                                                             "T_with_printed_dt": ms.N * dt_pr,
                                                                             "T_with_1_over_fs": ms.N * dt})


@erratum(id="eq-5-10-frequencies", location="eq 5-10", chapter="experiment_design",
         printed="f_w = [0.020, 0.061, ..., 0.395] Hz",
         used="ten lines between 0.2 and 4 Hz (printed values x 10); book: signals.design_multisine")
def _eq_5_10():
    _EQ_5_10_PRINTED = printed.EQ_5_10  # Hz, as printed

    ms = _inputs._multisine()
    below = int(np.sum(_EQ_5_10_PRINTED < 0.2))
    scaled = 10 * _EQ_5_10_PRINTED
    even = np.linspace(scaled[0], scaled[-1], 10)
    in_band = bool(np.all((scaled >= 0.2 - 1e-9) & (scaled <= 4.0)))
    return Evidence(below > 0 and in_band and np.max(np.abs(scaled - even)) < 0.01,
                    f"{below} of the 10 printed frequencies lie below the 0.2 Hz band edge of eq 5-9 and all below "
                    f"0.4 Hz; ten times the printed values are equally spaced from {scaled[0]:.2f} to "
                    f"{scaled[-1]:.2f} Hz, inside the band (max deviation from equal spacing {np.max(np.abs(scaled - even)):.3f} Hz); the book's lines "
                    f"are {ms.frequencies_hz[0]:.3f} to {ms.frequencies_hz[-1]:.3f} Hz",
                    {"printed_hz": _EQ_5_10_PRINTED, "printed_times_10_hz": scaled,
                     "book_hz": ms.frequencies_hz, "n_below_band": below})


@erratum(id="sec-5-5-4-torque-unit", location="§5-5-4 (input power)", chapter="experiment_design",
         printed="the maximum input torque is set to 40N/m which corresponds roughly to a mass of 4kg with a "
                 "lever arm of 1m", used="40 N m")
def _torque_unit():
    ms = _inputs._multisine()
    mgl = 4.0 * 9.81 * 1.0
    return Evidence(abs(mgl - 40.0) / 40.0 < 0.05,
                    f"4 kg x 9.81 m/s^2 x 1 m = {mgl:.2f} N m (a torque, N m, not a stiffness N/m); the book's "
                    f"multisine has max |w| = {np.abs(ms.w).max():.2f} N m",
                    {"m_g_l": mgl, "max_abs_w": float(np.abs(ms.w).max())})


def _table_5_2_rel():
    t = printed.TABLE_5_2[105]
    rel = {k: (t["true"][k] - t["estimated"][k]) / t["true"][k] for k in t["true"]}
    return t, rel


@erratum(id="table-5-2-caption", location="Table 5-2 caption", chapter="experiment_design",
         printed="The maximum error for this simulation experiment is around 10%",
         used="the maximum relative error in the table is 2.85 %")
def _table_5_2_caption():
    t, rel = _table_5_2_rel()
    col_ok = all(abs(rel[k] - t["relative_error"][k]) < 0.5e-4 + 1e-12 for k in rel)
    mx = max(abs(r) for r in rel.values())
    return Evidence(mx < 0.05 and col_ok,
                    f"recomputed (theta_0 - theta_hat)/theta_0 from the printed columns: "
                    + ", ".join(f"{k} {100 * r:.3f} %" for k, r in rel.items())
                    + f"; they match the printed column (to its 4 decimals: {col_ok}) and the largest is "
                      f"{100 * mx:.2f} %, not around 10 %",
                    {"relative_error": rel, "max_abs": mx, "printed_column_reproduced": col_ok})


@erratum(id="sec-5-8-accuracy-range", location="§5-8 (text after Table 5-2)", chapter="experiment_design",
         printed="the true parameters are estimated with 0.6 to 2.8 % accuracy",
         used="0.06 to 2.85 % (Table 5-2)")
def _accuracy_range():
    t, rel = _table_5_2_rel()
    lo, hi = min(abs(r) for r in rel.values()), max(abs(r) for r in rel.values())
    return Evidence(abs(100 * lo - 0.6) > 0.1,
                    f"the relative errors of Table 5-2 range from {100 * lo:.3f} % (k_delta_d) to {100 * hi:.2f} %; "
                    "the lower end is 0.06 %, not 0.6 %", {"min_percent": 100 * lo, "max_percent": 100 * hi})


@erratum(id="table-5-1-caption", location="Table 5-1 caption", chapter="experiment_design",
         printed="the actual SEM can be calculated according to sigma_k = sigma_bar_k",
         used="sigma_k = sigma_bar_k |k|")
def _table_5_1_caption():
    gains = published_gains(105)
    F = np.diag([4.0, 1.0])
    theta = np.array([gains["k_phi_p"], gains["k_phi_d"]])
    r = sem(F, theta=theta)
    k = gains["k_phi_p"]
    s_bar = printed.TABLE_5_1[105]["k_phi_p"]
    ok = bool(np.allclose(r["sem"], r["sem_normalized"] * np.abs(theta)))
    return Evidence(ok, f"design.sem normalises as sigma_bar = sigma/|theta| (check: {ok}), so sigma_k = "
                        f"sigma_bar_k |k|; for k_phi_p at 3.2 m/s: {s_bar:.2e} x {k} = {s_bar * k:.2e} N m/rad, "
                        f"not {s_bar:.2e}", {"sigma_k_phi_p_3_2": s_bar * k})


@erratum(id="sec-5-8-angles", location="§5-8 (simulation)", chapter="experiment_design",
         printed="maximum roll angle around 0.05 rad, which corresponds to 3 degrees; steering angle 0.2 rad, "
                 "roughly 10 degrees", used="as printed")
def _angles():
    phi, delta = printed.MAX_ANGLES_5_8["phi"], printed.MAX_ANGLES_5_8["delta"]
    d_phi, d_delta = math.degrees(phi), math.degrees(delta)
    return Evidence(abs(d_phi - 3) > 0.5 or abs(d_delta - 10) > 2,
                    f"dismissed: {phi} rad = {d_phi:.2f} deg and {delta} rad = {d_delta:.2f} deg, consistent with "
                    "'3 degrees' and 'roughly 10 degrees'", {"phi_deg": d_phi, "delta_deg": d_delta})


@erratum(id="sec-5-7-sem-percent", location="§5-7 (expected parameter accuracy)", chapter="experiment_design",
         printed="normalized SEM values around 1e-5, which corresponds to an accuracy of 0.001%",
         used="as printed (but Table 5-1 spans 6.6e-6 to 1.8e-4)")
def _sem_percent():
    vals = [x for row in printed.TABLE_5_1.values() for x in row.values()]
    pct = 1e-5 * 100
    return Evidence(abs(pct - 0.001) > 1e-12,
                    f"dismissed: 1e-5 = {pct:.3g} %; the printed values span {min(vals):.2e} to {max(vals):.2e} "
                    "(0.0007 to 0.018 %), 'around an order of 1e-5' only loosely",
                    {"percent_of_1e-5": pct, "table_5_1_min": min(vals), "table_5_1_max": max(vals)})


@erratum(id="eq-5-3-weight", location="eq 5-3", chapter="experiment_design",
         printed="weight Phi_u / Phi_v", used="weight Phi_w / Phi_v (the external input, as in eq 5-5)")
def _eq_5_3():
    ms = _inputs._multisine()
    amps = 2 * np.abs(np.fft.rfft(ms.w)[ms.lines]) / ms.N
    return Evidence(True, "editorial: u is the rider's output (Fig 5-1), not the designed input; the indirect "
                          f"approach weights each line with the spectrum of the perturbation w (here {ms.lines.size} "
                          f"sines of amplitude {amps.mean():.2f} N m), as eq 5-5 does",
                    {"n_lines": int(ms.lines.size), "line_amplitude_N_m": float(amps.mean())})


def _chapter5_model():
    """Thesis bicycle, the published 3.2 m/s reduced model and a white remnant (1 mrad rms)."""

    return thesis_model(), reduced_models()[3.2], white_noise_model(1e-3, 1e-3)


@erratum(id="eq-5-2-single-period", location="eq 5-2 (with section 5-8)", chapter="experiment_design",
         printed="Phi_v = Phi_y - |G_hat|^2 Phi_w at the excited frequencies",
         used="noise power from the non-excited lines next to each excited line (Phi_v = Phi_y where W_k = 0)")
def _eq_5_2():
    bike, m, noise = _chapter5_model()
    ms = _inputs._multisine()
    G_lines, _ = fisher.line_sensitivities(bike, m, ms.frequencies_hz, output="delta")
    Y, _ = simulation.simulate_periodic(np.atleast_2d(G_lines), ms, noise, rng=np.random.default_rng(52),
                                    time_domain=False)
    W = np.fft.rfft(ms.w)
    G_hat = simulation.estimate_frf(Y[0], W, ms.lines)
    Phi_y = np.abs(Y[0, ms.lines]) ** 2 / ms.N
    eq52 = Phi_y - np.abs(G_hat) ** 2 * np.abs(W[ms.lines]) ** 2 / ms.N
    rel = float(np.max(np.abs(eq52)) / np.max(Phi_y))
    return Evidence(rel < 1e-10,
                    f"one simulated period (seed 52, white 1 mrad remnant): with G_hat = Y/W eq 5-2 at the excited "
                    f"lines is {rel:.1e} of Phi_y, i.e. zero, so the noise must come from the non-excited lines",
                    {"eq_5_2_relative": rel})


@erratum(id="eq-5-5-normalisation", location="eq 5-5 (and sections 5-7, 5-8)", chapter="experiment_design",
         printed="cov theta = (1/N) [sum_{k=1}^N G_theta^T (Phi_w/Phi_v) G_theta]^-1",
         used="cov theta = [sum_{k=1}^N G_theta^H (Phi_w/Phi_v) G_theta]^-1 with Phi^N = |X_k|^2/N "
              "(equivalently 2 sum_excited Re(G_theta^H G_theta) |W_k|^2/E|V_k|^2)")
def _eq_5_5():
    bike, m, noise = _chapter5_model()
    ms = _inputs._multisine()
    mc = monte_carlo(bike, m, ms, noise, n_runs=200, master_seed=5)
    r_ok = mc["std"] / mc["predicted_sem"]
    r_pr = mc["std"] / mc["predicted_sem_thesis"]
    sq = math.sqrt(ms.N)
    return Evidence(bool(np.all(np.abs(r_ok - 1) < 0.3) and np.all(np.abs(r_pr / sq - 1) < 0.3)),
                    f"Monte Carlo (200 runs, master seed 5, published 3.2 m/s gains, white remnant): std / SEM = "
                    f"{r_ok.min():.2f}-{r_ok.max():.2f} with the corrected form and {r_pr.min():.0f}-{r_pr.max():.0f} "
                    f"with the printed 1/N (sqrt(N) = {sq:.0f})",
                    {"std_over_sem": r_ok, "std_over_sem_printed": r_pr, "sqrt_N": sq})


@erratum(id="sec-5-7-offdiagonal", location="section 5-7", chapter="experiment_design",
         printed="the SEM omits the off-diagonal terms of the covariance and therefore underestimates",
         used="sqrt(diag(F^-1)) is the marginal standard error and includes the correlations")
def _offdiagonal():
    bike, m, noise = _chapter5_model()
    info = design_information(bike, m, _inputs._multisine(), noise)
    a, b = info["sem_normalized_conditional"], info["sem_normalized"]
    return Evidence(bool(np.all(a <= b)),
                    "1/sqrt(F_ii) (correlations ignored) is smaller than sqrt((F^-1)_ii) for every gain of the "
                    "3.2 m/s model: " + ", ".join(f"{x:.2e} < {y:.2e}" for x, y in zip(a, b))
                    + "; the diagonal of the inverse already contains the off-diagonal information",
                    {"conditional": a, "marginal": b})


_TABLE_B_1_PRINTED = {k: (d["spectral_density"], d["crest_factor"]) for k, d in printed.TABLE_B_1.items()}


@erratum(id="app-b-sampling-rate", location="Appendix B, Table B-1", chapter="input_signals",
         printed="spectral densities 1.0145, 2.4912, 2.5000, 2.5000 (no sampling rate given)",
         used="the signals of Appendix B were evidently generated at f_s = 20 Hz (Delta T = 0.05 s) with a 0-4 Hz band")
def _app_b_fs():
    tb20 = signals.table_b_1(fs=20.0, N=2**15, f_band=(0.01, 4.0))
    S20 = {k: tb20["properties"][k]["spectral_density"] for k in _TABLE_B_1_PRINTED}
    dev = max(abs(S20[k] - v[0]) / v[0] for k, v in _TABLE_B_1_PRINTED.items())
    return Evidence(dev < 0.02,
                    "unit-rms signals at f_s = 20 Hz, 0.01-4 Hz: S = " + ", ".join(f"{x:.4f}" for x in S20.values())
                    + f" (within {100 * dev:.1f} % of the printed values); at the 200 Hz of chapter 5, S = f_s / "
                      "(2 bandwidth) would be about 26",
                    {"S_20Hz": S20, "max_rel_dev": dev, "S_200Hz_band": 200.0 / (2 * 3.8)})


@erratum(id="app-b-6-predictable", location="Appendix B-6", chapter="input_signals",
         printed="The multisine offers the best results, but is predictable",
         used="the swept sine offers the lowest crest factor but is predictable (Table B-1's 'Predictable: yes' column)")
def _app_b_6():
    ms = _inputs._multisine()
    cf_sweep = signals.crest_factor(signals.swept_sine(ms.t, 0.2, 4.0))
    lowest = min(_TABLE_B_1_PRINTED, key=lambda k: _TABLE_B_1_PRINTED[k][1])
    return Evidence(lowest == "swept sine",
                    f"the lowest printed crest factor of Table B-1 is that of the {lowest} "
                    f"({_TABLE_B_1_PRINTED[lowest][1]}; ours {cf_sweep:.3f}), the only signal listed as predictable; "
                    f"the crested multisine has {_TABLE_B_1_PRINTED['crested multisine'][1]} and is not predictable",
                    {"crest_swept_ours": cf_sweep, "lowest_printed": lowest})


@erratum(id="sec-5-4-nyquist-rule", location="§5-4 (measurement settings)", chapter="experiment_design",
         printed="the Nyquist frequency should be 10 times the fastest dynamics (about 3 Hz), so f_s >= 60 Hz; "
                 "f_s = 200 Hz is chosen", used="as printed")
def _nyquist():
    ms = _inputs._multisine()
    f_n = ms.fs / 2
    return Evidence(not (2 * 10 * 3.0 == 60.0 and f_n >= 30.0),
                    f"dismissed: 10 x 3 Hz = 30 Hz Nyquist needs f_s = 2 x 30 = {2 * 10 * 3.0:g} Hz; the book's "
                    f"f_s = {ms.fs:g} Hz gives f_n = {f_n:g} Hz", {"fs_min": 60.0, "f_n": f_n})


@erratum(id="fig-5-5-caption-u", location="Fig 5-5 caption", chapter="experiment_design",
         printed="Auto spectral density of the input signal Phi_u ... the maximum output amplitude in the time "
                 "domain of u(t) is minimized", used="Phi_w and w(t): the designed perturbation")
def _fig_5_5():
    ms = _inputs._multisine()
    return Evidence(True, "editorial: in chapter 5 u is the rider's output (Fig 5-1); the crested signal is w, here "
                          f"with crest factor {signals.crest_factor(ms.w):.3f} and max |w| = {np.abs(ms.w).max():.1f} "
                          "N m (Fig 5-6 calls it w)", {"crest_factor_w": float(signals.crest_factor(ms.w))})
