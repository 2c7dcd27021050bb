"""The plan of a campaign: its base scenario resolved and validated once, and the runs of a sampled parameter set.

:func:`build_plan` checks a campaign against its scenario (controllers, varied fields, metrics, memory) and
gives the :class:`CampaignPlan` every chunk needs; :func:`build_specs` turns one sampled parameter set into the
runs of every controller. The campaign's table and directory are described in :mod:`auvtrack.campaign.runner`.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from auvtrack.campaign.spec import (
    NOISE_SEED,
    REMUS_FIELDS,
    REMUS_GROUPS,
    VEHICLE_FIELDS,
    VEHICLE_GROUPS,
    Campaign,
    Choice,
    spec_hash,
)
from auvtrack.disturbance.current import Current
from auvtrack.disturbance.waves import Waves
from auvtrack.errors import ConfigError, unknown_name
from auvtrack.model.registry import vehicle_model
from auvtrack.model.remus_params import Remus100Params
from auvtrack.scenarios.schema import Initial, Scenario
from auvtrack.sim.result import TRACKED_ERROR_KEY
from auvtrack.sim.runner import RunSpec

INITIAL_STATES = tuple(f.removesuffix("_deg") for f in Initial.model_fields if f != "start")  # states they set

__all__ = [
    "PRIMARY_METRIC",
    "CampaignPlan",
    "build_plan",
    "build_specs",
    "check_campaign_memory",
    "metric_names",
    "plan_from_payload",
    "primary_metric",
    "resolve_scenario_data",
]

# the scenario's tracked error (Scenario.metric) as a campaign metric column
PRIMARY_METRIC = TRACKED_ERROR_KEY


def metric_names() -> list[str]:
    """Names of the metric columns of a campaign table (float columns; flags excluded)."""
    from auvtrack.sim.kernel import N_ACC
    from auvtrack.sim.result import summarize_accumulators

    return [k for k in summarize_accumulators(np.zeros(N_ACC), 1.0) if k != "diverged"]


# ------------------------------------------------------------------ the plan: base scenario and runs
def resolve_scenario_data(campaign: Campaign) -> dict[str, Any]:
    """The base scenario's raw data with the campaign's overrides applied and its controller library merged."""
    from auvtrack.scenarios.loader import apply_overrides, merge_controller_library, read_anchored, resolve_extends

    data, _ = read_anchored(campaign.scenario)
    return merge_controller_library(apply_overrides(resolve_extends(data), campaign.overrides))


@dataclass
class CampaignPlan:
    """A validated campaign with its base scenario built once (what every chunk needs).

    Attributes
    ----------
    campaign : Campaign
    scenario_data : dict
        The resolved base scenario (overrides applied, controller library merged): JSON-able, self-contained.
    scenario : Scenario
    base_specs : list of RunSpec
        The unperturbed run of each controller, in ``campaign.controllers`` order.
    spec_hash : str
        See :func:`auvtrack.campaign.spec.spec_hash`.
    """

    campaign: Campaign
    scenario_data: dict[str, Any]
    scenario: Scenario
    base_specs: list[RunSpec]
    spec_hash: str
    _refs: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def payload(self) -> dict[str, Any]:
        """Everything a worker needs to rebuild the plan (no file access)."""
        return {
            "campaign": self.campaign.model_dump(mode="json"),
            "scenario": self.scenario_data,
            "hash": self.spec_hash,
        }


def _scenario(data: Mapping[str, Any]) -> Scenario:
    return Scenario(**data)


def check_campaign_memory(campaign: Campaign, scenario: Scenario) -> None:
    """Refuse (:class:`ConfigError`) a campaign whose chunks or report would exceed the memory limit.

    A chunk simulates ``chunk_size x controllers`` runs without recording (one reference per run when
    ``vary.scenario`` is used, else one shared); the report re-simulates one run of every controller with
    recording on. See :mod:`auvtrack.sim.limits` for the estimate and how to raise the limit.

    Parameters
    ----------
    campaign : Campaign
        The campaign (chunk size, controllers, varied fields).
    scenario : Scenario
        Its resolved base scenario.
    """
    from auvtrack.sim.limits import check_memory

    sim, n_ctrl = scenario.simulation, len(campaign.controllers)
    n_refs = campaign.chunk_size if campaign.vary.scenario else 1
    check_memory(sim, campaign.chunk_size * n_ctrl, record=False, n_references=n_refs,
                 what=f"each chunk of the campaign ({campaign.chunk_size} runs x {n_ctrl} controllers)")  # fmt: skip
    check_memory(sim, n_ctrl, record=True, what="re-simulating a worst run for the campaign report")


def build_plan(campaign: Campaign, *, check_stability: bool = True) -> CampaignPlan:
    """Resolve and validate the base scenario, the controllers and the varied fields of ``campaign``.

    With ``check_stability`` the compared controllers' gains must pass the scenario's stability certificate on
    the nominal vehicle (as for ``auvtrack run``); sampled perturbations are not checked (a destabilising one is
    what a campaign wants to see: it is recorded as diverged).

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    check_stability : bool
        Require the compared controllers to pass the stability check on the nominal vehicle.
    """
    from auvtrack.scenarios.loader import apply_overrides
    from auvtrack.sim.build import scenario_runs

    data = resolve_scenario_data(campaign)
    scenario = _scenario(data)
    check_campaign_memory(campaign, scenario)  # before the references of the base runs are sampled
    for name in campaign.controllers:
        if name not in scenario.controllers:
            raise unknown_name("controllers", name, scenario.controllers, "controller")
    if campaign.vary.waves and not scenario.disturbance.waves.enabled:
        key = next(iter(campaign.vary.waves))
        raise ConfigError(
            f"vary.waves.{key}", None,
            "the base scenario has no waves: add overrides 'disturbance.waves.enabled' = true",
        )  # fmt: skip
    remus = scenario.vehicle.preset == "remus100"
    fields, groups = (REMUS_FIELDS, REMUS_GROUPS) if remus else (VEHICLE_FIELDS, VEHICLE_GROUPS)
    for key in campaign.vary.vehicle:
        if key not in fields and key not in groups:
            raise ConfigError(
                f"vary.vehicle.{key}", None,
                f"is not a coefficient of the {scenario.vehicle.preset} vehicle; "
                f"known: {', '.join((*fields, *groups))}",
            )  # fmt: skip
    model = vehicle_model(scenario.vehicle.model)
    for key in campaign.vary.initial:  # a drawn value for a state the model lacks would make every run invalid
        state = key.removesuffix("_deg")
        if state in INITIAL_STATES and state not in model.state_names:
            raise ConfigError(
                f"vary.initial.{key}", None,
                f"the {model.name} model has no {state} state; it has {', '.join(model.state_names)}",
            )  # fmt: skip
    for key, dist in campaign.vary.scenario.items():
        for value in dist.values if isinstance(dist, Choice) else [dist.center]:
            try:
                _scenario(apply_overrides(data, {key: value}))
            except ConfigError as exc:
                raise ConfigError(f"vary.scenario.{key}", value,
                                  f"does not make a valid scenario: {exc.field}: {exc.reason}") from None  # fmt: skip
    metrics = metric_names()
    for m in campaign.metrics:
        if m not in metrics:
            raise ConfigError("metrics", m, f"unknown metric; known: {', '.join(metrics)}")
    base = scenario_runs(scenario, campaign.controllers, check_stability=check_stability)
    return CampaignPlan(campaign, data, scenario, base, spec_hash(campaign, data))


def plan_from_payload(payload: Mapping[str, Any]) -> CampaignPlan:
    """Rebuild a plan from :meth:`CampaignPlan.payload` (on a worker; the driver already checked stability)."""
    from auvtrack.sim.build import scenario_runs

    campaign = Campaign(**payload["campaign"])
    scenario = _scenario(payload["scenario"])
    base = scenario_runs(scenario, campaign.controllers, check_stability=False)
    return CampaignPlan(campaign, dict(payload["scenario"]), scenario, base, payload["hash"])


def primary_metric(plan_or_scenario: CampaignPlan | Scenario) -> str:
    """The campaign metric column of the scenario's tracked error (e.g. ``rms_tracking_3d``)."""
    sc = plan_or_scenario.scenario if isinstance(plan_or_scenario, CampaignPlan) else plan_or_scenario
    return PRIMARY_METRIC[sc.metric]


