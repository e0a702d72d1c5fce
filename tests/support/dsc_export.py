"""Synthetic DSC scans with known tangent temperatures, and Pyris-style text exports of them.

The peak is a raised cosine on a straight baseline: ``q = b0 + b1 T + s A/2 (1 + cos(pi (T -
Tp) / w))`` for ``|T - Tp| < w``. Its inflection points are at ``Tp -+ w/2`` (value ``A/2``, slope
``+-A pi / (2 w)``), so the ASTM F2004 tangents meet the baseline at ``Tp -+ (w/2 + w/pi)``,
and its area over temperature is ``A w`` (over time ``A w / rate``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, kw_only=True)
class Bump:
    """One raised-cosine peak: centre [degC], half-width [K], height [heat-flow unit]."""

    centre_c: float
    half_width_k: float
    height: float

    @property
    def tangent_low_c(self) -> float:
        return self.centre_c - (self.half_width_k / 2 + self.half_width_k / math.pi)

    @property
    def tangent_high_c(self) -> float:
        return self.centre_c + (self.half_width_k / 2 + self.half_width_k / math.pi)

    @property
    def area_over_temperature(self) -> float:
        return self.height * self.half_width_k

    def __call__(self, temperature: np.ndarray) -> np.ndarray:
        x = (temperature - self.centre_c) / self.half_width_k
        return np.where(np.abs(x) < 1, 0.5 * self.height * (1 + np.cos(np.pi * x)), 0.0)


def scan(
    *,
    start_c: float,
    end_c: float,
    rate_k_per_s: float,
    bumps: Sequence[Bump],
    baseline: tuple[float, float],
    sign: int = 1,
    dt_s: float = 1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time [s], temperature [degC], heat flow) of a scan from ``start_c`` to ``end_c``."""
    duration = abs(end_c - start_c) / rate_k_per_s
    time = np.arange(0.0, duration + dt_s / 2, dt_s)
    temperature = start_c + np.sign(end_c - start_c) * rate_k_per_s * time
    slope, offset = baseline
    heat_flow = offset + slope * temperature + sign * sum(b(temperature) for b in bumps)
    return time, temperature, heat_flow


def pyris_text(
    scans: Sequence[tuple[str, float, float, float, np.ndarray]], *, mass_mg: float = 20.0
) -> str:
    """A Pyris-style export: header, method steps and one block per scan.

    Each scan is ``(kind, start_c, end_c, rate_k_per_min, heat_flow_mW)`` with ``kind`` heat,
    cool or hold (a hold's rate is its duration in min); time steps are 1 s and the sample
    temperature follows the program.
    """
    header = [
        "Filename:\tC:\\synthetic.dcd",
        "Sample ID:\tsynthetic NiTi",
        f"Sample Weight:\t{mass_mg:.3f} mg",
        "Initial Conditions",
        "Method Steps:",
    ]
    blocks = []
    t0 = 0.0
    for n, (kind, start, end, rate, heat_flow) in enumerate(scans, start=1):
        if kind == "hold":
            header += [f"{n})\tHold for {rate:.1f} min at {start:.2f}\u00b0C", ""]
            title = f"{n}) DSC Isothermal"
            temperature = np.full(len(heat_flow), start)
        else:
            verb = "Heat" if kind == "heat" else "Cool"
            header += [
                f"{n})\t{verb} from {start:.2f}\u00b0C to {end:.2f}\u00b0C at {rate:.2f}\u00b0C/min",
                "",
            ]
            title = f"{n}) DSC Temperature Scan"
            temperature = np.linspace(start, end, len(heat_flow))
        rows = [title]
        if n == 1:
            rows += [
                "\tTime     \tUnsubtracted\tBaseline     \tProgram     \tSample     \tApprox.      ",
                "\t          \tHeat Flow     \tHeat Flow     \tTemperature\tTemperature\tGas Flow      ",
            ]
        for k, (q, temp) in enumerate(zip(heat_flow, temperature, strict=True)):
            minutes = t0 + k / 60.0
            rows.append(f"\t{minutes:.6f}\t{q:.6f}\t0.000000\t{temp:.6f}\t{temp:.6f}\t0.000000 ")
        t0 += len(heat_flow) / 60.0
        blocks += rows
    footer = ["", "", "\tTEMPERATURE CALIBRATION INPUTS: ", "Calibration Type:\tOne-point"]
    return "\n".join(header + blocks + footer) + "\n"
