"""Errors and warnings raised by vision: one line naming the file and what was expected."""

from __future__ import annotations

from pathlib import Path


class VisionError(ValueError):
    """Base class of every vision error (a ValueError, so callers may catch either)."""


class VideoError(VisionError):
    """A video cannot be opened or decoded, or it holds no frames."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {problem}")


class NoMarkersError(VisionError):
    """No usable marker set was found in any frame of a video."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {problem}")


class MarkerKindError(VisionError):
    """The video holds markers of another kind than the one asked for."""

    def __init__(self, path: str | Path, problem: str) -> None:
        self.path = str(path)
        super().__init__(f"{self.path}: {problem}")


class TrackConfigError(VisionError):
    """A tracking option has an impossible value."""


class TrackingWarning(UserWarning):
    """Some frames could not be tracked (the message gives the counts), or the clip has a
    variable frame rate (the message gives its steps)."""


class TriggerError(VisionError):
    """No usable trigger-light edge in the region given (the message says why)."""
