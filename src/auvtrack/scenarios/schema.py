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
from typing import Literal, get_args

import numpy as np
from pydantic import ConfigDict, Field, field_validator, model_validator

from auvtrack.config import Config, plain
from auvtrack.control.spec import LOOPS, Autopilot, LoopSpec, OffSpec
from auvtrack.disturbance.config import Disturbance
from auvtrack.disturbance.waves import Waves
from auvtrack.errors import ConfigError, unknown_name
from auvtrack.guidance.config import Guidance
from auvtrack.guidance.paths import Path
from auvtrack.guidance.profiles import Profile
from auvtrack.model.actuators import ActuatorConfig, Actuators, FinActuatorConfig
from auvtrack.model.interface import VehicleModel
from auvtrack.model.params import VehicleParams, make_vehicle, paper_auv
from auvtrack.model.registry import PAPER_5DOF, vehicle_model
from auvtrack.model.remus_params import Remus100Params, make_remus100, remus100
from auvtrack.navigation.config import CHANNELS, Sensors
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import MAX_PITCH, MAX_RATE, MAX_SPEED

MAX_POSITION = 1e7  # [m]
MAX_PITCH_DEG = math.degrees(MAX_PITCH)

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
    """The plant: a preset with optional coefficient overrides and the added-mass scale of Section 5.5.

    ``preset = "paper"``: the paper's vehicle, equations ``model = "paper5dof"`` (default) or its surge-sway-yaw
    reduction ``"horizontal3dof"``. ``preset = "remus100"``: the REMUS 100 in 6-DOF (``model`` is ``"remus100"``)
    with a registered coefficient set (``coefficients``, default ``"fossen2021"``). Any other key overrides a
    coefficient of the preset (:class:`~auvtrack.model.params.VehicleParams` or
    :class:`~auvtrack.model.remus_params.Remus100Params` fields).
    """

    model_config = ConfigDict(frozen=True, extra="allow", allow_inf_nan=False)

    preset: Literal["paper", "remus100"] = "paper"
    model: Literal["paper5dof", "horizontal3dof", "remus100"] = Field(
        "paper5dof",
        description="Equations: the paper's 5-DOF model or its surge-sway-yaw reduction (speed and heading only) for "
        "the paper's vehicle; remus100 for the REMUS preset (its default).",
    )
    coefficients: str | None = Field(None, description="REMUS coefficient set (default fossen2021).")
    added_mass_scale: float = Field(1.0, gt=0, description="Scale of the added-mass derivatives (Section 5.5).")

    @model_validator(mode="before")
    @classmethod
    def _preset_equations(cls, data):
        if isinstance(data, dict) and data.get("preset") == "remus100" and "model" not in data:
            data = {**data, "model": "remus100"}
        return data

    @model_validator(mode="after")
    def _valid(self) -> VehicleSpec:
        allowed = ("remus100",) if self.preset == "remus100" else ("paper5dof", "horizontal3dof")
        if self.model not in allowed:
            raise ConfigError("vehicle.model", self.model, f"the {self.preset} preset runs on {' or '.join(allowed)}")
        if self.coefficients is not None and self.preset != "remus100":
            raise ConfigError("vehicle.coefficients", self.coefficients, "coefficient sets are for preset remus100")
        self.build()  # every override must give a valid vehicle, checked when the scenario is read
        return self

    def nominal(self) -> VehicleParams | Remus100Params:
        """The vehicle the controllers were tuned for (preset + overrides, no added-mass scaling)."""
        extra = dict(self.model_extra or {})
        if self.preset == "remus100":
            base = remus100(self.coefficients or "fossen2021")
            return make_remus100({**base.model_dump(), **extra}) if extra else base
        base = paper_auv()
        return make_vehicle({**base.model_dump(), **extra}, prefix="") if extra else base

    def build(self) -> VehicleParams | Remus100Params:
        """The simulated plant."""
        v = self.nominal()
        return v if self.added_mass_scale == 1.0 else v.with_added_mass_scale(self.added_mass_scale)


