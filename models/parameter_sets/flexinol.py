"""Flexinol (Dynalloy) NiTi actuator wire, with seed 000's convection and stress influence.

Values are data with provenance (pvlib's habit): ``FLEXINOL_WIRE[name] = (value, source)``.
Units are those of the parameter table in DESIGN.md (temperatures in degC).
"""

from __future__ import annotations

SEED_000 = "seed 000 (Kheirikhah et al. 2011)"
DYNALLOY = "Dynalloy Flexinol technical sheet"

# Flexinol 70 degC ("LT") wire, with seed 000's convection and stress-influence values.
FLEXINOL_WIRE: dict[str, tuple[float, str]] = {
    "As": (68.0, f"{DYNALLOY}, 70 degC wire (SEED_NOTES A 2.2, ASSUMED)"),
    "Af": (78.0, f"{DYNALLOY}, 70 degC wire (SEED_NOTES A 2.2, ASSUMED)"),
    "Ms": (52.0, f"{DYNALLOY}, 70 degC wire (SEED_NOTES A 2.2, ASSUMED)"),
    "Mf": (42.0, f"{DYNALLOY}, 70 degC wire (SEED_NOTES A 2.2, ASSUMED)"),
    "CA": (10.3e6, f"{SEED_000} Table II, C_A = 10.3 MPa/K"),
    "CM": (10.3e6, "ASSUMED equal to C_A (Liang & Rogers 1990; SEED_NOTES B 1.2)"),
    "Ea": (83e9, f"{DYNALLOY} via SEED_NOTES B 1.2 (not re-verified)"),
    "Em": (28e9, f"{DYNALLOY} via SEED_NOTES B 1.2 (not re-verified)"),
    "eps_L": (0.04, f"{DYNALLOY} recommended recoverable strain (SEED_NOTES B 1.2)"),
    "Theta": (0.55e6, "Liang & Rogers 1990 (SEED_NOTES A 1.2, B 1.2)"),
    "h": (85.0, f"{SEED_000} Table I (free convection)"),
    "c_p": (837.0, f"{DYNALLOY}, 0.2 cal/(g K) (SEED_NOTES B 1.2, checked); seed 000 prints 322"),
    "rho": (6450.0, f"{DYNALLOY} (SEED_NOTES B 1.2, checked)"),
    "rho_eA": (100e-8, f"{DYNALLOY}, 100 uohm cm (SEED_NOTES B 1.2, checked)"),
    "rho_eM": (80e-8, f"{DYNALLOY}, 80 uohm cm (SEED_NOTES B 1.2, checked)"),
    "dH": (24.2e3, f"{DYNALLOY}, 5.78 cal/g (SEED_NOTES B 1.2, checked)"),
}
