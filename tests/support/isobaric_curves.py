"""Isobaric strain-temperature curves (ASTM E3097) as a joint calibration problem.

Each curve (temperature [degC] and strain [1] in recorded order, at one stress [Pa]) becomes an
experiment of the ``isobaric`` device. The model form is the same for every material: Liang-Rogers
kinetics, the saturating transformation strain H(sigma) = H_sat (1 - exp(-k_H sigma)) and a
fitted thermal coefficient ``alpha`` (``FREE``; ``FREE_BY_LAW`` for the constant eps_L). Fitted
to real loops, ``alpha`` is an apparent coefficient: it also takes up plateaus that slope from
gradual transformation (on Flexinol, presumably R-phase, it comes out near -8e-5 /K: opposite in
sign to NiTi's thermal expansion and seven times as large), so it is no material constant.

Starting values come from the data: the tangent method on each curve and Clausius-Clapeyron
lines through them give As, Af, Ms, Mf, CA, CM (a curve the tangent method cannot read, e.g. one
that hardly transforms or whose ramp spans only a few samples, is left out of the start, not out
of the fit). The transformation strain at each stress, the heating branch's strain drop across
its window (the curve's tangent As and Af, else the Clausius-Clapeyron ones) read on the plateaus
beyond it, less the elastic difference sigma (1/Em - 1/Ea), gives H_sat and k_H (or eps_L);
``alpha`` starts at 0.

Strain zero: an export that zeroes the strain at the hot end of the loop (``Curve.strain_zero
= "hottest"``) is compared with the model's strain zeroed at the same point (the device's
``geometry.strain_zero``), so neither a fitted curve nor a held-out one needs an offset: the
alignment is the export's own convention, nothing is fitted to it. Curves with an unknown zero
(``"none"``) each get a fitted strain offset instead; one problem does not mix the two.
``held_out_problem`` builds the curves to predict (``calib.fit.fit(..., validation=...)``) with
the fitted problem's model form and no fitted nuisance at all.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from calib.errors import CalibError, TangentError
from calib.problem import ChannelOffset, ExperimentData, Nuisance, Problem, Target
from calib.tangent_method import (
    Tangents,
    clausius_clapeyron,
    split_branches,
    tangent_temperatures,
)
from ingest.noise import estimate_noise_sigma
from models.devices.isobaric import STRAIN_ZEROS, Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

KINETICS = "liang_rogers"
TRANSFORMATION_STRAIN = "saturating"
TEMPERATURES = ("As", "Af", "Ms", "Mf", "CA", "CM")
FREE_BY_LAW = {
    "saturating": (*TEMPERATURES, "H_sat", "k_H", "alpha"),
    "constant": (*TEMPERATURES, "eps_L", "alpha"),
}
FREE = FREE_BY_LAW[TRANSFORMATION_STRAIN]
STRAIN_OFFSET = Nuisance(ChannelOffset("strain"), -0.05, 0.05)
# the plateaus are read one window width beyond the tangent As and Af, past the ramp's rounded ends
PLATEAU_REACH = 1.0
K_H_GRID = 400  # log-spaced k_H values searched for the start (H_sat is linear given k_H)
AMBIENT_C = 23.0  # the device does not use it; the laboratory's, for the record


@dataclass(frozen=True)
class Curve:
    """One isobaric loop: its name, temperature [degC], strain [1] and stress [Pa].

    ``strain_zero`` is how the export zeroed the strain: ``"hottest"`` (at the hottest sample,
    the hot end of the loop) or ``"none"`` (unknown: a fitted offset aligns it).
    """

    name: str
    temperature: np.ndarray
    strain: np.ndarray
    stress: float
    strain_zero: str = "none"

    def __post_init__(self) -> None:
        if self.strain_zero not in STRAIN_ZEROS:
            raise ValueError(
                f"curve '{self.name}': strain_zero expected one of {', '.join(STRAIN_ZEROS)}, "
                f"found {self.strain_zero!r}"
            )


def curve_experiment(
    curve: Curve,
    device: Isobaric,
    kinetics: str = KINETICS,
    transformation_strain: str = TRANSFORMATION_STRAIN,
) -> ExperimentData:
    """The curve as an experiment; samples are numbered (the files carry no time column)."""
    index = np.arange(curve.temperature.size, dtype=float)
    inputs = {
        "temperature": Protocol(
            kind="temperature", time=index, values=curve.temperature, interpolation="linear"
        ),
        "stress": Protocol.steps("stress", [[0.0, curve.stress]]),
    }
    try:
        sigma = np.full(index.size, estimate_noise_sigma(curve.strain))
    except ValueError as error:
        raise CalibError(f"curve '{curve.name}': strain: {error}") from None
    target = Target(
        channel="strain",
        unit="1",
        time=index,
        values=curve.strain,
        sigma=sigma,
        sigma_method="estimated from the data",
    )
    meta = {"stress_pa": curve.stress, "samples": int(index.size), "strain_zero": curve.strain_zero}
    geometry = {
        "kinetics": kinetics,
        "transformation_strain": transformation_strain,
        "strain_zero": curve.strain_zero,
    }
    setup = device.setup(geometry, AMBIENT_C)
    return ExperimentData(
        session=curve.name,
        setup=setup,
        inputs=inputs,
        targets=(target,),
        meta=meta,
        geometry=geometry,
        ambient_c=AMBIENT_C,
    )


def heating_drop(curve: Curve, a_s: float, a_f: float) -> float:
    """Strain lost on the heating branch across its window [a_s, a_f] (degC, at the curve's
    stress), read ``PLATEAU_REACH`` widths beyond each end, on the plateaus [1]."""
    heating, _ = split_branches(curve.temperature)
    T, e = curve.temperature[heating], curve.strain[heating]
    order = np.argsort(T, kind="stable")
    reach = PLATEAU_REACH * (a_f - a_s)
    at = np.interp([a_s - reach, a_f + reach], T[order], e[order])
    return float(at[0] - at[1])


def saturation_start(
    stresses: np.ndarray, strains: np.ndarray, k_bounds: tuple[float, float]
) -> tuple[float, float] | None:
    """(H_sat, k_H) of the least-squares H_sat (1 - exp(-k_H sigma)) through the points, or None
    when one stress level cannot tell the two apart. ``k_H`` is searched on a log grid."""
    sigma, h = np.asarray(stresses, float), np.asarray(strains, float)
    if np.unique(sigma).size < 2:
        return None
    best: tuple[float, float, float] | None = None
    for k in np.geomspace(*k_bounds, K_H_GRID):
        g = -np.expm1(-k * sigma)
        h_sat = float(g @ h / (g @ g))
        cost = float(np.sum((h_sat * g - h) ** 2))
        if best is None or cost < best[0]:
            best = (cost, h_sat, float(k))
    assert best is not None
    return best[1], best[2]


def _start(curves: Sequence[Curve], params: ParameterSet, law: str) -> dict[str, float]:
    """Starting values from the data (see the module docstring)."""
    tangents: list[Tangents | None] = []
    for c in curves:
        try:
            tangents.append(tangent_temperatures(c.temperature, c.strain))
        except TangentError:  # no plateaus or too steep a ramp to fit lines to: not a start
            tangents.append(None)
    usable = [(c, t) for c, t in zip(curves, tangents, strict=True) if t is not None]
    if len(usable) < 2:
        raise TangentError(
            f"isobaric start: the tangent method found the transformation on {len(usable)} of "
            f"{len(curves)} curves; Clausius-Clapeyron needs two stress levels"
        )
    start = clausius_clapeyron(np.array([c.stress for c, _ in usable]), [t for _, t in usable])
    values = {k: getattr(start, k) for k in TEMPERATURES}
    # each curve's heating window: its own tangents, else the Clausius-Clapeyron line's
    windows = [
        (t.As, t.Af) if t is not None
        else (start.As + c.stress / start.CA, start.Af + c.stress / start.CA)
        for c, t in zip(curves, tangents, strict=True)
    ]  # fmt: skip
    stress = np.array([c.stress for c in curves])
    elastic = stress * (1.0 / params["Em"] - 1.0 / params["Ea"])
    drops = [heating_drop(c, *w) for c, w in zip(curves, windows, strict=True)]
    h = np.array(drops) - elastic

    def inside(name: str, value: float) -> float:
        spec = params.parameter(name)
        return float(np.clip(value, spec.lower, spec.upper))

    if law == "constant":
        values["eps_L"] = inside("eps_L", float(np.mean(h)))
    else:
        k_spec = params.parameter("k_H")
        fitted = saturation_start(stress, h, (k_spec.lower, k_spec.upper))
        if fitted is not None:
            values |= {"H_sat": inside("H_sat", fitted[0]), "k_H": fitted[1]}
    return values


def joint_problem(
    curves: Sequence[Curve],
    free: tuple[str, ...] | None = None,
    kinetics: str = KINETICS,
    transformation_strain: str = TRANSFORMATION_STRAIN,
) -> Problem:
    """All curves in one problem, starting from the data (free: ``FREE_BY_LAW`` by default)."""
    zeros = {c.strain_zero for c in curves}
    if len(zeros) > 1:
        raise ValueError(
            "isobaric curves: some are zeroed at the hot end and some are not "
            f"({', '.join(f'{c.name}: {c.strain_zero}' for c in curves)}); fit them separately"
        )
    device = Isobaric()
    free = FREE_BY_LAW[transformation_strain] if free is None else free
    params = ParameterSet.from_specs(device.parameters, free)
    params = params.with_values(_start(curves, params, transformation_strain))
    experiments = tuple(
        curve_experiment(c, device, kinetics, transformation_strain) for c in curves
    )
    nuisances = (STRAIN_OFFSET,) if zeros == {"none"} else ()
    return Problem(device, experiments=experiments, params=params, nuisances=nuisances)


def held_out_problem(curves: Sequence[Curve], fitted: Problem) -> Problem:
    """The curves to predict with ``fitted``'s model form: no nuisance is fitted to them; a
    curve zeroed at the hot end is compared with the model zeroed there, one with an unknown
    zero with the model's strain as it is."""
    geometry = fitted.experiments[0].geometry
    experiments = tuple(
        curve_experiment(c, fitted.device, geometry["kinetics"], geometry["transformation_strain"])
        for c in curves
    )
    return Problem(fitted.device, experiments=experiments, params=fitted.params)
