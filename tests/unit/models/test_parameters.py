"""ParamSpec / ParameterSet: bounds are checked, never swapped or clipped."""

from __future__ import annotations

import math

import pytest

from models.errors import ParameterError
from models.parameters import ParameterSet, ParamSpec


def spec(
    name: str = "As", default: float = 68.0, lower: float = 0.0, upper: float = 200.0
) -> ParamSpec:
    return ParamSpec(
        name=name,
        unit="degC",
        default=default,
        lower=lower,
        upper=upper,
        description="austenite start",
        source="test",
    )


def test_inverted_bounds_raise_naming_the_parameter() -> None:
    with pytest.raises(ParameterError, match=r"'As'.*lower bound \(200.0\).*upper bound \(0.0\)"):
        spec(lower=200.0, upper=0.0)


def test_equal_bounds_raise() -> None:
    with pytest.raises(ParameterError, match="'As'"):
        spec(lower=5.0, upper=5.0, default=5.0)


def test_default_outside_bounds_is_not_clipped() -> None:
    with pytest.raises(
        ParameterError, match=r"'Af': value 300.0 is outside its bounds \[0.0, 200.0\]"
    ):
        spec("Af", default=300.0)


def test_nan_value_raises() -> None:
    with pytest.raises(ParameterError, match="finite"):
        spec(default=math.nan)


def test_with_values_rejects_unknown_and_out_of_bounds() -> None:
    params = ParameterSet.from_specs([spec(), spec("Af", 78.0)])
    with pytest.raises(ParameterError, match="unknown parameter 'Ass'; known: As, Af"):
        params.with_values({"Ass": 1.0})
    with pytest.raises(ParameterError, match=r"'As': value -5.0 is outside"):
        params.with_values({"As": -5.0})


def test_overrides_with_inverted_bounds_raise_instead_of_swapping() -> None:
    params = ParameterSet.from_specs([spec()])
    with pytest.raises(ParameterError, match="lower bound"):
        params.with_overrides({"As": {"min": 100.0, "max": 50.0, "value": 70.0}})


def test_overrides_change_only_what_is_given_and_keep_the_original() -> None:
    params = ParameterSet.from_specs([spec(), spec("Af", 78.0)], free=["As"])
    changed = params.with_overrides({"Af": {"value": 80.0, "vary": True}}, source="P.yaml")
    assert changed["Af"] == 80.0 and changed.parameter("Af").source == "P.yaml"
    assert changed.free == ("As", "Af")
    assert params["Af"] == 78.0 and params.free == ("As",)


def test_vary_must_be_a_boolean() -> None:
    params = ParameterSet.from_specs([spec()])
    with pytest.raises(ParameterError, match="vary must be true or false"):
        params.with_overrides({"As": {"vary": "yes"}})


def test_unknown_free_name_raises() -> None:
    with pytest.raises(ParameterError, match="unknown parameter"):
        ParameterSet.from_specs([spec()], free=["h"])


def test_membership_of_an_unknown_name_is_false() -> None:
    params = ParameterSet.from_specs([spec()])
    assert "As" in params and "h" not in params
