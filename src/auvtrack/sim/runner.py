"""Build the kernel's arrays from validated configs, run the batch, and label what comes back.

:class:`RunSpec` is one fully specified closed-loop run. :func:`run_batch_specs` packs any number of them (each
with its own vehicle, gains, references and initial state) into one call of the compiled kernel. A scenario becomes
runs in :mod:`auvtrack.sim.build`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.control.spec import Autopilot
from auvtrack.disturbance.current import Current
from auvtrack.disturbance.waves import Waves
from auvtrack.errors import ConfigError
from auvtrack.fuzzy.compiled import empty_bank
from auvtrack.guidance.config import Guidance
from auvtrack.guidance.paths import Path
from auvtrack.model.actuators import ACT, Actuators, plane_gain
from auvtrack.model.interface import VehicleModel
from auvtrack.model.linearize import ground_state, trim_inputs
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import PAPER_5DOF
from auvtrack.model.remus_params import Remus100Params
from auvtrack.navigation.config import Sensors
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import N_ACC, N_SIG, SIGNAL_NAMES, SIGNAL_UNITS, run_batch
from auvtrack.sim.limits import check_memory
from auvtrack.sim.result import Result, summarize_accumulators


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run, fully specified.

    ``model`` is the controller's own model of the vehicle (used by DFFL): the nominal vehicle, even when the
    plant ``plant`` has drifted.
    """

    label: str
    plant: VehicleParams | Remus100Params
    model: VehicleParams | Remus100Params
    actuators: Actuators
    autopilot: Autopilot
    x0: np.ndarray  # initial state, its body velocities through the water (pack_runs adds the current at t = 0)
    reference: np.ndarray
    waves: Waves = field(default_factory=Waves)
    current: Current = field(default_factory=Current)
    guidance: Guidance = field(default_factory=Guidance)
    sensors: Sensors = field(default_factory=Sensors)  # off: the controllers see the true state
    config: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None  # the horizontal path y = f(x), for the cross-track metrics (None: no path)
    start: str = "trim"  # "trim": actuators and integrators start at the trim of x0; "cold": at zero
    vehicle_model: VehicleModel = PAPER_5DOF  # the equations of plant and controller model (one per batch)

    @property
    def tracks_path(self) -> bool:
        """The run follows a path, so position and cross-track errors are meaningful."""
        return self.path is not None


def start_state(spec: RunSpec) -> tuple[dict[str, float], tuple[float, float, float]]:
    """Trim command of each loop and initial actuator states ``(tau_u, delta, tau_r)`` of a run.

    A trimmed start holds :func:`auvtrack.model.trim_inputs` of the plant at ``x0``'s velocities through the water
    in the current at t = 0 (saturated to the actuator limits, which follow the speed through the water), and the
    depth loop's output (the pitch reference) starts at the initial pitch; a cold start is zero. Units are the
    actuators' (paper: N, rad, N m; REMUS: rpm, rad, rad).
    """
    if spec.start != "trim":
        return {}, (0.0, 0.0, 0.0)
    a = spec.actuators
    current = spec.current.ned()
    tau = trim_inputs(spec.plant, ground_state(spec.x0, spec.vehicle_model, current), spec.vehicle_model,
                      current=current)  # fmt: skip
    u0 = float(spec.x0[spec.vehicle_model.state_names.index("u")])  # through the water: the planes' flow
    limits = a.limits(u0)
    tau_u = min(max(float(tau[0]), -limits["tau_u"]), limits["tau_u"])
    tau_r = min(max(float(tau[2]), -limits["tau_r"]), limits["tau_r"])
    gain = plane_gain(a.pack(), u0)
    dmax = a.pack()[ACT.delta_max]
    delta = min(max(float(tau[1]) / gain, -dmax), dmax) if abs(gain) > 1e-9 else 0.0
    names = spec.vehicle_model.state_names
    theta0 = float(spec.x0[names.index("theta")]) if "theta" in names else 0.0
    loops = {"speed": tau_u, "pitch": gain * delta, "heading": tau_r, "depth": theta0}
    return loops, (tau_u, delta, tau_r)


def _uses_fuzzy(autopilot: Autopilot) -> bool:
    return any(spec.type in ("FAPID", "FLC") for spec in autopilot.loops().values())


def _once_each(items: Sequence[Any], key, make) -> list[Any]:
    """``[make(x) for x in items]``, calling ``make`` once per distinct ``key(x)``.

    The runs of a batch share their configs (the controllers of a run its plant, start and current; every run its
    waves, guidance and sensors), and trimming (tens of ms for the REMUS) and packing (~10 us a row) are Python
    work that a 100,000-run batch would otherwise repeat. Keys built from ``id`` hold while ``items`` is alive.
    """
    done: dict[Any, Any] = {}
    out = []
    for x in items:
        k = key(x)
        if k not in done:
            done[k] = make(x)
        out.append(done[k])
    return out


