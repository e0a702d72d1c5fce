"""Terminal output of the ``calib`` command: progress on stderr, result tables on stdout (rich)."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
from rich.progress import Progress as RichProgress
from rich.table import Table

from reports.units import pretty_unit

if TYPE_CHECKING:
    from calib.batch import BatchSummary, SessionOutcome
    from calib.result import FitResult


class Progress:
    """A one-line status on stderr with the number of model evaluations so far."""

    def __init__(self, what: str) -> None:
        self.what = what
        self.console = Console(stderr=True)
        self.status = self.console.status(f"{what}: starting")

    def __enter__(self) -> Progress:
        self.status.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.status.__exit__(*exc)

    def update(self, nfev: int) -> None:
        self.status.update(f"{self.what}: {nfev} model evaluations")

    def update_frames(self, done: int, total: int | None) -> None:
        self.status.update(f"{self.what}: frame {done}" + (f" of {total}" if total else ""))

    def update_points(self, done: int, total: int) -> None:
        self.status.update(f"{self.what}: {done} of {total} points")

    def update_example(self, example: str, nfev: int) -> None:
        self.status.update(f"{self.what}: {example}, {nfev} model evaluations")


#: Width [columns] of the output when stdout is not a terminal and COLUMNS does not say.
PIPE_COLUMNS = 120


def stdout_console() -> Console:
    """Console on stdout, as wide as COLUMNS says when set; otherwise the terminal's width, or
    PIPE_COLUMNS when stdout is not a terminal."""
    columns = os.environ.get("COLUMNS", "")
    if columns.isdigit() and int(columns) > 0:
        return Console(width=int(columns))
    console = Console()
    return console if console.is_terminal else Console(width=max(console.width, PIPE_COLUMNS))


#: How each verdict mark reads on the terminal.
MARK_TEXT = {
    "pass": "[green]pass[/green]",
    "look": "[yellow]look at this[/yellow]",
    "warn": "[red]warning[/red]",
    "none": "—",
}


def print_agreement(console: Console, result: FitResult) -> None:
    """The report's verdict: per session and channel NRMSE and reduced chi-square against the
    stated limits, the fitted sessions first, then the held-out ones (the validation metric)."""
    # imported here, not at the top: `calib --help` and the progress lines need none of it
    from calib.report_document import NRMSE_LIMIT, REDCHI_LIMIT, agreement, agreement_warnings

    checks = agreement(result).checks
    if not checks:
        return
    table = Table(
        "session", "role", "channel", "NRMSE [%]", "reduced χ²", "mark",
        title=f"agreement (limits: NRMSE {100 * NRMSE_LIMIT:g} %, reduced χ² {REDCHI_LIMIT:g})",
    )  # fmt: skip
    for c in checks:
        table.add_row(
            escape(c.session),
            "fit" if c.role == "fit" else "held out",
            escape(c.channel),
            "—" if c.nrmse is None else f"{100 * c.nrmse:.3g}",
            "—" if c.redchi is None else f"{c.redchi:.3g}",
            MARK_TEXT[c.mark],
        )
    console.print(table)
    for warning in agreement_warnings(checks):
        console.print(f"[red]warning:[/red] {escape(warning)}")


def print_result(result: FitResult, truth: dict[str, float] | None = None) -> None:
    console = stdout_console()
    held_out = [s for s in result.sessions if s in result.validation]
    fitted = [s for s in result.sessions if s not in held_out]
    session = ", ".join(fitted) + (f" (held out: {', '.join(held_out)})" if held_out else "")
    colour = "green" if result.converged else "red"
    console.print(
        f"[bold]{escape(session)}[/bold] {result.model}: [{colour}]{result.status}[/{colour}] "
        f"({escape(result.message)}); reduced chi-square {result.redchi:.3g}, {result.nfev} evaluations, "
        f"{result.wall_s:.1f} s"
    )
    columns = ["parameter", "unit", "value", "stderr", "95 % interval"] + (
        ["truth", "(fit - truth)/stderr"] if truth else []
    )
    table = Table(*columns)
    for name, p in result.parameters.items():
        if not p.vary:
            continue
        row = [
            name,
            pretty_unit(p.unit),
            f"{p.value:.5g}",
            f"{p.stderr:.3g}" if p.stderr else "—",
            f"[{p.ci95[0]:.5g}, {p.ci95[1]:.5g}]" if p.ci95 else "—",
        ]
        if truth:
            t = truth.get(name)
            row += [
                f"{t:.5g}" if t is not None else "—",
                f"{(p.value - t) / p.stderr:+.2f}" if t is not None and p.stderr else "—",
            ]
        table.add_row(*(escape(cell) for cell in row))
    console.print(table)
    print_agreement(console, result)
    for warning in result.warnings:
        console.print(f"[yellow]warning:[/yellow] {escape(warning)}")


class BatchProgress:
    """A progress bar over a batch's sessions on stderr, with one line per finished session."""

    def __init__(self, executor: str) -> None:
        self.console = Console(stderr=True)
        self.bar = RichProgress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TimeElapsedColumn(),
            console=self.console,
        )
        self.executor = executor
        self.task = self.bar.add_task("finding sessions", total=None)

    def __enter__(self) -> BatchProgress:
        self.bar.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.__exit__(*exc)

    def planned(self, to_run: int, skipped: int) -> None:
        description = f"fitting ({self.executor})" + (f", {skipped} unchanged" if skipped else "")
        self.bar.update(self.task, description=description, total=to_run)

    def done(self, outcome: SessionOutcome) -> None:
        colour = "green" if outcome.status == "converged" else "red"
        self.console.print(
            f"[{colour}]{outcome.status}[/{colour}] {escape(outcome.task.relative)} "
            + (f"(session: {escape(label)}) " if (label := outcome.task.label) else "")
            + f"({outcome.wall_s:.1f} s)"
            + ("" if outcome.status == "converged" else f": {escape(outcome.message)}")
        )
        if outcome.detail:
            self.console.print(escape(outcome.detail))
        self.bar.advance(self.task)


def print_batch(summary: BatchSummary) -> None:
    """Counts of the batch and where its index and catalog are."""
    console = stdout_console()
    total = len(summary.entries)
    colour = "red" if summary.failed else "green"
    console.print(
        f"{total} session(s): {total - summary.failed} converged "
        f"({summary.skipped} unchanged, not rerun), [{colour}]{summary.failed} failed[/{colour}]"
    )
    print(f"wrote {summary.index}; catalog {summary.catalog} (run {summary.run_id})")
