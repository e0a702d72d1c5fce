"""The ``calib`` command line: parse arguments, call one library function, map errors to exits.

Exit codes (DESIGN.md): 0 success; 1 the work ran but failed (a fit that did not converge or
did not identify its parameters, results still written); 2 bad input or usage. Bad input prints
one line to stderr; any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from rich.markup import escape
from rich.table import Table

from calib import __version__
from calib.errors import bad_input_errors
from calib.terminal import Progress, print_result, stdout_console

if TYPE_CHECKING:
    from calib.fit import FitOptions

# 0: success (status converged); 1: the work ran but gave no valid calibration (status failed or
# not_identified; fit.json and the report are written); 2: bad input or usage, nothing written
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="calib", description="Calibrate SMA actuator models against lab recordings."
    )
    parser.add_argument("--version", action="version", version=f"calib (smacal) {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    models = sub.add_parser("models", help="list the devices, their inputs, outputs and parameters")
    models.add_argument("--json", action="store_true", help="print JSON instead of tables")

    sim = sub.add_parser("simulate", help="simulate a device into a CSV table")
    sim.add_argument("model", help="a name from `calib models`")
    _add_parameter_options(sim)
    sim.add_argument("--protocol", type=Path, help="protocol YAML (default: the seed experiment's)")
    sim.add_argument(
        "--session", type=Path, help="take geometry, load and protocol from this session"
    )
    sim.add_argument("--t-end", type=float, help="end time [s]")
    sim.add_argument("--dt", type=float, default=0.01, help="output spacing [s] (default 0.01)")
    sim.add_argument("--out", type=Path, required=True, help="CSV file to write")

    fit = sub.add_parser("fit", help="fit a model to one or more sessions")
    fit.add_argument(
        "sessions", nargs="+", type=Path, metavar="SESSION", help="session folder or session.yaml"
    )
    fit.add_argument("--model", help="device to fit (default: the sessions' device)")
    _add_fit_options(fit)
    fit.add_argument(
        "--per-session",
        metavar="NAME,NAME",
        help="parameters free per session: time_offset, ambient_c, offset.<channel>, geometry.<key>",
    )
    fit.add_argument("--max-nfev", type=int, help="stop after this many model evaluations")
    fit.add_argument(
        "--profile-ci",
        action="store_true",
        help="95 %% intervals by profile likelihood (several fits per parameter)",
    )
    fit.add_argument("--emcee-steps", type=int, help="emcee steps per walker (default 600)")
    fit.add_argument("--emcee-walkers", type=int, help="emcee walkers (default 32)")
    fit.add_argument("--emcee-burn", type=int, help="emcee burn-in steps discarded (default 200)")
    fit.add_argument("--workers", type=int, help="emcee: processes for the walkers (default 1)")
    fit.add_argument(
        "--validate",
        nargs="+",
        type=Path,
        default=[],
        metavar="SESSION",
        help="sessions to predict with the fitted parameters, without refitting",
    )
    fit.add_argument("--out", type=Path, required=True, help="folder for fit.json and report.html")

    batch = sub.add_parser(
        "batch", help="fit every session under a folder; catalog, reports and an index page"
    )
    batch.add_argument("root", type=Path, metavar="ROOT", help="folder searched for session.yaml")
    batch.add_argument("--out", type=Path, required=True, help="folder for reports and index.html")
    batch.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local worker processes (default: one per core; 1 runs in this process)",
    )
    batch.add_argument(
        "--scheduler", metavar="tcp://HOST:PORT", help="send the sessions to this Dask cluster"
    )
    batch.add_argument(
        "--catalog", type=Path, help="SQLite catalog of runs and fits (default OUT/catalog.sqlite)"
    )
    batch.add_argument(
        "--force",
        action="store_true",
        help="refit sessions whose inputs and settings are unchanged",
    )
    batch.add_argument("--model", help="device to fit (default: each session's device)")
    _add_fit_options(batch)

    track = sub.add_parser("track", help="cam angle per frame from an overhead video")
    track.add_argument("video", type=Path, metavar="VIDEO")
    track.add_argument(
        "--markers",
        choices=["shapes", "aruco"],
        default="shapes",
        help="drawn circle/cross/squares (default) or fiducials",
    )
    track.add_argument(
        "--dictionary",
        default="DICT_4X4_50",
        help="ArUco/AprilTag dictionary, e.g. DICT_APRILTAG_16h5 (default DICT_4X4_50)",
    )
    track.add_argument(
        "--out",
        type=Path,
        required=True,
        help="CSV: time [s], angle [rad], angle_sigma [rad], confidence [1]",
    )
    track.add_argument("--overlay", type=Path, help="QA video with detections and the angle")

    inspect = sub.add_parser("inspect", help="channels, units, rates, gaps, flags and provenance")
    inspect.add_argument(
        "target",
        type=Path,
        metavar="SESSION|FILE",
        help="session folder, session.yaml, .mcap or .tdms file",
    )

    ingest = sub.add_parser("ingest", help="write a session's aligned recording as MCAP")
    ingest.add_argument("session", type=Path, metavar="SESSION")
    ingest.add_argument("--out", type=Path, required=True, help="MCAP file to write")

    report = sub.add_parser("report", help="write the HTML report of a fit.json")
    report.add_argument("fit_json", type=Path, metavar="FIT.json")
    report.add_argument("--out", type=Path, required=True, help="HTML file to write")

    demo = sub.add_parser("demo", help="fit the bundled example sessions and write their reports")
    demo.add_argument(
        "--out", type=Path, default=Path("demo-out"), help="output folder (default demo-out)"
    )
    demo.add_argument(
        "--examples", type=Path, help="folder of example sessions (default: examples/)"
    )
    return parser


def _add_fit_options(parser: argparse.ArgumentParser) -> None:
    """The options that say how to fit, shared by ``fit`` and ``batch``."""
    _add_parameter_options(parser)
    parser.add_argument(
        "--free", help="comma-separated names of the parameters to fit (default: the model's)"
    )
    parser.add_argument(
        "--method",
        default="least_squares",
        choices=["least_squares", "differential_evolution", "emcee"],
        help="minimiser",
    )
    parser.add_argument(
        "--start",
        default="auto",
        choices=["auto", "defaults", "tangent"],
        help="starting values: auto (default) takes As/Af/Ms/Mf (and CA/CM from several stress "
        "levels) by the tangent method where the sessions hold temperature-deformation loops, "
        "else the model's defaults; defaults or tangent force one",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the global start and of emcee")
    parser.add_argument(
        "--no-clean",
        action="store_true",
        help="skip the Kalman cleaning stage (fit the raw samples)",
    )
    parser.add_argument(
        "--no-sensitivity",
        action="store_true",
        help="skip the refits that show how the cleaning settings move the result",
    )


def _add_parameter_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--params",
        type=Path,
        help="parameter YAML: {NAME: VALUE} or {NAME: {value, min, max, vary}}",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="override one parameter value",
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``calib`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    command = "calib " + shlex.join(argv)
    handlers = {
        "track": _track,
        "inspect": _inspect,
        "ingest": _ingest,
        "models": _models,
        "simulate": _simulate,
        "fit": _fit,
        "report": _report,
        "demo": _demo,
        "batch": _batch,
    }
    try:
        return handlers[args.command](args, command)
    except bad_input_errors() as error:
        print(f"calib {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _models(args: argparse.Namespace, command: str) -> int:
    from calib.model_info import describe_models

    models = describe_models()
    if args.json:
        print(json.dumps(models, indent=1))
        return EXIT_OK
    console = stdout_console()
    for m in models:
        console.print(f"[bold]{m['name']}[/bold] (seed {m['seed']}): {escape(m['description'])}")
        console.print(
            "  inputs: "
            + escape("; ".join(f"{i['name']} ({'/'.join(i['kinds'])})" for i in m["inputs"]))
        )
        console.print(
            "  outputs: " + escape(", ".join(f"{o['name']} [{o['unit']}]" for o in m["outputs"]))
        )
        table = Table(
            "parameter", "unit", "default", "min", "max", "source", caption="* fitted by default"
        )
        for p in m["parameters"]:
            name = p["name"] + (" *" if p["name"] in m["default_free"] else "")
            table.add_row(
                name,
                p["unit"],
                f"{p['default']:.6g}",
                f"{p['min']:.6g}",
                f"{p['max']:.6g}",
                escape(p["source"]),
            )
        console.print(table)
    return EXIT_OK


def _simulate(args: argparse.Namespace, command: str) -> int:
    from calib.experiments import resolve_device
    from calib.pipeline import initial_parameters
    from calib.simulate_run import run_simulation, simulation_table, summary_rows
    from ingest.atomic_file import atomic_write_text

    params = initial_parameters(
        resolve_device(args.model), params_file=args.params, set_items=args.set
    )
    run = run_simulation(
        args.model,
        params=params,
        protocol_file=args.protocol,
        session=args.session,
        t_end=args.t_end,
        dt=args.dt,
    )
    order = [o.name for o in resolve_device(args.model).outputs]
    atomic_write_text(args.out, simulation_table(run.simulation, order))
    table = Table(
        "output", "unit", "min", "max", "final", title=escape(f"{args.model}: {run.description}")
    )
    for name, unit, lo, hi, last in summary_rows(run.simulation):
        table.add_row(name, unit, f"{lo:.5g}", f"{hi:.5g}", f"{last:.5g}")
    stdout_console().print(table)
    if run.headlines:
        table = Table("seed experiment", "value", "unit", "paper", "source")
        for h in run.headlines:
            paper = "—" if h.paper is None else f"{h.paper:.5g}"
            table.add_row(escape(h.name), f"{h.value:.5g}", h.unit, paper, escape(h.source))
        stdout_console().print(table)
    print(f"wrote {args.out}")
    return EXIT_OK


def _fit(args: argparse.Namespace, command: str) -> int:
    from calib.cleaning_stage import CleaningChoice
    from calib.config import parse_free_option, parse_per_session_option
    from calib.outputs import write_fit_outputs
    from calib.pipeline import ParameterChoices, fit_sessions

    choices = ParameterChoices(
        params_file=args.params,
        set_items=tuple(args.set),
        free=parse_free_option(args.free),
        per_session=parse_per_session_option(args.per_session),
        start=args.start,
    )
    options = _fit_options(args)
    with Progress(f"fitting {len(args.sessions)} session(s)") as progress:
        cleaning = CleaningChoice(not args.no_clean, not args.no_sensitivity)
        result = fit_sessions(
            args.sessions,
            model=args.model,
            choices=choices,
            options=options,
            progress=progress.update,
            command=command,
            validate_paths=args.validate,
            cleaning=cleaning,
        )
    written = write_fit_outputs(result, args.out)
    print_result(result)
    print(f"wrote {written.fit_json} and {written.report}")
    return EXIT_OK if result.converged else EXIT_FAILED


EMCEE_OPTIONS = {"emcee_steps": 600, "emcee_walkers": 32, "emcee_burn": 200, "workers": 1}


def _fit_options(args: argparse.Namespace) -> FitOptions:
    """FitOptions from the command line; the sampler's options are checked only for emcee."""
    from calib.fit import FitOptions

    given = {k: getattr(args, k) for k in EMCEE_OPTIONS if getattr(args, k) is not None}
    if given and args.method != "emcee":
        names = ", ".join("--" + k.replace("_", "-") for k in given)
        print(f"calib fit: warning: {names} apply only to --method emcee; ignored", file=sys.stderr)
        given = {}
    return FitOptions(
        method=args.method,
        max_nfev=args.max_nfev,
        seed=args.seed,
        profile_ci=args.profile_ci,
        **(EMCEE_OPTIONS | given),
    )


