"""Benchmark: ``calib batch`` throughput, in one process against a local process pool.

Scenario: a campaign folder of N sessions (copies of the two bundled examples, alternating, in
their own folders; 20 by default), fitted with the default settings (cleaning on; the
sensitivity refits only with ``--sensitivity``). Each run is a fresh process, as a user runs
``calib batch`` (its imports included): first ``--workers 1`` (in that process, one session
after the other: the baseline), then ``--workers N`` (a pool; its forkserver started first
thing, as the command does), then the pool's command again, when every session is unchanged
and skipped.

Printed, besides sessions per second and the wall-clock speed-up (which depends on what else
the machine runs), where the pool's time goes, from each task's wall and CPU time in its
worker: the pool's start-up (until its first task starts), the workers' idle time, each task's
CPU in a worker against in one process, the extra CPU of each worker's first task (numba
loading its cache, first calls in a fresh process), the coordinator's own CPU (imports, keys,
writes, index), and the speed-up the CPU times allow (the pool run's imports plus all its
tasks' CPU, as one process would spend it, over the pool's critical path: its imports plus its
busiest worker's CPU plus the index; less dependent on the load than the wall times, though a
task's CPU time still grows when other processes share the cores); and the cost of an
unchanged (skipped) session. ``--scale N`` adds a run of N tiny synthetic sessions
(bench_batch_scale.py: catalog writes per second, the coordinator's memory against the number
of sessions, the size of the index page).

    python benchmarks/bench_batch.py [--quick] [--workers N] [--sessions N] [--scale N]

The last line printed is one JSON object (benchmark contract in DESIGN.md).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import _support  # noqa: F401  (this checkout and tests/ on sys.path: see _support.py)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def campaign(root: Path, sessions: int) -> int:
    """``sessions`` copies of the examples (alternating) under ``root``; returns the number."""
    examples = sorted(p.parent for p in EXAMPLES.glob("*/session.yaml"))
    for i in range(sessions):
        example = examples[i % len(examples)]
        shutil.copytree(example, root / f"day{i // len(examples) + 1}" / example.name)
    return sessions


def run_fresh(root: Path, out: Path, workers: int, sensitivity: bool) -> dict:
    """One ``calib batch`` run in a new process (`_driver`); its figures, with its wall time
    from the interpreter's start to its exit."""
    argv = [sys.executable, __file__, "--driver", str(root), str(out), str(workers)]
    argv += ["--sensitivity"] if sensitivity else []
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"the run failed:\n{done.stderr}")
    return json.loads(done.stdout.splitlines()[-1]) | {"wall_s": time.perf_counter() - start}


def _driver(root: Path, out: Path, workers: int, sensitivity: bool) -> None:
    """The child of `run_fresh`: what ``calib batch`` does, its figures as JSON on stdout."""
    start, cpu = time.perf_counter(), time.process_time()
    if workers > 1:
        from calib.worker_guard import start_forkserver

        start_forkserver()  # as the command does, before its own imports
    from calib.batch import BatchSettings, run_batch
    from calib.cleaning_stage import CleaningChoice

    import_s, import_cpu_s = time.perf_counter() - start, time.process_time() - cpu
    settings = BatchSettings(cleaning=CleaningChoice(enabled=True, sensitivity=sensitivity))
    summary = run_batch(root, out, settings=settings, workers=workers)
    outcomes = summary.outcomes
    print(
        json.dumps(
            {
                "import_s": import_s,
                "import_cpu_s": import_cpu_s,
                "coordinator_cpu_s": time.process_time() - cpu,
                "timings": summary.timings,
                "failed": summary.failed,
                "skipped": summary.skipped,
                "tasks": [
                    [o.task.name, o.worker, o.cpu_s, o.wall_s, o.started_at] for o in outcomes
                ],
            }
        )
    )


def breakdown(run: dict, workers: int) -> dict[str, float]:
    """Where a run's time went, from its tasks (see the module docstring)."""
    tasks, timings = run["tasks"], run["timings"]
    if not tasks:
        return {}
    started = timings["compute_started_at"]
    span = max(t[4] + t[3] for t in tasks) - started
    per_worker: dict[int, float] = defaultdict(float)
    for _, worker, cpu, _, _ in tasks:
        per_worker[worker] += cpu
    busy = sum(t[3] for t in tasks)
    return {
        "startup_s": min(t[4] for t in tasks) - started,
        "idle_s": max(span * min(workers, len(per_worker)) - busy, 0.0),
        "task_cpu_s": sum(t[2] for t in tasks),
        "max_worker_cpu_s": max(per_worker.values()),
    }


