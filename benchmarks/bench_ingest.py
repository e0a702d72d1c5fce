"""Benchmark: session ingest of a 600,000-row logger CSV against a bare ``pandas.read_csv``,
and MCAP read throughput.

Scenario: a logger CSV with a time column and 3 channels (600,000 rows, 1 kHz), read through
``load_session`` (manifest validation, unit conversion, a 50 N/V load-cell scale, time checks,
SHA-256 of the raw file, Traces). Baseline, in the same run and on the same file: a bare
``pandas.read_csv(path)``. Contract (issue 4): ingest <= 1.5x the baseline's time, peak memory
<= 3x the parsed arrays' size (rows x 4 columns x 8 bytes); peak memory is the tracemalloc peak
(Python and numpy allocations) during ``load_session``. MCAP: a Recording written by
``write_recording_mcap`` is read back by ``read_recording_mcap`` (MB of file per second).

    python benchmarks/bench_ingest.py [--quick]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
import tracemalloc
from pathlib import Path

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)
import numpy as np
import pandas as pd
import yaml

from ingest.mcap_export import read_recording_mcap, write_recording_mcap
from ingest.session import load_session

ROWS = 600_000
SEED = 4  # the benchmark's data are random but fixed
MANIFEST = {
    "session": "bench-ingest", "device": "sma_wire", "ambient_c": 23.0,
    "protocol": {"kind": "current", "unit": "A", "steps": [[0.0, 0.0], [1.0, 0.45]]},
    "sensors": {"logger": {
        "file": "log.csv", "format": "csv", "time": {"column": "t_s", "unit": "s"},
        "channels": {"force": {"column": "F_V", "unit": "V", "scale": 50.0},
                     "temperature": {"column": "T_C", "unit": "degC"},
                     "displacement": {"column": "x_mm", "unit": "mm"}}}},
}  # fmt: skip


def write_session(folder: Path, rows: int) -> Path:
    rng = np.random.default_rng(SEED)
    frame = pd.DataFrame({
        "t_s": np.arange(rows) * 1e-3,
        "F_V": 0.1 + 0.01 * rng.standard_normal(rows),
        "T_C": 25.0 + rng.standard_normal(rows),
        "x_mm": 2.0 + 0.1 * rng.standard_normal(rows),
    })  # fmt: skip
    frame.to_csv(folder / "log.csv", index=False, float_format="%.6f")
    (folder / "session.yaml").write_text(yaml.safe_dump(MANIFEST), encoding="utf-8")
    return folder


def paired_times(folder: Path, repeats: int) -> tuple[float, float, float]:
    """Median seconds of the baseline and of ingest, and the median of their per-pair ratios."""
    pairs = []
    for _ in range(repeats):
        start = time.perf_counter()
        pd.read_csv(folder / "log.csv")
        middle = time.perf_counter()
        load_session(folder)
        pairs.append((middle - start, time.perf_counter() - middle))
    base = statistics.median(p[0] for p in pairs)
    ours = statistics.median(p[1] for p in pairs)
    return base, ours, statistics.median(p[1] / p[0] for p in pairs)


def peak_mb(folder: Path) -> float:
    tracemalloc.start()
    load_session(folder)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 1e6


def mcap_read(folder: Path, samples: int, repeats: int) -> tuple[float, float]:
    """File size [MB] and read throughput [MB/s] of a written Recording of ``samples`` rows."""
    recording = load_session(folder).recording
    short = {
        name: type(t)(
            channel=t.channel,
            unit=t.unit,
            time=t.time[:samples],
            values=t.values[:samples],
            provenance=t.provenance,
        )
        for name, t in recording.traces.items()
    }
    path = write_recording_mcap(
        type(recording)(recording.session, short, recording.meta), folder / "rec.mcap"
    )
    size = path.stat().st_size / 1e6
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        read_recording_mcap(path)
        seconds.append(time.perf_counter() - start)
    return size, size / statistics.median(seconds)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats, a smaller MCAP")
    quick = parser.parse_args().quick
    repeats, mcap_samples = (5, 20_000) if quick else (15, 100_000)
    with tempfile.TemporaryDirectory() as tmp:
        folder = write_session(Path(tmp), ROWS)
        load_session(folder)  # warm up: imports, page cache
        base_s, ingest_s, ratio = paired_times(folder, repeats)
        peak = peak_mb(folder)
        parsed = ROWS * 4 * 8 / 1e6
        size_mb, mcap_mb_s = mcap_read(folder, mcap_samples, 3)
    print(
        f"pandas.read_csv: {base_s * 1e3:.1f} ms; load_session: {ingest_s * 1e3:.1f} ms; "
        f"ratio {ratio:.2f} (contract <= 1.5)"
    )
    print(
        f"peak memory {peak:.1f} MB for {parsed:.1f} MB of parsed arrays: "
        f"{peak / parsed:.2f}x (contract <= 3)"
    )
    print(f"MCAP read-back: {size_mb:.2f} MB ({3 * mcap_samples} messages) at {mcap_mb_s:.2f} MB/s")
    figures = {"rows": ROWS, "pandas_read_csv_s": base_s, "ingest_s": ingest_s,
               "time_ratio": ratio, "peak_mb": peak, "parsed_mb": parsed,
               "memory_ratio": peak / parsed, "mcap_mb": size_mb,
               "mcap_read_mb_per_s": mcap_mb_s}  # fmt: skip
    units = {"rows": "1", "pandas_read_csv_s": "s", "ingest_s": "s", "time_ratio": "1",
             "peak_mb": "MB", "parsed_mb": "MB", "memory_ratio": "1", "mcap_mb": "MB",
             "mcap_read_mb_per_s": "MB/s"}  # fmt: skip
    print(json.dumps({"benchmark": "ingest", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
