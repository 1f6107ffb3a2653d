"""Every value the thesis prints that the book compares with: one module, one key scheme.

de Lange (2011), *Rider control identification in bicycling -- a preliminary analysis*, MSc
thesis, TU Delft. Each constant names its location in the thesis (section, equation, table or
figure). These are **reference values**: the science computes its own numbers and the report
layer (:mod:`bikeid_core.report`) and the errata (:mod:`bikeid_core.errata`) set them
side by side. Nothing in the package computes *from* these values except where the thesis's
own printed input is the model input (for example the printed matrices of section 3-1-2 as an
alternative bicycle, or the printed ``H_fw`` of eq 3-1); that use is stated where it happens.

Key scheme: the thesis's measured experiments are keyed by their **run id** (``int``):
:data:`SPEED` gives each run's speed (m/s). Nothing here imports from the package, so every
layer may read it.

Examples
--------
>>> SPEED[105]
3.2
>>> TABLE_4_1[105]["tau0"][0][0]["k_phi_p"]
81.41
"""
from __future__ import annotations

import numpy as np

# ============================================================ experiments (key scheme)
#: Run id -> speed (m/s) of the thesis's three identified runs (Table 4-1, Table 4-2).
SPEED = {105: 3.2, 282: 4.3, 285: 7.4}

# ============================================================ chapter 2: system description
#: Section 3-1-2: the Davis bicycle+rider matrices as printed (M in kg m^2, C1 in kg m^2/s per
#: m/s, K0 in kg m^2/s^2, K2 in kg m^2/s^2 per (m/s)^2), state order [phi, delta].
MATRICES_3_1_2 = {
    "M": np.array([[131.5085, 2.6812], [2.6812, 0.2495]]),
    "C1": np.array([[0.0, 42.748], [-0.31806, 1.6022]]),
    "K0": np.array([[-116.19, -2.7633], [-2.7633, -0.94874]]),
    "K2": np.array([[0.0, 102.02], [0.0, 2.5001]]),
}
for _m in MATRICES_3_1_2.values():
    _m.setflags(write=False)

#: Eq 3-1: lateral pull force to generalized forces, [T_phi, T_delta] per N (m).
H_FW_EQ_3_1 = np.array([0.91, 0.014408])
H_FW_EQ_3_1.setflags(write=False)

#: Below eq 2-17: the neuromuscular cut-off frequency f_c (Hz) and damping ratio zeta as
#: printed (omega_c = 2 pi f_c; the printed zeta is an erratum, see ``eq-2-17-zeta``).
NEUROMUSCULAR_EQ_2_17 = {"f_c": 2.17, "zeta": float(np.sqrt(2.0))}

#: Below eq 2-18: the transport delay tau_d (s) as printed.
TAU_D_EQ_2_18 = 0.03

# (section kept apart for chapter 2 additions)


# ============================================================ chapter 3: experimental data
#: Thesis Table 3-2, the four runs as printed, by run id: rider, task, environment, date/time,
#: speed v (m/s) and duration T (s).
TABLE_3_2 = {
    105: {"rider": "Jason", "task": "Line tracking with disturbance", "environment": "Horse treadmill",
          "datetime": "24-Feb-2011 18:28:23", "speed": 3.2, "duration": 60.0},
    280: {"rider": "Luke", "task": "Balance with disturbance", "environment": "Horse treadmill",
          "datetime": "30-Aug-2011 15:38:43", "speed": 2.1, "duration": 90.0},
    282: {"rider": "Luke", "task": "Balance with disturbance", "environment": "Horse treadmill",
          "datetime": "30-Aug-2011 16:07:59", "speed": 4.3, "duration": 90.0},
    285: {"rider": "Luke", "task": "Balance with disturbance", "environment": "Horse treadmill",
          "datetime": "30-Aug-2011 16:20:52", "speed": 7.4, "duration": 90.0},
}

# (section kept apart for chapter 3 additions)


# ============================================================ chapter 4: FIR identification

# (section kept apart for chapter 4 FIR additions)


# ============================================================ chapter 4: parametric identification
#: Column order of Table 4-1 (the eight gains of eq 2-20, as printed).
TABLE_4_1_COLUMNS = ("k_phi_p", "k_phi_i", "k_phi_d", "k_phi_dd",
                     "k_delta_p", "k_delta_i", "k_delta_d", "k_delta_dd")


