"""Seed 002 (soft origami robot, Bouc SMA muscle): module geometry and Bouc constants.

Values are data with provenance: ``SEED_002[name] = (value, source)`` in SI units. The paper
prints no numerical parameter; every value is ASSUMED, DERIVED or CAL as SEED_NOTES B 2.2 labels
it. The stroke and force numbers they rest on are the paper's "3 mm at 90 deg" and "~10 N".
"""

from __future__ import annotations

import math

from models.constitutive.bouc_wen import calibrate_A

NOTES = "SEED_NOTES B 2.2"
PAPER_STROKE = 3.0e-3  # m of muscle displacement at 90 deg of bending (seed 002, Results)
PAPER_BEND = math.pi / 2.0  # rad, the bending angle of that stroke
PAPER_FORCE = 10.0  # N, "maximum muscle force ~10 N" (seed 002, Fig. 6 text)
MODULES = 15  # revolute joints / muscle segments of the robot (seed 002, Introduction)

_A0 = 2.0e3  # N/m = 2 N/mm
_BETA = 1.0e3  # 1/m = 1 mm^-1

SEED_002: dict[str, tuple[float, str]] = {
    "r": (1.2e-3, f"{NOTES}, ASSUMED: node circle radius (the robot is 3 mm in diameter)"),
    "h_column": (
        2.0e-3,
        f"{NOTES}, ASSUMED: column arc length h per module (0.5 mm joint + 1.5 mm muscle)",
    ),
    "r_m": (
        PAPER_STROKE / PAPER_BEND,
        f"{NOTES}, DERIVED from '3 mm stroke at 90 deg' with u = r_m Phi (1.91 mm)",
    ),
    "A0": (_A0, f"{NOTES}, ASSUMED: 2 N/mm"),
    "beta": (_BETA, f"{NOTES}, ASSUMED: 1 mm^-1"),
    "A": (
        calibrate_A(PAPER_FORCE, PAPER_STROKE, _A0, beta=_BETA),
        f"{NOTES}, CAL: 10 N at u = 3 mm on first loading (4.21 N/mm)",
    ),
}
