"""The calibrated material of a fit.json, its covariance, and samples of it (no I/O).

A fit gives each fitted parameter a value and a standard error, and the fitted parameters a
correlation matrix; together they are the covariance of the estimate (for an emcee fit, of its
posterior). Sampling draws from that multivariate normal and clips each draw to the parameter's
bounds, so every sample is a valid parameter set; parameters the fit held fixed stay fixed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from calib.errors import CalibError
from calib.result import FitResult
from models.base import Device


@dataclass(frozen=True, kw_only=True)
class Material:
    """The fitted values a design takes from a fit, and the covariance of the fitted ones."""

    source: str  # what the values came from, for reports
    values: dict[str, float]  # every parameter of the fit the device also has
    names: tuple[str, ...]  # the parameters with a standard error, in covariance order
    mean: np.ndarray
    covariance: np.ndarray | None  # None when the fit reports no standard errors
    lower: np.ndarray
    upper: np.ndarray


def material_from_fit(device: Device, fit: FitResult, source: str) -> Material:
    """The values of ``fit`` that ``device`` has, and the covariance of the fitted ones.

    CalibError when the fit shares no parameter with the device.
    """
    declared = {p.name for p in device.parameters}
    values = {n: e.value for n, e in fit.parameters.items() if n in declared}
    if not values:
        raise CalibError(
            f"--material {source}: the fit of '{fit.model}' has no parameter of {device.name}"
        )
    names = tuple(
        n
        for n, e in fit.parameters.items()
        if n in declared and e.vary and e.stderr is not None and e.stderr > 0
    )
    sd = np.array([fit.parameters[n].stderr for n in names], dtype=float)
    corr = np.eye(len(names))
    for i, a in enumerate(names):
        for j, b in enumerate(names):
            if i != j:
                corr[i, j] = fit.correlation.get(a, {}).get(b, 0.0)
    return Material(
        source=source,
        values=values,
        names=names,
        mean=np.array([values[n] for n in names], dtype=float),
        covariance=(sd[:, None] * corr * sd[None, :]) if names else None,
        lower=np.array([fit.parameters[n].min for n in names], dtype=float),
        upper=np.array([fit.parameters[n].max for n in names], dtype=float),
    )


def without(material: Material, names: set[str]) -> Material:
    """``material`` without the parameters ``names`` (set by the user: neither taken nor sampled)."""
    keep = [i for i, n in enumerate(material.names) if n not in names]
    cov = material.covariance
    return Material(
        source=material.source,
        values={n: v for n, v in material.values.items() if n not in names},
        names=tuple(material.names[i] for i in keep),
        mean=material.mean[keep],
        covariance=None if cov is None or not keep else cov[np.ix_(keep, keep)],
        lower=material.lower[keep],
        upper=material.upper[keep],
    )


def sample_material(material: Material, count: int, rng: np.random.Generator) -> list[dict]:
    """``count`` draws of the fitted parameters (multivariate normal, clipped to the bounds).

    The covariance is symmetrised and its negative eigenvalues (rounding in a fit.json) set to
    zero before drawing. CalibError when the fit has no covariance.
    """
    if material.covariance is None or count < 1:
        raise CalibError(
            f"--samples: the fit {material.source} reports no standard errors to sample from "
            "(for the parameters that --params/--set leave to it)"
        )
    cov = 0.5 * (material.covariance + material.covariance.T)
    eigval, eigvec = np.linalg.eigh(cov)
    root = eigvec * np.sqrt(np.clip(eigval, 0.0, None))
    draws = material.mean + rng.standard_normal((count, material.mean.size)) @ root.T
    draws = np.clip(draws, material.lower, material.upper)
    return [dict(zip(material.names, map(float, row), strict=True)) for row in draws]


def probability_met(values: Sequence[float], satisfied: Sequence[bool]) -> float:
    """Fraction of the samples with a finite value that meet the constraint."""
    finite = np.isfinite(np.asarray(values, dtype=float))
    if not finite.any():
        return float("nan")
    return float(np.mean(np.asarray(satisfied, dtype=bool)[finite]))