def _row(v):
    return dict(zip(TABLE_4_1_COLUMNS, v))


#: Thesis Table 4-1 (gains in N m/rad, N m/(rad s), N m s/rad, N m s^2/rad; VAF %).
#: ``None`` marks a gain that was removed (fixed to zero). Reference values only:
#: they are shown beside ours and used by the tests, never as starting points.
TABLE_4_1 = {
    105: {
        "v": 3.2,
        "tau0": [
            (_row([81.41, -7.68, 57.99, -1.98, -8.10, 182.73, -6.98, -0.21]), 97.56),
            (_row([79.48, None, 57.50, -2.00, -8.19, 177.40, -6.99, -0.20]), 97.56),
            (_row([54.66, None, 50.20, -0.87, None, 147.99, -5.30, -0.13]), 97.33),
            (_row([52.18, None, 43.51, None, None, 131.94, -3.97, -0.14]), 97.09),
            (_row([36.81, None, 32.99, None, None, 89.45, -3.25, None]), 94.24),
            (_row([None, None, 32.80, None, None, 90.91, -1.72, None]), 0.00),
        ],
        "pade": [
            (_row([67.32, -11.18, 48.26, 0.13, -2.69, 151.70, -4.99, -0.27]), 97.73),
            (_row([69.15, -9.87, 49.03, None, -3.41, 153.84, -5.18, -0.27]), 97.73),
            (_row([66.53, None, 48.41, None, -3.38, 147.06, -5.17, -0.27]), 97.71),
            (_row([57.92, None, 49.67, None, None, 146.22, -5.22, -0.24]), 97.52),
            (_row([-18.19, None, 53.42, None, None, 350.97, -3.47, None]), 0.00),
        ],
        "selected": {"tau0": 4, "pade": 3},
    },
    282: {
        "v": 4.3,
        "tau0": [
            (_row([44.93, -56.22, 39.65, 1.16, 16.25, 277.79, -3.10, -0.05]), 99.31),
            (_row([29.98, -40.27, 33.78, 1.60, 21.72, 222.31, -2.05, None]), 99.26),
            (_row([29.58, None, 33.79, 1.26, 17.08, 195.40, -2.74, None]), 98.75),
            (_row([299.44, None, 0.87, None, -54.16, -446.57, -16.06, None]), 0.00),
        ],
        "selected": {"tau0": 2},
    },
    285: {
        "v": 7.4,
        "tau0": [
            (_row([97.95, -128.03, 58.78, -0.63, -30.42, 1424.31, -14.10, -0.19]), 96.15),
            (_row([77.81, -108.86, 51.84, None, -1.34, 1230.16, -11.43, -0.13]), 96.12),
            (_row([76.54, -108.23, 51.83, None, None, 1226.80, -11.44, -0.12]), 96.11),
            (_row([62.40, -42.25, 42.19, None, None, 886.86, -10.34, None]), 95.25),
            (_row([59.20, None, 41.56, None, None, 816.11, -10.56, None]), 95.06),
            (_row([None, None, 68.98, None, None, 1372.49, -19.47, None]), 0.00),
        ],
        "selected": {"tau0": 4},
    },
}



def selected_row(run_id: int, model: str = "tau0") -> tuple[dict, float]:
    """The row of Table 4-1 the thesis selected for one run (its reduced model).

    Parameters
    ----------
    run_id : int
        A run of :data:`TABLE_4_1` (105, 282, 285).
    model : {"tau0", "pade"}
        The delay-free block or the Padé block (printed for run 105 only).

    Returns
    -------
    row : dict
        Gain name -> printed value (``None``: removed gain), units of :data:`TABLE_4_1`.
    vaf : float
        Its printed VAF (%).

    Examples
    --------
    >>> row, vaf = selected_row(105)
    >>> vaf
    94.24
    >>> sorted(free_gains(row))
    ['k_delta_d', 'k_delta_i', 'k_phi_d', 'k_phi_p']
    """
    if run_id not in TABLE_4_1:
        raise ValueError(f"run_id must be one of {sorted(TABLE_4_1)}, got {run_id!r}")
    table = TABLE_4_1[run_id]
    if model not in table["selected"]:
        raise ValueError(f"model must be one of {sorted(table['selected'])} for run {run_id}, got {model!r}")
    return table[model][table["selected"][model]]


