"""``calib plan FIT.json --candidates CANDIDATES.yaml``: read, plan, print the table, write PLAN.json.

The fitted sessions' protocols are read from their folders (fit.json's ``sessions.*.path``);
everything else comes from fit.json. PLAN.json is written atomically.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rich.markup import escape
from rich.table import Table

from calib.errors import CalibError, ResultError
from calib.experiments import resolve_device, to_inputs
from calib.plan import CRITERIA, UNDETERMINED, Plan, plan
from calib.plan_candidates import read_candidates
from calib.plan_model import calibrated_from
from calib.result import FitResult
from calib.terminal import stdout_console
from ingest.atomic_file import atomic_write_text
from ingest.session import load_session
from models.base import Device, Inputs


def read_fit(path: Path) -> FitResult:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CalibError(f"{path}: file not found") from None
    try:
        return FitResult.from_json(text)
    except ResultError as error:
        raise CalibError(f"{path}: {error}") from None


def session_inputs(result: FitResult, device: Device, fit_path: Path) -> dict[str, Inputs]:
    """The protocol of every fitted session, read from its folder."""
    inputs = {}
    for name, meta in result.sessions.items():
        if meta.get("role", "fit") != "fit":
            continue
        folder = meta.get("path")
        if not folder or not Path(folder).exists():
            raise CalibError(
                f"{fit_path}: sessions.{name}.path: session folder {folder!r} not found "
                "(plan reads the fitted sessions' protocols from it)"
            )
        session = load_session(folder)
        inputs[name] = to_inputs(device, session.inputs_protocols, str(session.manifest_path))
    return inputs


def _targets(text: str | None) -> list[str] | None:
    if text is None:
        return None
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CalibError("--target: expected a comma-separated list of parameter names")
    return names


def plan_command(args: argparse.Namespace, command: str) -> bool:
    result = read_fit(args.fit_json)
    device = resolve_device(result.model)
    candidates = read_candidates(args.candidates)
    calibrated = calibrated_from(result, device, session_inputs(result, device, args.fit_json))
    found = plan(calibrated, candidates, targets=_targets(args.target), criterion=args.criterion)
    print_plan(found)
    if args.out is not None:
        document = found.to_dict() | {"fit": str(args.fit_json), "command": command}
        atomic_write_text(args.out, json.dumps(document, indent=1, allow_nan=False) + "\n")
        stdout_console().print(f"wrote {args.out}")
    return True


def print_plan(found: Plan) -> None:
    console = stdout_console()
    definition = CRITERIA if found.before is not None else UNDETERMINED
    console.print(f"criterion: {escape(definition[found.criterion])}; ranked by {found.criterion}")
    console.print(f"standard errors scaled by the fit's reduced chi-square {found.noise_scale:.3g}")
    table = Table(
        title="standard errors of the targets, before and after adding each candidate",
        caption="(x): after / before; *: chosen",
    )
    table.add_column("rank", min_width=4)
    table.add_column("candidate", no_wrap=True)
    for name in found.targets:
        table.add_column(escape(f"se {name} [{found.units[name]}]"), justify="right")
    table.add_column(escape("d_gain [nats]"), justify="right")
    table.add_column(escape("a_gain [1]"), justify="right")
    fit_row = [_se(found.fit_stderr.get(n)) for n in found.targets]
    table.add_row("", "fit.json", *fit_row, "", "")
    before = found.before or {}
    table.add_row("", "now (Fisher)", *[_se(before.get(n)) for n in found.targets], "", "")
    for i, c in enumerate(found.candidates):
        after = c.after or {}
        cells = [_after(after.get(n), before.get(n)) for n in found.targets]
        table.add_row(
            f"{i + 1}*" if i == 0 and c.after is not None else f"{i + 1}",
            escape(c.name),
            *cells,
            _se(c.d_gain),
            "-" if c.a_gain is None else f"{c.a_gain:.3f}",
        )
    console.print(table)


def _se(x: float | None) -> str:
    """3 significant digits; "-" where there is no value (not determined)."""
    return "-" if x is None else f"{x:.3g}"


def _after(after: float | None, before: float | None) -> str:
    if after is None or before is None:
        return _se(after)
    return f"{_se(after)}\n({after / before:.2f}x)"
