"""Turn a validated scenario into runs: sampled references, the stability gate, one :class:`RunSpec` per controller.

This is the simulation layer's view of a scenario: it reads a :class:`auvtrack.scenarios.schema.Scenario` (typed
here only for the type checker, so that ``sim`` never imports the scenario layer above it) and hands the runner
plain configs.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from auvtrack.model.registry import vehicle_model
from auvtrack.sim.config import Simulation
from auvtrack.sim.kernel import N_REF, REF
from auvtrack.sim.runner import RunSpec

if TYPE_CHECKING:
    from auvtrack.scenarios.schema import References, Scenario


def sample_references(refs: References, sim: Simulation) -> np.ndarray:
    """The reference array at the controller's sample times.

    Parameters
    ----------
    refs : References
        The scenario's set-point profiles and optional horizontal path.
    sim : Simulation
        Time settings (number of samples and sample time).

    Returns
    -------
    (n_steps, N_REF) array
        References in kernel order, SI units and radians.
    """
    t = np.arange(sim.n_steps) * sim.sample_time
    out = np.zeros((sim.n_steps, N_REF))
    ts = sim.sample_time
    out[:, REF.u] = refs.speed.sample(t, ts)
    out[:, REF.z] = refs.depth.sample(t, ts)
    out[:, REF.psi] = np.radians(refs.heading_deg.sample(t, ts))
    out[:, REF.theta] = np.radians(refs.pitch_deg.sample(t, ts))
    if refs.path is not None:
        out[:, REF.x], out[:, REF.y] = refs.path.point(t)
    return out


def cruise_speed(reference: np.ndarray) -> float:
    """The cruise speed of a sampled reference [m/s]: the largest speed reference (1 m/s if it is zero).

    Parameters
    ----------
    reference : ndarray, shape (n_steps, N_REF)
        Sampled references (:func:`sample_references`).
    """
    return float(np.max(np.abs(reference[:, REF.u]))) or 1.0


def scenario_runs(
    scenario: Scenario, controllers: Iterable[str] | None = None, *, check_stability: bool = True
) -> list[RunSpec]:
    """One :class:`RunSpec` per compared controller, all sharing the same references.

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.
    controllers : iterable of str, optional
        Controller families to run (default: the scenario's ``compare`` list).
    check_stability : bool
        With ``True`` (default) and ``stability_gate = "require"``, every controller must be stable on the nominal
        vehicle by the discrete gate's one standard for every family (:mod:`auvtrack.control.gate`;
        :func:`auvtrack.control.certification.require_stable`), else :class:`auvtrack.errors.ConfigError`.
    """
    names = list(controllers) if controllers is not None else list(scenario.compare)
    reference = sample_references(scenario.reference, scenario.simulation)
    plant, nominal = scenario.vehicle.build(), scenario.vehicle.nominal()
    if check_stability and scenario.stability_gate == "require":
        from auvtrack.control.certification import require_stable  # loaded only when a gate runs

        cruise = cruise_speed(reference)
        for name in names:
            # the gains were designed for the nominal vehicle: that is what they must be stable for
            require_stable(
                scenario.autopilot(name), nominal, speed=cruise, where=f"controllers.{name}",
                actuators=scenario.actuators, sample_time=scenario.simulation.sample_time,
            )  # fmt: skip
    vm = vehicle_model(scenario.vehicle.model)
    x0 = scenario.initial.vector(vm)
    return [
        RunSpec(
            label=name,
            plant=plant,
            model=nominal,
            actuators=scenario.actuators,
            autopilot=scenario.autopilot(name),
            x0=x0,
            reference=reference,
            waves=scenario.disturbance.waves,
            current=scenario.disturbance.current,
            guidance=scenario.guidance,
            sensors=scenario.sensors,
            config={
                "scenario": scenario.name,
                "controller": name,
                "vehicle": plant.model_dump(),
                "vehicle_model": vm.name,
            },
            path=scenario.reference.path,
            start=scenario.initial.start,
            vehicle_model=vm,
        )
        for name in names
    ]
