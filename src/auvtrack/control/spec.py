"""Validated, frozen descriptions of the controllers of each loop, and their packing for the kernel.

An :class:`Autopilot` has four loops: ``speed`` (tau_u), ``depth`` (outer: depth error -> pitch reference),
``pitch`` (inner: pitch error -> tau_q through the stern plane) and ``heading`` (tau_r). Each loop is a
:class:`LoopSpec` of type ``off``, ``PID``, ``FAPID`` (fuzzy adaptive PID), ``FLC`` (direct Mamdani) or ``DFFL``
(feedback linearisation; speed, pitch and heading only).

Defaults shared by every type (so that comparisons are fair): a first-order derivative filter of 0.1 s on the
error rate, conditional-integration anti-windup, output limits equal to the actuator limits (the depth loop: the
pitch-reference limit of the autopilot, default +-30 deg).
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from pydantic import ConfigDict, Field, model_validator

from auvtrack.config import Config
from auvtrack.control.laws import AW_BACK_CALCULATION, AW_CONDITIONAL, AW_NONE, CONTROLLER_TYPES, CP, N_CP
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import ActuatorConfig

LOOPS = ("speed", "depth", "pitch", "heading")
AW_CODES = {"none": AW_NONE, "conditional": AW_CONDITIONAL, "back_calculation": AW_BACK_CALCULATION}

# Fixed layout of the shared fuzzy bank (see auvtrack.control.bank): Table 1 systems and the standard FLC.
FZ_DKP, FZ_DKI, FZ_DKD, FZ_FLC = 0, 1, 2, 3


class GainBounds(Config):
    """An interval of gains ``[lo, hi]`` per PID gain (the certified box the scheduler is projected into)."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=True)  # +-inf bounds allowed

    kp: tuple[float, float] = (-math.inf, math.inf)
    ki: tuple[float, float] = (-math.inf, math.inf)
    kd: tuple[float, float] = (-math.inf, math.inf)

    @model_validator(mode="after")
    def _ordered(self) -> GainBounds:
        for name in ("kp", "ki", "kd"):
            lo, hi = getattr(self, name)
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise ConfigError(name, (lo, hi), "must be an interval [lo, hi] with lo <= hi")
        return self


class LoopSpec(Config):
    """Controller of one loop. Units of the gains follow the loop: output units per error unit (per second...).

    Speed: e [m/s] -> tau_u [N]; depth: e [m] -> theta_ref [rad]; pitch: e [rad] -> tau_q [N m];
    heading: e [rad] -> tau_r [N m].
    """

    type: Literal["off", "PID", "FAPID", "FLC", "DFFL"] = Field("off", description="Controller type.")
    kp: float = Field(0.0, description="Proportional gain Kp (FAPID: the base gain Kp0).")
    ki: float = Field(0.0, description="Integral gain Ki [1/s] (FAPID: Ki0).")
    kd: float = Field(0.0, description="Derivative gain Kd [s] (FAPID: Kd0).")
    derivative_filter: float = Field(0.1, ge=0, description="Time constant Tf of the error-rate filter [s].")
    derivative_on: Literal["error", "measurement"] = Field("error", description="Signal the D term acts on.")
    anti_windup: Literal["none", "conditional", "back_calculation"] = Field("conditional")
    tracking_gain: float = Field(0.0, ge=0, description="Back-calculation gain kt [1/s]; 0 means Ki/Kp.")
    output_limit: float | None = Field(
        None, gt=0, description="Symmetric output limit in output units; default: the actuator (or pitch-ref) limit."
    )
    ke: float = Field(1.0, gt=0, description="Fuzzy input scaling: e_n = ke * e.")
    kec: float = Field(1.0, gt=0, description="Fuzzy input scaling: ec_n = kec * de/dt.")
    dkp: float = Field(0.0, ge=0, description="FAPID: |dKp| when the fuzzy output is at its universe edge.")
    dki: float = Field(0.0, ge=0, description="FAPID: |dKi| at the universe edge.")
    dkd: float = Field(0.0, ge=0, description="FAPID: |dKd| at the universe edge.")
    gain_bounds: GainBounds | None = Field(None, description="FAPID: certified box; gains are projected into it.")
    fuzzy_path: Literal["table", "exact"] = Field("table", description="Fuzzy inference path in the kernel.")
    ku: float = Field(
        1.0, description="FLC: command (absolute) or command rate per second (incremental) at the universe edge."
    )
    flc_mode: Literal["absolute", "incremental"] = Field(
        "incremental", description="FLC: u = ku f (PD-like) or u_k = u_{k-1} + Ts ku f (PI-like)."
    )
    k1: float = Field(0.0, description="DFFL: e' gain (pitch/yaw: 2 zeta omega_n) or surge rate k [1/s].")
    k2: float = Field(0.0, description="DFFL: e gain (pitch/yaw: omega_n^2) [1/s^2].")

    @model_validator(mode="after")
    def _consistent(self) -> LoopSpec:
        if self.type == "DFFL" and self.k1 <= 0:
            raise ConfigError("k1", self.k1, "DFFL needs k1 > 0")
        if self.type == "FAPID":
            box = self.reachable_box()
            for name in ("kp", "ki", "kd"):
                lo, hi = getattr(box, name)
                if lo > hi:
                    raise ConfigError(
                        "gain_bounds", getattr(self.gain_bounds, name), f"does not overlap {name}0 +- d{name}"
                    )
        return self

    def reachable_box(self, out_edge: float = 1.0) -> GainBounds:
        """Gains a FAPID can schedule: K0 +- dK per gain, intersected with ``gain_bounds``."""

        def one(k0: float, dk: float, bounds: tuple[float, float]) -> tuple[float, float]:
            return max(k0 - dk, bounds[0]), min(k0 + dk, bounds[1])

        b = self.gain_bounds or GainBounds()
        if self.type != "FAPID":
            return GainBounds(kp=(self.kp, self.kp), ki=(self.ki, self.ki), kd=(self.kd, self.kd))
        return GainBounds(
            kp=one(self.kp, self.dkp, b.kp), ki=one(self.ki, self.dki, b.ki), kd=one(self.kd, self.dkd, b.kd)
        )


