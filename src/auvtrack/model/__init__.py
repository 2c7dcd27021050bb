"""The vehicle: parameters, the 5-DOF model, its linearisation, and the actuators."""

from auvtrack.model.actuators import ActuatorConfig
from auvtrack.model.dynamics import INPUT_NAMES, INPUT_UNITS, STATE_NAMES, STATE_UNITS, derivatives
from auvtrack.model.linearize import cruise_point, linearize, trim_inputs
from auvtrack.model.params import VehicleParams, load_vehicle, make_vehicle, paper_auv

__all__ = [
    "INPUT_NAMES",
    "INPUT_UNITS",
    "STATE_NAMES",
    "STATE_UNITS",
    "ActuatorConfig",
    "VehicleParams",
    "cruise_point",
    "derivatives",
    "linearize",
    "load_vehicle",
    "make_vehicle",
    "paper_auv",
    "trim_inputs",
]
