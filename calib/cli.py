"""The ``calib`` command line: parse arguments, call one library function, map errors to exits.

The parser, ``main`` and the exit codes are here; the commands are in ``calib.fit_commands``
(fit, batch, demo, report), ``calib.model_commands`` (models, simulate) and
``calib.data_commands`` (track, inspect, ingest), each returning whether the work succeeded.

Exit codes (DESIGN.md): 0 success; 1 the work ran but failed (a fit that did not converge or
did not identify its parameters, results still written); 2 bad input or usage. Bad input prints
one line to stderr; any other exception is a bug and keeps its traceback.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path

from calib import __version__, data_commands, fit_commands, model_commands
from calib.errors import bad_input_errors
from calib.service import command as serve_command

# 0: success (status converged); 1: the work ran but gave no valid calibration (status failed or
# not_identified; fit.json and the report are written); 2: bad input or usage, nothing written
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
# the commands whose --out is a folder; every other --out, and these options, name a file
FOLDER_OUT_COMMANDS = frozenset({"fit", "batch", "demo"})
FILE_OUTPUT_OPTIONS = ("overlay", "params_out", "catalog")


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
    _add_method_options(fit)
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
    _add_method_options(batch)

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
        "--cam-id",
        type=_id_list,
        metavar="ID[,ID...]",
        help="fiducial id(s) on the cam; several on one rigid sheet are fused into one pose "
        "(default: the lowest id in the first frame with fiducials)",
    )
    track.add_argument(
        "--out",
        type=Path,
        required=True,
        help="CSV: time [s], angle [rad], angle_sigma [rad], confidence [1]",
    )
    track.add_argument("--overlay", type=Path, help="QA video with detections and the angle")

    inspect = sub.add_parser(
        "inspect",
        help="channels, units, rates, gaps, glitches and provenance; of a raw file, its "
        "format and a sensors: entry for session.yaml",
    )
    inspect.add_argument(
        "target",
        type=Path,
        metavar="SESSION|FILE",
        help="session folder, session.yaml, or a raw file of any supported format",
    )

    ingest = sub.add_parser("ingest", help="write a session's aligned recording as MCAP")
    ingest.add_argument("session", type=Path, metavar="SESSION")
    ingest.add_argument("--out", type=Path, required=True, help="MCAP file to write")

    report = sub.add_parser("report", help="write the HTML report of a fit.json")
    report.add_argument("fit_json", type=Path, metavar="FIT.json")
    report.add_argument("--out", type=Path, required=True, help="HTML file to write")

    _add_dsc_parser(sub)
    _add_plan_parser(sub)
    _add_study_parsers(sub)

    serve_command.add_parser(sub)

    demo = sub.add_parser("demo", help="fit the bundled example sessions and write their reports")
    demo.add_argument(
        "--out", type=Path, default=Path("demo-out"), help="output folder (default demo-out)"
    )
    demo.add_argument(
        "--examples", type=Path, help="folder of example sessions (default: examples/)"
    )
    return parser


def _id_list(text: str) -> tuple[int, ...]:
    """``101,601`` -> (101, 601): fiducial ids, comma-separated."""
    try:
        ids = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected fiducial ids such as 101,601, found '{text}'"
        ) from None
    if any(i < 0 for i in ids):
        raise argparse.ArgumentTypeError(f"expected ids >= 0, found '{text}'")
    return ids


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
        help="skip the refit with the cleaning off that shows how the cleaning moves the result",
    )


def _add_method_options(parser: argparse.ArgumentParser) -> None:
    """Per-session parameters, the evaluation budget, profile intervals, the sampler's size."""
    parser.add_argument(
        "--per-session",
        metavar="NAME,NAME",
        help="parameters free per session: time_offset, ambient_c, offset.<channel>, geometry.<key>",
    )
    parser.add_argument("--max-nfev", type=int, help="stop after this many model evaluations")
    parser.add_argument(
        "--profile-ci",
        action="store_true",
        help="95 %% intervals by profile likelihood (several fits per parameter)",
    )
    parser.add_argument("--emcee-steps", type=int, help="emcee steps per walker (default 600)")
    parser.add_argument("--emcee-walkers", type=int, help="emcee walkers (default 32)")
    parser.add_argument(
        "--emcee-burn", type=int, help="emcee burn-in steps discarded (default 200)"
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


def _add_dsc_parser(sub: argparse._SubParsersAction) -> None:
    dsc = sub.add_parser("dsc", help="transformation temperatures and enthalpies from a DSC export")
    dsc.add_argument("file", type=Path, metavar="FILE", help="DSC text export (PerkinElmer Pyris)")
    dsc.add_argument("--out", type=Path, help="DSC.json to write")
    dsc.add_argument("--params-out", type=Path, help="parameter YAML for calib fit --params")
    dsc.add_argument("--figure", type=Path, help="figure to write (.svg, .png or .pdf)")
    dsc.add_argument("--rate", type=float, help="headline rate [K/min] (default: the slowest)")
    dsc.add_argument(
        "--flanks", default="main", choices=["main", "outer"], help="which peaks' flanks"
    )
    dsc.add_argument("--model", default="sma_wire", help="model whose names P.yaml keeps")


def _add_plan_parser(sub: argparse._SubParsersAction) -> None:
    plan = sub.add_parser(
        "plan", help="rank candidate experiments by how much each shrinks the fit's uncertainty"
    )
    plan.add_argument("fit_json", type=Path, metavar="FIT.json")
    plan.add_argument(
        "--candidates", type=Path, required=True, metavar="CANDIDATES.yaml", help="candidates"
    )
    plan.add_argument(
        "--target", metavar="NAME,NAME", help="parameters to plan for (default: free)"
    )
    plan.add_argument(
        "--criterion", default="D", choices=["D", "A"], help="rank by D- (default) or A-optimality"
    )
    plan.add_argument("--out", type=Path, metavar="PLAN.json", help="PLAN.json to write")


def _plan_command(args: argparse.Namespace, command: str) -> bool:
    from calib.plan_command import plan_command

    return plan_command(args, command)


def _add_study_parsers(sub: argparse._SubParsersAction) -> None:
    from calib.study_options import add_study_options

    sweep = sub.add_parser("sweep", help="headline outputs of a device over a parameter grid")
    add_study_options(sweep)
    sweep.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=START:STOP:N",
        help="an axis of the grid (or NAME=v1,v2,...): a parameter, geometry.<key>, ambient_c "
        "or input.<name>.peak",
    )
    sweep.add_argument("--out", type=Path, required=True, help="CSV file to write")
    sweep.add_argument("--figure", type=Path, help="figure to write (.svg, .png or .pdf)")

    design = sub.add_parser("design", help="optimise a device's design under constraints")
    add_study_options(design)
    design.add_argument("--objective", required=True, help="'maximize OUTPUT' or 'minimize OUTPUT'")
    design.add_argument(
        "--constraint",
        action="append",
        default=[],
        metavar="'OUTPUT <= VALUE [UNIT]'",
        help="a limit on a headline output (<= or >=; the unit defaults to the output's)",
    )
    design.add_argument(
        "--vary", action="append", default=[], metavar="NAME=LO:HI", help="a design variable"
    )
    design.add_argument("--starts", type=int, default=6, help="multistart points (default 6)")
    design.add_argument("--out", type=Path, help="DESIGN.json to write")
    design.add_argument("--figure", type=Path, help="figure to write (.svg, .png or .pdf)")


