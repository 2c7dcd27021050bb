"""The gate itself: :func:`gate` runs every point of an autopilot and gives its verdict, a :class:`GateReport`.

One standard for every family: stability and ``Ms <= ms_max`` of the discrete closed loop on the simulated plant,
at every point of the set of linear laws the controller can take in operation. PID and DFFL: their (exact, resp.
linearised) law; FAPID: the vertices of the gains its rule base can reach
(:func:`~auvtrack.control.gate.blocks.fapid_reachable_gains`); FLC: the corners of its slope sector over the
operating envelope (:mod:`~auvtrack.control.gate.envelope`). The margins of each actuator loop are the worst over
the points. Frozen-gain points are not a proof for the whole set or for fast scheduling; the report says so.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from auvtrack.control.gate._common import _ROW
from auvtrack.control.gate.blocks import LOOP_BLOCK, block_points, fapid_reachable_gains
from auvtrack.control.gate.closed_loop import ClosedLoop
from auvtrack.control.gate.discretise import discrete_closed_loop
from auvtrack.control.gate.envelope import operating_envelope
from auvtrack.control.gate.flc import FlcSlopeBox, flc_command_reach, flc_slope_box
from auvtrack.control.gate.margins import LoopMargins, loop_margins
from auvtrack.control.laws import CP, CT_DFFL, CT_FAPID, CT_FLC, CT_OFF, CT_OPEN, CT_PID, CT_RELAY
from auvtrack.control.spec import LOOPS, Autopilot
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import Actuators
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import model_of

__all__ = ["GateReport", "gate"]

_TYPE_NAME = {CT_OFF: "off", CT_PID: "PID", CT_FAPID: "FAPID", CT_FLC: "FLC", CT_DFFL: "DFFL"}
_METHOD = {
    "PID": "PID",
    "FAPID": "FAPID reachable gains (hull vertices)",
    "FLC": "FLC slope sector on the operating envelope",
    "DFFL": "DFFL linearisation",
}
_FAPID_BOX = "FAPID reachable gains (box: the projection binds)"
# A point is stable only if its spectral radius is below 1 by more than rounding: an FLC slope corner on a flat
# part of the rule surface (fe = 0) leaves an integrating state with a pole at exactly z = 1, which the eigenvalue
# solver puts at 1 +- 1e-14; such a loop is not asymptotically stable and is refused.
STABILITY_MARGIN = 1e-12


@dataclass(frozen=True)
class GateReport:
    """Verdict of the discrete gate on one autopilot.

    Attributes
    ----------
    stable : bool
        Every point's closed loop has spectral radius < 1 - ``STABILITY_MARGIN`` (1e-12).
    spectral_radius : float
        Largest spectral radius over the vertices.
    dominant_eigenvalue : complex
        The z-plane eigenvalue of largest modulus at the worst vertex.
    dominant_continuous : complex
        Its continuous equivalent ``log(z) / Ts`` [1/s].
    margins : dict of LoopMargins
        Per actuator loop, the worst over the points field by field (largest Ms, gain margin closest to 1,
        smallest phase margin and its crossover).
    n_vertices : int
        Number of points (closed loops) checked.
    worst_vertex : dict
        At the point of largest spectral radius, per varied loop: frozen ``(kp, ki, kd)`` of a FAPID loop or the
        slopes ``(fe, fec)`` of an FLC loop (empty: no FAPID or FLC).
    methods : dict
        Per active loop (speed, depth, pitch, heading): how it was certified.
    flc_sectors : dict of FlcSlopeBox
        Per FLC loop, its slope sector on the operating envelope and, at its corners, the spectral radius of the
        loop's own block (:meth:`ClosedLoop.block_radius`).
    command_reach : dict
        Per absolute FLC loop, ``(reach, limit)``: the largest command it can give and the loop's command limit
        (loop units); a reach below the limit is a command range the controller cannot use.
    ms_max : float
    passed : bool
        ``stable`` and every loop's Ms <= ms_max.
    sample_time, speed : float
    notes : tuple of str
        What the linear certificate leaves out.
    unstable_blocks : tuple of str
        At the worst vertex, the decoupled blocks with an unstable mode: ``"speed"``, ``"depth"`` (the depth and
        pitch loops with heave and pitch) or ``"heading"`` (:meth:`ClosedLoop.unstable_blocks`).
    """

    stable: bool
    spectral_radius: float
    dominant_eigenvalue: complex
    dominant_continuous: complex
    margins: dict[str, LoopMargins]
    n_vertices: int
    worst_vertex: dict[str, tuple[float, ...]]
    methods: dict[str, str]
    flc_sectors: dict[str, FlcSlopeBox]
    command_reach: dict[str, tuple[float, float]]
    ms_max: float
    passed: bool
    sample_time: float
    speed: float
    notes: tuple[str, ...] = ()
    unstable_blocks: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex numbers as [re, im], inf as a string)."""
        z, s = self.dominant_eigenvalue, self.dominant_continuous
        return {
            "stable": self.stable,
            "passed": self.passed,
            "spectral_radius": self.spectral_radius,
            "dominant_eigenvalue": [z.real, z.imag],
            "dominant_continuous": [s.real, s.imag],
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
            "n_vertices": self.n_vertices,
            "worst_vertex": {k: list(v) for k, v in self.worst_vertex.items()},
            "methods": dict(self.methods),
            "flc_sectors": {k: e.to_dict() for k, e in self.flc_sectors.items()},
            "command_reach": {k: [_json(r), _json(lim)] for k, (r, lim) in self.command_reach.items()},
            "ms_max": self.ms_max,
            "sample_time": self.sample_time,
            "speed": self.speed,
            "notes": list(self.notes),
        }

    def summary(self) -> str:
        """One paragraph for a person."""
        verdict = "PASSED" if self.passed else ("FAILED (unstable)" if not self.stable else "FAILED (Ms too large)")
        s = self.dominant_continuous
        parts = [
            f"Discrete gate {verdict} at Ts = {self.sample_time:g} s, U0 = {self.speed:g} m/s over {self.n_vertices} "
            f"vertex(es): spectral radius {self.spectral_radius:.6f}, dominant mode s = {s.real:.4g} "
            f"{'+' if s.imag >= 0 else '-'} {abs(s.imag):.4g}j 1/s."
        ]
        for m in self.margins.values():
            parts.append(
                f"{m.loop}: Ms {m.ms:.3g} (limit {self.ms_max:g}), GM {m.gain_margin:.3g}, PM {m.phase_margin:.3g} deg "
                f"at {m.crossover:.3g} rad/s."
            )
        parts.append("Methods: " + ", ".join(f"{k} {v}" for k, v in self.methods.items()) + ".")
        for e in self.flc_sectors.values():
            parts.append(
                f"FLC {e.loop} slope sector on |en| <= {e.en_max:.3g}, |ecn| <= {e.ecn_max:.3g}: "
                f"fe {e.fe_range[0]:.3g}..{e.fe_range[1]:.3g}, fec {e.fec_range[0]:.3g}..{e.fec_range[1]:.3g}, corners "
                f"{'stable' if e.stable else 'NOT all stable'}."
            )
        parts += self.reach_lines()
        parts.append("Not covered: saturations, anti-windup, rate limits, angle wrapping, fast gain scheduling.")
        return " ".join(parts)

    def reach_lines(self) -> list[str]:
        """One sentence per loop whose controller cannot reach its whole command range."""
        return [
            f"FLC {loop} commands at most {reach:.4g} ({100 * reach / limit:.3g} % of its limit {limit:.4g}, loop "
            f"units): the rest of the range is out of its reach."
            for loop, (reach, limit) in self.command_reach.items()
            if reach < limit
        ]


