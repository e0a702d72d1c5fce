"""Declared model parameters (ParamSpec) and immutable parameter values (ParameterSet).

Bounds are never swapped and values never clipped: anything inconsistent raises ParameterError
naming the parameter, the value and the bounds (lmfit's Parameter silently swaps min > max).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, replace

from models.errors import ParameterError

# where a parameter's value came from: the model's default (its spec's source), a parameter
# file, the command line (--set), a start estimated from the data, or a fit
ORIGINS = ("default", "file", "command line", "data start", "fitted")


def _check_bounds(name: str, value: float, lower: float, *, upper: float) -> None:
    if not math.isfinite(value):
        raise ParameterError(f"parameter '{name}': value must be finite, found {value!r}")
    if math.isnan(lower) or math.isnan(upper):
        raise ParameterError(f"parameter '{name}': bounds must not be NaN")
    if not lower < upper:
        raise ParameterError(
            f"parameter '{name}': lower bound ({lower!r}) must be less than upper bound ({upper!r})"
        )
    if not lower <= value <= upper:
        raise ParameterError(
            f"parameter '{name}': value {value!r} is outside its bounds [{lower!r}, {upper!r}]"
        )


@dataclass(frozen=True, kw_only=True)
class ParamSpec:
    """A parameter as a model declares it: unit, default with its source, physical bounds.

    Parameters
    ----------
    name : the literature symbol, e.g. ``"As"`` or ``"h"``.
    unit : e.g. ``"degC"``, ``"Pa/degC"``, ``"W/(m^2*K)"``.
    default : the default value, from ``source``.
    lower, upper : physical bounds (may be infinite); a fit never leaves them.
    description : what the parameter is.
    source : where the default comes from (seed table, data sheet, ASSUMED).
    """

    name: str
    unit: str
    default: float
    lower: float
    upper: float
    description: str
    source: str

    def __post_init__(self) -> None:
        _check_bounds(self.name, self.default, self.lower, upper=self.upper)


@dataclass(frozen=True, kw_only=True)
class Parameter:
    """One parameter's current value, bounds, vary flag, and where its value came from.

    ``origin`` is one of ``ORIGINS``; ``source`` says more (the literature source of a default,
    the file's name, the sessions a data start came from).
    """

    spec: ParamSpec
    value: float
    lower: float
    upper: float
    vary: bool
    source: str
    origin: str = "default"

    def __post_init__(self) -> None:
        _check_bounds(self.spec.name, self.value, self.lower, upper=self.upper)
        if self.origin not in ORIGINS:
            raise ParameterError(
                f"parameter '{self.spec.name}': origin must be one of {', '.join(ORIGINS)}, "
                f"found {self.origin!r}"
            )

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def unit(self) -> str:
        return self.spec.unit


class ParameterSet(Mapping[str, float]):
    """An immutable mapping name -> value, bound to the parameters' specs.

    ``params["As"]`` gives the value in the spec's unit; ``params.parameter("As")`` the whole
    entry. Every change returns a new ParameterSet.
    """

    __slots__ = ("_entries",)

    def __init__(self, parameters: Iterable[Parameter]) -> None:
        entries: dict[str, Parameter] = {}
        for parameter in parameters:
            if parameter.name in entries:
                raise ParameterError(f"parameter '{parameter.name}' is declared twice")
            entries[parameter.name] = parameter
        self._entries = entries

    @classmethod
    def from_specs(cls, specs: Iterable[ParamSpec], free: Iterable[str] = ()) -> ParameterSet:
        """Defaults of ``specs``; the names in ``free`` vary, the others are fixed."""
        specs = tuple(specs)
        free_set = set(free)
        unknown = free_set - {s.name for s in specs}
        if unknown:
            raise ParameterError(
                f"unknown parameter(s) {', '.join(sorted(unknown))}; "
                f"known: {', '.join(s.name for s in specs)}"
            )
        return cls(
            Parameter(
                spec=s,
                value=s.default,
                lower=s.lower,
                upper=s.upper,
                vary=s.name in free_set,
                source=s.source,
            )
            for s in specs
        )

    def __getitem__(self, name: str) -> float:
        return self.parameter(name).value

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __contains__(self, name: object) -> bool:
        # Mapping's default catches only KeyError; an unknown name raises ParameterError here
        return name in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        inner = ", ".join(f"{n}={p.value!r}" for n, p in self._entries.items())
        return f"ParameterSet({inner})"

    def parameter(self, name: str) -> Parameter:
        """The entry of ``name``; ParameterError (a ValueError) lists the known names."""
        try:
            return self._entries[name]
        except KeyError:
            raise ParameterError(
                f"unknown parameter '{name}'; known: {', '.join(self._entries)}"
            ) from None

    @property
    def entries(self) -> tuple[Parameter, ...]:
        return tuple(self._entries.values())

    @property
    def free(self) -> tuple[str, ...]:
        """Names of the parameters that vary in a fit, in declaration order."""
        return tuple(n for n, p in self._entries.items() if p.vary)

    def with_values(
        self, values: Mapping[str, float], source: str | None = None, origin: str | None = None
    ) -> ParameterSet:
        """New set with ``values`` replaced; unknown names and out-of-bound values raise."""
        return self.with_overrides({n: {"value": v} for n, v in values.items()}, source, origin)

    def with_overrides(
        self,
        overrides: Mapping[str, Mapping[str, object]],
        source: str | None = None,
        origin: str | None = None,
    ) -> ParameterSet:
        """New set with fields of entries replaced: ``{NAME: {value, min, max, vary}}``.

        A replaced value takes ``source`` and ``origin`` (one of ``ORIGINS``) when given.
        """
        entries = dict(self._entries)
        for name, fields in overrides.items():
            current = self.parameter(name)
            unknown = set(fields) - {"value", "min", "max", "vary"}
            if unknown:
                raise ParameterError(
                    f"parameter '{name}': unknown field(s) {', '.join(sorted(unknown))}; "
                    "expected value, min, max, vary"
                )
            changes: dict[str, object] = {}
            if "value" in fields:
                changes["value"] = float(fields["value"])  # type: ignore[arg-type]
                if source is not None:
                    changes["source"] = source
                if origin is not None:
                    changes["origin"] = origin
            if "min" in fields:
                changes["lower"] = float(fields["min"])  # type: ignore[arg-type]
            if "max" in fields:
                changes["upper"] = float(fields["max"])  # type: ignore[arg-type]
            if "vary" in fields:
                if not isinstance(fields["vary"], bool):
                    raise ParameterError(
                        f"parameter '{name}': vary must be true or false, found {fields['vary']!r}"
                    )
                changes["vary"] = fields["vary"]
            entries[name] = replace(current, **changes)
        return ParameterSet(entries.values())

    def with_free(self, names: Iterable[str]) -> ParameterSet:
        """New set in which exactly ``names`` vary."""
        names = tuple(names)
        for name in names:
            self.parameter(name)
        chosen = set(names)
        return ParameterSet(replace(p, vary=p.name in chosen) for p in self._entries.values())
