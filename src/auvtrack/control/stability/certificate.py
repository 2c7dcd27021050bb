"""Per-channel certificates of a controller configuration: :func:`certify` and its reports.

For each channel it combines the vertex check (:mod:`~auvtrack.control.stability.boxes`), the common
Lyapunov function (:mod:`~auvtrack.control.stability.lyapunov`) and the margins at the box centre.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.control.stability._common import _ALL_CHANNELS, _check_tf, _finite, _gains3
from auvtrack.control.stability.boxes import GainBox, VertexReport, check_vertices, reachable_box
from auvtrack.control.stability.depth import depth_cascade_poles
from auvtrack.control.stability.lyapunov import LyapunovReport, common_lyapunov
from auvtrack.control.stability.routh import stability_margin
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

__all__ = ["CertificateReport", "ChannelCertificate", "certify"]


@dataclass(frozen=True)
class ChannelCertificate:
    """Certificate of one channel (see :func:`certify`)."""

    channel: str
    box: GainBox
    inner_box: GainBox | None
    nominal: dict[str, Any]
    vertices: VertexReport
    lyapunov: LyapunovReport
    notes: tuple[str, ...] = ()

    @property
    def frozen_stable(self) -> bool:
        """Every reachable frozen gain vector is stable (exact, or numeric evidence: ``vertices.exact``)."""
        return bool(self.vertices.all_stable)

    @property
    def verdict(self) -> str:
        """One-word verdict: ``certified``, ``frozen-only``, ``evidence`` or ``UNSTABLE``."""
        if not self.frozen_stable:
            return "UNSTABLE"
        if self.lyapunov.certified:
            return "certified"
        return "frozen-only" if self.vertices.exact else "evidence"

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values."""
        return {
            "channel": self.channel,
            "verdict": self.verdict,
            "frozen_stable": self.frozen_stable,
            "box": self.box.to_dict(),
            "inner_box": None if self.inner_box is None else self.inner_box.to_dict(),
            "nominal": self.nominal,
            "vertices": self.vertices.to_dict(),
            "lyapunov": self.lyapunov.to_dict(),
            "notes": list(self.notes),
        }