def _json(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)


def _worst(margins: list[LoopMargins]) -> LoopMargins:
    pm_k = min(margins, key=lambda m: m.phase_margin)
    gms = [m.gain_margin for m in margins if math.isfinite(m.gain_margin) and m.gain_margin > 0]
    gm = min(gms, key=lambda x: abs(math.log(x))) if gms else math.inf
    return LoopMargins(margins[0].loop, max(m.ms for m in margins), gm, pm_k.phase_margin, pm_k.crossover)


def gate(
    autopilot: Autopilot,
    plant: VehicleParams,
    actuators: Actuators,
    *,
    sample_time: float,
    speed: float,
    ms_max: float = 2.0,
    model: VehicleParams | None = None,
    envelope: Mapping[str, tuple[float, float]] | None = None,
) -> GateReport:
    """The discrete-time linear gate of a whole autopilot on the simulated plant (see :mod:`auvtrack.control.gate`).

    Parameters
    ----------
    autopilot, plant, actuators
        What the kernel runs.
    sample_time : float
        Ts [s].
    speed : float
        Cruise speed U0 [m/s].
    ms_max : float
        Largest admissible peak sensitivity of every actuator loop (2 is a common robustness target).
    model : VehicleParams, optional
        The DFFL's model of the vehicle (default: ``plant``).
    envelope : mapping, optional
        loop -> (error, error-rate magnitude) [SI] over which FLC loops are gated (default: the vehicle model's
        :data:`~auvtrack.control.gate.envelope.OPERATING_ENVELOPE`).
    """
    from auvtrack.control.bank import default_bank

    bank, edges = default_bank(input_width=autopilot.mf_width)
    ctl = autopilot.pack(actuators, edges)
    types = {loop: int(ctl[_ROW[loop], CP.type]) for loop in LOOPS}
    manoeuvres = [loop for loop, t in types.items() if t in (CT_OPEN, CT_RELAY)]
    if manoeuvres:
        raise ConfigError(
            f"controllers.{manoeuvres[0]}.type", getattr(autopilot, manoeuvres[0]).type,
            "an open-loop manoeuvre has no closed loop to gate (give the scenario stability_gate = 'report')",
        )  # fmt: skip
    methods = {loop: _METHOD[_TYPE_NAME[t]] for loop, t in types.items() if t != CT_OFF}
    kw = dict(sample_time=sample_time, speed=speed, model=model)
    env = envelope if envelope is not None else operating_envelope(model_of(plant).name)
    per_loop_points: dict[str, list[tuple[str, tuple[float, ...]]]] = {}
    sectors: dict[str, FlcSlopeBox] = {}
    reach: dict[str, tuple[float, float]] = {}
    for loop, typ in types.items():
        row = ctl[_ROW[loop]]
        if typ == CT_FAPID:
            vertices, hull = fapid_reachable_gains(row, bank)
            per_loop_points[loop] = [("gains", tuple(float(g) for g in v)) for v in vertices]
            methods[loop] = methods[loop] if hull else _FAPID_BOX
        elif typ == CT_FLC:
            e_max, ec_max = env[loop]
            box = flc_slope_box(row, bank, loop=loop, en_max=row[CP.ke] * e_max, ecn_max=row[CP.kec] * ec_max)
            sectors[loop] = box
            per_loop_points[loop] = [("slopes", (fe, fec)) for fe in box.fe_range for fec in box.fec_range]
            if row[CP.flc_inc] == 0.0:  # an incremental FLC integrates: it reaches any command
                reach[loop] = (flc_command_reach(row, bank), float(max(abs(row[CP.lo]), abs(row[CP.hi]))))
    best: tuple[float, ClosedLoop, dict[str, tuple[float, ...]]] | None = None
    per_loop: dict[str, list[LoopMargins]] = {}
    radii: dict[str, list[float]] = {loop: [] for loop in sectors}
    points = block_points(per_loop_points)
    stable = True
    for block, point in points:
        gains = {loop: v for loop, (kind, v) in point.items() if kind == "gains"}
        slopes = {loop: v for loop, (kind, v) in point.items() if kind == "slopes"}
        cl = discrete_closed_loop(autopilot, plant, actuators, gains=gains or None, flc_slopes=slopes or None, **kw)
        rho = cl.spectral_radius
        stable &= rho < 1.0 - STABILITY_MARGIN
        if best is None or rho > best[0]:
            best = (rho, cl, {loop: v for loop, (_, v) in point.items()})
        for name, ol in cl.open_loops.items():
            if not block or LOOP_BLOCK[name] == block:  # the other blocks' margins do not change here
                per_loop.setdefault(name, []).append(loop_margins(ol, cl.sample_time))
        for loop in slopes:
            if not block or LOOP_BLOCK[loop] == block:
                radii[loop].append(cl.block_radius(LOOP_BLOCK[loop]))
    assert best is not None
    rho, worst_cl, worst_vertex = best
    margins = {name: _worst(ms) for name, ms in per_loop.items()}
    sectors = {
        loop: FlcSlopeBox(
            loop, b.fe, b.fec, b.fe_range, b.fec_range, tuple(radii[loop]),
            bool(max(radii[loop]) < 1.0 - STABILITY_MARGIN), b.en_max, b.ecn_max,
        )
        for loop, b in sectors.items()
    }  # fmt: skip
    z = worst_cl.dominant_eigenvalue()
    passed = bool(stable and all(m.ms <= ms_max for m in margins.values()))
    notes = [
        "linearised about straight, level cruise; saturations, anti-windup, rate limits and angle wrapping are "
        "not in the linear certificate",
    ]
    if worst_cl.dropped_states:
        modes = ", ".join(f"{complex(m).real:.3g}{complex(m).imag:+.3g}j" for m in worst_cl.dropped_modes)
        notes.append(
            f"plant states no loop acts on were left out ({', '.join(worst_cl.dropped_states)}); their open-loop "
            f"modes [1/s]: {modes} (not excited in straight, level flight)"
        )
    if any(t == CT_FAPID for t in types.values()):
        notes.append("FAPID: frozen gains at the vertices of its reachable set (not a proof for the set's interior "
                     "or for fast scheduling)")  # fmt: skip
    if any(t == CT_FLC for t in types.values()):
        notes.append("FLC: frozen slopes at the corners of its slope sector on the operating envelope (not a proof "
                     "for the interior, nor outside the envelope)")  # fmt: skip
    return GateReport(
        stable=bool(stable),
        spectral_radius=float(rho),
        dominant_eigenvalue=z,
        dominant_continuous=worst_cl.continuous_equivalent(z),
        margins=margins,
        n_vertices=len(points),
        worst_vertex=worst_vertex,
        methods=methods,
        flc_sectors=sectors,
        command_reach=reach,
        ms_max=float(ms_max),
        passed=passed,
        sample_time=float(sample_time),
        speed=float(speed),
        notes=tuple(notes),
        unstable_blocks=() if stable else worst_cl.unstable_blocks(),
    )
