"""reports imports no other package of the project: calib converts its results into a document."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

PROJECT = {"calib", "ingest", "models", "vision"}
ROOT = Path(__file__).resolve().parents[3]


def test_reports_imports_no_other_project_package() -> None:
    code = (
        "import json, sys\n"
        "import reports.document, reports.figures, reports.html\n"
        "print(json.dumps(sorted({n.split('.')[0] for n in sys.modules})))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert not set(json.loads(done.stdout)) & PROJECT


def test_reports_sources_name_no_other_project_package() -> None:
    # also the imports a function makes when it runs
    for source in (ROOT / "reports").glob("*.py"):
        for line in source.read_text(encoding="utf-8").splitlines():
            words = line.split()
            if words[:1] in (["import"], ["from"]) and len(words) > 1:
                assert words[1].split(".")[0] not in PROJECT, f"{source.name}: {line.strip()}"
