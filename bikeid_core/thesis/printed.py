"""Every value the thesis prints that the book compares with: one module, one key scheme.

de Lange (2011), *Rider control identification in bicycling -- a preliminary analysis*, MSc
thesis, TU Delft. Each constant names its location in the thesis (section, equation, table or
figure). These are **reference values**: the science computes its own numbers and the report
layer (:mod:`bikeid_core.report`) and the errata (:mod:`bikeid_core.thesis.errata`) set them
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

# (section kept apart for chapter 2 additions)


# ============================================================ chapter 3: experimental data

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

#: Thesis Table 4-1, the tau_d = 0 rows, by speed (m/s, as str): a list of
#: ``(gains in GAIN_NAMES order, VAF in %)``; blank cells of the table are 0.
#: Derived from :data:`TABLE_4_1`.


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

#: Table 6-1: max |x|, max |x_dot|, max |f_x|, max |P_x| in the units of x (rad for the swing,
#: m otherwise), x/s, N m (swing) or N, W.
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

# (section kept apart for appendix A, C, E additions)


# ============================================================ appendix D: covariance

# (section kept apart for appendix D additions)


# ============================================================ chapter 8: conclusions and recommendations
#: Section 7-3: the number of free gains of the selected reduced models, by run id (3.2 and
#: 7.4 m/s "reduced by 4 parameters", 4.3 m/s "only by 2", a 6-parameter model).
REDUCED_FREE_GAINS_7_3 = {105: 4, 282: 6, 285: 4}

# (section kept apart for chapter 8 additions)
