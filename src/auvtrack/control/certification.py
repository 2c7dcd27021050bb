"""Stability certificates of an :class:`~auvtrack.control.spec.Autopilot`, and the check run before simulating.

Maps the autopilot's loops onto the channels of :mod:`auvtrack.control.stability`: speed -> ``surge``,
pitch -> ``pitch``, heading -> ``yaw``, and the depth outer loop with the pitch loop as its inner loop ->
``depth``. A fixed PID is a point box; a FAPID loop is its reachable box (K0 +- dK, intersected with its
projection bounds: the gains the kernel can schedule). FLC and DFFL loops are not PID-type and get no
certificate.

Before a run, :func:`require_stable` rejects an autopilot whose reachable PID/FAPID gains contain an unstable
frozen gain vector (the exact vertex test, with the paper's linearised loops: ideal derivative, depth
kinematics z' = -U0 theta), raising :class:`~auvtrack.errors.ConfigError` naming the loop and the vertex.
"""

from __future__ import annotations

from typing import Any

from auvtrack.control.spec import Autopilot, LoopSpec
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

_CHANNEL = {"speed": "surge", "pitch": "pitch", "heading": "yaw"}


def _box(spec: LoopSpec) -> dict[str, Any]:
    b = spec.reachable_box()
    return {"box": {"kp": b.kp, "ki": b.ki, "kd": b.kd}}


def _pid_like(spec: LoopSpec) -> bool:
    return spec.type in ("PID", "FAPID")


def certificate_loops(autopilot: Autopilot) -> dict[str, Any]:
    """The ``loops`` argument of :func:`auvtrack.control.stability.certify` for an autopilot."""
    loops: dict[str, Any] = {}
    for name, channel in _CHANNEL.items():
        spec = getattr(autopilot, name)
        if _pid_like(spec):
            loops[channel] = _box(spec)
    if _pid_like(autopilot.depth) and _pid_like(autopilot.pitch):
        loops["depth"] = {"outer": _box(autopilot.depth), "inner": _box(autopilot.pitch)}
    return loops


def certify_autopilot(autopilot: Autopilot, params: VehicleParams, *, speed: float, heave: bool = False, **kw):
    """Full certificate (vertex test, common Lyapunov function, margins) of every PID-type loop."""
    from auvtrack.control.stability import certify

    loops = certificate_loops(autopilot)
    if not loops:
        raise ConfigError("controller", "", "has no PID or FAPID loop to certify (FLC and DFFL have no certificate)")
    return certify(loops, params, speed=speed, heave=heave, **kw)


def require_stable(autopilot: Autopilot, params: VehicleParams, *, speed: float, where: str) -> None:
    """Raise ConfigError if any reachable frozen gain vector of a PID/FAPID loop is unstable (see module doc)."""
    from auvtrack.control.stability import GainBox, check_vertices

    for channel, desc in certificate_loops(autopilot).items():
        if channel == "depth":
            outer, inner = (GainBox(**desc[k]["box"]) for k in ("outer", "inner"))
            report = check_vertices("depth", outer, params, speed=speed, inner=inner)
            loop = "depth"
        else:
            report = check_vertices(channel, GainBox(**desc["box"]), params)
            loop = next(k for k, v in _CHANNEL.items() if v == channel)
        if not report.all_stable:
            bad = report.vertices[~report.stable]
            vertex = tuple(round(float(v), 6) for v in (bad[0] if len(bad) else report.vertices[0]))
            raise ConfigError(
                f"{where}.{loop}",
                vertex,
                "gains outside the stable set: this (kp, ki, kd) vertex of the reachable "
                "gains gives an unstable linearised loop (see `auvtrack certify`)",
            )