class Initial(Config):
    """Initial state (angles in degrees at this boundary) and how the autopilot starts.

    Positions are in NED [m], angles zyx Euler [deg], angular rates p, q, r [rad/s]. The body velocities u, v, w
    [m/s] are **through the water** (relative to it), what a vehicle's speed loop measures (a DVL in water-track
    mode, a propeller model): in a current (``[disturbance.current]``) the simulated state is over ground, and its
    initial velocities are these plus the current's body components at t = 0 (``R(Theta)^T v_c``). In still water
    the two are the same.

    ``start = "trim"`` (default): the run starts in trim at the initial state. The actuators hold the forces and
    moments that keep the initial velocities through the water steady in the current at t = 0
    (:func:`auvtrack.model.trim_inputs`), every integrator (PID, FAPID) and incremental FLC starts from that
    command, and the depth loop from the initial pitch, so nothing moves until a reference does (a current across
    the vehicle still pushes its unactuated sway and heave). ``"cold"``: integrators and actuators start at zero
    (the first version's behaviour: a vehicle at cruise speed with zero thrust first slows down).
    """

    start: Literal["trim", "cold"] = Field("trim", description="Trimmed (bumpless) or cold start.")
    # bounds: inside the kernel's divergence limits (a run starting beyond them would be "diverged" at t = 0, and
    # the trim of a 1e308 m/s vehicle fails inside numpy), positions within 10,000 km
    x: float = Field(0.0, ge=-MAX_POSITION, le=MAX_POSITION, description="North [m].")
    y: float = Field(0.0, ge=-MAX_POSITION, le=MAX_POSITION, description="East [m].")
    z: float = Field(0.0, ge=-MAX_POSITION, le=MAX_POSITION, description="Depth, positive down [m].")
    phi_deg: float = Field(0.0, ge=-180, le=180, description="Roll [deg].")
    theta_deg: float = Field(0.0, gt=-MAX_PITCH_DEG, lt=MAX_PITCH_DEG, description="Pitch [deg].")
    psi_deg: float = Field(0.0, ge=-360, le=360, description="Heading [deg].")
    u: float = Field(
        0.0, gt=-MAX_SPEED, lt=MAX_SPEED, description="Surge speed through the water [m/s] (over ground: plus the "
        "current's).",
    )  # fmt: skip
    v: float = Field(0.0, gt=-MAX_SPEED, lt=MAX_SPEED, description="Sway speed through the water [m/s].")
    w: float = Field(0.0, gt=-MAX_SPEED, lt=MAX_SPEED, description="Heave speed through the water [m/s].")
    p: float = Field(0.0, gt=-MAX_RATE, lt=MAX_RATE, description="Roll rate [rad/s].")
    q: float = Field(0.0, gt=-MAX_RATE, lt=MAX_RATE, description="Pitch rate [rad/s].")
    r: float = Field(0.0, gt=-MAX_RATE, lt=MAX_RATE, description="Yaw rate [rad/s].")

    def vector(self, model: str | VehicleModel = PAPER_5DOF) -> np.ndarray:
        """The state vector of a vehicle model in kernel order and SI units.

        Parameters
        ----------
        model : str or VehicleModel
            The vehicle model whose state is wanted; an initial value it has no state for must be zero.
        """
        vm = vehicle_model(model)
        d = self.model_dump(exclude={"start"})
        for angle in ("phi", "theta", "psi"):
            d[angle] = math.radians(d.pop(f"{angle}_deg"))
        for name, value in d.items():
            if name not in vm.state_names and value != 0.0:
                field = f"{name}_deg" if name in ("phi", "theta", "psi") else name
                raise ConfigError(f"initial.{field}", getattr(self, field), f"the {vm.name} model has no {name} state")
        return np.array([d[k] for k in vm.state_names], dtype=float)


