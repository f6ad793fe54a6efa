"""The controller registry, filled by the :func:`register` decorator."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, TypeVar

from controllers.errors import AdaptiveBenchError

if TYPE_CHECKING:  # the base module imports this registry's users, not the registry
    from controllers.base import Controller

T = TypeVar("T")

#: name -> controller class
CONTROLLERS: dict[str, type[Controller]] = {}


class UnknownControllerError(AdaptiveBenchError, KeyError):
    """An unknown controller name; the message lists the valid ones."""

    def __str__(self) -> str:
        return str(self.args[0])


def register(name: str) -> Callable[[T], T]:
    """Class decorator adding a controller to :data:`CONTROLLERS` under ``name``."""

    def deco(cls: T) -> T:
        if name in CONTROLLERS:
            raise AdaptiveBenchError(f"controller '{name}' registered twice")
        cls.name = name  # type: ignore[attr-defined]
        CONTROLLERS[name] = cls  # type: ignore[assignment]
        return cls

    return deco


def get(name: str) -> type[Controller]:
    """Return the controller class registered as ``name``."""
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise UnknownControllerError(
            f"unknown controller '{name}'; valid: {', '.join(sorted(CONTROLLERS))}"
        ) from None
