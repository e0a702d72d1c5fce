"""The real HX711 load-cell log: reader, glitch flagging, and the calibration of the clean steps.

Data: mvsivaselvan/CIE324-Swing-Project calibration/LoadCellCalibrationData.txt (SOURCES.md
section 3.2): two load cells in series (columns 11 and 12), weights on in 10 lb steps up to
40 lb and off again, about 10 Hz; the authors' scale is about 1 lb per 1000 counts
(calibration/loadCellCal.m draws 10-lb grid lines "using a calibration factor 1lb/1000units").
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from smacal_testing import external
from support.hx711_csv import read_hx711_log

from ingest.cleaning import clean_series
from ingest.errors import DataFormatError
from ingest.kalman import ChannelSettings

LOG = external("mvsivaselvan_CIE324-Swing-Project/calibration/LoadCellCalibrationData.txt")
WEIGHTS_LB = np.array([0.0, 10.0, 20.0, 30.0, 40.0, 30.0, 20.0, 10.0, 0.0])  # SOURCES.md 3.2
AUTHORS_COUNTS_PER_LB = 1000.0  # loadCellCal.m: "calibration factor 1lb/1000units"
AUTHORS_RTOL = 0.05  # "about 1 lb per 1000 counts": checked by eye against 10 000-count grid lines
CELLS_AGREE_RTOL = (
    0.02  # loadCellCal.m: "the two lines overlap" (800 counts at 40 lb, a line width)
)
RAW_MEDIAN_RTOL = 0.005  # the authors' own way (spikes out, plateau level) on the raw counts
GLITCH_BELOW = -(2**22)  # HX711 glitches read about -2^23 counts (SOURCES.md 3.2)
TRANSITION_GAP = 20  # samples (2 s): level changes closer than this are one weight change
SETTLE = 30  # samples (3 s) after a weight change before the plateau counts (weights swing)
# strain-gauge cells leak no charge: the force model without its drifting bias
SETTINGS = ChannelSettings(model="force", drift=False)


def plateaus(jumps: np.ndarray, n: int) -> list[tuple[int, int]]:
    """(start, stop) sample ranges between weight changes, found from the filter's level changes."""
    changes = np.flatnonzero(jumps > 0)
    groups = np.split(changes, np.flatnonzero(np.diff(changes) > TRANSITION_GAP) + 1)
    edges = [0] + [i for g in groups for i in (int(g[0]), int(g[-1]))] + [n]
    return [(a + (SETTLE if a else 0), b) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def counts_per_lb(levels: np.ndarray) -> float:
    slope, _ = np.polyfit(WEIGHTS_LB, levels, 1)
    return float(slope)


@pytest.fixture(scope="module")
def cleaned() -> dict[str, tuple]:
    log = read_hx711_log(LOG, {"cell_a": 11, "cell_b": 12})
    return {
        name: (counts, clean_series(name, "count", log.time, values=counts, settings=SETTINGS)[0])
        for name, counts in log.counts.items()
    }


def test_reader_gives_raw_counts_and_time() -> None:
    log = read_hx711_log(LOG, {"cell_a": 11, "cell_b": 12})
    assert log.time.size == 1324 and log.time[0] == pytest.approx(23.682)  # first row: millis 23682
    assert log.counts["cell_a"][0] == 5864.0 and log.counts["cell_b"][0] == 12464.0
    assert np.sum(log.counts["cell_a"] < GLITCH_BELOW) == 4  # raw: glitches untouched
    assert log.provenance["cell_b"].locator.startswith("column 12")


@pytest.mark.parametrize("name", ["cell_a", "cell_b"])
def test_every_glitch_is_flagged_and_none_survives(cleaned: dict, name: str) -> None:
    raw, run = cleaned[name]
    glitches = np.flatnonzero(raw < GLITCH_BELOW)
    assert glitches.size == 4
    assert np.all(run.flags[glitches] == 1)
    good = raw[raw >= GLITCH_BELOW]
    assert run.states[:, 0].min() > good.min() and run.states[:, 0].max() < good.max()


@pytest.mark.parametrize("name", ["cell_a", "cell_b"])
def test_clean_steps_give_the_authors_calibration(cleaned: dict, name: str) -> None:
    raw, run = cleaned[name]
    ranges = plateaus(run.jumps, raw.size)
    assert len(ranges) == WEIGHTS_LB.size  # 0, 10, 20, 30, 40, 30, 20, 10, 0 lb
    clean_levels = np.array([np.mean(run.states[a:b, 0]) for a, b in ranges])
    slope = counts_per_lb(clean_levels - clean_levels[0])
    assert slope == pytest.approx(AUTHORS_COUNTS_PER_LB, rel=AUTHORS_RTOL)
    raw_levels = np.array([np.median(raw[a:b][raw[a:b] >= GLITCH_BELOW]) for a, b in ranges])
    assert slope == pytest.approx(counts_per_lb(raw_levels), rel=RAW_MEDIAN_RTOL)


def test_both_cells_give_the_same_factor(cleaned: dict) -> None:
    slopes = []
    for raw, run in cleaned.values():
        ranges = plateaus(run.jumps, raw.size)
        slopes.append(counts_per_lb(np.array([np.mean(run.states[a:b, 0]) for a, b in ranges])))
    assert slopes[0] == pytest.approx(slopes[1], rel=CELLS_AGREE_RTOL)


def test_reader_errors_name_the_line(tmp_path: Path) -> None:
    bad = tmp_path / "log.txt"
    bad.write_text("100,1,2\n200,1\n", encoding="ascii")
    with pytest.raises(
        DataFormatError, match=r"log.txt: line 2: expected 3 comma-separated fields, found 2"
    ):
        read_hx711_log(bad, {"cell": 2}, n_columns=3)
    bad.write_text("100,1,2\n100,1,2\n", encoding="ascii")
    with pytest.raises(DataFormatError, match=r"line 2: field 'time': millis must increase"):
        read_hx711_log(bad, {"cell": 2}, n_columns=3)
    bad.write_text("100,1,2\n200,x,2\n", encoding="ascii")
    with pytest.raises(DataFormatError, match=r"line 2: expected a number, found 'x'"):
        read_hx711_log(bad, {"cell": 2}, n_columns=3)
