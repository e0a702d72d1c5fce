"""Benchmark: ``calib batch`` at scale, N tiny synthetic sessions through the local pool.

Scenario: N copies of the bundled blocked-wire session cut to its first 3 s (one heating
step), each its own folder, fitted with one free parameter (h), no cleaning and at most
``MAX_NFEV`` evaluations: the fits are small on purpose, so the coordinator's share shows.
Printed: catalog writes per second (the catalog's ``add_fit`` alone), the coordinator's
resident memory after half and after all the sessions (and the growth per session between
the two), the index page's size, and the sessions per second through the pool.

    python benchmarks/bench_batch_scale.py [--sessions N] [--workers N]

The last line printed is one JSON object (benchmark contract in DESIGN.md); bench_batch.py
``--scale N`` adds these figures to its own.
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
import psutil

from calib.batch import BatchSettings, run_batch
from calib.catalog import Catalog
from calib.cleaning_stage import CleaningChoice
from calib.fit import FitOptions
from calib.pipeline import ParameterChoices

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "wire-blocked"
KEEP_ROWS = 300  # 3 s at 100 Hz: the preload and the first heating second
MAX_NFEV = 10
SETTINGS = BatchSettings(
    choices=ParameterChoices(free=("h",), start="defaults"),
    options=FitOptions(max_nfev=MAX_NFEV),
    cleaning=CleaningChoice(enabled=False, sensitivity=False),
)


def tiny_campaign(root: Path, sessions: int) -> None:
    """``sessions`` folders of the cut session, ten per day folder."""
    lines = (EXAMPLE / "loadcell.tsv").read_text().splitlines()[: KEEP_ROWS + 1]
    manifest = (EXAMPLE / "session.yaml").read_text()
    for i in range(sessions):
        folder = root / f"day{i // 10:04d}" / f"s{i % 10}"
        folder.mkdir(parents=True)
        (folder / "loadcell.tsv").write_text("\n".join(lines) + "\n")
        (folder / "session.yaml").write_text(
            manifest.replace("session: wire-blocked", f"session: w{i}")
        )


class TimedCatalog(Catalog):
    """The catalog, timing its add_fit calls (the writes the coordinator makes per session)."""

    seconds = 0.0
    writes = 0

    def add_fit(self, run_id, row):
        start = time.perf_counter()
        fit_id = super().add_fit(run_id, row)
        TimedCatalog.seconds += time.perf_counter() - start
        TimedCatalog.writes += 1
        return fit_id


def scale_run(folder: Path, sessions: int, *, workers: int) -> dict[str, float]:
    """The scale figures of one run of ``sessions`` tiny sessions in ``folder``."""
    import calib.batch

    root, out = folder / "campaign", folder / "out"
    tiny_campaign(root, sessions)
    me = psutil.Process()
    rss: dict[int, int] = {}

    def on_done(outcome) -> None:
        done = len(rss) + 1
        rss[done] = me.memory_info().rss

    original = calib.batch.Catalog
    calib.batch.Catalog = TimedCatalog
    try:
        start = time.perf_counter()
        summary = run_batch(root, out, settings=SETTINGS, workers=workers, on_done=on_done)
        wall = time.perf_counter() - start
    finally:
        calib.batch.Catalog = original
    assert len(summary.entries) == sessions
    assert all(e.row.status != "error" for e in summary.entries), "a tiny session failed"
    half, end = rss[sessions // 2], rss[sessions]
    return {
        "scale_sessions": sessions,
        "scale_sessions_per_s": round(sessions / wall, 2),
        "scale_catalog_writes_per_s": round(TimedCatalog.writes / TimedCatalog.seconds, 1),
        "scale_rss_half_mib": round(half / 2**20, 1),
        "scale_rss_mib": round(end / 2**20, 1),
        "scale_rss_growth_kib_per_session": round(
            (end - half) / 1024 / (sessions - sessions // 2), 2
        ),
        "scale_index_kib": round((out / "index.html").stat().st_size / 1024, 1),
        "scale_catalog_kib": round((out / "catalog.sqlite").stat().st_size / 1024, 1),
        "scale_write_s": round(summary.timings["write_s"], 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        figures = scale_run(Path(tmp), args.sessions, workers=args.workers)
        shutil.rmtree(tmp, ignore_errors=True)
    f = figures
    print(
        f"{f['scale_sessions']} tiny sessions: {f['scale_sessions_per_s']:.2f}/s through the pool; "
        f"{f['scale_catalog_writes_per_s']:.0f} catalog writes/s; coordinator RSS "
        f"{f['scale_rss_half_mib']:.0f} MiB after half, {f['scale_rss_mib']:.0f} MiB at the end "
        f"({f['scale_rss_growth_kib_per_session']:.1f} KiB per session); index "
        f"{f['scale_index_kib']:.0f} KiB, catalog {f['scale_catalog_kib']:.0f} KiB"
    )
    units = {k: "1" for k in figures} | {
        "scale_sessions_per_s": "1/s", "scale_catalog_writes_per_s": "1/s",
        "scale_rss_half_mib": "MiB", "scale_rss_mib": "MiB",
        "scale_rss_growth_kib_per_session": "KiB", "scale_index_kib": "KiB",
        "scale_catalog_kib": "KiB", "scale_write_s": "s",
    }  # fmt: skip
    print(json.dumps({"benchmark": "batch_scale", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
