"""Versions of the software a result was produced with (recorded in fit.json)."""

from __future__ import annotations

import platform
from importlib import metadata

PACKAGES = ("smacal", "numpy", "scipy", "lmfit", "pandas", "matplotlib", "pydantic")


def software_versions() -> dict[str, str]:
    """``{package: version}`` for Python and the numerical stack."""
    versions = {"python": platform.python_version()}
    for package in PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions
