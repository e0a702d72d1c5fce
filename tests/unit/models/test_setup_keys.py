"""A device's declared geometry numbers, and the key checks of its setup."""

from __future__ import annotations

import pytest

from models.errors import SetupError
from models.setup_keys import keys_of, number, only_keys

UNITS = {"wire.diameter_m": "m", "wire.length_m": "m", "load.preload_n": "N", "turns": "1"}


def test_keys_of_a_section_keep_their_declared_order() -> None:
    assert keys_of(UNITS, "wire") == ("diameter_m", "length_m")
    assert keys_of(UNITS, "load") == ("preload_n",)
    assert keys_of(UNITS, "spring") == ()


def test_key_errors_name_the_dotted_key() -> None:
    with pytest.raises(SetupError, match=r"^geometry.wire.lenght_m: unknown key \(did you mean"):
        only_keys({"lenght_m": 0.1}, set(keys_of(UNITS, "wire")), "geometry.wire")
    with pytest.raises(SetupError, match=r"^geometry.load.preload_n: expected a number, found 'x'"):
        number({"preload_n": "x"}, "preload_n", "geometry.load")
