"""Defaults that follow the campaign: which parameters to free, which nuisances, which start.

A device declares a default free set for one session. A campaign says more:
- sessions at two or more stress levels (dead weights, preloads, imposed stresses) make the
  Clausius-Clapeyron slopes CA and CM observable (the transformation window shifts by
  sigma/C), so CA is freed with As/Af and CM with Ms/Mf (SEED_NOTES B 1.6);
- strain recorded by an export that zeroes it at one end of the loop (the first, last, smallest
  or hottest sample is exactly 0) has an unknown reference length: each session gets its own
  strain offset;
- the tangent start (ASTM E3097) is taken where the sessions hold temperature-deformation loops.

Each decision comes with a one-line reason, written to fit.json (``method_info.defaults``) and
the report. The user's ``--free``, ``--per-session`` and ``--start`` always win. Pure numerics.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from calib.data_start import DISTINCT_STRESS_SPREAD
from calib.problem import ChannelOffset, ExperimentData, Nuisance
from models.base import Device
from models.errors import ParameterError, ProtocolError, SetupError, SimulationError
from models.material import STRESS_SLOPES
from models.parameters import ParameterSet

# 10 % strain: more than any SMA's transformation strain, so the bound never binds a real fit
STRAIN_OFFSET = Nuisance(ChannelOffset("strain"), -0.1, 0.1)


@dataclass(frozen=True)
class CampaignDefaults:
    """What the campaign adds to the device's defaults, with the reason for each choice."""

    free: tuple[str, ...]
    nuisances: tuple[Nuisance, ...]
    notes: tuple[str, ...]

    def to_dict(self) -> dict[str, object]:
        return {
            "free": list(self.free),
            "per_session": [n.name for n in self.nuisances],
            "notes": list(self.notes),
        }


def session_stress(
    device: Device, experiment: ExperimentData, params: ParameterSet
) -> float | None:
    """The median stress [Pa] a session imposes (its stress input) or the device carries
    (its simulated ``stress`` output at ``params``); None when the device says nothing."""
    if "stress" in experiment.inputs:
        return float(np.median(experiment.inputs["stress"].values))
    if "stress" not in {o.name for o in device.outputs}:
        return None
    try:
        simulation = device.simulate(
            params, experiment.inputs, experiment.times, setup=experiment.setup
        )
    except (SimulationError, ParameterError, ProtocolError, SetupError):
        return None
    return float(np.median(simulation["stress"]))


def distinct_stress_levels(stresses: Sequence[float | None]) -> bool:
    """Two or more known stresses at least DISTINCT_STRESS_SPREAD (of the largest) apart."""
    known = np.array([s for s in stresses if s is not None], dtype=float)
    if known.size < 2:
        return False
    return float(np.ptp(known) / max(float(np.max(np.abs(known))), 1.0)) >= DISTINCT_STRESS_SPREAD


def _temperature_at(experiment: ExperimentData, time: np.ndarray) -> np.ndarray | None:
    for target in experiment.targets:
        if target.channel == "temperature":
            return np.interp(time, target.time, target.values)
    if "temperature" in experiment.inputs:
        return experiment.inputs["temperature"].value_at(time)
    return None


def zeroed_strain(experiment: ExperimentData) -> bool:
    """Whether the session's strain was zeroed by its export (exactly 0 at the first, last,
    smallest or hottest sample) and the model does not already zero its prediction the same
    way (``geometry.strain_zero``)."""
    if experiment.geometry.get("strain_zero", "none") != "none":
        return False
    for target in experiment.targets:
        if target.channel != "strain" or not target.values.size:
            continue
        v = target.values
        candidates = [v[0], v[-1], np.min(v)]
        temperature = _temperature_at(experiment, target.time)
        if temperature is not None:
            candidates.append(v[int(np.argmax(temperature))])
        return any(x == 0.0 for x in candidates)
    return False


def campaign_defaults(
    device: Device,
    experiments: Sequence[ExperimentData],
    *,
    params: ParameterSet,
    free_given: bool,
    per_session_given: bool,
) -> CampaignDefaults:
    """The free set and nuisances the campaign implies (unchanged where the user chose)."""
    free = tuple(params.free)
    notes: list[str] = []
    nuisances: list[Nuisance] = []
    if free_given:
        notes.append("free parameters: as given by --free")
    else:
        stresses = [session_stress(device, e, params) for e in experiments]
        levels = sorted({round(s / 1e6, 1) for s in stresses if s is not None})
        if distinct_stress_levels(stresses):
            for slope, temperatures in STRESS_SLOPES:
                if slope in params and slope not in free and set(temperatures) & set(free):
                    free += (slope,)
                    notes.append(
                        f"{slope} freed: the sessions span {len(levels)} stress levels "
                        f"({', '.join(f'{x:g}' for x in levels)} MPa), which separate it from "
                        f"{'/'.join(temperatures)} (Clausius-Clapeyron)"
                    )
        elif any(slope in params for slope, _ in STRESS_SLOPES):
            if not levels:
                reason = "the device reports no stress"
            elif len(levels) == 1:
                reason = f"one stress level ({levels[0]:g} MPa)"
            else:
                reason = (
                    f"the stress levels ({', '.join(f'{x:g}' for x in levels)} MPa) lie within "
                    f"{DISTINCT_STRESS_SPREAD:.0%} of each other"
                )
            notes.append(f"CA, CM keep the model's default free set: {reason}")
        notes.append(f"free parameters: {', '.join(free)} (the model's default and the above)")
    if per_session_given:
        notes.append("per-session parameters: as given")
    elif any(zeroed_strain(e) for e in experiments):
        nuisances.append(STRAIN_OFFSET)
        notes.append(
            "offset.strain per session: the recorded strain is zeroed at one end of the loop, "
            "so each session's reference length is unknown"
        )
    return CampaignDefaults(free, tuple(nuisances), tuple(notes))
