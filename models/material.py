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


@dataclass(frozen=True)
class ParamRow:
    """A parameter as a device declares it, without its default: name, unit, bounds, text."""

    name: str
    unit: str
    lower: float
    upper: float
    description: str


_ROWS = (
    ParamRow("As", "degC", -50.0, 250.0, "austenite start temperature at zero stress"),
    ParamRow("Af", "degC", -50.0, 250.0, "austenite finish temperature at zero stress"),
    ParamRow("Ms", "degC", -50.0, 250.0, "martensite start temperature at zero stress"),
    ParamRow("Mf", "degC", -50.0, 250.0, "martensite finish temperature at zero stress"),
    ParamRow("CA", "Pa/degC", 1e5, 1e8, "stress influence on the austenite temperatures"),
    ParamRow("CM", "Pa/degC", 1e5, 1e8, "stress influence on the martensite temperatures"),
    ParamRow("Ea", "Pa", 1e9, 2e11, "Young's modulus of austenite"),
    ParamRow("Em", "Pa", 1e9, 2e11, "Young's modulus of martensite"),
    ParamRow("Ga", "Pa", 1e9, 1e11, "shear modulus of austenite"),
    ParamRow("Gm", "Pa", 1e9, 1e11, "shear modulus of martensite"),
    ParamRow("eps_L", "1", 0.0, 0.1, "maximum recoverable (transformation) strain"),
    ParamRow("Theta", "Pa/degC", -5e6, 5e6, "thermoelastic coefficient"),
    ParamRow("h", "W/(m^2*K)", 1.0, 5000.0, "convection coefficient (effective)"),
    ParamRow("c_p", "J/(kg*K)", 100.0, 2000.0, "specific heat"),
    ParamRow("rho", "kg/m^3", 4000.0, 9000.0, "density"),
    ParamRow("rho_eA", "ohm*m", 1e-7, 3e-6, "electrical resistivity of austenite"),
    ParamRow("rho_eM", "ohm*m", 1e-7, 3e-6, "electrical resistivity of martensite"),
    ParamRow("dH", "J/kg", 0.0, 1e5, "latent heat of transformation (0 switches it off)"),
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
        ParamSpec(r.name, r.unit, defaults[r.name][0], r.lower, r.upper, r.description,
                  defaults[r.name][1])
        for r in rows
    )  # fmt: skip
