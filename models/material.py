"""The shared SMA material parameters: one row each (unit, bounds, description) and their order.

These are the names every device uses for the same quantity (DESIGN.md, "Parameter names"), so
one material can be fitted across rigs: a device takes the rows it needs with `shared`, keeps
its own defaults and sources (its seed's table), and gives its own description or bounds only
where they differ (e.g. a shear law's CA, a wire on a rod with another density range).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from models.parameters import ParamSpec


@dataclass(frozen=True, kw_only=True)
class ParamRow:
    """A parameter as a device declares it, without its default: name, unit, bounds, text."""

    name: str
    unit: str
    lower: float
    upper: float
    description: str


_ROWS = (
    ParamRow(
        name="As",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="austenite start temperature at zero stress",
    ),
    ParamRow(
        name="Af",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="austenite finish temperature at zero stress",
    ),
    ParamRow(
        name="Ms",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="martensite start temperature at zero stress",
    ),
    ParamRow(
        name="Mf",
        unit="degC",
        lower=-50.0,
        upper=250.0,
        description="martensite finish temperature at zero stress",
    ),
    ParamRow(
        name="CA",
        unit="Pa/degC",
        lower=1e5,
        upper=1e8,
        description="stress influence on the austenite temperatures",
    ),
    ParamRow(
        name="CM",
        unit="Pa/degC",
        lower=1e5,
        upper=1e8,
        description="stress influence on the martensite temperatures",
    ),
    ParamRow(
        name="Ea", unit="Pa", lower=1e9, upper=2e11, description="Young's modulus of austenite"
    ),
    ParamRow(
        name="Em", unit="Pa", lower=1e9, upper=2e11, description="Young's modulus of martensite"
    ),
    ParamRow(name="Ga", unit="Pa", lower=1e9, upper=1e11, description="shear modulus of austenite"),
    ParamRow(
        name="Gm", unit="Pa", lower=1e9, upper=1e11, description="shear modulus of martensite"
    ),
    ParamRow(
        name="eps_L",
        unit="1",
        lower=0.0,
        upper=0.1,
        description="maximum recoverable (transformation) strain",
    ),
    ParamRow(
        name="Theta", unit="Pa/degC", lower=-5e6, upper=5e6, description="thermoelastic coefficient"
    ),
    ParamRow(
        name="h",
        unit="W/(m^2*K)",
        lower=1.0,
        upper=5000.0,
        description="convection coefficient (effective)",
    ),
    ParamRow(name="c_p", unit="J/(kg*K)", lower=100.0, upper=2000.0, description="specific heat"),
    ParamRow(name="rho", unit="kg/m^3", lower=4000.0, upper=9000.0, description="density"),
    ParamRow(
        name="rho_eA",
        unit="ohm*m",
        lower=1e-7,
        upper=3e-6,
        description="electrical resistivity of austenite",
    ),
    ParamRow(
        name="rho_eM",
        unit="ohm*m",
        lower=1e-7,
        upper=3e-6,
        description="electrical resistivity of martensite",
    ),
    ParamRow(
        name="dH",
        unit="J/kg",
        lower=0.0,
        upper=1e5,
        description="latent heat of transformation (0 switches it off)",
    ),
)
MATERIAL: Mapping[str, ParamRow] = {row.name: row for row in _ROWS}
"""The shared parameter names with their unit, physical bounds and default description."""

# (lower, upper) pairs that physics orders: a fit keeps lo < hi (calib.parameter_map), a data
# start that breaks the order is not used (calib.data_start)
ORDERINGS: tuple[tuple[str, str], ...] = (
    ("As", "Af"), ("Mf", "Ms"), ("Gm", "Ga"), ("Em", "Ea"), ("sigma_s_cr", "sigma_f_cr"),
)  # fmt: skip
# stress-influence coefficient -> the temperatures it shifts (Clausius-Clapeyron: T = T0 + sigma/C)
STRESS_SLOPES: tuple[tuple[str, tuple[str, str]], ...] = (
    ("CA", ("As", "Af")),
    ("CM", ("Ms", "Mf")),
)


def shared(
    name: str,
    description: str | None = None,
    lower: float | None = None,
    *,
    upper: float | None = None,
) -> ParamRow:
    """The shared row ``name``, with the device's own description or bounds where given."""
    row = MATERIAL[name]
    return replace(
        row,
        description=row.description if description is None else description,
        lower=row.lower if lower is None else lower,
        upper=row.upper if upper is None else upper,
    )


def shared_rows(*names: str) -> list[ParamRow]:
    """The shared rows ``names`` as declared (their default descriptions and bounds)."""
    return [MATERIAL[name] for name in names]


def parameter_specs(
    rows: Sequence[ParamRow], defaults: Mapping[str, tuple[float, str]]
) -> tuple[ParamSpec, ...]:
    """ParamSpecs of ``rows`` in order, each with its ``(default, source)`` from ``defaults``."""
    return tuple(
        ParamSpec(
            name=r.name,
            unit=r.unit,
            default=defaults[r.name][0],
            lower=r.lower,
            upper=r.upper,
            description=r.description,
            source=defaults[r.name][1],
        )
        for r in rows
    )