def free_gains(row: dict) -> dict:
    """The gains of a Table 4-1 row that were kept (the removed ones, ``None``, left out).

    Parameters
    ----------
    row : dict
        Gain name -> printed value or ``None`` (a row of :data:`TABLE_4_1`).

    Returns
    -------
    dict
        Gain name -> value, in the row's order.

    Examples
    --------
    >>> list(free_gains({"k_phi_p": 1.5, "k_phi_i": None}))
    ['k_phi_p']
    """
    return {k: g for k, g in row.items() if g is not None}


#: Thesis Table 4-2: closed-loop eigenvalues (1/s) of the selected reduced rider models
#: (tau_d = 0) by run id, as printed: the real pole, then one of each complex pair.
TABLE_4_2_PRINTED = {105: [-22.76, -1.70 + 11.53j, -1.40 + 5.25j, -1.16 + 2.60j],
                     282: [-25.08, -2.31 + 13.12j, -1.88 + 5.76j, -0.99 + 2.99j],
                     285: [-36.57, -2.18 + 17.86j, -1.93 + 7.26j, -1.27 + 2.91j]}
#: Table 4-2 with each complex pole preceded by its conjugate, shape (7,) per run.
TABLE_4_2 = {run: np.array([p[0]] + [z for q in p[1:] for z in (q.conjugate(), q)])
             for run, p in TABLE_4_2_PRINTED.items()}

# (section kept apart for chapter 4 additions)


# ============================================================ chapter 5: experiment design and appendix B
#: Section 5-4 / 5-9: the measurement settings as printed (f_s in Hz, N samples, T in s, and the
#: summary's time step Delta T in s, which contradicts f_s = 200 Hz).
SETTINGS_5_9 = {"fs": 200.0, "N": 2**15, "T": 163.84, "dt": 0.05}

#: Section 5-5-4: peak of the designed roll torque, max ``|w|`` (printed "40 N/m"; N m).
MAX_TORQUE_5_5_4 = 40.0

#: Eq 5-10 as printed: the ten excited frequencies (Hz), a factor 10 too low (an erratum).
EQ_5_10 = np.array([0.020, 0.061, 0.103, 0.145, 0.186, 0.228, 0.270, 0.311, 0.353, 0.395])
EQ_5_10.setflags(write=False)

#: Thesis Table 5-1: normalised SEM per gain of the three reduced models, by run id (as printed;
#: the models are the selected tau_d = 0 rows of Table 4-1 of runs 105, 282, 285).
TABLE_5_1 = {
    105: {"k_phi_p": 58.10e-6, "k_phi_d": 6.64e-6, "k_delta_i": 35.59e-6, "k_delta_d": 9.55e-6},
    282: {"k_phi_p": 182.32e-6, "k_phi_d": 42.81e-6, "k_phi_dd": 157.33e-6, "k_delta_p": 88.23e-6,
          "k_delta_i": 67.09e-6, "k_delta_d": 79.85e-6},
    285: {"k_phi_p": 173.69e-6, "k_phi_d": 15.51e-6, "k_delta_i": 87.07e-6, "k_delta_d": 20.43e-6},
}

#: Thesis Table 5-2: true and estimated gains of the simulation study of run 105's model
#: (3.2 m/s), by run id (as printed; relative error dimensionless).
TABLE_5_2 = {
    105: {
        "true": {"k_phi_p": 36.7135, "k_phi_d": 32.9633, "k_delta_i": 89.2661, "k_delta_d": -3.2486},
        "estimated": {"k_phi_p": 36.6692, "k_phi_d": 32.5039, "k_delta_i": 86.7232, "k_delta_d": -3.2466},
        "relative_error": {"k_phi_p": 0.0012, "k_phi_d": 0.0139, "k_delta_i": 0.0285, "k_delta_d": 0.0006},
    },
}

#: Section 5-8: maximum simulated roll and steer angle (rad), as printed.
MAX_ANGLES_5_8 = {"phi": 0.05, "delta": 0.2}

