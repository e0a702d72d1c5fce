"""``calib demo``: fit every bundled example session and write its report and an index page."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path

from calib.errors import CalibError
from calib.outputs import write_fit_outputs, write_index
from calib.pipeline import fit_sessions
from calib.result import FitResult
from ingest.yaml_loader import load_yaml
from reports.document import FittedValue, IndexEntry

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@dataclass(frozen=True)
class DemoFit:
    """One example: its session folder, the fit, where the report went, the known truth."""

    folder: Path
    result: FitResult
    report: Path
    truth: dict[str, float]


def example_sessions(root: Path = EXAMPLES) -> list[Path]:
    """Session folders under ``root`` (each holds a session.yaml), sorted by name."""
    if not root.is_dir():
        raise CalibError(
            f"{root}: examples folder not found (run from a source checkout, or give --examples)"
        )
    folders = sorted(p.parent for p in root.glob("*/session.yaml"))
    if not folders:
        raise CalibError(f"{root}: no example sessions (*/session.yaml)")
    return folders


def read_truth(folder: Path) -> dict[str, float]:
    """The parameters an example was generated with (``truth.yaml``), or {} without one."""
    path = folder / "truth.yaml"
    if not path.is_file():
        return {}
    document = load_yaml(path.read_text(encoding="utf-8")) or {}
    return {str(k): float(v) for k, v in (document.get("parameters") or {}).items()}


def fitted_values(result: FitResult) -> tuple[FittedValue, ...]:
    """The free parameters of a fit, as the index's parameter table lists them."""
    return tuple(
        FittedValue(n, p.unit, p.value, p.stderr) for n, p in result.parameters.items() if p.vary
    )


def run_demo(
    out: Path,
    examples: Path = EXAMPLES,
    progress: Callable[[str, int], None] | None = None,
    command: str = "calib demo",
) -> list[DemoFit]:
    """Fit each example with its device's defaults; write OUT/<session>/{fit.json,report.html}.

    ``progress(example, nfev)`` is called after every model evaluation.
    """
    fits = []
    for folder in example_sessions(examples):
        callback = None if progress is None else partial(progress, folder.name)
        result = fit_sessions([folder], progress=callback, command=command)
        session = next(iter(result.sessions))
        report = write_fit_outputs(result, out / session).report
        fits.append(DemoFit(folder, result, report, read_truth(folder)))
    entries = [
        IndexEntry(
            session=next(iter(f.result.sessions)),
            model=f.result.model,
            status=f.result.status,
            report_href=f"{f.report.parent.name}/{f.report.name}",
            redchi=f.result.redchi,
            summary=", ".join(
                f"{n} = {p.value:.4g} {p.unit}" for n, p in f.result.parameters.items() if p.vary
            ),
            fitted=fitted_values(f.result),
        )
        for f in fits
    ]
    write_index(entries, out / "index.html")
    return fits
