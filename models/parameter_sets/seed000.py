"""Seed 000 (SMA-wire snake robot, Kheirikhah et al. 2011): parameters and rig geometry.

Values are data with provenance: ``SEED000[name] = (value, source)``, each source giving the
status of SEED_NOTES A 1.2 (paper / paper, resolved / ASSUMED / DERIVED). Units are those of
the parameter table in DESIGN.md (temperatures in degC). ``SEED000_GEOMETRY`` is the rig of
the seed experiment (6 V, K = 110 N m/rad, L_w = 0.7 m); ``SEED000_GEOMETRY_SOURCES`` gives
the status of each of its entries.
"""

from __future__ import annotations

import math

from models.parameter_sets.flexinol import FLEXINOL_WIRE

SEED = "seed 000 (Kheirikhah et al. 2011)"
NOTES = "SEED_NOTES A 1.2"

WIRE_RADIUS = 0.25e-3  # m; paper, resolved (Table I "0.25e-3", a 0.5 mm wire)
WIRE_LENGTH = 0.7  # m; paper (Fig. 7, Tables III/IV)
RESISTANCE_AT_0_7_M = 6.0  # ohm; paper, resolved (Table I "6"), R grows with L_w
# R = rho_e L_w / (pi r_w^2): the resistivity that gives 6 ohm at 0.7 m
RESISTIVITY = RESISTANCE_AT_0_7_M * math.pi * WIRE_RADIUS**2 / WIRE_LENGTH

SEED000: dict[str, tuple[float, str]] = {
    "As": (75.0, f"{SEED} Table II ({NOTES}: paper)"),
    "Af": (110.0, f"{SEED} Table II ({NOTES}: paper)"),
    "CA": (10.3e6, f"{SEED} Table II, C_A = 10.3 MPa/K ({NOTES}: paper)"),
    "D": (25e9, f"{SEED} Table II, D = 25e9 Pa ({NOTES}: paper)"),
    "Omega": (
        -2.06e9,
        f"{SEED} Table II OCR '20.6e8', sign restored to Omega = -eps_L D "
        f"({NOTES}: paper, resolved)",
    ),
    "Theta": (-0.055e6, f"{SEED} Table II OCR '-0.055e6' ({NOTES}: paper, garbled)"),
    "h": (85.0, f"{SEED} Table I '85' ({NOTES}: paper, resolved; 95.73 reproduces 80 degC)"),
    "c_p": (322.0, f"{SEED} Table I, 0.077 cal/(g K) ({NOTES}: paper)"),
    "rho": (6450.0, f"Flexinol density, used only for the wire mass ({NOTES}: ASSUMED)"),
    "rho_eA": (
        RESISTIVITY,
        f"{SEED} Table I R = 6 ohm at L_w = 0.7 m, r_w = 0.25 mm; constant R "
        f"({NOTES}: paper, resolved; DERIVED resistivity)",
    ),
    "rho_eM": (
        RESISTIVITY,
        f"{SEED} Table I R = 6 ohm at L_w = 0.7 m, r_w = 0.25 mm; constant R "
        f"({NOTES}: paper, resolved; DERIVED resistivity)",
    ),
    # not in the paper (its model has only the M->A equation); used by the windowed law only
    "Ms": (FLEXINOL_WIRE["Ms"][0], f"not in {SEED}; {FLEXINOL_WIRE['Ms'][1]}"),
    "Mf": (FLEXINOL_WIRE["Mf"][0], f"not in {SEED}; {FLEXINOL_WIRE['Mf'][1]}"),
    "CM": (10.3e6, f"not in {SEED}; ASSUMED equal to C_A (Liang & Rogers 1990)"),
    "c_d": (0.0, f"joint damping; {SEED} eq 4 has none ({NOTES}, 1.4: 0.05 changes 0.0 %)"),
}

# the initial martensite fraction xi_M of eq 7, fully martensite at rest (ASSUMED, A 1.2)
XI_M = 1.0

SEED000_GEOMETRY: dict[str, object] = {
    "links": {"half_length_m": 0.1, "mass_kg": 1.0},
    "wire": {"radius_m": WIRE_RADIUS, "length_m": WIRE_LENGTH},
    "spring": {"stiffness_n_m_per_rad": 110.0},
    "kinetics": "windowed",
}

SEED000_GEOMETRY_SOURCES: dict[str, str] = {
    "links.half_length_m": f"{SEED}, L = 0.1 m ({NOTES}: paper)",
    "links.mass_kg": f"{SEED}, m = 1 kg ({NOTES}: paper)",
    "wire.radius_m": f"{SEED} Table I '0.25e-3' ({NOTES}: paper, resolved)",
    "wire.length_m": f"{SEED} Fig. 7 / Tables III-IV: 0.42, 0.7, 0.9 m ({NOTES}: paper)",
    "spring.stiffness_n_m_per_rad": f"{SEED} Table III: 100, 110, 120 N m/rad ({NOTES}: paper)",
    "kinetics": "textbook windowed Liang-Rogers law; 'paper' gives the unswitched eq 9",
}