#: Thesis Table B-1 as printed: spectral density, crest factor, "predictable", by signal.
TABLE_B_1 = {
    "white noise": {"spectral_density": 1.0145, "crest_factor": 3.6129, "predictable": "no"},
    "swept sine": {"spectral_density": 2.4912, "crest_factor": 1.4026, "predictable": "yes"},
    "random-phase multisine": {"spectral_density": 2.5000, "crest_factor": 3.2857, "predictable": "no"},
    "crested multisine": {"spectral_density": 2.5000, "crest_factor": 2.3943, "predictable": "no"},
}

# (section kept apart for chapter 5 / appendix B additions)


# ============================================================ chapter 6: perturbators
#: Example parameters of sections 6-1-2 (swing: r = sqrt(2) h / 3), 6-2-2 (slider) and 6-3-2
#: (lateral accelerator: the rider and bicycle's own mass and mass-centre height), in kg, m, m/s^2.
#: Model inputs of the chapter's examples.
PERTURBATOR_EXAMPLES = {
    "swing": {"m": 20.0, "h": 0.7, "r": np.sqrt(2.0) * 0.7 / 3.0, "g": 9.81},
    "slider": {"m": 10.0, "h": 0.7, "g": 9.81},
    "lateral": {"m": 80.0, "h": 1.2, "g": 9.81},
}

#: Linearised M, C, K as printed: eqs 6-11 -- 6-13 (swing, q = [phi, theta]), 6-27 -- 6-29
#: (slider, q = [phi, u]), 6-40 -- 6-42 (lateral accelerator, q = [phi, u]); entries are sympy
#: expressions in the symbols m, h, r, g (kept as text: this module imports numpy only).
MATRICES_6 = {
    "swing": {
        "M": [["m*(h**2 - sqrt(2)*h*r + r**2)", "m*r*(2*r - sqrt(2)*h)/2"],
              ["m*r*(2*r - sqrt(2)*h)/2", "m*r**2"]],
        "C": [["0", "0"], ["0", "0"]],
        "K": [["-m*(2*g*h - sqrt(2)*r*g)/2", "sqrt(2)*r*m*g/2"],
              ["sqrt(2)*r*m*g/2", "sqrt(2)*r*m*g/2"]],
    },
    "slider": {
        "M": [["m*h**2", "m*h"], ["m*h", "m"]],
        "C": [["0", "0"], ["0", "0"]],
        "K": [["-m*g*h", "-m*g"], ["-m*g", "0"]],
    },
    "lateral": {
        "M": [["m*h**2", "m*h"], ["m*h", "m"]],
        "C": [["0", "0"], ["0", "0"]],
        "K": [["-m*g*h", "0"], ["0", "0"]],
    },
}

#: Thesis equation numbers of the printed M, C, K of each design.
MATRICES_6_EQUATIONS = {"swing": ("6-11", "6-12", "6-13"), "slider": ("6-27", "6-28", "6-29"),
                        "lateral": ("6-40", "6-41", "6-42")}

#: Sections 6-1-2 and 6-2-2: passive contributions of the swing and slider examples,
#: m11 in kg m^2, k11 in N m/rad.
PASSIVE_6 = {"swing": {"m11": 5.44, "k11": -91.45}, "slider": {"m11": 4.9, "k11": -68.67}}

#: Section 6-1-2: lowest zero-gain frequency of the feasible swing designs (Hz), at r = h = 2 m.
ZERO_GAIN_MIN_HZ = 0.54

#: Table 6-1: ``max |x|``, ``max |x_dot|``, ``max |f_x|``, ``max |P_x|`` in the units of x (rad for
#: the swing, m otherwise), x/s, N m (swing) or N, W.
TABLE_6_1 = {
    "swing": {"max_x": 0.35, "max_xdot": 2.23, "max_force": 65.27, "max_power": 67.22},
    "slider": {"max_x": 0.12, "max_xdot": 0.44, "max_force": 52.78, "max_power": 12.25},
    "lateral": {"max_x": 0.06, "max_xdot": 0.10, "max_force": 33.33, "max_power": 2.04},
}

#: Values the text of chapter 6 prints that differ from Table 6-1 (errata): the slider's peak
#: force in section 6-2-2 (N), the lateral accelerator's displacement in sections 6-3-2, 6-3-3,
#: 6-5-2 (m), the swing angle "of over 30 degrees" and the slider "deviation" of section 6-5-2.
TEXT_6 = {"slider_max_force_6_2_2": 52.73, "lateral_max_x_6_3_2": 0.05, "swing_angle_6_5_2_deg": 30.0,
          "slider_deviation_6_5_2": 0.23}

