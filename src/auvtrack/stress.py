"""The stress set: the tested controllers off their design point, reported apart from the verdicts.

A verdict says which controller tracks better on the experiments; it does not say which one still works when the
vehicle, the sea or the sensors are not what it was tuned for. Each case here is a test scenario with one thing
changed, and no controller is retuned for it. For every controller it reports, over the same seeded draws of
the nominal and the stressed scenario (paired; every tuning replicate on every draw, as the verdicts):

* the **failure rate**: the share of runs that fail by :mod:`auvtrack.failures`'s one definition (divergence, path
  lost, sustained oscillation, saturation);
* the **RMSE ratio**: mean tracked error of the stressed scenario over that of the nominal one (1: unaffected).

The cases (:data:`STRESS_SET`): added mass x1.5 (paper/added_mass against the nominal vehicle), wave amplitude
x1.5 (paper/waves), a 0.3 m/s current across the path and noisy sensors with the EKF (paper/comprehensive), and
smaller and larger depth steps than paper/depth's (0.5 m and 10-13 m). None of them is a tuning case
(``tests/test_tuning_tasks.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from auvtrack.comparison import TEST_SEED, compare_over_draws
from auvtrack.scenarios.loader import load_scenario
from auvtrack.scenarios.schema import Scenario
from auvtrack.verdicts import finite_mean

__all__ = ["STRESS_DRAWS", "STRESS_SET", "StressCase", "StressRow", "run_stress", "stress_markdown"]

STRESS_DRAWS = 12  # draws per case (each with every tuning replicate of every controller)


@dataclass(frozen=True)
class StressCase:
    """One stress case: a test scenario, what is changed, and what its nominal counterpart is.

    Attributes
    ----------
    name : str
        Name of the case in reports.
    base : str
        Shipped test scenario.
    stress : callable
        The base scenario -> dotted overrides of the stressed scenario.
    nominal : dict
        Overrides of the nominal scenario the ratio divides by (default: the base itself).
    description : str
        What is changed, for a person.
    """

    name: str
    base: str
    stress: Callable[[Scenario], dict[str, Any]]
    description: str
    nominal: dict[str, Any] = field(default_factory=dict)


# the sensor suite of the shipped noisy REMUS scenarios (remus100/alos_waypoints_noisy): noise in each channel's
# unit (m, deg, deg/s, m/s) and rates in Hz, with the EKF in the loop
NOISY_SENSORS = {
    "sensors.enabled": True, "sensors.estimator": "ekf",
    "sensors.depth.noise": 0.05, "sensors.depth.rate": 10.0, "sensors.pitch.noise": 0.2, "sensors.pitch.rate": 50.0,
    "sensors.heading.noise": 1.0, "sensors.heading.rate": 10.0, "sensors.gyro.noise": 0.1, "sensors.gyro.rate": 50.0,
    "sensors.dvl.noise": 0.02, "sensors.dvl.rate": 5.0, "sensors.position.noise": 2.0, "sensors.position.rate": 1.0,
}  # fmt: skip


def _waves_scaled(factor: float) -> Callable[[Scenario], dict[str, Any]]:
    def overrides(sc: Scenario) -> dict[str, Any]:
        w = sc.disturbance.waves
        return {"disturbance.waves.amplitude_u": factor * w.amplitude_u,
                "disturbance.waves.amplitude_v": factor * w.amplitude_v}  # fmt: skip

    return overrides


STRESS_SET = (
    StressCase("added_mass_x1.5", "paper/added_mass", lambda sc: {"vehicle.added_mass_scale": 1.5},
               "added mass x1.5 (the paper's experiment: x1.2), against the nominal vehicle",
               nominal={"vehicle.added_mass_scale": 1.0}),
    StressCase("waves_x1.5", "paper/waves", _waves_scaled(1.5), "wave amplitudes x1.5 (0.45 and 0.75 m/s^2)"),
    StressCase("cross_current", "paper/comprehensive",
               lambda sc: {"disturbance.current.speed": 0.3, "disturbance.current.direction_deg": 90.0},
               "a steady 0.3 m/s current across the path"),
    StressCase("sensor_noise", "paper/comprehensive", lambda sc: dict(NOISY_SENSORS),
               "noisy, sampled sensors with the EKF in the loop (remus100/alos_waypoints_noisy's suite)"),
    StressCase("depth_small_steps", "paper/depth", lambda sc: {"reference.depth.values": [3.0, 3.5, 3.0, 3.5]},
               "0.5 m depth steps after the first dive"),
    StressCase("depth_large_steps", "paper/depth", lambda sc: {"reference.depth.values": [3.0, 15.0, 5.0, 18.0]},
               "10-13 m depth steps (the pitch-reference limit binds)"),
)  # fmt: skip


@dataclass(frozen=True)
class StressRow:
    """One controller on one stress case.

    Attributes
    ----------
    case, controller : str
    metric : str
        The tracked error (the base scenario's metric).
    nominal, stressed : float
        Mean tracked error over the draws and replicates (m, or m/s for speed; NaN if every run diverged).
    ratio : float
        ``stressed / nominal`` [-].
    failure_rate : float
        Failed runs of the stressed scenario over its runs [-].
    failures : dict
        :func:`auvtrack.failures.count_failures` of the stressed runs.
    runs : int
        Stressed runs (draws x tuning replicates).
    """

    case: str
    controller: str
    metric: str
    nominal: float
    stressed: float
    ratio: float
    failure_rate: float
    failures: dict[str, int]
    runs: int

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN as None)."""
        out = dict(self.__dict__)
        for k in ("nominal", "stressed", "ratio"):
            out[k] = out[k] if math.isfinite(out[k]) else None
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> StressRow:
        """The row of :meth:`to_dict`'s dictionary (None back to NaN)."""
        floats = {k: math.nan if data[k] is None else float(data[k]) for k in ("nominal", "stressed", "ratio")}
        return cls(**{**data, **floats})


def run_stress(
    cases: Sequence[StressCase] = STRESS_SET,
    *,
    n_draws: int = STRESS_DRAWS,
    seed: int = TEST_SEED,
    progress: Callable[[int, int, str], None] | None = None,
) -> list[StressRow]:
    """Every controller of each case's base scenario, nominal and stressed, on the same draws.

    Parameters
    ----------
    cases : sequence of StressCase
        Default: :data:`STRESS_SET`.
    n_draws : int
        Seeded draws per case (>= 2).
    seed : int
        Seed of the draws (the reported comparison's, ``TEST_SEED``).
    progress : callable, optional
        Called with (cases done, cases, label) before each case.

    Returns
    -------
    list of StressRow
        Case by case, in the base scenario's controller order.
    """
    rows = []
    for k, case in enumerate(cases):
        if progress:
            progress(k, len(cases), f"stress: {case.name}")
        base = load_scenario(case.base)
        nominal = compare_over_draws(load_scenario(case.base, case.nominal or None), n_draws=n_draws, seed=seed)
        stressed = compare_over_draws(load_scenario(case.base, case.stress(base)), n_draws=n_draws, seed=seed)
        for name in base.compare:
            runs = stressed.replicate_values[name].size
            fails = stressed.failures[name]
            mean_n = finite_mean(nominal.replicate_values[name].ravel())
            mean_s = finite_mean(stressed.replicate_values[name].ravel())
            rows.append(StressRow(
                case.name, name, base.metric, mean_n, mean_s, mean_s / mean_n if mean_n > 0 else math.nan,
                fails["failed"] / runs, dict(fails), runs,
            ))  # fmt: skip
    if progress:
        progress(len(cases), len(cases), "stress: done")
    return rows


def stress_markdown(rows: Sequence[StressRow]) -> str:
    """A Markdown table of :func:`run_stress`: per case and controller, failure rate (and kinds) and RMSE ratio.

    Parameters
    ----------
    rows : sequence of StressRow
    """
    lines = [
        "| stress case | controller | nominal RMSE | stressed RMSE | ratio | failure rate (runs) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        kinds = ", ".join(k for k, n in r.failures.items() if k != "failed" and n)
        lines.append(
            f"| {r.case} | {r.controller} | {r.nominal:.4g} | {r.stressed:.4g} | {r.ratio:.3g} | "
            f"{100 * r.failure_rate:.1f} % ({r.runs}){': ' + kinds if kinds else ''} |"
        )
    return "\n".join(lines)
