"""Versions of the software a result was produced with, and where and when it ran (fit.json)."""

from __future__ import annotations

import datetime
import os
import platform
from importlib import metadata

#: Every package whose numbers or pages a result depends on: the numerical stack, the sampler,
#: the compiled kernels, the Kalman reference, the tracker and the report renderer.
PACKAGES = (
    "smacal",
    "numpy",
    "scipy",
    "lmfit",
    "pandas",
    "matplotlib",
    "pydantic",
    "emcee",
    "numba",
    "llvmlite",
    "filterpy",
    "jinja2",
)

#: OpenCV is installed under one of these distribution names (cv2 is the same module).
OPENCV_DISTRIBUTIONS = ("opencv-python-headless", "opencv-python", "opencv-contrib-python")


def software_versions() -> dict[str, str]:
    """``{package: version}`` for Python and the scientific stack ("not installed" if absent)."""
    versions = {"python": platform.python_version()}
    for package in PACKAGES:
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = "not installed"
    for package in OPENCV_DISTRIBUTIONS:
        try:
            versions["opencv"] = f"{metadata.version(package)} ({package})"
            break
        except metadata.PackageNotFoundError:
            versions["opencv"] = "not installed"
    return versions


def run_context() -> dict[str, str]:
    """When, where and from which folder a fit ran: UTC date, host name, working directory,
    platform."""
    return {
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "host": platform.node(),
        "cwd": os.getcwd(),
        "platform": platform.platform(),
    }