class Autopilot(Config):
    """The four loops of the vehicle's autopilot."""

    speed: LoopSpec = LoopSpec()
    depth: LoopSpec = LoopSpec()
    pitch: LoopSpec = LoopSpec()
    heading: LoopSpec = LoopSpec()
    theta_ref_limit_deg: float = Field(30.0, gt=0, le=80, description="Limit of the pitch reference [deg].")
    mf_width: float = Field(
        1.0, gt=0.5, le=3.0, description="Width of the fuzzy input membership functions relative to the default."
    )

    @model_validator(mode="after")
    def _dffl_channels(self) -> Autopilot:
        if self.depth.type == "DFFL":
            raise ConfigError(
                "depth.type", "DFFL", "DFFL acts on u, theta, psi; the depth loop must be PID, FAPID or FLC"
            )
        return self

    def loops(self) -> dict[str, LoopSpec]:
        """The loop specs by name, in kernel order."""
        return {name: getattr(self, name) for name in LOOPS}

    def pack(
        self, actuators: ActuatorConfig, out_edges: dict[int, float], trim: dict[str, float] | None = None
    ) -> np.ndarray:
        """The (4, N_CP) parameter block of the kernel.

        Parameters
        ----------
        actuators : ActuatorConfig
            Gives the default output limits of the speed, pitch and heading loops.
        out_edges : dict
            Output-universe half-width of each fuzzy system of the bank (by bank index), to scale dK.
        trim : dict, optional
            Trim command of each loop by name, in its output units (N, rad, N m): the integrator's initial value
            (bumpless start). Missing loops start from zero.
        """
        trim = trim or {}
        limits = {
            "speed": actuators.tau_u_max,
            "depth": math.radians(self.theta_ref_limit_deg),
            "pitch": actuators.pitch_moment_limit(1.0) if actuators.plane_map == "constant" else math.inf,
            "heading": actuators.tau_r_max,
        }
        block = np.zeros((len(LOOPS), N_CP))
        for row, (name, spec) in enumerate(self.loops().items()):
            c = block[row]
            c[CP.type] = CONTROLLER_TYPES[spec.type]
            c[CP.kp], c[CP.ki], c[CP.kd] = spec.kp, spec.ki, spec.kd
            c[CP.tf] = spec.derivative_filter
            lim = spec.output_limit if spec.output_limit is not None else limits[name]
            if name == "depth":
                lim = min(lim, limits["depth"])
            c[CP.lo], c[CP.hi] = -lim, lim
            c[CP.sign] = -1.0 if name == "depth" else 1.0  # deeper reference (e > 0) -> nose down (theta < 0)
            c[CP.dmeas] = 1.0 if spec.derivative_on == "measurement" else 0.0
            c[CP.aw] = AW_CODES[spec.anti_windup]
            c[CP.kt] = spec.tracking_gain
            c[CP.angle] = 1.0 if name == "heading" else 0.0
            c[CP.ke], c[CP.kec] = spec.ke, spec.kec
            c[CP.fz0], c[CP.fz1], c[CP.fz2] = FZ_DKP, FZ_DKI, FZ_DKD
            if spec.type == "FLC":
                c[CP.fz0] = FZ_FLC
            c[CP.dkp] = spec.dkp / out_edges.get(FZ_DKP, 1.0)
            c[CP.dki] = spec.dki / out_edges.get(FZ_DKI, 1.0)
            c[CP.dkd] = spec.dkd / out_edges.get(FZ_DKD, 1.0)
            box = spec.reachable_box()
            c[CP.kp_lo], c[CP.kp_hi] = box.kp
            c[CP.ki_lo], c[CP.ki_hi] = box.ki
            c[CP.kd_lo], c[CP.kd_hi] = box.kd
            c[CP.table] = 1.0 if spec.fuzzy_path == "table" else 0.0
            c[CP.ku] = spec.ku / out_edges.get(FZ_FLC, 1.0)
            c[CP.flc_inc] = 1.0 if spec.flc_mode == "incremental" else 0.0
            c[CP.df1], c[CP.df2] = spec.k1, spec.k2
            c[CP.u0] = _clamp(trim.get(name, 0.0), c[CP.lo], c[CP.hi])
        return block


def _clamp(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)
