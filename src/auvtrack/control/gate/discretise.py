"""The discrete closed loop assembled as the kernel runs it: exact-ZOH plant, actuator lags, controllers.

:func:`discrete_closed_loop` lays out the closed-loop state, writes each controller's linear law in kernel order
(PID and FAPID gains, the FLC's slopes, the DFFL's Jacobian), discretises the linearised plant with the exact
zero-order hold, drops the plant channels no loop acts on and returns a
:class:`~auvtrack.control.gate.closed_loop.ClosedLoop`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import scipy.linalg

from auvtrack.control.dffl import DFFL_BY_MODEL
from auvtrack.control.gate._common import _ROW, ACTUATOR_LOOPS, Gains, plant_states
from auvtrack.control.gate.closed_loop import ClosedLoop
from auvtrack.control.gate.flc import flc_linearisation
from auvtrack.control.gate.margins import OpenLoop
from auvtrack.control.laws import CP, CT_DFFL, CT_FAPID, CT_FLC, CT_OFF, CT_PID
from auvtrack.control.spec import LOOPS, Autopilot
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import Actuators, plane_gain
from auvtrack.model.linearize import cruise_point, linearize, trim_point
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import PAPER_5DOF, model_of
from auvtrack.model.remus_params import Remus100Params

__all__ = ["discrete_closed_loop"]


class _Lin:
    """Rows of linear maps over the closed-loop state, built in kernel order."""

    def __init__(self) -> None:
        self.names: list[str] = []

    def add(self, name: str) -> int:
        self.names.append(name)
        return len(self.names) - 1


def _pid_gains(row: np.ndarray, loop: str, gains: Mapping[str, Gains] | None) -> Gains:
    if gains is not None and loop in gains:
        kp, ki, kd = gains[loop]
        return float(kp), float(ki), float(kd)
    if row[CP.type] == CT_FAPID:  # the gains at e = ec = 0 (f(0, 0) = 0): K0 projected into the box
        return (
            float(np.clip(row[CP.kp], row[CP.kp_lo], row[CP.kp_hi])),
            float(np.clip(row[CP.ki], row[CP.ki_lo], row[CP.ki_hi])),
            float(np.clip(row[CP.kd], row[CP.kd_lo], row[CP.kd_hi])),
        )
    return float(row[CP.kp]), float(row[CP.ki]), float(row[CP.kd])


def _dffl_jacobian(loop: str, row: np.ndarray, pc: np.ndarray, s0: np.ndarray, speed: float, code: int) -> np.ndarray:
    """d(command)/d(state, ref, ref', ref'') of a compiled DFFL law at trim: shape (n_states + 3,)."""
    base = np.concatenate([s0, [speed if loop == "speed" else 0.0, 0.0, 0.0]])
    actuator = {"speed": 0, "pitch": 1, "heading": 2}[loop]
    n = s0.size
    dffl = DFFL_BY_MODEL[code]  # the model's compiled copy (only its inverse compiles)

    def law(x: np.ndarray) -> float:
        s = np.ascontiguousarray(x[:n])
        return dffl(actuator, row, pc, s, x[n], x[n + 1], x[n + 2])

    jac = np.zeros(base.size)
    for i in range(base.size):
        h = 1e-6 * max(1.0, abs(base[i]))
        xp, xm = base.copy(), base.copy()
        xp[i] += h
        xm[i] -= h
        jac[i] = (law(xp) - law(xm)) / (2.0 * h)
    return jac


def _zoh(a_c: np.ndarray, b_c: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = b_c.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a_c, b_c
    e = scipy.linalg.expm(big * ts)
    return e[:n, :n], e[:n, n:]


def discrete_closed_loop(
    autopilot: Autopilot,
    plant: VehicleParams | Remus100Params,
    actuators: Actuators,
    *,
    sample_time: float,
    speed: float,
    gains: Mapping[str, Gains] | None = None,
    model: VehicleParams | None = None,
    flc_slopes: Mapping[str, tuple[float, float]] | None = None,
) -> ClosedLoop:
    """The linear discrete closed loop of ``autopilot`` on ``plant`` at cruise speed ``speed``, as the kernel runs it.

    Parameters
    ----------
    autopilot : Autopilot
    plant : VehicleParams
    actuators : ActuatorConfig or FinActuatorConfig
    sample_time : float
        Controller sample time Ts [s].
    speed : float
        Cruise speed U0 [m/s] of the operating point (straight, level, heading 0).
    gains : mapping loop -> (kp, ki, kd), optional
        Frozen gains of PID/FAPID loops (FAPID vertices); default: the packed gains (FAPID: K0 in its box).
    model : VehicleParams, optional
        The controller's model of the vehicle (DFFL); default: ``plant``.
    flc_slopes : mapping loop -> (fe, fec), optional
        Slopes of FLC loops in place of their local linearisation (slope-box vertices).

    Returns
    -------
    ClosedLoop
    """
    from auvtrack.control.bank import default_bank

    if not (sample_time > 0 and math.isfinite(sample_time)):
        raise ConfigError("sample_time", sample_time, "must be a finite number > 0")
    if not (speed > 0 and math.isfinite(speed)):
        raise ConfigError("speed", speed, "must be a cruise speed > 0 [m/s] (the planes need way on)")
    ts = float(sample_time)
    vm = model_of(plant)
    names_plant, keep_idx = plant_states(vm)
    bank, edges = default_bank(input_width=autopilot.mf_width)
    ctl = autopilot.pack(actuators, edges, input_signs=vm.input_signs)
    act = actuators.pack()
    pc = (model or plant).pack()
    types = {loop: int(ctl[_ROW[loop], CP.type]) for loop in LOOPS}
    g0 = float(plane_gain(act, speed))
    if types["pitch"] != CT_OFF and abs(g0) < 1e-9:
        raise ConfigError("speed", speed, "gives the stern plane no authority (speed-squared map)")
    units = np.array([1.0, g0, 1.0])  # applied input per actuator unit

    # --- state layout
    lin = _Lin()
    for name in names_plant:
        lin.add(name)
    lag_idx: dict[str, int] = {}
    alpha = {}
    for loop, (_, lag_field, unit) in ACTUATOR_LOOPS.items():
        if types[loop] != CT_OFF and act[lag_field] > 0.0:
            lag_idx[loop] = lin.add(f"lag.{unit}")
            alpha[loop] = math.exp(-ts / act[lag_field])
    mem: dict[str, dict[str, int]] = {}
    for loop in LOOPS:
        typ = types[loop]
        if typ in (CT_PID, CT_FAPID):
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in ("I", "e_prev", "ec", "y_prev", "dy")}
        elif typ == CT_FLC:
            keys = ("e_prev", "ec", "v_prev") if ctl[_ROW[loop], CP.flc_inc] != 0.0 else ("e_prev", "ec")
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in keys}
        elif typ == CT_DFFL and loop == "pitch" and types["depth"] != CT_OFF:
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in ("r_prev", "rd", "rdd")}
        else:
            mem[loop] = {}
    n = len(lin.names)
    eye = np.eye(n)
    ip = {name: i for i, name in enumerate(names_plant)}

    def unit_row(i: int) -> np.ndarray:
        return eye[i].copy()

    f = np.zeros((n, n))
    g = np.zeros((n, 3))
    h = np.zeros((3, n))
    used_gains: dict[str, Gains] = {}
    start: dict[str, Any] = {"units": units}

    # --- controllers in kernel order; signals are rows over X_k
    if vm is PAPER_5DOF:
        s0, tau0 = cruise_point(plant, speed)
    else:  # a copy of the cached trim
        s0, tau0 = (a.copy() for a in _level_trim(plant.model_dump_json(), speed))
    start["cruise"] = s0
    measurement = {"speed": "u", "depth": "z", "pitch": "theta", "heading": "psi"}
    theta_ref = np.zeros(n)  # depth off: the pitch reference is the (constant) reference input
    for loop in LOOPS:
        typ = types[loop]
        row = ctl[_ROW[loop]]
        y = unit_row(ip[measurement[loop]])
        e = theta_ref - y if loop == "pitch" else -y  # constant references: deviation of the error
        m = mem[loop]
        tf = float(row[CP.tf])
        af, bf = tf / (tf + ts), 1.0 / (tf + ts)
        if typ == CT_OFF:
            continue
        if typ == CT_DFFL:
            jac = _dffl_jacobian(loop, row, pc, s0, speed, vm.code)
            v = jac[keep_idx] @ eye[: len(names_plant)]
            ns = s0.size
            if m:  # the pitch reference's filtered rates (laws.reference_rates)
                rd = af * unit_row(m["rd"]) + bf * (theta_ref - unit_row(m["r_prev"]))
                rdd = af * unit_row(m["rdd"]) + bf * (rd - unit_row(m["rd"]))
                v = v + jac[ns] * theta_ref + jac[ns + 1] * rd + jac[ns + 2] * rdd
                f[m["r_prev"]], f[m["rd"]], f[m["rdd"]] = theta_ref, rd, rdd
                start[loop] = [(f"{loop}.r_prev", theta_ref)]
            h[ACTUATOR_LOOPS[loop][0]] = v
            continue
        ec = af * unit_row(m["ec"]) + bf * (e - unit_row(m["e_prev"]))
        f[m["e_prev"]], f[m["ec"]] = e, ec
        start[loop] = [(f"{loop}.e_prev", e)]
        if typ == CT_FLC:
            fe, fec = (flc_slopes or {}).get(loop) or flc_linearisation(row, bank)
            ku, ke, kec = float(row[CP.ku]), float(row[CP.ke]), float(row[CP.kec])
            law = ku * (fe * ke * e + fec * kec * ec)
            if "v_prev" in m:
                v = unit_row(m["v_prev"]) + ts * law
                f[m["v_prev"]] = v
                used_gains[loop] = (ku * fec * kec, ku * fe * ke, 0.0)  # velocity-form PI: (kp, ki, kd)
            else:
                v = law
                used_gains[loop] = (ku * fe * ke, 0.0, ku * fec * kec)
        else:
            kp, ki, kd = _pid_gains(row, loop, gains)
            used_gains[loop] = (kp, ki, kd)
            dy = af * unit_row(m["dy"]) + bf * (y - unit_row(m["y_prev"]))
            f[m["y_prev"]], f[m["dy"]] = y, dy
            start[loop].append((f"{loop}.y_prev", y))
            rate = -dy if row[CP.dmeas] != 0.0 else ec
            v = kp * e + unit_row(m["I"]) + kd * rate
            f[m["I"]] = unit_row(m["I"]) + ts * ki * e
        out = row[CP.sign] * v
        if loop == "depth":
            theta_ref = out
        else:
            h[ACTUATOR_LOOPS[loop][0]] = out

    # --- actuators and plant: s_{k+1} = Phi s_k + Gamma tau_k, tau_k = units * lag_k (or the target itself)
    if vm is PAPER_5DOF:
        a_c, b_c = linearize(plant, speed=speed)
    else:
        a_c, b_c = linearize(plant, s0, tau0, model=vm)
    phi, gam = _zoh(a_c[np.ix_(keep_idx, keep_idx)], b_c[keep_idx], ts)
    npl = len(names_plant)
    f[:npl, :npl] = phi
    for loop, (j, _, _) in ACTUATOR_LOOPS.items():
        if types[loop] == CT_OFF:
            continue
        if loop in lag_idx:
            li, al = lag_idx[loop], alpha[loop]
            f[li, li] = al
            g[li, j] = (1.0 - al) / units[j]
            f[:npl, li] += gam[:, j] * units[j] * al
            g[:npl, j] += gam[:, j] * (1.0 - al)
        else:
            g[:npl, j] = gam[:, j]

    active = [loop for loop in ACTUATOR_LOOPS if types[loop] != CT_OFF]
    cols = [ACTUATOR_LOOPS[loop][0] for loop in active]

    # --- drop the plant channels no loop acts on (they decouple from the rest at straight, level cruise)
    keep = _kept_states(types, f, h[cols], names_plant)
    dropped = [i for i in range(npl) if i not in keep]
    dropped_modes = np.linalg.eigvals(a_c[np.ix_(keep_idx[dropped], keep_idx[dropped])]) if dropped else np.zeros(0)
    sel = np.array(keep + list(range(npl, n)), dtype=int)
    f, g, h = f[np.ix_(sel, sel)], g[sel], h[:, sel]
    for loop in LOOPS:
        if loop in start:
            start[loop] = [(name, row[sel]) for name, row in start[loop]]
    start["plant"] = keep_idx[keep]
    names = tuple(lin.names[i] for i in sel)
    a_cl = f + g[:, cols] @ h[cols]
    open_loops = {}
    for loop in active:
        j = ACTUATOR_LOOPS[loop][0]
        others = [c for c in cols if c != j]
        a_j = f + g[:, others] @ h[others]
        open_loops[loop] = OpenLoop(loop, a_j, g[:, j].copy(), h[j].copy())
    return ClosedLoop(
        a=a_cl,
        state_names=names,
        f=f,
        g=g,
        h=h,
        open_loops=open_loops,
        sample_time=ts,
        speed=float(speed),
        gains=used_gains,
        trim_command=np.asarray(tau0, dtype=float),
        dropped_states=tuple(names_plant[i] for i in dropped),
        dropped_modes=dropped_modes,
        _start=start,
    )


