"""The shared material rows: one declaration, a device's own wording or bounds on top."""

from __future__ import annotations

import pytest

from models.material import MATERIAL, ORDERINGS, ParamRow, parameter_specs, shared, shared_rows


def test_a_device_may_reword_or_narrow_a_shared_row_but_keeps_its_unit() -> None:
    row = shared("rho", "wire density", 1000.0, upper=20000.0)
    assert row == ParamRow(
        name="rho", unit="kg/m^3", lower=1000.0, upper=20000.0, description="wire density"
    )
    assert shared("As") == MATERIAL["As"]
    assert shared_rows("CA", "CM") == [MATERIAL["CA"], MATERIAL["CM"]]


def test_specs_take_each_default_and_source_from_the_device_table() -> None:
    rows = [
        MATERIAL["h"],
        ParamRow(
            name="c_d", unit="N*m*s/rad", lower=0.0, upper=10.0, description="viscous damping"
        ),
    ]
    h, c_d = parameter_specs(rows, {"h": (90.0, "data sheet"), "c_d": (0.1, "ASSUMED")})
    assert (h.name, h.unit, h.default, h.source) == ("h", "W/(m^2*K)", 90.0, "data sheet")
    assert (c_d.lower, c_d.upper, c_d.default) == (0.0, 10.0, 0.1)
    with pytest.raises(KeyError, match="c_d"):
        parameter_specs(rows, {"h": (90.0, "data sheet")})


def test_orderings_name_pairs_of_one_unit() -> None:
    for lo, hi in ORDERINGS:
        if lo in MATERIAL and hi in MATERIAL:
            assert MATERIAL[lo].unit == MATERIAL[hi].unit, (lo, hi)