def pack_runs(specs: Sequence[RunSpec]) -> dict[str, Any]:
    """The kernel arrays for a list of runs (references deduplicated by identity)."""
    if not specs:
        raise ValueError("no runs to simulate")
    n = len(specs)
    models = {s.vehicle_model.name for s in specs}
    if len(models) > 1:  # the states of one batch have one length
        raise ConfigError("vehicle.model", sorted(models), "runs of one batch must share the vehicle model")
    vm = specs[0].vehicle_model
    if any(_uses_fuzzy(s.autopilot) for s in specs):
        from auvtrack.control.bank import default_bank

        widths = {s.autopilot.mf_width for s in specs}
        if len(widths) > 1:  # one bank serves the whole batch
            raise ConfigError("mf_width", sorted(widths), "runs of one batch must share the fuzzy input widths")
        bank, edges = default_bank(input_width=widths.pop())
    else:
        bank, edges = empty_bank(), {}
    ref_ids: dict[int, int] = {}
    stack: list[np.ndarray] = []
    ref_idx = np.empty(n, dtype=np.int64)
    for i, s in enumerate(specs):
        key = id(s.reference)
        if key not in ref_ids:
            ref_ids[key] = len(stack)
            stack.append(np.asarray(s.reference, dtype=float))
        ref_idx[i] = ref_ids[key]
    starts = _once_each(
        specs,
        lambda s: (
            id(s.plant),
            np.asarray(s.x0).tobytes(),
            id(s.current),
            id(s.actuators),
            s.start,
            s.vehicle_model.name,
        ),
        start_state,
    )
    return dict(
        model=vm,
        # the model's state is over ground: the initial velocities through the water plus the current at t = 0
        x0=np.stack([ground_state(s.x0, vm, s.current.ned()) for s in specs]),
        vp=np.stack([vm.pack(s.plant) for s in specs]),
        vc=np.stack([vm.pack(s.model) for s in specs]),
        act=np.stack([s.actuators.pack(act0) for s, (_, act0) in zip(specs, starts, strict=True)]),
        ctl=np.stack(
            [
                s.autopilot.pack(s.actuators, edges, trim, vm.input_signs)
                for s, (trim, _) in zip(specs, starts, strict=True)
            ]
        ),
        bank=bank,
        refs=np.stack(stack),
        ref_idx=ref_idx,
        dist=np.stack(_once_each(specs, lambda s: id(s.waves), lambda s: s.waves.pack())),
        cur=np.stack(_once_each(specs, lambda s: id(s.current), lambda s: s.current.pack())),
        guid=np.stack(_once_each(specs, lambda s: (id(s.guidance), id(s.path)), lambda s: s.guidance.pack(s.path))),
        sensors=tuple(s.sensors for s in specs),  # packed by run_packed: their periods count the sample time
    )


def run_packed(arrays: dict[str, Any], sim: Simulation, record: bool = True):
    """Call the kernel on packed arrays. Returns (time, rec_states, rec_signals, acc, final).

    Parameters
    ----------
    arrays : dict
        Kernel arrays (:func:`pack_runs`).
    sim : Simulation
        Sample time, substeps, duration and record stride.
    record : bool
        Record the trajectories (else only accumulators and final states).

    Returns
    -------
    time : ndarray, shape (n_rec,)
        Recording times [s].
    rec_s : ndarray, shape (N, n_rec, n_states)
        Recorded states (SI units).
    rec_g : ndarray, shape (N, n_rec, N_SIG)
        Recorded signals.
    acc : ndarray, shape (N, N_ACC)
        Accumulators.
    final : ndarray, shape (N, n_states)
        Final states.
    """
    check_memory(sim, len(arrays["x0"]), record=record)  # refuse an oversized run before allocating anything
    n = arrays["x0"].shape[0]
    n_steps = sim.n_steps
    if arrays["refs"].shape[1] < n_steps:
        raise ValueError(f"references have {arrays['refs'].shape[1]} samples, need {n_steps}")
    n_rec = math.ceil(n_steps / sim.record_every) if record else 0
    n_x = arrays["x0"].shape[1]
    nav = np.stack(_once_each(arrays["sensors"], id, lambda c: c.pack(sim.sample_time)))
    rec_s = np.zeros((n, n_rec, n_x))
    rec_g = np.zeros((n, n_rec, N_SIG))
    acc = np.zeros((n, N_ACC))
    final = np.zeros((n, n_x))
    run_batch(
        int(arrays["model"].code), arrays["x0"], arrays["vp"], arrays["vc"], arrays["act"], arrays["ctl"],
        arrays["bank"], arrays["refs"], arrays["ref_idx"], arrays["dist"], arrays["cur"], arrays["guid"], nav,
        float(sim.sample_time),
        int(sim.substeps), int(n_steps), int(sim.record_every), rec_s, rec_g, acc, final,
    )  # fmt: skip
    time = np.arange(n_rec) * sim.record_every * sim.sample_time
    return time, rec_s, rec_g, acc, final


def signal_units(vm: VehicleModel) -> tuple[str, ...]:
    """Units of the recorded signals for vehicle model ``vm``: its inputs' units in the ``tau_u/q/r`` columns."""
    units = list(SIGNAL_UNITS)
    for name, unit in zip(("tau_u", "tau_q", "tau_r"), vm.input_units, strict=True):
        units[SIGNAL_NAMES.index(name)] = unit
    return tuple(units)


def run_batch_specs(specs: Sequence[RunSpec], sim: Simulation, record: bool = True) -> list[Result]:
    """Simulate every run in one kernel call and return one labelled :class:`Result` each.

    Parameters
    ----------
    specs : sequence of RunSpec
        The runs.
    sim : Simulation
        Sample time, substeps, duration and record stride.
    record : bool
        Record the trajectories.
    """
    time, rec_s, rec_g, acc, _ = run_packed(pack_runs(specs), sim, record)
    return [
        Result(
            label=s.label,
            time=time,
            states=rec_s[i],
            signals=rec_g[i],
            summary=summarize_accumulators(acc[i], sim.sample_time, s.tracks_path),
            state_names=s.vehicle_model.state_names,
            state_units=s.vehicle_model.state_units,
            signal_units=signal_units(s.vehicle_model),
            config={**s.config, "simulation": sim.model_dump(), "autopilot": s.autopilot.model_dump()},
        )
        for i, s in enumerate(specs)
    ]
