"""Stability certificates of an :class:`~auvtrack.control.spec.Autopilot`, and the check run before simulating.

Maps the autopilot's loops onto the channels of :mod:`auvtrack.control.stability`: speed -> ``surge``,
pitch -> ``pitch``, heading -> ``yaw``, and the depth outer loop with the pitch loop as its inner loop ->
``depth``. A fixed PID is a point box; a FAPID loop is its reachable box (K0 +- dK, intersected with its
projection bounds: the gains the kernel can schedule). FLC and DFFL loops are not PID-type and get no
certificate.

Before a run, :func:`require_stable` rejects an autopilot that the discrete-time gate
(:mod:`auvtrack.control.gate`, the plant as simulated) finds unstable, raising
:class:`~auvtrack.errors.ConfigError` naming the controller and the vertex. :func:`certify_autopilot` keeps the
continuous-time certificates of :mod:`auvtrack.control.stability` (Routh, vertex proofs, common Lyapunov function)
for the paper's idealised loops.
"""

from __future__ import annotations

from typing import Any

from auvtrack.control.spec import Autopilot, FAPIDSpec, LoopSpec, PIDSpec
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import ActuatorConfig, Actuators
from auvtrack.model.params import VehicleParams

_CHANNEL = {"speed": "surge", "pitch": "pitch", "heading": "yaw"}


def _box(spec: PIDSpec | FAPIDSpec) -> dict[str, Any]:
    return {"box": spec.reachable_box()}


def _pid_like(spec: LoopSpec) -> bool:
    return isinstance(spec, PIDSpec | FAPIDSpec)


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
    """Full certificate (vertex test, common Lyapunov function, margins) of every PID-type loop.

    Parameters
    ----------
    autopilot : Autopilot
        The controller; its PID and FAPID loops are certified.
    params : VehicleParams
        Vehicle the loops are linearised on.
    speed : float
        Cruise surge speed U0 [m/s] of the linearisation.
    heave : bool
        Include the heave coupling in the depth channel.
    **kw
        Passed on to :func:`auvtrack.control.stability.certify` (``solver``, ``grid``, ...).

    Returns
    -------
    CertificateReport
        The report of :func:`auvtrack.control.stability.certify`.

    Raises
    ------
    ConfigError
        If the autopilot has no PID or FAPID loop.
    """
    from auvtrack.control.stability import certify
    from auvtrack.model.registry import PAPER_5DOF, model_of

    if model_of(params) is not PAPER_5DOF:
        raise ConfigError(
            "vehicle.preset", "remus100", "the continuous single-channel certificates are derived for the paper's "
            "5-DOF model; the REMUS 100 is certified by the discrete gate (auvtrack certify without --continuous)",
        )  # fmt: skip
    loops = certificate_loops(autopilot)
    if not loops:
        raise ConfigError("controller", "", "has no PID or FAPID loop to certify (FLC and DFFL have no certificate)")
    return certify(loops, params, speed=speed, heave=heave, **kw)


def require_stable(
    autopilot: Autopilot,
    params: VehicleParams,
    *,
    speed: float,
    where: str,
    actuators: Actuators | None = None,
    sample_time: float = 0.05,
) -> None:
    """Raise ConfigError unless the discrete-time gate finds the autopilot stable on the simulated plant.

    The gate (:func:`auvtrack.control.gate.gate`) is the same for every family: the sampled closed loop of the
    whole autopilot linearised at cruise, with heave, derivative filters, zero-order hold and actuator lags;
    FAPID at every vertex of its reachable gain box, FLC by its local linearisation, DFFL by its linearisation.
    Only stability is required to run; the robustness margin (``Ms``) is required of tuned candidates.

    Parameters
    ----------
    autopilot : Autopilot
        The controller to gate.
    params : VehicleParams
        The simulated vehicle.
    speed : float
        Cruise surge speed U0 [m/s] of the linearisation.
    where : str
        Config field named in the error (the loops at fault are appended to it).
    actuators : ActuatorConfig or None
        Actuator limits and lags of the simulated plant; ``None`` for the defaults.
    sample_time : float
        Controller sample time [s] of the sampled closed loop.

    Raises
    ------
    ConfigError
        If the sampled closed loop is unstable (spectral radius > 1), naming the loops and their gains.
    """
    from auvtrack.control.gate import BLOCK_LOOPS, gate

    report = gate(autopilot, params, actuators or ActuatorConfig(), sample_time=sample_time, speed=speed)
    if not report.stable:
        block = report.unstable_blocks[0] if report.unstable_blocks else ""
        loops = [lp for lp in BLOCK_LOOPS.get(block, ()) if getattr(autopilot, lp).type != "off"]
        gains = {lp: (s.kp, s.ki, s.kd) for lp in loops if _pid_like(s := getattr(autopilot, lp))}
        at = f" at the gate's point {report.worst_vertex}" if report.worst_vertex else ""  # FAPID gains, FLC slopes
        raise ConfigError(
            f"{where}.{'/'.join(loops)}" if loops else where,
            gains or None,
            f"gains outside the stable set: the sampled closed loop is unstable (spectral radius "
            f"{report.spectral_radius:.6f} > 1{at}): see `auvtrack certify`",
        )
