"""Benchmark: ``calib batch`` throughput, in one process against a local process pool.

Scenario: a campaign folder of N sessions (copies of the two bundled examples in their own
folders), fitted with the default settings (quick: without the cleaning-sensitivity refits):
first in this process, one session after the other (the baseline), then by a process pool of
``--workers`` workers (their start-up included), then again with the pool's catalog, when
every session is unchanged and skipped. Printed: sessions per second of each, the pool's speed-up
over the baseline, and the time of the all-skipped rerun (hashing every input file).

    python benchmarks/bench_batch.py [--quick] [--workers N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)

from calib.batch import BatchSettings, run_batch
from calib.cleaning_stage import CleaningChoice

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def campaign(root: Path, copies: int) -> int:
    """``copies`` of each example under ``root``; returns the number of sessions."""
    examples = sorted(p.parent for p in EXAMPLES.glob("*/session.yaml"))
    for i in range(copies):
        for example in examples:
            shutil.copytree(example, root / f"day{i + 1}" / example.name)
    return copies * len(examples)


def timed(function) -> tuple[float, object]:
    start = time.perf_counter()
    value = function()
    return time.perf_counter() - start, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="under a minute")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    args = parser.parse_args()
    copies = 2 if args.quick else 4
    settings = BatchSettings(cleaning=CleaningChoice(enabled=True, sensitivity=not args.quick))

    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "campaign"
        n = campaign(root, copies)
        serial_s, serial = timed(lambda: run_batch(root, Path(tmp) / "serial", settings=settings))
        pool_out = Path(tmp) / "pool"
        pool_s, pooled = timed(
            lambda: run_batch(root, pool_out, settings=settings, workers=args.workers)
        )
        rerun_s, rerun = timed(
            lambda: run_batch(root, pool_out, settings=settings, workers=args.workers)
        )
    assert serial.failed == pooled.failed == 0, "a bundled example did not converge"
    assert rerun.skipped == n
    figures = {
        "sessions": n,
        "workers": args.workers,
        "cores": os.cpu_count(),
        "in_process_sessions_per_s": round(n / serial_s, 3),
        "pool_sessions_per_s": round(n / pool_s, 3),
        "pool_speedup": round(serial_s / pool_s, 2),
        "in_process_s": round(serial_s, 2),
        "pool_s": round(pool_s, 2),
        "unchanged_rerun_s": round(rerun_s, 3),
    }
    print(
        f"{n} sessions: in process {serial_s:.1f} s ({n / serial_s:.2f}/s); pool of "
        f"{args.workers} {pool_s:.1f} s ({n / pool_s:.2f}/s, x{serial_s / pool_s:.2f}); "
        f"unchanged rerun {rerun_s:.2f} s"
    )
    units = {k: "1" for k in figures} | {
        "in_process_sessions_per_s": "1/s", "pool_sessions_per_s": "1/s",
        "in_process_s": "s", "pool_s": "s", "unchanged_rerun_s": "s",
    }  # fmt: skip
    print(json.dumps({"benchmark": "batch", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