class References(Config):
    """Set-point profiles and the horizontal path.

    The speed reference is a surge speed **through the water** [m/s]: the speed loop measures and regulates
    ``u - u_c`` (``u_c`` the current's surge component in the body frame), so in a current the speed over ground
    differs by the current. The depth [m], heading and pitch [deg] references and the path are over ground (NED).
    """

    speed: Profile = Field(
        Profile(kind="constant", value=0.0), description="Surge speed through the water [m/s] (what the speed loop "
        "regulates; over ground it differs by the current)."
    )  # fmt: skip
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
    actuators: Actuators = Field(
        ActuatorConfig(),
        description="The paper's force/moment actuators, or (preset remus100) propeller rpm, stern plane, rudder.",
    )
    initial: Initial = Initial()
    reference: References = References()
    guidance: Guidance = Guidance()
    sensors: Sensors = Field(
        Sensors(), description="Seeded sensors and the estimator the controllers read (off: the true state)."
    )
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

    @model_validator(mode="before")
    @classmethod
    def _actuators_of_vehicle(cls, data):
        # the actuator section is read as the vehicle's kind (force/moment or fins), so its errors name its fields
        if isinstance(data, dict):
            vehicle = data.get("vehicle") or {}
            preset = vehicle.get("preset", "paper") if isinstance(vehicle, dict) else getattr(vehicle, "preset", "")
            presets = get_args(VehicleSpec.model_fields["preset"].annotation)
            if preset not in presets:  # before the actuators are read as some vehicle's: blame the preset
                raise unknown_name("vehicle.preset", plain(preset), presets, "preset")
            kind = FinActuatorConfig if preset == "remus100" else ActuatorConfig
            raw = data.get("actuators", {})
            if isinstance(raw, dict):
                try:
                    data = {**data, "actuators": kind(**raw)}
                except ConfigError as exc:
                    field = "actuators" if exc.whole else f"actuators.{exc.field}"
                    known = ", ".join(kind.model_fields)
                    raise ConfigError(field, exc.value, f"{exc.reason} (the {preset} actuators: {known})") from None
            elif not isinstance(raw, kind):
                raise ConfigError("actuators", type(raw).__name__, f"the {preset} vehicle takes {kind.__name__}")
        return data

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
        if self.guidance.mode != "none" and self.reference.path is None:
            raise ConfigError(
                "guidance.mode", self.guidance.mode, f"{self.guidance.mode} guidance needs reference.path"
            )
        if self.guidance.mode in ("los", "ilos", "alos") and self.reference.path.kind == "pulse":
            raise ConfigError("guidance.mode", self.guidance.mode, "line-of-sight guidance needs a path with a "
                              "tangent everywhere, not a pulse train")  # fmt: skip
        self._check_vertical_guidance()
        for channel in CHANNELS:  # a channel faster than the controller is named here, not when the runs pack
            self.sensors.period(channel, self.simulation.sample_time)
        if self.metric in ("cross_track", "position", "tracking_3d") and self.reference.path is None:
            raise ConfigError("metric", self.metric, "needs reference.path")
        return self

    def _check_vertical_guidance(self) -> None:
        g, path = self.guidance, self.reference.path
        if g.vertical != "profile" and path is None:
            raise ConfigError("guidance.vertical", g.vertical, "following the path's depth needs reference.path")
        if g.vertical == "los":
            if g.mode not in ("los", "ilos", "alos"):
                raise ConfigError("guidance.vertical", g.vertical, "the 3-D form needs guidance.mode los, ilos or alos")
            if "depth" in self.loops or "pitch" not in self.loops:
                raise ConfigError("loops", self.loops, "guidance.vertical = 'los' gives the pitch reference itself: "
                                  "run the pitch loop and not the depth loop")  # fmt: skip
        if path is not None and path.kind == "waypoints":
            shortest = float(np.min(path.segment_lengths()))
            if g.switch_radius >= shortest:
                raise ConfigError("guidance.switch_radius", g.switch_radius,
                                  f"must be shorter than the shortest segment ({shortest:g} m)")  # fmt: skip

    def autopilot(self, family: str) -> Autopilot:
        """The autopilot of controller family ``family`` in this scenario (see module doc)."""
        if family not in self.controllers:
            raise unknown_name("controller", family, self.controllers, "controller")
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