def _batch(args: argparse.Namespace, command: str) -> int:
    from calib.batch import BatchSettings, executor_name, run_batch
    from calib.cleaning_stage import CleaningChoice
    from calib.config import parse_free_option
    from calib.fit import FitOptions
    from calib.pipeline import ParameterChoices
    from calib.terminal import BatchProgress, print_batch

    settings = BatchSettings(
        model=args.model,
        choices=ParameterChoices(
            params_file=args.params,
            set_items=tuple(args.set),
            free=parse_free_option(args.free),
            start=args.start,
        ),
        options=FitOptions(method=args.method, seed=args.seed),
        cleaning=CleaningChoice(not args.no_clean, not args.no_sensitivity),
    )
    with BatchProgress(executor_name(args.workers, args.scheduler)) as progress:
        summary = run_batch(
            args.root,
            args.out,
            settings=settings,
            workers=args.workers,
            scheduler=args.scheduler,
            catalog_path=args.catalog,
            force=args.force,
            command=command,
            on_planned=progress.planned,
            on_done=progress.done,
        )
    print_batch(summary)
    return EXIT_OK if summary.failed == 0 else EXIT_FAILED


def _track(args: argparse.Namespace, command: str) -> int:
    import warnings

    from ingest.angle_csv import write_angle_csv
    from ingest.atomic_file import atomic_output
    from vision.config import TrackConfig
    from vision.errors import TrackingWarning
    from vision.overlay_video import write_overlay
    from vision.pipeline import track_video

    config = TrackConfig(markers=args.markers, dictionary=args.dictionary)
    with (
        warnings.catch_warnings(record=True) as caught,
        Progress(f"tracking {args.video.name}") as bar,
    ):
        warnings.simplefilter("always", TrackingWarning)
        result = track_video(args.video, config, progress=bar.update_frames)
        write_angle_csv(result, args.out)
        if args.overlay is not None:
            # the temporary file keeps the extension: the encoder picks the container by it
            suffix = args.overlay.suffix or ".mp4"
            with atomic_output(args.overlay, suffix=suffix) as temporary:
                write_overlay(args.video, result, temporary, progress=bar.update_frames)
    for warning in caught:
        if issubclass(warning.category, TrackingWarning):
            print(f"calib track: warning: {warning.message}", file=sys.stderr)
    print(f"wrote {args.out}" + (f" and {args.overlay}" if args.overlay else ""))
    return EXIT_OK


