"""What the cleaning stage flags in a channel, as a list a person can read before the fit.

Pure numerics on a `ingest.cleaning.ChannelCleaning`: the samples the Kalman gate flagged as
outliers (their times and raw values) and the level changes it found. No second rule: these
are the stage's own flags, so ``calib inspect`` names exactly the samples ``calib fit`` leaves
out. The gate marks a level change on each sample where the filter took a new level; a
transition that takes a few samples (a weight swinging on) is several of them, so those no
further apart than the gate's longest wait for a run to settle (``RUN_WAIT_FACTOR *
(max_spike_run + 1)`` samples) are shown as one step, from the smoothed level before its first
sample to the level at its last.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ingest.cleaning import ChannelCleaning
from ingest.kalman_gating import FLAG_OUTLIER, RUN_WAIT_FACTOR


@dataclass(frozen=True, kw_only=True)
class Step:
    """A level change from ``start_s`` to ``end_s`` [s]: the smoothed level before its first
    sample and at its last [channel unit], and how many samples the gate marked in it."""

    start_s: float
    end_s: float
    before: float
    after: float
    samples: int


@dataclass(frozen=True, kw_only=True)
class ChannelGlitches:
    """One channel's flagged samples (times [s], raw values and the smoothed level there
    [unit]) and its level changes."""

    channel: str
    unit: str
    samples: int
    outlier_times: np.ndarray
    outlier_values: np.ndarray
    outlier_levels: np.ndarray
    steps: tuple[Step, ...]
    level_changes: int
    missing: int
    gate_chi2: float

    @property
    def outliers(self) -> int:
        return int(self.outlier_times.size)


def channel_glitches(cleaning: ChannelCleaning) -> ChannelGlitches:
    """The outliers and level changes the cleaning stage flagged in one channel."""
    raw, report = cleaning.raw, cleaning.report
    flagged = np.flatnonzero(cleaning.flags == FLAG_OUTLIER)
    level = cleaning.states[:, 0]
    marked = np.flatnonzero(cleaning.jumps > 0)
    apart = RUN_WAIT_FACTOR * (report.max_spike_run + 1)
    groups = np.split(marked, np.flatnonzero(np.diff(marked) > apart) + 1) if marked.size else []
    steps = tuple(
        Step(
            start_s=float(raw.time[g[0]]),
            end_s=float(raw.time[g[-1]]),
            before=float(level[max(g[0] - 1, 0)]),
            after=float(level[g[-1]]),
            samples=int(g.size),
        )
        for g in groups
    )
    return ChannelGlitches(
        channel=report.channel,
        unit=report.unit,
        samples=report.samples,
        outlier_times=raw.time[flagged],
        outlier_values=raw.values[flagged],
        outlier_levels=level[flagged],
        steps=steps,
        level_changes=report.level_changes,
        missing=report.missing,
        gate_chi2=report.gate_chi2,
    )


def largest_outliers(glitches: ChannelGlitches, count: int) -> np.ndarray:
    """Indices into the outlier arrays, in time order, of the ``count`` outliers farthest from
    the smoothed level (all of them when there are no more than ``count``)."""
    distance = np.abs(glitches.outlier_values - glitches.outlier_levels)
    return np.sort(np.argsort(-distance, kind="stable")[:count])
