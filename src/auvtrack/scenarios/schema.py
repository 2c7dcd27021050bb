"""The scenario file: one experiment as validated, frozen data.

A scenario names the vehicle, actuators, initial state, references, guidance, disturbance, simulation settings,
and the controllers it compares. Controllers come from a library of *families* (``PID``, ``FLC``, ``FAPID``,
``DFFL``; the paper's are in ``scenarios/paper/controllers.toml``), each giving a :data:`LoopSpec` per loop. The
autopilot of family F in a scenario uses, for each active loop, F's spec if the loop is one of
``compared_loops`` and F defines it, and the baseline ``PID`` spec otherwise; inactive loops are off. So only the
compared loops differ between the controllers of one experiment.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import ConfigDict, Field, field_validator, model_validator

from auvtrack.config import Config
from auvtrack.control.spec import LOOPS, Autopilot, LoopSpec, OffSpec
from auvtrack.disturbance.config import Disturbance
from auvtrack.disturbance.waves import Waves
from auvtrack.errors import ConfigError
from auvtrack.guidance.config import Guidance
from auvtrack.guidance.paths import Path
from auvtrack.guidance.profiles import Profile
from auvtrack.model.actuators import ActuatorConfig
from auvtrack.model.dynamics import STATE_NAMES
from auvtrack.model.interface import VehicleModel
from auvtrack.model.params import VehicleParams, make_vehicle, paper_auv
from auvtrack.model.registry import PAPER_5DOF, vehicle_model
from auvtrack.sim.config import Simulation

# composed here, declared beside their code; importable from this module as before
__all__ = [
    "METRICS",
    "ControllerFamily",
    "Disturbance",
    "Guidance",
    "Initial",
    "LoopName",
    "Path",
    "Profile",
    "References",
    "Scenario",
    "Simulation",
    "VehicleSpec",
    "Waves",
]

LoopName = Literal["speed", "depth", "pitch", "heading"]
METRICS = ("speed", "depth", "heading", "cross_track", "position", "tracking_3d")


class VehicleSpec(Config):
    """The plant: a preset with optional coefficient overrides and the added-mass scale of Section 5.5."""

    model_config = ConfigDict(frozen=True, extra="allow", allow_inf_nan=False)

    preset: Literal["paper"] = "paper"
    model: Literal["paper5dof", "horizontal3dof"] = Field(
        "paper5dof",
        description="Equations: the paper's 5-DOF model, or its surge-sway-yaw reduction (speed and heading only).",
    )
    added_mass_scale: float = Field(1.0, gt=0, description="Scale of the added-mass derivatives (Section 5.5).")

    @model_validator(mode="after")
    def _valid(self) -> VehicleSpec:
        self.build()  # every override must give a valid vehicle, checked when the scenario is read
        return self

    def nominal(self) -> VehicleParams:
        """The vehicle the controllers were tuned for (preset + overrides, no added-mass scaling)."""
        base = paper_auv()
        extra = dict(self.model_extra or {})
        return make_vehicle({**base.model_dump(), **extra}, prefix="") if extra else base

    def build(self) -> VehicleParams:
        """The simulated plant."""
        v = self.nominal()
        return v if self.added_mass_scale == 1.0 else v.with_added_mass_scale(self.added_mass_scale)


class Initial(Config):
    """Initial state (angles in degrees at this boundary) and how the autopilot starts.

    ``start = "trim"`` (default): the run starts in trim at the initial state. The actuators hold the forces and
    moments that keep the initial velocities steady (:func:`auvtrack.model.trim_inputs`), every integrator (PID,
    FAPID) and incremental FLC starts from that command, and the depth loop from the initial pitch, so nothing
    moves until a reference does. ``"cold"``: integrators and actuators start at zero (the first version's
    behaviour: a vehicle at cruise speed with zero thrust first slows down).
    """

    start: Literal["trim", "cold"] = Field("trim", description="Trimmed (bumpless) or cold start.")
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    theta_deg: float = 0.0
    psi_deg: float = 0.0
    u: float = 0.0
    v: float = 0.0
    w: float = 0.0
    q: float = 0.0
    r: float = 0.0

    def vector(self, model: str | VehicleModel = PAPER_5DOF) -> np.ndarray:
        """The state vector of a vehicle model in kernel order and SI units.

        Parameters
        ----------
        model : str or VehicleModel
            The vehicle model whose state is wanted; an initial value it has no state for must be zero.
        """
        vm = vehicle_model(model)
        d = self.model_dump(exclude={"start"})
        d["theta"], d["psi"] = math.radians(d.pop("theta_deg")), math.radians(d.pop("psi_deg"))
        for name in STATE_NAMES:
            if name not in vm.state_names and d[name] != 0.0:
                field = {"theta": "theta_deg", "psi": "psi_deg"}.get(name, name)
                raise ConfigError(f"initial.{field}", getattr(self, field), f"the {vm.name} model has no {name} state")
        return np.array([d[k] for k in vm.state_names], dtype=float)


class References(Config):
    """Set-point profiles and the horizontal path."""

    speed: Profile = Profile(kind="constant", value=0.0)
    depth: Profile = Profile(kind="constant", value=0.0)
    heading_deg: Profile = Profile(kind="constant", value=0.0)
    pitch_deg: Profile = Profile(kind="constant", value=0.0)
    path: Path | None = None


class ControllerFamily(Config):
    """Loop specs of one controller family (missing loops fall back to the PID baseline)."""

    speed: LoopSpec | None = None
    depth: LoopSpec | None = None
    pitch: LoopSpec | None = None
    heading: LoopSpec | None = None
    theta_ref_limit_deg: float = Field(30.0, gt=0, le=80)


class Scenario(Config):
    """One experiment (see module doc)."""

    name: str
    description: str = ""
    paper_section: str = ""
    compare: list[str] = Field(default_factory=lambda: ["PID"], min_length=1)
    loops: list[LoopName] = Field(default_factory=lambda: ["speed"], min_length=1)
    compared_loops: list[LoopName] = Field(default_factory=list)
    metric: Literal["speed", "depth", "heading", "cross_track", "position", "tracking_3d"] = "speed"
    paper_nrmse: dict[str, float] = Field(default_factory=dict, description="The paper's normalized RMSEs.")
    paper_tau: dict[str, float] = Field(default_factory=dict, description="The paper's time constants [s].")
    paper_tau_kind: Literal["effective", "tau63"] = "effective"
    simulation: Simulation = Simulation()
    vehicle: VehicleSpec = VehicleSpec()
    actuators: ActuatorConfig = ActuatorConfig()
    initial: Initial = Initial()
    reference: References = References()
    guidance: Guidance = Guidance()
    disturbance: Disturbance = Disturbance()
    controllers: dict[str, ControllerFamily] = Field(default_factory=dict)
    fuzzy_mf_width: float = Field(
        1.0,
        gt=0.5,
        le=3.0,
        description="Width of every fuzzy input membership function relative to the default (1: neighbours cross "
        "at 0.5); the same for every family (FLC and FAPID).",
    )
    stability_gate: Literal["require", "report"] = Field(
        "require",
        description="'require': refuse to run a controller the discrete-time gate finds unstable; 'report': run "
        "it anyway (for scenarios that exist to show an instability, e.g. paper/depth_radian).",
    )

    @field_validator("name")
    @classmethod
    def _file_name(cls, v: str) -> str:
        from auvtrack.io import FILE_NAME_RULE, is_file_name

        if not is_file_name(v):  # the name becomes output file names: it must not reach outside --out
            raise ValueError(FILE_NAME_RULE)
        return v

    @model_validator(mode="after")
    def _check(self) -> Scenario:
        unknown = [c for c in self.compare if c not in self.controllers]
        if unknown:
            raise ConfigError(
                "compare", unknown, f"unknown controller(s); known: {', '.join(sorted(self.controllers))}"
            )
        if self.vehicle.model == "horizontal3dof":
            planar = [loop for loop in self.loops if loop not in ("speed", "heading")]
            if planar:
                raise ConfigError("loops", self.loops, "the horizontal3dof model has only the speed and heading loops")
            self.initial.vector(self.vehicle.model)  # no depth, pitch, heave or pitch rate to start from
        if "PID" not in self.controllers:
            raise ConfigError("controllers", sorted(self.controllers), "the library must define the baseline 'PID'")
        for loop in self.compared_loops:
            if loop not in self.loops:
                raise ConfigError("compared_loops", loop, f"is not an active loop (loops = {self.loops})")
        if self.guidance.mode == "pursuit" and self.reference.path is None:
            raise ConfigError("guidance.mode", "pursuit", "pursuit guidance needs reference.path")
        if self.metric in ("cross_track", "position", "tracking_3d") and self.reference.path is None:
            raise ConfigError("metric", self.metric, "needs reference.path")
        return self

    def autopilot(self, family: str) -> Autopilot:
        """The autopilot of controller family ``family`` in this scenario (see module doc)."""
        if family not in self.controllers:
            raise ConfigError("controller", family, f"unknown controller; known: {sorted(self.controllers)}")
        fam, base = self.controllers[family], self.controllers["PID"]
        loops: dict[str, LoopSpec] = {}
        for loop in LOOPS:
            if loop not in self.loops:
                loops[loop] = OffSpec()
                continue
            spec = getattr(fam, loop) if loop in self.compared_loops else None
            spec = spec or getattr(base, loop)
            if spec is None:
                raise ConfigError(f"controllers.PID.{loop}", None, "the baseline must define every active loop")
            loops[loop] = spec
        return Autopilot(**loops, theta_ref_limit_deg=fam.theta_ref_limit_deg, mf_width=self.fuzzy_mf_width)