@functools.lru_cache(maxsize=64)
def _level_trim(plant_json: str, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """Level trim of a REMUS plant (cached by its JSON: the tuner gates hundreds of candidates on one plant)."""
    plant = Remus100Params.model_validate_json(plant_json)
    return trim_point(plant, model_of(plant), speed)


def _kept_states(types: dict[str, int], f: np.ndarray, h: np.ndarray, names: tuple[str, ...]) -> list[int]:
    """Plant states (indices into ``names``, the model's plant states) the closed loop needs.

    At straight, level cruise the plant splits into three decoupled channels: surge (u), kept if the speed loop
    is on; vertical (theta, w, q, and z if the depth loop is on), kept if the pitch or depth loop is; lateral
    (psi, v, r, and roll where the model has it), kept if the heading loop is. Then, until nothing changes, every
    state that a kept state, a controller memory or a command depends on is added (so nothing is dropped that
    feeds back; REMUS's propeller torque couples roll into every channel).
    """
    npl = len(names)
    idx = {name: i for i, name in enumerate(names)}
    want: set[str] = set()
    if types["speed"] != CT_OFF:
        want.add("u")
    if types["pitch"] != CT_OFF or types["depth"] != CT_OFF:
        want |= {"theta", "w", "q"}
    if types["depth"] != CT_OFF:
        want.add("z")
    if types["heading"] != CT_OFF:
        want |= {"psi", "v", "r"} | ({"phi", "p"} & set(names))
    keep = {idx[k] for k in want}
    n = f.shape[0]
    while True:
        rows = sorted(keep) + list(range(npl, n))
        reads = np.any(np.abs(f[rows, :npl]) > 0.0, axis=0) | np.any(np.abs(h[:, :npl]) > 0.0, axis=0)
        grown = keep | {int(i) for i in np.nonzero(reads)[0]}
        if grown == keep:
            return sorted(keep)
        keep = grown
