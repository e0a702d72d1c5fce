"""Every error lives in its package's errors.py, in the package's family and under its builtin,
so ``except CalibError`` / ``except IngestError`` / ``except ValueError`` all keep catching it."""

from __future__ import annotations

import pytest

from calib.errors import CalibError, ResultError, TangentError, UploadError
from ingest.errors import FilterSettingError, IngestError, NoiseTuningError


@pytest.mark.parametrize(
    ("error", "family", "builtin"),
    [
        (ResultError, CalibError, ValueError),
        (TangentError, CalibError, ValueError),
        (UploadError, CalibError, ValueError),
        (FilterSettingError, IngestError, ValueError),
        (NoiseTuningError, IngestError, ValueError),
    ],
)
def test_each_error_is_in_its_family(error: type, family: type, builtin: type) -> None:
    assert issubclass(error, family) and issubclass(error, builtin)
    assert error.__module__ == family.__module__  # defined in the package's errors.py
