"""CVT component controller of the Empact CVT (thesis chapters 4 and 6), ROS-free core.

Estimator (§4.1), K1 ratio / K2 secondary-servo velocity / K3 slip controllers at 1 kHz (§5.4.1,
§6.1.1), clamping feedforward (§4.3), gain scheduling (§6.2), switching (§6.3, §7) and a watchdog,
composed in :class:`ComponentController`. Loop analysis in :mod:`empact_control.loops`, scripted rig
experiments in :mod:`empact_ws.scenario.rig_script`.
"""

from __future__ import annotations

from empact_control.component import ComponentController
from empact_control.config import STRATEGIES, ControllerConfig
from empact_control.controllers import RatioController, SlipController, VelocityController
from empact_control.errors import ConfigError, ControlError, DesignError
from empact_control.estimator import Estimate, Estimator

__all__ = [
    "STRATEGIES",
    "ComponentController",
    "ConfigError",
    "ControlError",
    "ControllerConfig",
    "DesignError",
    "Estimate",
    "Estimator",
    "RatioController",
    "SlipController",
    "VelocityController",
]