def _sweep_command(args: argparse.Namespace, command: str) -> bool:
    from calib.sweep_command import sweep_command

    return sweep_command(args, command)


def _design_command(args: argparse.Namespace, command: str) -> bool:
    from calib.design_command import design_command

    return design_command(args, command)


def _dsc_command(args: argparse.Namespace, command: str) -> bool:
    from calib.dsc_command import dsc_command

    return dsc_command(args, command)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``calib`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    command = "calib " + shlex.join(argv)
    handlers = {
        "track": data_commands.track_command,
        "inspect": data_commands.inspect_command,
        "ingest": data_commands.ingest_command,
        "models": model_commands.models_command,
        "simulate": model_commands.simulate_command,
        "fit": fit_commands.fit_command,
        "report": fit_commands.report_command,
        "demo": fit_commands.demo_command,
        "batch": fit_commands.batch_command,
        "dsc": _dsc_command,
        "plan": _plan_command,
        "sweep": _sweep_command,
        "design": _design_command,
        "serve": serve_command.serve_command,
    }
    try:
        _check_outputs(args)
        return EXIT_OK if handlers[args.command](args, command) else EXIT_FAILED
    except bad_input_errors() as error:
        print(f"calib {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse an unwritable output path before the work starts (a fit can take minutes): a
    folder where a file is written (an existing file is replaced), a file where a folder is,
    or a folder that refuses new files."""
    from ingest.atomic_file import check_output_file, check_output_folder

    out = getattr(args, "out", None)
    if out is not None:
        check = check_output_folder if args.command in FOLDER_OUT_COMMANDS else check_output_file
        check(out)
    for name in FILE_OUTPUT_OPTIONS:
        if getattr(args, name, None) is not None:
            check_output_file(getattr(args, name))


if __name__ == "__main__":
    sys.exit(main())
