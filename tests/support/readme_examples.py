"""The session.yaml examples of README.md, each paired with the raw files it reads.

An example is a fenced ``yaml`` block right after a line ``<!-- example: NAME -->`` in the
README. Its raw files live in ``tests/data/readme/NAME/`` beside ``expect.yaml``, which states
what loading the session must give, per channel: ``samples`` (count) and optionally ``first``
and ``last`` (values in the channel's SI unit, read by hand from the raw file) and ``unit``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
DATA = REPO / "tests" / "data" / "readme"
_EXAMPLE = re.compile(r"<!-- example: ([\w.-]+) -->\s*\n```yaml\n(.*?)\n```", re.DOTALL)


@dataclass(frozen=True)
class ReadmeExample:
    """One named manifest example of the README and the folder of its raw files."""

    name: str
    manifest: str
    folder: Path


def readme_examples(readme: Path = README) -> list[ReadmeExample]:
    """Every ``<!-- example: NAME -->`` yaml block of ``readme``, in the order they appear."""
    text = readme.read_text(encoding="utf-8")
    return [ReadmeExample(name, body + "\n", DATA / name) for name, body in _EXAMPLE.findall(text)]