@dataclass(frozen=True)
class CertificateReport:
    """Per-channel stability certificates of a controller configuration (see :func:`certify`)."""

    channels: dict[str, ChannelCertificate]
    speed: float
    surge_speed: float
    tf: float
    vehicle: str = ""
    notes: tuple[str, ...] = field(default=())

    @property
    def ok(self) -> bool:
        """Every channel is stable for every reachable frozen gain and has a verified CQLF."""
        return all(c.verdict == "certified" for c in self.channels.values())

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (floats, bools, strings, lists, dicts)."""
        return {
            "vehicle": self.vehicle,
            "speed": float(self.speed),
            "surge_speed": float(self.surge_speed),
            "tf": float(self.tf),
            "ok": bool(self.ok),
            "channels": {k: v.to_dict() for k, v in self.channels.items()},
            "notes": list(self.notes),
        }

    def format_text(self) -> str:
        """A readable table, one row per channel, then the notes."""

        def fmt_box(b: GainBox) -> str:
            return " ".join(
                f"{k}[{lo:g},{hi:g}]" if lo != hi else f"{k}={lo:g}"
                for k, (lo, hi) in (("Kp", b.kp), ("Ki", b.ki), ("Kd", b.kd))
            )

        head = (
            f"{'channel':<8} {'verdict':<11} {'vertices':<14} {'min decay':>10} {'slack':>7} "
            f"{'CQLF':<12} {'alpha':>8}  box"
        )
        lines = [
            f"Stability certificate  vehicle: {self.vehicle}  U0 = {self.speed:g} m/s  "
            f"surge at {self.surge_speed:g} m/s  tf = {self.tf:g} s",
            head,
            "-" * len(head),
        ]
        for name, c in self.channels.items():
            v = c.vertices
            nv = f"{int(np.sum(v.stable))}/{len(v.stable)}" + (" exact" if v.exact else f" +{v.grid_points}g")
            slack = np.nanmin(v.routh_slack) if not np.all(np.isnan(v.routh_slack)) else math.nan
            alpha = c.lyapunov.decay_rate_bound
            box = fmt_box(c.box) + (f" | inner {fmt_box(c.inner_box)}" if c.inner_box is not None else "")
            lines.append(
                f"{name:<8} {c.verdict:<11} {nv:<14} {v.min_decay_rate:>10.4g} "
                f"{'-' if math.isnan(slack) else f'{slack:.3f}':>7} {c.lyapunov.status:<12} "
                f"{'-' if math.isnan(alpha) else f'{alpha:.3g}':>8}  {box}"
            )
        lines.append("")
        lines.append(
            "min decay: -max Re(pole) over vertices/grid [1/s]; slack: smallest relative Routh slack; "
            "alpha: decay rate guaranteed by the CQLF for any switching [1/s]"
        )
        for name, c in self.channels.items():
            lines.extend(f"  {name}: {n}" for n in c.notes)
        lines.extend(f"  {n}" for n in self.notes)
        return "\n".join(lines)


_LOOP_KEYS = {"k0", "gains", "dk_scale", "out_range", "clamp", "box"}


def _box_from_desc(desc: Any, name: str) -> GainBox:
    """A (finite) gain box from a GainBox, fixed gains (kp, ki, kd) or a dict (k0/dk_scale/out_range/...)."""
    return _box_or_point(desc, name).bounded(name)


def _box_or_point(desc: Any, name: str) -> GainBox:
    if isinstance(desc, GainBox):
        return desc
    if not isinstance(desc, Mapping):
        return GainBox.point(_gains3(desc, name))
    unknown = set(desc) - _LOOP_KEYS
    if unknown:
        raise ConfigError(f"{name}.{sorted(unknown)[0]}", desc[sorted(unknown)[0]], "unknown key")
    clamp = desc.get("clamp")
    if clamp is not None and not isinstance(clamp, GainBox):
        if not isinstance(clamp, Mapping):
            raise ConfigError(f"{name}.clamp", clamp, "must be a mapping {kp: [lo, hi], ki: ..., kd: ...}")
        clamp = GainBox(**{k: clamp[k] for k in ("kp", "ki", "kd")})
    if "box" in desc:
        b = desc["box"]
        box = b if isinstance(b, GainBox) else GainBox(**{k: b[k] for k in ("kp", "ki", "kd")})
        return box.intersect(clamp) if clamp is not None else box
    if "k0" in desc and "gains" in desc:
        raise ConfigError(f"{name}.gains", desc["gains"], "give either k0 or gains, not both")
    k0 = desc.get("k0", desc.get("gains"))
    if k0 is None:
        raise ConfigError(f"{name}.k0", None, "required value is missing")
    dk = desc.get("dk_scale", (0.0, 0.0, 0.0))
    if any(float(s) != 0 for s in dk) and "out_range" not in desc:
        raise ConfigError(f"{name}.out_range", None, "required when dk_scale is not zero")
    out_range = desc.get("out_range", (0.0, 0.0))
    return reachable_box(k0, dk, out_range, clamp=clamp)


def certify(
    loops: Mapping[str, Any],
    params: VehicleParams,
    *,
    speed: float = 1.5,
    surge_speed: float = 0.0,
    tf: float = 0.0,
    heave: bool = False,
    inner_derivative: str = "error",
    solver: str = "CLARABEL",
    grid: int | None = None,
) -> CertificateReport:
    """Certify the scheduled gains of every channel: vertex test, CQLF, margins.

    Parameters
    ----------
    loops : mapping
        Per channel ("surge", "pitch", "yaw", "depth") a description of the reachable gains:
        ``{"k0": (kp, ki, kd), "dk_scale": (sp, si, sd), "out_range": (lo, hi), "clamp": {...}}`` (a FAPID
        loop, see :func:`reachable_box`; ``clamp`` is the kernel's projection box),
        ``{"gains": (kp, ki, kd)}`` or just ``(kp, ki, kd)`` (a fixed PID), ``{"box": {"kp": (lo, hi), ...}}``
        or a :class:`GainBox`.
        "depth" is ``{"outer": <description>, "inner": <description>}``.
    params : VehicleParams
    speed : float
        Cruise speed U0 [m/s] of the depth cascade.
    surge_speed : float
        Operating speed [m/s] of the surge linearisation. Default 0 (rest): every surge Routh condition
        increases with ``d11``, and ``d11`` is smallest at rest, so rest is the conservative frozen-gain case.
    tf : float
        Derivative filter time constant [s] of all loops (0 = the paper's ideal PID).
    heave, inner_derivative
        Depth-cascade model options, see :func:`depth_cascade_matrix`.
    solver : str
        First LMI solver ("CLARABEL" or "SCS").
    grid : int, optional
        Grid points per axis for the non-exact checks (see :func:`check_vertices`).

    Returns
    -------
    CertificateReport
        ``.to_dict()`` (JSON-able) and ``.format_text()``.
    """
    if not isinstance(loops, Mapping) or not loops:
        raise ConfigError("loops", loops, "must be a non-empty mapping of channel -> description")
    speed, surge_speed, tf = _finite("speed", speed), _finite("surge_speed", surge_speed), _check_tf(tf)
    out: dict[str, ChannelCertificate] = {}
    for name, desc in loops.items():
        if name not in _ALL_CHANNELS:
            raise ConfigError(f"loops.{name}", name, f"unknown channel; must be one of {', '.join(_ALL_CHANNELS)}")
        notes: list[str] = []
        if name == "depth":
            if not isinstance(desc, Mapping) or set(desc) - {"outer", "inner"} or "outer" not in desc:
                raise ConfigError("loops.depth", desc, "must be {'outer': ..., 'inner': ...}")
            if "inner" not in desc:
                raise ConfigError("loops.depth.inner", None, "required value is missing")
            box = _box_from_desc(desc["outer"], "loops.depth.outer")
            ibox = _box_from_desc(desc["inner"], "loops.depth.inner")
            kw = dict(speed=speed, tf=tf, inner=ibox, heave=heave, inner_derivative=inner_derivative)
            nom_poles = depth_cascade_poles(
                _centre(box),
                _centre(ibox),
                params,
                speed=speed,
                tf=tf,
                heave=heave,
                inner_derivative=inner_derivative,
            )
            nominal = {
                "gains": [float(v) for v in np.r_[_centre(box), _centre(ibox)]],
                "stable": bool(np.all(nom_poles.real < 0)),
                "decay_rate": float(-np.max(nom_poles.real)),
            }
            scheduled_outer = bool(np.any(box.hi > box.lo))
            if tf == 0 and scheduled_outer:
                notes.append(
                    "tf = 0 with a scheduled outer loop: the CQLF covers the frozen-form model; the ideal "
                    "inner "
                    "derivative of theta_ref adds dK/dt terms (use tf > 0 for an exact model)"
                )
            notes.append(f"cruise U0 = {speed:g} m/s, {'with' if heave else 'without'} heave")
        else:
            box = _box_from_desc(desc, f"loops.{name}")
            ibox = None
            sp = surge_speed if name == "surge" else 0.0
            kw = dict(speed=sp, tf=tf)
            nominal = stability_margin(name, *_centre(box), params, speed=sp, tf=tf).to_dict()
            nominal["gains"] = [float(v) for v in _centre(box)]
        vert = check_vertices(name, box, params, grid=grid, **kw)
        lyap = common_lyapunov(name, box, params, solver=solver, **kw)
        notes.append(vert.note)
        out[name] = ChannelCertificate(name, box, ibox, nominal, vert, lyap, tuple(notes))
    return CertificateReport(
        out,
        speed,
        surge_speed,
        tf,
        vehicle=params.name,
        notes=("continuous-time linearised loops; saturation, anti-windup and sampling are not covered",),
    )


def _centre(box: GainBox) -> np.ndarray:
    return 0.5 * (box.lo + box.hi)
