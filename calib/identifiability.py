"""Warnings about what a fit could not determine, with the experiment that would help.

The thresholds and the hints follow the identifiability study of seed 001 (SEED_NOTES B 1.6)
and the confounded cases it names: h vs CA from one heating record, Ms vs CM from one
cooling run, As vs CA from one isobaric curve.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

CORRELATION_WARNING = 0.95  # |r| above this: the pair is practically not separable
BOUND_FRACTION = 1e-6  # a value this close to a bound (relative to the range) is "at the bound"
# both parameters of a correlated pair known to 1 % of their values: correlated, not confounded
DETERMINED_FRACTION = 0.01
REDCHI_RANGE = (0.5, 2.0)  # reduced chi-square outside this: the noise model or the model is off

_CA_HINT = (
    "record at two or more stress levels (preloads or dead weights): the onset shift "
    "sigma/CA separates the coefficient from the transformation temperatures"
)
_ESMAA_HINT = (
    "measure the wire's temperature (a thermocouple on it) or record a cooling with the power "
    "off: its time constant gives h without the transformation law (SEED_NOTES, seed 003)"
)
HINTS: dict[frozenset[str], str] = {
    frozenset({"h", "CA"}): (
        "only CA/h is observable from one heating record: add a cooling phase (its time constant "
        "gives h without Joule heating) or measure the temperature (SEED_NOTES B 1.6)"
    ),
    frozenset({"h", "c_p"}): "only c_p/h is observable: measure the temperature, or c_p by DSC",
    frozenset(
        {"As", "c_p"}
    ): "the time to reach As scales with c_p: measure the temperature or c_p",
    frozenset({"Ms", "CM"}): (
        "one cooling run at a single stress level cannot separate Ms from CM: cool at two or "
        "more preloads (SEED_NOTES B 1.6)"
    ),
    frozenset({"Mf", "CM"}): "cool at two or more preloads to separate Mf from CM",
    frozenset({"As", "CA"}): _CA_HINT,
    frozenset({"Af", "CA"}): _CA_HINT,
    frozenset(
        {"As", "Af"}
    ): "a record that crosses the whole window slowly (smaller current) shapes both ends",
    frozenset({"Af", "dH"}): "run DSC on a sample: it gives Af and the latent heat dH",
    frozenset({"Ga", "Gm"}): (
        "measure isothermal force-extension below Mf and above Af: it gives Gm and Ga directly"
    ),
    frozenset({"Ea", "Em"}): "measure isothermal stress-strain below Mf and above Af",
    # esmaa_bending (seed 003): the exponential law's mid temperatures and h both set when the
    # curvature moves; a temperature record, or a cooling with the power off, gives h alone
    frozenset({"beta_H", "h"}): _ESMAA_HINT,
    frozenset({"beta_C", "h"}): _ESMAA_HINT,
    frozenset({"k_H", "h"}): _ESMAA_HINT,
    frozenset({"k_C", "h"}): _ESMAA_HINT,
    frozenset({"beta_H", "k_H"}): (
        "heat in smaller power steps: each plateau of curvature pins the heating law at one "
        "temperature"
    ),
    frozenset({"beta_C", "k_C"}): (
        "cool from several partial heatings: each plateau pins the cooling law at one temperature"
    ),
}


def correlation_warnings(
    correlation: Mapping[str, Mapping[str, float]],
    stderr: Mapping[str, float] | None = None,
    values: Mapping[str, float] | None = None,
) -> list[str]:
    """One warning per pair with |r| above CORRELATION_WARNING, with a hint where one is known.

    The wording weighs the standard errors: a pair whose members are both determined to better
    than DETERMINED_FRACTION of their values is correlated, but separated by the data.
    """
    stderr, values = stderr or {}, values or {}
    warnings = []
    names = list(correlation)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            r = correlation[a][b]
            if not abs(r) > CORRELATION_WARNING:
                continue
            base_a, base_b = a.split("[")[0], b.split("[")[0]
            hint = HINTS.get(frozenset({base_a, base_b}))
            relative = [_relative(stderr.get(n), values.get(n)) for n in (a, b)]
            if all(x is not None and x < DETERMINED_FRACTION for x in relative):
                warnings.append(
                    f"parameters '{a}' and '{b}' are correlated (r = {r:+.3f}) but both are "
                    f"determined (relative standard errors {relative[0]:.2g} and "
                    f"{relative[1]:.2g}): the estimates move together, the data separate them"
                )
                continue
            text = (
                f"parameters '{a}' and '{b}' are correlated (r = {r:+.3f}): the data cannot "
                "separate them well"
            )
            warnings.append(text + (f"; to separate them, {hint}" if hint else ""))
    return warnings


def _relative(stderr: float | None, value: float | None) -> float | None:
    if stderr is None or value is None or value == 0 or not math.isfinite(stderr):
        return None
    return abs(stderr / value)


def bound_warnings(values: Sequence[tuple[str, float, float, float, str]]) -> list[str]:
    """Warnings for (name, value, lower, upper, unit) rows that sit at a bound."""
    warnings = []
    for name, value, lower, upper, unit in values:
        span = upper - lower
        if math.isfinite(span) and min(value - lower, upper - value) <= BOUND_FRACTION * span:
            warnings.append(
                f"parameter '{name}' = {value:.6g} {unit} is at a bound [{lower:.6g}, {upper:.6g}]: "
                "the fit wanted to go further; check the bound or the model"
            )
    return warnings


def redchi_warning(redchi: float) -> list[str]:
    """A warning when the reduced chi-square is far from 1."""
    lo, hi = REDCHI_RANGE
    if math.isfinite(redchi) and not lo <= redchi <= hi:
        return [
            f"reduced chi-square is {redchi:.3g} (expected near 1): the noise estimate or the "
            "model does not match the data; standard errors are scaled by it"
        ]
    return []


def correlation_matrix(names: Sequence[str], covariance: np.ndarray) -> dict[str, dict[str, float]]:
    """{a: {b: r}} from a covariance matrix."""
    sd = np.sqrt(np.diag(covariance))
    with np.errstate(invalid="ignore", divide="ignore"):
        r = covariance / np.outer(sd, sd)
    return {a: {b: float(r[i, j]) for j, b in enumerate(names)} for i, a in enumerate(names)}