#: Table 6-2: criteria and their weights (inputs of the scores).
TABLE_6_2_WEIGHTS = {
    "active system contribution": 0.40,
    "passive system contribution": 0.20,
    "rider interaction": 0.15,
    "implementability": 0.15,
    "cost": 0.10,
}

#: Table 6-2: ratings (1--10) per design, in the order of :data:`TABLE_6_2_WEIGHTS` (inputs).
TABLE_6_2_RATINGS = {
    "swing": (8, 4, 8, 7, 6),
    "slider": (9, 4, 8, 8, 7),
    "lateral": (8, 10, 4, 2, 2),
    "rope": (2, 9, 6, 10, 10),
}

#: Table 6-2: printed total scores.
TABLE_6_2_SCORES = {"swing": 6.85, "slider": 7.50, "lateral": 6.30, "rope": 6.00}

#: Section 7-6 ("Cresting of the sliding displacement"), as printed: the displacement of the
#: slider example before and after cresting (m; printed in the wrong order, see errata) and the
#: reduction "around 15 %" (fraction).
CREST_7_6 = {"printed_before": 0.10, "printed_after": 0.12, "reduction": 0.15}

# (section kept apart for chapter 6 additions)


# ============================================================ appendices A, C, E

# --- Appendix A: the van Lunteren-Stassen rider and the LQR rider
#: §A-1: forward speed of all van Lunteren-Stassen experiments (km/h). Model input.
V_LUNTEREN_STASSEN_KMH = 15.0

#: Table A-1 (signs as corrected by the thesis): rider ``H(s) = K (1 + T s) exp(-tau s)``,
#: gains K (rad/rad), lead times T (s), delays tau (s). Model input of the literature riders.
TABLE_A1 = {
    "1969": {"K_delta": 1.07, "T_delta": 0.15, "tau_delta": 0.16, "K_theta": 0.13, "T_theta": 1.6, "tau_theta": 0.09},
    "1972": {"K_delta": 3.6, "T_delta": 0.0, "tau_delta": 0.074, "K_theta": 3.0, "T_theta": 0.052, "tau_theta": 0.026},
}

#: Table A-2 (signs as corrected by the thesis): roll-equation coefficients of eq A-1,
#: m (kg m^2), c (N m s/rad), k (N m/rad). Model input of the literature bicycles.
TABLE_A2 = {
    "lunteren_stassen": {"m11": 109.0, "c11": 0.0, "k11": -940.0, "m12": 0.0, "c12": 104.2, "k12": 998.3,
                         "m13": 23.9, "c13": 0.0, "k13": -162.0},
    "stratos": {"m11": 87.92, "c11": 0.0, "k11": -806.9, "m12": 2.4, "c12": 164.6, "k12": 1306.0,
                "m13": 15.74, "c13": 0.0, "k13": -117.5},
}

#: Table A-3: closed-loop poles (1/s, delays omitted), keyed ``"<bicycle>|<rider>"``.
TABLE_A3 = {
    "lunteren_stassen|1969": np.array([-23.9534, -1.2298, -0.7312], dtype=complex),
    "lunteren_stassen|1972": np.array([-46.7246, -0.8706 + 3.4184j, -0.8706 - 3.4184j]),
    "stratos|1969": np.array([-29.3204, -1.5918 + 1.6804j, -1.5918 - 1.6804j]),
    "stratos|1972": np.array([-54.7641, -1.8941 + 4.7689j, -1.8941 - 4.7689j]),
}

#: §A-2: Batavus Stratos with leaning rider, q = [phi, delta, theta]: M0 (kg m^2), C1 (kg m,
#: times v), K0 (kg m, times g), K2 (kg, times v^2). Model input of the Stratos/LQR rider.
STRATOS_MATRICES_A2 = {
    "M0": np.array([[87.92, 2.40, 15.74], [2.40, 0.72, 0.53], [15.74, 0.53, 4.62]]),
    "C1": np.array([[-0.00, 39.50, 0.00], [-0.49, 2.41, 0.00], [-0.00, 6.18, 0.00]]),
    "K0": np.array([[-82.25, -2.72, -11.98], [-2.72, -0.99, 1.52], [-11.98, 1.52, -12.87]]),
    "K2": np.array([[-0.00, 76.74, 0.00], [-0.00, 2.63, 0.00], [-0.00, 11.06, 0.00]]),
}

