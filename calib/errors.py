"""Errors raised by calib (subclassing builtins so callers may catch either)."""


class CalibError(ValueError):
    """Bad input to a calibration: unknown model, channel mismatch, bad parameter file."""
