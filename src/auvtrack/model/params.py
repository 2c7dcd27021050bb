"""Vehicle parameters of the 5-DOF model (SNAME notation, SI units).

The paper (Fan et al. 2025, Section 5) prints the coefficients as magnitudes. Here they are stored with the
SNAME sign convention: added-mass derivatives (``X_udot`` ...) and damping derivatives (``X_u``, ``X_uu`` ...)
are **negative** for a passive hull, so that

    m11 = m - X_udot,   d11(u) = -X_u - X_uu * |u|,   and so on (paper-notes section 1).

A parameter object is frozen and validated when built: a negative mass, a positive damping derivative, a NaN,
... raise :class:`auvtrack.errors.ConfigError` naming the field.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ConfigDict, Field, ValidationError, field_validator, model_validator

from auvtrack.config import StrictTypes
from auvtrack.errors import ConfigError, from_pydantic
from auvtrack.io import read_toml_file
from auvtrack.layout import layout, size

# The packed parameter vector the compiled model reads (see ``pack``): ``VP.<name>`` is the index of a field.
VP = layout(
    "VehicleParamsRow",
    [
        ("m11", "kg", "m - X_udot"),
        ("m22", "kg", "m - Y_vdot"),
        ("m33", "kg", "m - Z_wdot"),
        ("m55", "kg m^2", "I_y - M_qdot"),
        ("m66", "kg m^2", "I_z - N_rdot"),
        ("xu", "N s/m", "-X_u (linear surge damping, magnitude)"),
        ("xuu", "N s^2/m^2", "-X_u|u|"),
        ("yv", "N s/m", "-Y_v"),
        ("yvv", "N s^2/m^2", "-Y_v|v|"),
        ("zw", "N s/m", "-Z_w"),
        ("zww", "N s^2/m^2", "-Z_w|w|"),
        ("mq", "N m s/rad", "-M_q"),
        ("mqq", "N m s^2/rad^2", "-M_q|q|"),
        ("nr", "N m s/rad", "-N_r"),
        ("nrr", "N m s^2/rad^2", "-N_r|r|"),
        ("gmlb", "N m", "GM_L B, the restoring moment per sin(theta)"),
    ],
    "Packed parameters of the paper's 5-DOF vehicle.",
)
N_PARAMS = size(VP)

_ADDED_MASS = ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")
_DAMPING = ("X_u", "Y_v", "Z_w", "M_q", "N_r", "X_uu", "Y_vv", "Z_ww", "M_qq", "N_rr")


class VehicleParams(StrictTypes):
    """Rigid-body, added-mass, damping and hydrostatic coefficients of a 5-DOF AUV.

    All values SI. Signs follow SNAME: hydrodynamic derivatives are negative (<= 0).
    """

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False)

    name: str = Field("custom", description="Label of the vehicle (and its source).")
    m: float = Field(..., gt=0, description="Rigid-body mass m [kg].")
    I_y: float = Field(..., gt=0, description="Moment of inertia about the body y axis I_y [kg m^2].")
    I_z: float = Field(..., gt=0, description="Moment of inertia about the body z axis I_z [kg m^2].")
    X_udot: float = Field(..., le=0, description="Surge added-mass derivative X_u' [kg], <= 0.")
    Y_vdot: float = Field(..., le=0, description="Sway added-mass derivative Y_v' [kg], <= 0.")
    Z_wdot: float = Field(..., le=0, description="Heave added-mass derivative Z_w' [kg], <= 0.")
    K_pdot: float = Field(
        0.0, le=0, description="Roll added-mass derivative K_p' [kg m^2/rad], <= 0 (unused in 5-DOF)."
    )
    M_qdot: float = Field(..., le=0, description="Pitch added-mass derivative M_q' [kg m^2/rad], <= 0.")
    N_rdot: float = Field(..., le=0, description="Yaw added-mass derivative N_r' [kg m^2/rad], <= 0.")
    X_u: float = Field(..., le=0, description="Linear surge damping X_u [N s/m], <= 0.")
    Y_v: float = Field(..., le=0, description="Linear sway damping Y_v [N s/m], <= 0.")
    Z_w: float = Field(..., le=0, description="Linear heave damping Z_w [N s/m], <= 0.")
    M_q: float = Field(..., le=0, description="Linear pitch damping M_q [N m s/rad], <= 0.")
    N_r: float = Field(..., le=0, description="Linear yaw damping N_r [N m s/rad], <= 0.")
    X_uu: float = Field(..., le=0, description="Quadratic surge damping X_u|u| [N s^2/m^2], <= 0.")
    Y_vv: float = Field(..., le=0, description="Quadratic sway damping Y_v|v| [N s^2/m^2], <= 0.")
    Z_ww: float = Field(..., le=0, description="Quadratic heave damping Z_w|w| [N s^2/m^2], <= 0.")
    M_qq: float = Field(..., le=0, description="Quadratic pitch damping M_q|q| [N m s^2/rad^2], <= 0.")
    N_rr: float = Field(..., le=0, description="Quadratic yaw damping N_r|r| [N m s^2/rad^2], <= 0.")
    GM_L: float = Field(..., gt=0, description="Longitudinal metacentric height GM_L [m], > 0 (stabilising).")
    B: float = Field(..., gt=0, description="Buoyancy force B [N]; GM_L*B is the restoring moment per sin(theta).")

    @field_validator("*", mode="before")
    @classmethod
    def _finite(cls, v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError("must be a finite number")
        return v

    @model_validator(mode="after")
    def _positive_inertia(self) -> VehicleParams:
        # m - X_udot etc. are positive automatically given the signs; keep the check explicit for clarity.
        for name, value in self.inertia().items():
            if not value > 0:
                raise ValueError(f"{name} = {value} must be > 0")
        return self

    # ----------------------------------------------------------------- derived quantities
    def inertia(self) -> dict[str, float]:
        """Total (rigid-body + added) inertia terms ``m11, m22, m33, m55, m66`` [kg, kg m^2]."""
        return {
            "m11": self.m - self.X_udot,
            "m22": self.m - self.Y_vdot,
            "m33": self.m - self.Z_wdot,
            "m55": self.I_y - self.M_qdot,
            "m66": self.I_z - self.N_rdot,
        }

    @property
    def restoring(self) -> float:
        """Hydrostatic restoring moment coefficient GM_L * B [N m]."""
        return self.GM_L * self.B

    def with_added_mass_scale(self, k: float) -> VehicleParams:
        """The same vehicle with only the added-mass derivatives scaled by ``k`` (paper Section 5.5).

        Parameters
        ----------
        k : float
            Scale factor (> 0) applied to X_u', Y_v', Z_w', K_p', M_q', N_r'; the rigid-body mass and inertia
            are unchanged.
        """
        if not (isinstance(k, int | float) and math.isfinite(k) and k > 0):
            raise ConfigError("added_mass_scale", k, "must be a finite number > 0")
        update = {f: getattr(self, f) * k for f in _ADDED_MASS}
        return self.replace(name=f"{self.name} (added mass x{k:g})", **update)

    def scaled(self, factors: dict[str, float]) -> VehicleParams:
        """The same vehicle with the named coefficients multiplied by the given factors."""
        update = {}
        for field, k in factors.items():
            if field not in type(self).model_fields or field == "name":
                raise ConfigError(f"vehicle.{field}", k, "is not a vehicle coefficient")
            update[field] = getattr(self, field) * float(k)
        return self.replace(**update)

    def replace(self, **changes: Any) -> VehicleParams:
        """A validated copy with some fields changed."""
        return make_vehicle({**self.model_dump(), **changes})

    def pack(self) -> np.ndarray:
        """The float64 vector of length ``N_PARAMS`` that the compiled model reads.

        Damping entries are stored as positive magnitudes (``d11 = p[VP.xu] + p[VP.xuu] * |u|``).
        """
        inertia = self.inertia()
        p = np.empty(N_PARAMS)
        p[VP.m11], p[VP.m22], p[VP.m33] = inertia["m11"], inertia["m22"], inertia["m33"]
        p[VP.m55], p[VP.m66] = inertia["m55"], inertia["m66"]
        p[VP.xu], p[VP.xuu] = -self.X_u, -self.X_uu
        p[VP.yv], p[VP.yvv] = -self.Y_v, -self.Y_vv
        p[VP.zw], p[VP.zww] = -self.Z_w, -self.Z_ww
        p[VP.mq], p[VP.mqq] = -self.M_q, -self.M_qq
        p[VP.nr], p[VP.nrr] = -self.N_r, -self.N_rr
        p[VP.gmlb] = self.restoring
        return p


def make_vehicle(values: dict[str, Any], prefix: str = "vehicle") -> VehicleParams:
    """Build a :class:`VehicleParams` from a mapping, turning validation errors into :class:`ConfigError`.

    Parameters
    ----------
    values : dict
        Field values of :class:`VehicleParams` (SI units, see its fields).
    prefix : str
        Config field path named in errors.

    Raises
    ------
    ConfigError
        If a value is missing, unknown or non-physical.
    """
    try:
        return VehicleParams(**values)
    except ValidationError as exc:
        raise from_pydantic(exc, prefix) from None
    except ValueError as exc:  # model_validator messages
        raise ConfigError(prefix, values, str(exc)) from None


def paper_auv() -> VehicleParams:
    """The vehicle of Fan et al. (2025), Section 5, in SNAME signs.

    m11 = 215 kg, m22 = m33 = 265 kg, m55 = 160 kg m^2, m66 = 80 kg m^2, GM_L * B = 72.52 N m.
    """
    return make_vehicle(
        dict(
            name="Fan et al. 2025, Section 5",
            m=185.0, I_y=130.0, I_z=50.0,
            X_udot=-30.0, Y_vdot=-80.0, Z_wdot=-80.0, K_pdot=0.0, M_qdot=-30.0, N_rdot=-30.0,
            X_u=-70.0, Y_v=-100.0, Z_w=-100.0, M_q=-50.0, N_r=-50.0,
            X_uu=-100.0, Y_vv=-200.0, Z_ww=-200.0, M_qq=-100.0, N_rr=-50.0,
            GM_L=0.02, B=3626.0,
        )
    )  # fmt: skip


def load_vehicle(path: str | Path) -> VehicleParams:
    """Read a vehicle from a TOML file whose top-level keys are the :class:`VehicleParams` fields."""
    data = read_toml_file(path, "vehicle file")
    return make_vehicle(data)
