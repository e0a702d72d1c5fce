"""Errors raised by calib (subclassing builtins so callers may catch either)."""


class CalibError(ValueError):
    """Bad input to a calibration: unknown model, channel mismatch, bad parameter file."""


class ResultError(CalibError):
    """A fit.json document does not have the expected structure."""


class TangentError(CalibError):
    """The loop does not have the plateaus and ramp the tangent method needs."""


class UploadError(CalibError):
    """An upload calib serve refuses (a session zip or loose files): one line naming the archive
    and member; ``file`` is the offending name and ``key`` the form field, when known."""

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None) -> None:
        super().__init__(message)
        self.file = file
        self.key = key


def bad_input_errors() -> tuple[type[BaseException], ...]:
    """The exceptions that mean bad input (exit 2, one line), as opposed to a bug."""
    from ingest.errors import IngestError
    from models.errors import ParameterError, ProtocolError, SetupError
    from vision.errors import VisionError

    return (
        CalibError,
        ResultError,
        IngestError,
        ParameterError,
        ProtocolError,
        SetupError,
        VisionError,
    )