def _inspect(args: argparse.Namespace, command: str) -> int:
    from ingest.inspect_report import inspect_report

    print(inspect_report(args.target))
    return EXIT_OK


def _ingest(args: argparse.Namespace, command: str) -> int:
    from ingest.mcap_export import ingest_to_mcap

    print(f"wrote {ingest_to_mcap(args.session, args.out)}")
    return EXIT_OK


def _report(args: argparse.Namespace, command: str) -> int:
    from calib.errors import ResultError
    from calib.outputs import write_report
    from calib.result import FitResult

    try:
        text = args.fit_json.read_text(encoding="utf-8")
    except OSError as error:
        raise ResultError(f"{args.fit_json}: cannot read: {error.strerror}") from None
    write_report(FitResult.from_json(text), args.out)
    print(f"wrote {args.out}")
    return EXIT_OK


def _demo(args: argparse.Namespace, command: str) -> int:
    from calib.demo import EXAMPLES, run_demo

    with Progress("fitting the examples") as progress:
        fits = run_demo(
            args.out,
            examples=args.examples or EXAMPLES,
            progress=progress.update_example,
            command=command,
        )
    for fit in fits:
        print_result(fit.result, fit.truth)
    print(f"wrote {args.out / 'index.html'}")
    return EXIT_OK if all(f.result.converged for f in fits) else EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
