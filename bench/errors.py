"""Errors of the bench harness; all derive from :class:`AdaptiveBenchError`."""

from __future__ import annotations

from collections.abc import Iterable

from controllers.errors import AdaptiveBenchError, ControllerError

__all__ = [
    "AdaptiveBenchError",
    "ConfigError",
    "ControllerError",
    "OutOfRangeError",
    "RenderError",
    "TimingError",
    "UnknownNameError",
]


class ConfigError(AdaptiveBenchError):
    """A configuration value is invalid."""


class UnknownNameError(ConfigError):
    """An unknown name (scenario, controller, key, ...) was requested."""

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        self.kind, self.name, self.valid = kind, name, sorted(valid)
        super().__init__(f"unknown {kind} '{name}'; valid: {', '.join(self.valid)}")


class OutOfRangeError(ConfigError):
    """A value lies outside its allowed range."""

    def __init__(self, key: str, value: object, allowed: str) -> None:
        self.key, self.value, self.allowed = key, value, allowed
        super().__init__(f"{key}={value!r} is out of range; allowed: {allowed}")


class TimingError(ConfigError):
    """The control period is not a whole multiple of the physics time step."""


class RenderError(AdaptiveBenchError):
    """Off-screen rendering could not be set up."""
