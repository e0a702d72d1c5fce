"""Seed 003 (planar bending ESMAA): Table 1, the P+ controller, and the assumed thermal values.

Values are data with provenance: ``SEED_003[name] = (value, source)`` in SI units, with the
status SEED_NOTES A 2.2 gives each one (paper / ASSUMED / DERIVED). The paper prints no constant
of the exponential law, no transformation temperature, heat transfer coefficient, current or
resistance; only the static curvature model (Table 1) is fully specified.
"""

from __future__ import annotations

import math

NOTES = "SEED_NOTES A 2.2"
TABLE_1 = "seed 003 Table 1"
PAPER_K_MAX = 28.5  # 1/m, measured maximum curvature (seed 003 V.A)
PAPER_AIR_RESTORING = 3.0  # s, air cooling restoring time (seed 003 Table 2)
AMBIENT_C = 20.0  # degC, ASSUMED (SEED_NOTES A 2.2)

SEED_003: dict[str, tuple[float, str]] = {
    "E_rod": (0.78e6, f"{TABLE_1} (0.78 MPa; paper, read as MPa: GPa gives 0.04 1/m)"),
    "R_r": (5.0e-3, f"{TABLE_1}, rod radius (paper)"),
    "Ea": (83.3e9, f"{TABLE_1}, wire austenite modulus (paper)"),
    "Em": (60.5e9, f"{TABLE_1}, wire martensite modulus (paper)"),
    "d_1": (3.0e-3, f"{TABLE_1}, offset of the restoring wire (paper)"),
    "r_s": (0.25e-3, f"{TABLE_1}, wire radius (paper)"),
    "k_r": (57.0, f"{TABLE_1}, wire recoverable curvature k_r = k'_max (paper)"),
    "L": (60.0e-3, f"{TABLE_1}, actuator length (paper)"),
    "k_H": (2.0 * math.log(99.0) / 10.0, f"{NOTES}, ASSUMED: R from 99 % to 1 % in 10 K"),
    "beta_H": (73.0, f"{NOTES}, ASSUMED: Flexinol 70 degC wire, (As + Af) / 2 = (68 + 78) / 2"),
    "k_C": (2.0 * math.log(99.0) / 10.0, f"{NOTES}, ASSUMED: equal to k_H"),
    "beta_C": (47.0, f"{NOTES}, ASSUMED: Flexinol 70 degC wire, (Ms + Mf) / 2 = (52 + 42) / 2"),
    "rho": (6450.0, f"{NOTES}, ASSUMED (Flexinol)"),
    "c_p": (322.0, f"{NOTES}, ASSUMED (Flexinol, 0.077 cal/(g K))"),
    "rho_e": (80e-8, f"{NOTES}, ASSUMED (Flexinol; R_el = 0.2445 ohm for 60 mm)"),
    "I_max": (4.0, f"{NOTES}, ASSUMED (Flexinol 0.020 in rating)"),
    "h": (90.0, f"{NOTES}, DERIVED from the 3 s air restoring time (so not a check of it)"),
    "Kp": (0.05, "seed 003 V.B, P+ gain (paper), duty per 1/m"),
    "Ts": (15.4e-3, "seed 003 V.B, sampling period (paper)"),
}
