"""Errors raised by models (each subclasses a builtin so callers may catch either)."""


class ParameterError(ValueError):
    """A parameter, its bounds or its value are invalid; the message names the parameter."""


class ProtocolError(ValueError):
    """A protocol (the electrical or thermal input over time) is invalid."""


class SetupError(ValueError):
    """A device's geometry or load description is invalid; the message names the key."""


class SimulationError(RuntimeError):
    """The simulation could not be carried out (solver failure, singular kinetics...)."""