#: Fig A-2 caption: crossover frequency (rad/s) and slope of ``|L|`` at crossover (-).
FIG_A2_OMEGA_C = 5.8
FIG_A2_SLOPE = -2.0

#: Eq A-14: velocity jump [phi_dot, delta_dot, theta_dot] (rad/s) after a unit lean-torque impulse.
EQ_A14_QDOT = np.array([-0.0980, -0.0875, 0.5606])

#: Text after eq A-15: rider torques per unit error at omega = 0, printed as "T_delta/e" (N/rad)
#: and "T_phi/e" (N m/rad; the lean torque T_theta is meant).
EQ_A15_DC = {"T_delta": -30.5432, "T_theta": 267.5570}

#: Eq A-19, A-20: LQR scales phi_max (rad), T_delta_max and T_theta_max (N m). Model input.
EQ_A19_A20 = {"phi_max": 0.1, "T_delta_max": 2.0, "T_theta_max": 2.0}

# --- Appendix C: double inverted pendulum on a cart
#: Eq C-3, C-4: the printed mass and stiffness matrices for q = [u, phi, theta], as sympy
#: expressions in m1, l1, m2, l2, g (text, parsed by :func:`bikeid_core.mechanics.pendulum.printed_matrices`).
EQ_C3_C4 = {
    "M": [["m1 + m2", "l1*m1/2 + l1*m2 + l2*m2/2", "l2*m2/2"],
          ["l1*m1/2 + l1*m2 + l2*m2/2", "l1**2*m1/3 + l1**2*m2 + l2**2*m2/3 + l1*l2*m2", "l2*m2*(3*l1 + 2*l2)/6"],
          ["l2*m2/2", "l2*m2*(3*l1 + 2*l2)/6", "l2**2*m2/3"]],
    "K": [["0", "0", "0"],
          ["0", "-l1*g*m1/2 - g*m2*(2*l1 + l2)/2", "-l2*g*m2/2"],
          ["0", "-l2*g*m2/2", "-l2*g*m2/2"]],
}

#: Eq C-12: the lean-LQR gains [phi_dot, theta_dot, phi, theta] (N m s/rad, N m/rad), for
#: masses and lengths the thesis does not give.
EQ_C12_K = np.array([-723.16, -328.71, -1680.4, -720.17])

# --- Appendix E: human sensors and muscles
#: §E-1-1 sensor models (van der Kooij et al. 1999): afferent firing rate per unit stimulus,
#: numerator and denominator coefficients in s (highest power first), from the printed factored
#: forms 5(s+4)/(s+20), 0.574 s(s+100)/((s+0.1)(s+0.033)), 90(s+0.1)/(s+0.2), 1, (s+0.01)/(s+0.1).
#: Model input of the sensor models.
SENSORS_E_1_1 = {
    "muscle_spindle": ("muscle spindle", "position", (5.0, 20.0), (1.0, 20.0)),
    "semicircular_canal": ("semicircular canal", "angular acceleration",
                           tuple(0.574 * np.array([1.0, 100.0, 0.0])), tuple(np.polymul([1.0, 0.1], [1.0, 0.033]))),
    "otolith": ("otolith", "specific force", (90.0, 9.0), (1.0, 0.2)),
    "vision": ("vision", "distance head - visual scene", (1.0,), (1.0,)),
    "tactile": ("tactile", "force", (1.0, 0.01), (1.0, 0.1)),
}

#: §E-1-1: total neural time delay (s).
TAU_NEURAL_E = 0.100

for _m in (*TABLE_A3.values(), *STRATOS_MATRICES_A2.values(), EQ_A14_QDOT, EQ_C12_K):
    _m.setflags(write=False)


# ============================================================ appendix D: covariance

# (section kept apart for appendix D additions)


# ============================================================ chapter 8: conclusions and recommendations
#: Section 7-3: the number of free gains of the selected reduced models, by run id (3.2 and
#: 7.4 m/s "reduced by 4 parameters", 4.3 m/s "only by 2", a 6-parameter model).
REDUCED_FREE_GAINS_7_3 = {105: 4, 282: 6, 285: 4}

# (section kept apart for chapter 8 additions)
