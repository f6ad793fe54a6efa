"""Adaptive controllers of WFW report 91.044 and of Tar's chapter 4, one module each.

Importing this package registers every controller in :data:`CONTROLLERS`.
"""

from controllers import (  # noqa: F401  (registration)
    aid,
    aid_svd,
    computed_torque,
    kelly,
    pd,
    slotine_li,
    slotine_li_int,
    slotine_li_int_svd,
    slotine_li_svd,
)
from controllers.base import Controller, Gains
from controllers.errors import AdaptiveBenchError, ControllerError
from controllers.model import FrictionColumn, PinocchioModel, RegressorModel, ThetaDef
from controllers.registry import CONTROLLERS, get, register

__all__ = [
    "CONTROLLERS",
    "AdaptiveBenchError",
    "Controller",
    "ControllerError",
    "FrictionColumn",
    "Gains",
    "PinocchioModel",
    "RegressorModel",
    "ThetaDef",
    "get",
    "register",
]