def first_task_extra_cpu(pool: dict, baseline: dict) -> float:
    """Mean extra CPU of each worker's first task over the same session's CPU in the baseline
    (numba cache loads and first calls, which the baseline's process paid in its own first)."""
    reference = {name: cpu for name, _, cpu, _, _ in baseline["tasks"][1:]}
    firsts: dict[int, list] = {}
    for task in sorted(pool["tasks"], key=lambda t: t[4]):
        firsts.setdefault(task[1], task)
    extras = [t[2] - reference[t[0]] for t in firsts.values() if t[0] in reference]
    return statistics.mean(extras) if extras else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="4 sessions")
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--sessions", type=int, default=20)
    parser.add_argument("--sensitivity", action="store_true", help="with the refits (x4 work)")
    parser.add_argument("--scale", type=int, default=0, help="also N tiny synthetic sessions")
    parser.add_argument("--driver", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.driver:
        root, out, workers = args.driver
        _driver(Path(root), Path(out), int(workers), args.sensitivity)
        return
    n = 4 if args.quick else args.sessions
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "campaign"
        campaign(root, n)
        serial = run_fresh(root, Path(tmp) / "serial", 1, args.sensitivity)
        pool = run_fresh(root, Path(tmp) / "pool", args.workers, args.sensitivity)
        rerun = run_fresh(root, Path(tmp) / "pool", args.workers, args.sensitivity)
        scale = {}
        if args.scale:
            from bench_batch_scale import scale_run

            scale = scale_run(Path(tmp) / "scale", args.scale, workers=args.workers)
    assert serial["failed"] == pool["failed"] == 0, "a bundled example did not converge"
    assert rerun["skipped"] == n
    s, p = breakdown(serial, 1), breakdown(pool, args.workers)
    serial_s, pool_s = serial["wall_s"], pool["wall_s"]
    # the pool's critical path in CPU: its imports (the forkserver's run beside the
    # coordinator's), its busiest worker, the index written after the last task; against
    # the same work done by one process (the imports once, every task). Both from the pool's
    # run, as the CPU time of a task grows when other processes share the cores' caches
    critical_cpu_s = pool["import_cpu_s"] + p["max_worker_cpu_s"] + pool["timings"]["index_s"]
    one_process_cpu_s = pool["import_cpu_s"] + p["task_cpu_s"] + pool["timings"]["index_s"]
    figures = {
        "sessions": n,
        "workers": args.workers,
        "cores": os.cpu_count(),
        "in_process_sessions_per_s": round(n / serial_s, 3),
        "pool_sessions_per_s": round(n / pool_s, 3),
        "pool_speedup": round(serial_s / pool_s, 2),
        "in_process_s": round(serial_s, 2),
        "pool_s": round(pool_s, 2),
        "in_process_cpu_s": round(serial["coordinator_cpu_s"], 2),
        "import_cpu_s": round(serial["import_cpu_s"], 2),
        "in_process_task_cpu_per_session_s": round(s["task_cpu_s"] / n, 3),
        "pool_task_cpu_per_session_s": round(p["task_cpu_s"] / n, 3),
        "pool_first_task_extra_cpu_s": round(first_task_extra_cpu(pool, serial), 3),
        "pool_busiest_worker_cpu_s": round(p["max_worker_cpu_s"], 2),
        "pool_cpu_speedup": round(one_process_cpu_s / critical_cpu_s, 2),
        "in_process_cpu_over_pool_critical": round(serial["coordinator_cpu_s"] / critical_cpu_s, 2),
        "pool_startup_s": round(p["startup_s"], 3),
        "pool_idle_s": round(p["idle_s"], 2),
        "pool_coordinator_cpu_s": round(pool["coordinator_cpu_s"], 3),
        "pool_plan_s": round(pool["timings"]["plan_s"], 3),
        "pool_write_s": round(pool["timings"]["write_s"], 3),
        "pool_index_s": round(pool["timings"]["index_s"], 3),
        "unchanged_rerun_s": round(rerun["wall_s"], 3),
        "skipped_session_ms": round(1000 * rerun["timings"]["plan_s"] / n, 2),
        **scale,
    }
    f = figures
    print(
        f"{n} sessions: in process {serial_s:.1f} s ({n / serial_s:.2f}/s); pool of "
        f"{args.workers} {pool_s:.1f} s ({n / pool_s:.2f}/s): x{f['pool_speedup']:.2f} wall "
        f"(depends on the machine's load), x{f['pool_cpu_speedup']:.2f} from CPU times"
    )
    print(
        f"CPU: imports {f['import_cpu_s']:.2f} s; per session {s['task_cpu_s'] / n:.2f} s in "
        f"process, {p['task_cpu_s'] / n:.2f} s in a worker; each worker's first task "
        f"+{f['pool_first_task_extra_cpu_s']:.2f} s; busiest worker {p['max_worker_cpu_s']:.1f} s;"
        f" coordinator {f['pool_coordinator_cpu_s']:.2f} s (keys {f['pool_plan_s']:.2f} s wall, "
        f"writes {f['pool_write_s']:.2f} s, index {f['pool_index_s']:.2f} s)"
    )
    print(
        f"pool wall: start-up {f['pool_startup_s']:.2f} s until the first task, idle "
        f"{f['pool_idle_s']:.1f} worker-s; unchanged rerun {f['unchanged_rerun_s']:.2f} s "
        f"({f['skipped_session_ms']:.1f} ms per skipped session, after the imports)"
    )
    if scale:
        print(
            f"scale: {f['scale_sessions']} tiny sessions, {f['scale_catalog_writes_per_s']:.0f} "
            f"catalog writes/s, coordinator RSS {f['scale_rss_mib']:.0f} MiB at the end "
            f"(+{f['scale_rss_growth_kib_per_session']:.1f} KiB/session over the second half), "
            f"index {f['scale_index_kib']:.0f} KiB"
        )
    units = {k: "s" if k.endswith("_s") else "1" for k in figures} | {
        "in_process_sessions_per_s": "1/s", "pool_sessions_per_s": "1/s",
        "skipped_session_ms": "ms", "scale_catalog_writes_per_s": "1/s", "scale_rss_mib": "MiB",
        "scale_rss_growth_kib_per_session": "KiB", "scale_index_kib": "KiB",
    }  # fmt: skip
    units = {k: u for k, u in units.items() if k in figures}
    print(json.dumps({"benchmark": "batch", "figures": figures, "units": units}))


if __name__ == "__main__":
    main()
