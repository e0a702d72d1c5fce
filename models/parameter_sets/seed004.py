"""Seed 004 (Sun, Zi, Li): hybrid knee orthosis, SMA springs plus a geared brushless DC motor.

Values are data with provenance (pvlib's habit): ``SEED_004[name] = (value, source)``, in the units
of the parameter table in DESIGN.md (temperatures in degC). Status tags as in SEED_NOTES A 3.2:
paper / paper, resolved / ASSUMED / DERIVED. The motor constants are referred to the output shaft
of the 18:1 planetary gear, where Table III's numbers are read (SEED_NOTES A 3.2).
"""

from __future__ import annotations

import math

from models.parameter_sets.flexinol import FLEXINOL_WIRE

SEED = "seed 004 (Sun, Zi, Li)"
NOTES = "SEED_NOTES A 3.2"

# Table II prints As = 56, Af = 34 degC (Af < As is impossible; check 004-2 must reject it).
TABLE_II_AS_PRINTED: dict[str, float] = {"As": 56.0, "Af": 34.0}

POISSON_RATIO = 0.33  # ASSUMED (SEED_NOTES A 3.2): G = E / (2 (1 + nu))
YOUNG_AUSTENITE = 75e9  # Pa, paper Table II
YOUNG_MARTENSITE = 30e9  # Pa, paper Table II

# Table III (output shaft of the 18:1 gear) and the constants DERIVED from it
VOLTAGE = 24.0  # V, paper Table III
NO_LOAD_SPEED = 589.0 * 2.0 * math.pi / 60.0  # rad/s, paper Table III (589 rpm)
RATED_TORQUE = 4.6  # N m, paper Table III
RATED_CURRENT = 15.7  # A, paper Table III
GEAR_RATIO = 18.0  # paper text: planetary reducer, ratio 18

# Table I spring geometry and the ASSUMED antagonistic installation (SEED_NOTES A 3.2)
SPRING_GEOMETRY: dict[str, float] = {
    "coil_radius_m": 12e-3,  # paper Table I, R (mean coil radius)
    "wire_radius_m": 0.5e-3,  # paper Table I, r
    "turns": 28.0,  # paper Table I, N
}
PULLEY_GEOMETRY: dict[str, float] = {
    "radius_m": 20e-3,  # ASSUMED r_p (SEED_NOTES A 3.2)
    "prestretch_a_m": 100e-3,  # ASSUMED h_10: spring A stretched by its length (SEED_NOTES A 3.2)
    "prestretch_b_m": 0.0,  # ASSUMED h_20 (SEED_NOTES A 3.2)
}


def _shear(young: float) -> float:
    return young / (2.0 * (1.0 + POISSON_RATIO))


_G_SOURCE = "DERIVED: G = E/(2(1+nu)), {e} (paper Table II), nu = 0.33 ASSUMED ({notes})"
_NO_FRICTION = "paper: no value; 0 is the paper's numerical model, R and L only (SEED_NOTES A 3.3)"
_THERMAL = "ASSUMED: not in seed 004; Flexinol value as for sma_wire ({src})"

SEED_004: dict[str, tuple[float, str]] = {
    "As": (34.0, f"{SEED} Table II, paper, resolved: printed As 56 / Af 34 swapped ({NOTES})"),
    "Af": (56.0, f"{SEED} Table II, paper, resolved: printed As 56 / Af 34 swapped ({NOTES})"),
    "Ms": (52.0, f"{SEED} Table II, paper"),
    "Mf": (32.0, f"{SEED} Table II, paper"),
    "Ga": (_shear(YOUNG_AUSTENITE), _G_SOURCE.format(e="E_a = 75 GPa", notes=NOTES)),
    "Gm": (_shear(YOUNG_MARTENSITE), _G_SOURCE.format(e="E_m = 30 GPa", notes=NOTES)),
    **{
        name: (FLEXINOL_WIRE[name][0], _THERMAL.format(src=FLEXINOL_WIRE[name][1]))
        for name in ("h", "c_p", "rho", "rho_eA", "rho_eM")
    },
    "R_m": (0.194, f"{SEED} Table III, paper (phase resistance)"),
    "L_m": (0.097e-3, f"{SEED} Table III, paper (phase inductance; L/R = 0.50 ms)"),
    "K_b": (VOLTAGE / NO_LOAD_SPEED, f"DERIVED: K_b = U/w_0, Table III, output shaft ({NOTES})"),
    "K_t": (RATED_TORQUE / RATED_CURRENT, f"DERIVED: K_t = T_N/I_N, Table III ({NOTES})"),
    "J_m": (5e-5, "ASSUMED: rotor inertia of a 3508-class outrunner, order of magnitude"),
    "K_f": (0.0, _NO_FRICTION),
    "tau_c": (0.0, _NO_FRICTION),
}
