"""Errors raised by ingest: one line naming the file, the line or field, what was expected."""

from __future__ import annotations

from pathlib import Path


class IngestError(ValueError):
    """Base class of every ingest error (a ValueError, so callers may catch either)."""


class DataFormatError(IngestError):
    """A raw data file does not have the expected content.

    The message reads ``FILE: line N: field 'X': expected E, found F`` with the parts
    that are known.
    """

    def __init__(
        self,
        path: str | Path,
        problem: str,
        *,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.path = str(path)
        self.line = line
        self.field = field
        self.problem = problem
        parts = [self.path]
        if line is not None:
            parts.append(f"line {line}")
        if field is not None:
            parts.append(f"field '{field}'")
        super().__init__(": ".join(parts) + ": " + problem)


class ManifestError(IngestError):
    """A session manifest (session.yaml) is invalid: unknown key, missing file, bad value."""

    def __init__(self, path: str | Path, key: str | None, problem: str) -> None:
        self.path = str(path)
        self.key = key
        self.problem = problem
        where = f"{self.path}: {key}" if key else self.path
        super().__init__(f"{where}: {problem}")


class UnitError(IngestError):
    """A unit is unknown, or cannot be converted to the channel's SI unit."""


class NoiseEstimateError(IngestError):
    """A channel's noise cannot be estimated from its samples (constant, or too few): its
    1-sigma must be given (``sigma:`` in session.yaml)."""


class TraceError(IngestError):
    """A Trace or Recording was built from inconsistent arrays or metadata."""


class FilterSettingError(IngestError):
    """A filter model or noise setting is invalid (names the setting, expected vs found)."""


class NoiseTuningError(IngestError):
    """Noise could not be estimated (names the channel or segment, expected vs found)."""


class OutputPathError(IngestError):
    """An output path cannot be written: a folder where a file is expected (or the reverse), or a
    folder that refuses new files. Raised before any work where the command can tell."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
