"""Errors raised by models: one family under ModelError.

Each subclasses ModelError and a builtin, so callers may catch the family or the builtin.
"""


class ModelError(Exception):
    """Base of the errors raised by models."""


class ParameterError(ModelError, ValueError):
    """A parameter, its bounds or its value are invalid; the message names the parameter."""


class ProtocolError(ModelError, ValueError):
    """A protocol (the electrical or thermal input over time) is invalid."""


class SetupError(ModelError, ValueError):
    """A device's geometry or load description is invalid; the message names the key."""


class SimulationError(ModelError, RuntimeError):
    """The simulation could not be carried out (solver failure, singular kinetics...)."""
