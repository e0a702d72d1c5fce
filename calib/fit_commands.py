"""The ``calib`` commands that fit or render fits: ``fit``, ``batch``, ``demo`` and ``report``.

Each takes the parsed arguments and the command line as typed, and returns whether the work gave
valid calibrations (``calib.cli`` turns that into the exit code).
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

from calib.terminal import Progress, print_result

if TYPE_CHECKING:
    from calib.fit import FitOptions


def fit_command(args: argparse.Namespace, command: str) -> bool:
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
    return result.converged


EMCEE_OPTIONS = {"emcee_steps": 600, "emcee_walkers": 32, "emcee_burn": 200, "workers": 1}


def _fit_options(args: argparse.Namespace, *, emcee_workers: bool = True) -> FitOptions:
    """FitOptions from the command line; the sampler's options are checked only for emcee.
    Without ``emcee_workers`` (``calib batch``, whose --workers is its pool) emcee runs in
    one process per fit."""
    from calib.fit import FitOptions

    names = [k for k in EMCEE_OPTIONS if emcee_workers or k != "workers"]
    given = {k: getattr(args, k) for k in names if getattr(args, k) is not None}
    if given and args.method != "emcee":
        names = ", ".join("--" + k.replace("_", "-") for k in given)
        print(
            f"calib {args.command}: warning: {names} apply only to --method emcee; ignored",
            file=sys.stderr,
        )
        given = {}
    return FitOptions(
        method=args.method,
        max_nfev=args.max_nfev,
        seed=args.seed,
        profile_ci=args.profile_ci,
        **(EMCEE_OPTIONS | given),
    )


def batch_command(args: argparse.Namespace, command: str) -> bool:
    if args.workers > 1 and not args.scheduler:
        from calib.worker_guard import start_forkserver

        start_forkserver()  # the workers' imports overlap this process's own
    from calib.batch import BatchSettings, run_batch
    from calib.cleaning_stage import CleaningChoice
    from calib.config import parse_free_option, parse_per_session_option
    from calib.executors import executor_name
    from calib.pipeline import ParameterChoices
    from calib.terminal import BatchProgress, print_batch

    settings = BatchSettings(
        model=args.model,
        choices=ParameterChoices(
            params_file=args.params,
            set_items=tuple(args.set),
            free=parse_free_option(args.free),
            per_session=parse_per_session_option(args.per_session),
            start=args.start,
        ),
        options=_fit_options(args, emcee_workers=False),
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
    return summary.failed == 0


def demo_command(args: argparse.Namespace, command: str) -> bool:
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
    return all(f.result.converged for f in fits)


def report_command(args: argparse.Namespace, command: str) -> bool:
    from calib.errors import ResultError
    from calib.outputs import write_report
    from calib.result import FitResult

    try:
        text = args.fit_json.read_text(encoding="utf-8")
    except OSError as error:
        raise ResultError(f"{args.fit_json}: cannot read: {error.strerror}") from None
    except UnicodeDecodeError as error:
        raise ResultError(
            f"{args.fit_json}: not UTF-8 text (a fit.json?): {error.reason}"
        ) from None
    try:
        result = FitResult.from_json(text)
    except ResultError as error:  # its messages say "fit.json": name the file given instead
        raise ResultError(f"{args.fit_json}: {str(error).removeprefix('fit.json: ')}") from None
    write_report(result, args.out)
    print(f"wrote {args.out}")
    return True
