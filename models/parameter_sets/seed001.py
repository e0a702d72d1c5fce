"""Seed 001 (bipennate SMA-spring rotary actuator): parameters and rig geometry.

Values are data with provenance: ``SEED001[name] = (value, source)``, each source carrying the
label of SEED_NOTES B 1.2 (paper / Dynalloy / lit. / CAL / FIT / ASSUMED). Units are those of
the parameter table in DESIGN.md (temperatures in degC, angles in rad). CA, CM and Theta are
tensile values; the shear laws divide them by sqrt(3). ``SEED001_GEOMETRY`` is the rig of the
seed experiment (the manifest's ``geometry``), ``SEED001_GEOMETRY_SOURCES`` the status of each
entry.
"""

from __future__ import annotations

import math

NOTES = "SEED_NOTES B 1.2"
DYNALLOY = f"Dynalloy Flexinol sheet F1140 ({NOTES}: Dynalloy"

SEED001: dict[str, tuple[float, str]] = {
    "As": (88.0, f"{DYNALLOY}, HT 90 degC wire, from memory)"),
    "Af": (98.0, f"{DYNALLOY}, HT 90 degC wire, from memory)"),
    "Ms": (72.0, f"{DYNALLOY}, HT 90 degC wire, from memory)"),
    "Mf": (62.0, f"{DYNALLOY}, HT 90 degC wire, from memory)"),
    "CA": (10.3e6, f"Elahinia-Ahmadian / Liang-Rogers 10.3 MPa/K tensile ({NOTES}: lit.)"),
    "CM": (10.3e6, f"Elahinia-Ahmadian / Liang-Rogers 10.3 MPa/K tensile ({NOTES}: lit.)"),
    "Ga": (31.2e9, f"E_A = 83 GPa / 2(1 + nu) ({NOTES}: Dynalloy, moduli from memory)"),
    "Gm": (10.5e9, f"E_M = 28 GPa / 2(1 + nu) ({NOTES}: Dynalloy, moduli from memory)"),
    "gamma_L": (0.0693, f"sqrt(3) eps_L, eps_L = 4 % ({NOTES}: lit.)"),
    "Theta": (0.55e6, f"Liang-Rogers, tensile; eq 10 uses Theta/sqrt(3) ({NOTES}: lit.)"),
    "h": (292.0, f"effective, calibrated to F_blocked(10 s) = 136 N ({NOTES}: CAL)"),
    "c_p": (837.0, f"{DYNALLOY}, checked)"),
    "rho": (6450.0, f"{DYNALLOY}, checked)"),
    "rho_eA": (100e-8, f"{DYNALLOY}, checked) 100 uohm cm"),
    "rho_eM": (80e-8, f"{DYNALLOY}, checked) 80 uohm cm"),
    "dH": (24.2e3, f"{DYNALLOY}, checked)"),
    "nu": (0.33, f"{DYNALLOY}, checked) Poisson's ratio"),
    "wire_diameter": (0.508e-3, f"0.020 in Flexinol spring wire ({NOTES}: ASSUMED)"),
    "coil_diameter": (2.89e-3, f"memorised mean coil, OD 0.134 in - d ({NOTES}: ASSUMED)"),
    "pitch_angle": (math.radians(1.0), f"memorised pitch 1 deg, close-wound ({NOTES}: ASSUMED)"),
    "n_coils": (
        8.38,
        f"calibrated to theta + beta(10 s) = 62 deg; 8.55 gives 64 deg ({NOTES}: CAL)",
    ),
}

SEED001_GEOMETRY: dict[str, object] = {
    "test": "paper",
    "n_springs": 16,
    "springs_in_series": 4,
    "groups_parallel": 4,
    "pennation_deg": 8.0,
    "preload_n": 5.0,
    "cam": {"a_m": 77.17e-3, "b_m": 44.14e-3, "r_m": 9.37e-3},
    "wahl": False,
}

SEED001_GEOMETRY_SOURCES: dict[str, str] = {
    "n_springs": f"16 springs ({NOTES}: paper)",
    "springs_in_series": f"4 series x 4 parallel ({NOTES}: paper)",
    "groups_parallel": f"4 series x 4 parallel ({NOTES}: paper)",
    "pennation_deg": f"alpha_p,inst = 8 deg, below arcsin(L_0/L_inst) = 9.9 deg ({NOTES}: ASSUMED)",
    "preload_n": f"F_pre = 5 N total, equal to the free test's friction ({NOTES}: ASSUMED)",
    "cam": f"a, b, r = 77.17, 44.14, 9.37 mm fitted to l(61), beta(61), max beta ({NOTES}: FIT)",
    "wahl": f"eq 6 without the Wahl factor ({NOTES}, SEED_NOTES B 1.1 eq 6)",
}