def build_specs(plan: CampaignPlan, params: Mapping[str, float]) -> list[RunSpec]:
    """The runs (one per controller) of one sampled parameter set ``{column: value}``.

    Used for the campaign and, from the recorded parameters of a results row, to re-simulate a run. Raises
    :class:`ConfigError` if the parameters do not make a valid vehicle or scenario.

    Parameters
    ----------
    plan : CampaignPlan
        The campaign.
    params : mapping
        Sampled parameters ``{column: value}`` (:func:`auvtrack.campaign.spec.sample_run`): vehicle entries are
        scale factors [-], the others in their fields' SI units.
    """
    from auvtrack.scenarios.loader import apply_overrides
    from auvtrack.sim.build import scenario_runs

    choices = plan.campaign.vary.scenario
    generic = {
        k.removeprefix("scenario."): (choices[key].value(v) if isinstance(choices.get(key := k[9:]), Choice) else v)
        for k, v in params.items()
        if k.startswith("scenario.")
    }
    if generic:
        scenario = _scenario(apply_overrides(plan.scenario_data, generic))
        specs = scenario_runs(scenario, plan.campaign.controllers, check_stability=False)
        ref = specs[0].reference
        key = hashlib.sha1(np.ascontiguousarray(ref).tobytes()).hexdigest()
        ref = plan._refs.setdefault(key, ref)  # share identical references: pack_runs stores each object once
        if len(plan._refs) > 256:
            plan._refs.clear()
        specs = [dataclasses.replace(s, reference=ref) for s in specs]
    else:
        scenario, specs = plan.scenario, plan.base_specs
    factors: dict[str, float] = {}
    initial: dict[str, float] = {}
    waves: dict[str, float] = {}
    current: dict[str, float] = {}
    for col, value in params.items():
        table, _, key = col.partition(".")
        if table == "vehicle":
            factors[key] = float(value)
        elif table == "initial":
            initial[key] = float(value)
        elif table == "waves":
            waves[key] = float(value)
        elif table == "current":
            current[key] = float(value)
    groups = REMUS_GROUPS if isinstance(specs[0].plant, Remus100Params) else VEHICLE_GROUPS
    factors = {m: v for k, v in factors.items() for m in groups.get(k, (k,))}
    plant = specs[0].plant.scaled(factors) if factors else specs[0].plant
    x0 = (
        Initial(**{**scenario.initial.model_dump(), **initial}).vector(scenario.vehicle.model)
        if initial
        else specs[0].x0
    )
    sea = Waves(**{**scenario.disturbance.waves.model_dump(), **waves}) if waves else specs[0].waves
    flow = Current(**{**scenario.disturbance.current.model_dump(), **current}) if current else specs[0].current
    sensors = specs[0].sensors
    if NOISE_SEED in params:  # each run its own noise, the same for every controller of the run
        seed = int(params[NOISE_SEED])
        if sensors.enabled and "sensors.seed" not in choices:
            sensors = sensors.model_copy(update={"seed": seed})
        if flow.time_constant > 0 and "seed" not in current:
            flow = flow.model_copy(update={"seed": seed})
    return [dataclasses.replace(s, plant=plant, x0=x0, waves=sea, current=flow, sensors=sensors) for s in specs]
