"""``calib demo``: the batch (calib.batch) over the bundled example sessions, plus the truth.

Each example is fitted with its device's defaults, in this process, into
OUT/<example>/{fit.json,report.html} with OUT/index.html; each fit is then compared with the
parameters the example was generated with (its ``truth.yaml``). The batch's catalog goes to a
temporary folder: the demo always refits, and leaves no catalog in OUT.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from calib.batch import DEFAULT_CATALOG, BatchSettings, run_batch
from calib.errors import CalibError
from calib.result import FitResult
from ingest.manifest import MANIFEST_NAME
from ingest.yaml_loader import load_yaml

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@dataclass(frozen=True, kw_only=True)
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
    folders = sorted(p.parent for p in root.glob(f"*/{MANIFEST_NAME}"))
    if not folders:
        raise CalibError(f"{root}: no example sessions (*/{MANIFEST_NAME})")
    return folders


def read_truth(folder: Path) -> dict[str, float]:
    """The parameters an example was generated with (``truth.yaml``), or {} without one."""
    path = folder / "truth.yaml"
    if not path.is_file():
        return {}
    document = load_yaml(path.read_text(encoding="utf-8")) or {}
    return {str(k): float(v) for k, v in (document.get("parameters") or {}).items()}


def run_demo(
    out: Path,
    *,
    examples: Path = EXAMPLES,
    progress: Callable[[str, int], None] | None = None,
    command: str = "calib demo",
) -> list[DemoFit]:
    """Fit each example with its device's defaults; write OUT/<example>/{fit.json,report.html}
    and OUT/index.html (calib.batch.run_batch, one worker).

    ``progress(example, nfev)`` is called after every model evaluation.

    Raises
    ------
    CalibError
        When there are no examples, or an example could not be fitted (after the index is
        written, which lists its error).
    """
    example_sessions(examples)  # the demo's own messages for a missing or empty folder
    with tempfile.TemporaryDirectory(prefix="calib-demo-") as scratch:
        summary = run_batch(
            examples,
            out,
            settings=BatchSettings(),
            workers=1,
            catalog_path=Path(scratch) / DEFAULT_CATALOG,
            command=command,
            on_evaluation=progress,
        )
    fits = []
    for entry in summary.entries:
        row = entry.row
        if row.fit_json is None or row.report is None:
            raise CalibError(f"example {row.session}: {row.message}")
        result = FitResult.from_json(Path(row.fit_json).read_text(encoding="utf-8"))
        folder = Path(row.folder)
        fits.append(
            DemoFit(folder=folder, result=result, report=Path(row.report), truth=read_truth(folder))
        )
    return fits
