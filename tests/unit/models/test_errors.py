"""The models error family: one base, each error also its builtin."""

import pytest

from models.errors import ModelError, ParameterError, ProtocolError, SetupError, SimulationError


@pytest.mark.parametrize(
    ("error", "builtin"),
    [
        (ParameterError, ValueError),
        (ProtocolError, ValueError),
        (SetupError, ValueError),
        (SimulationError, RuntimeError),
    ],
)
def test_each_error_is_a_model_error_and_its_builtin(error: type, builtin: type) -> None:
    with pytest.raises(ModelError) as caught:
        raise error("message")
    assert isinstance(caught.value, builtin)
    assert str(caught.value) == "message"


def test_model_error_is_an_exception_not_a_builtin_value_error() -> None:
    assert issubclass(ModelError, Exception)
    assert not issubclass(ModelError, (ValueError, RuntimeError))
