"""Deterministic tuning of the FLC and FAPID scalings on the nominal single-loop cases.

The paper tunes its baselines once on the nominal case and keeps them fixed, and tunes the FLC "with the same
performance indices" (Section 5). We make that a procedure in code, the same for FLC and FAPID:

* each compared loop is tuned on its own nominal experiment: ``speed`` on paper/speed, ``depth`` on paper/depth,
  ``heading`` on paper/horizontal (the single-loop cases; the 3-D, added-mass and wave cases are never used);
* the objective is the experiment's own RMSE (the tracked error of :mod:`auvtrack.experiments`) times
  ``1 + S``, where S is the mean slew rate of the loop's actuator (total variation per second) divided by its
  limit. Without that factor the search rewards bang-bang chatter of the actuator (the paper tunes for IAE with
  "reasonable" responses, not for chatter); with it a full-scale swing per second doubles the cost;
* the search is a scrambled Sobol design of ``N_SOBOL`` points over the unit cube of the parameters (mapped to
  log-uniform ranges for scalings, uniform fractions of K0 for the gain increments), then ``N_REFINE`` Gaussian
  perturbations (sigma ``REFINE_SIGMA`` in the unit cube) around the best point: the same budget for both
  families and every loop;
* a FAPID candidate whose reachable gain box is not certified (every vertex stable by the exact test; the depth
  cascade by its numeric vertex + grid check) is rejected before it is simulated: the fuzzy layer may only
  schedule certified gains;
* every random number comes from seeded generators (``SEED``), so rerunning gives the same parameters.

``auvtrack tune`` prints the result and, with ``--write``, rewrites the tuned section of the shipped controller
library (``scenarios/paper/controllers.toml``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.stats import qmc

from auvtrack.control.spec import GainBounds, LoopSpec
from auvtrack.experiments import tracked_error
from auvtrack.scenarios.loader import load_scenario, scenario_runs
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.result import Result
from auvtrack.sim.runner import run_batch_specs

SEED = 20250926  # the paper's publication date
N_SOBOL = 128
N_REFINE = 64
REFINE_SIGMA = 0.05
OBJECTIVE_RECORD_EVERY = 1  # every sample, so the slew rate sees chatter
CHUNK = 32

TUNING_CASES = {"speed": "paper/speed", "depth": "paper/depth", "heading": "paper/horizontal"}
# typical error and error-rate magnitudes of each loop (SI), centring the search ranges of ke and kec
TYPICAL = {"speed": (1.0, 0.5), "depth": (10.0, 0.5), "heading": (1.0, 0.2)}
FLC_KU_RANGE = {"speed": (30.0, 30000.0), "depth": (0.02, 2.0), "heading": (30.0, 5000.0)}
FLC_MODE = {"speed": "incremental", "depth": "absolute", "heading": "absolute"}
MAX_FRACTION = 4.0  # FAPID: |dK| <= 4 K0 ...
GAIN_FLOOR = 0.1  # ... with the scheduled gains projected to >= 0.1 K0, so that no gain changes sign
_CHANNEL = {"speed": "surge", "heading": "yaw"}


@dataclass(frozen=True)
class Dim:
    """One tuned parameter: name and range; log-uniform if ``log``."""

    name: str
    lo: float
    hi: float
    log: bool = True

    def value(self, x: float) -> float:
        """Map x in [0, 1] to the parameter's range."""
        if self.log:
            return float(math.exp(math.log(self.lo) + x * (math.log(self.hi) - math.log(self.lo))))
        return float(self.lo + x * (self.hi - self.lo))


def _scaling_dims(loop: str) -> list[Dim]:
    e, ec = TYPICAL[loop]
    # the input universes are [-3, 3]: ke ~ 3 / e puts a typical error at the universe edge
    return [Dim("ke", 0.1 / e, 100.0 / e), Dim("kec", 0.1 / ec, 100.0 / ec)]


def search_space(family: str, loop: str, base: LoopSpec) -> list[Dim]:
    """The tuned parameters of ``family`` on ``loop`` (see module doc)."""
    dims = _scaling_dims(loop)
    if family == "FLC":
        lo, hi = FLC_KU_RANGE[loop]
        return [*dims, Dim("ku", lo, hi)]
    if family == "FAPID":
        return [*dims, *(Dim(f"frac_{g}", 0.0, MAX_FRACTION, log=False) for g in ("kp", "ki", "kd"))]
    raise ValueError(f"cannot tune family {family!r}")


def candidate_spec(family: str, loop: str, base: LoopSpec, dims: Sequence[Dim], x: np.ndarray) -> LoopSpec:
    """The loop spec of one candidate point ``x`` in the unit cube."""
    v = {d.name: d.value(xi) for d, xi in zip(dims, x, strict=True)}
    if family == "FLC":
        return LoopSpec(type="FLC", ke=v["ke"], kec=v["kec"], ku=v["ku"], flc_mode=FLC_MODE[loop])
    kd_scale = base.kd if base.kd > 0 else base.kp
    floor = GainBounds(
        kp=(GAIN_FLOOR * base.kp, math.inf), ki=(GAIN_FLOOR * base.ki, math.inf), kd=(GAIN_FLOOR * base.kd, math.inf)
    )
    return LoopSpec(
        type="FAPID", kp=base.kp, ki=base.ki, kd=base.kd, ke=v["ke"], kec=v["kec"],
        dkp=v["frac_kp"] * base.kp, dki=v["frac_ki"] * base.ki, dkd=v["frac_kd"] * kd_scale, gain_bounds=floor,
    )  # fmt: skip


def certified(loop: str, spec: LoopSpec, scenario: Scenario) -> bool:
    """Whether the reachable gain box of a FAPID candidate passes the vertex test of its channel."""
    if spec.type != "FAPID":
        return True
    from auvtrack.control.stability import GainBox, check_vertices

    box = spec.reachable_box()
    gbox = GainBox(kp=box.kp, ki=box.ki, kd=box.kd)
    params = scenario.vehicle.nominal()
    if loop == "depth":
        inner = scenario.controllers["PID"].pitch
        report = check_vertices(
            "depth", gbox, params, speed=scenario.reference.speed.value, inner=(inner.kp, inner.ki, inner.kd)
        )
    else:
        report = check_vertices(_CHANNEL[loop], gbox, params)
    return bool(report.all_stable)


# the actuator signal of each loop and its limit (for the slew-rate factor of the objective)
_ACTUATOR = {"speed": "tau_u", "depth": "delta", "heading": "tau_r"}


def _limit(loop: str, scenario: Scenario) -> float:
    a = scenario.actuators
    return {"speed": a.tau_u_max, "depth": math.radians(a.plane_max_deg), "heading": a.tau_r_max}[loop]


def objective(result: Result, scenario: Scenario, loop: str) -> float:
    """RMSE of the tracked error times (1 + mean actuator slew rate / limit); inf if the run diverged."""
    err = tracked_error(result, scenario)
    if result.diverged or not np.isfinite(err).all():
        return math.inf
    u = result[_ACTUATOR[loop]]
    slew = float(np.sum(np.abs(np.diff(u)))) / (result.time[-1] - result.time[0]) / _limit(loop, scenario)
    return float(np.sqrt(np.mean(err**2))) * (1.0 + slew)


def evaluate(family: str, loop: str, specs: Sequence[LoopSpec], scenario: Scenario) -> np.ndarray:
    """RMSE of the tracked error of each candidate on the loop's tuning case (inf if rejected or diverged)."""
    sim = scenario.simulation.model_copy(update={"record_every": OBJECTIVE_RECORD_EVERY})
    base_run = scenario_runs(scenario, ["PID"], check_stability=False)[0]  # candidates are certified below
    values = np.full(len(specs), math.inf)
    todo = [i for i, s in enumerate(specs) if certified(loop, s, scenario)]
    for start in range(0, len(todo), CHUNK):
        idx = todo[start : start + CHUNK]
        runs = [
            replace(base_run, label=f"{family}-{i}", autopilot=base_run.autopilot.model_copy(update={loop: specs[i]}))
            for i in idx
        ]
        values[idx] = [objective(r, scenario, loop) for r in run_batch_specs(runs, sim)]
    return values


@dataclass(frozen=True)
class TuneResult:
    """The best spec of one family on one loop, its objective, and the search record."""

    family: str
    loop: str
    spec: LoopSpec
    cost: float
    baseline_cost: float
    evaluations: int
    rejected: int


def tune_loop(
    family: str,
    loop: str,
    *,
    n_sobol: int = N_SOBOL,
    n_refine: int = N_REFINE,
    seed: int = SEED,
    progress: Callable[[int], None] | None = None,
) -> TuneResult:
    """Tune one family on one loop with the fixed budget ``n_sobol + n_refine`` (see module doc)."""
    scenario = load_scenario(TUNING_CASES[loop])
    base = getattr(scenario.controllers["PID"], loop)
    dims = search_space(family, loop, base)
    sobol = qmc.Sobol(d=len(dims), scramble=True, seed=seed).random(n_sobol)
    specs = [candidate_spec(family, loop, base, dims, x) for x in sobol]
    values = evaluate(family, loop, specs, scenario)
    if progress:
        progress(n_sobol)
    best = int(np.argmin(values))
    rng = np.random.default_rng(seed + 1)
    local = np.clip(sobol[best] + REFINE_SIGMA * rng.standard_normal((n_refine, len(dims))), 0.0, 1.0)
    specs_local = [candidate_spec(family, loop, base, dims, x) for x in local]
    values_local = evaluate(family, loop, specs_local, scenario)
    if progress:
        progress(n_refine)
    all_specs, all_values = [*specs, *specs_local], np.concatenate([values, values_local])
    best = int(np.argmin(all_values))
    if not np.isfinite(all_values[best]):
        raise RuntimeError(f"no admissible {family} candidate on the {loop} loop")
    baseline = evaluate("PID", loop, [base], scenario)[0]
    return TuneResult(
        family=family,
        loop=loop,
        spec=all_specs[best],
        cost=float(all_values[best]),
        baseline_cost=float(baseline),
        evaluations=len(all_specs),
        rejected=int(np.sum(~np.isfinite(all_values))),
    )


def tune_all(
    families: Sequence[str] = ("FLC", "FAPID"),
    loops: Sequence[str] = ("speed", "depth", "heading"),
    **kwargs: Any,
) -> list[TuneResult]:
    """Tune every family on every loop (same procedure and budget for all)."""
    return [tune_loop(f, lp, **kwargs) for f in families for lp in loops]


TUNED_MARKER = "# --- tuned families"

_FIELDS = {
    "FAPID": ("type", "kp", "ki", "kd", "ke", "kec", "dkp", "dki", "dkd", "gain_bounds"),
    "FLC": ("type", "ke", "kec", "ku", "flc_mode"),
}


def _fmt(v: Any) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, GainBounds):
        parts = (f"{g} = [{_fmt(lo)}, {'inf' if hi == math.inf else _fmt(hi)}]" for g, (lo, hi) in v)
        return "{ " + ", ".join(parts) + " }"
    return repr(float(f"{v:.6g}"))


def tuned_section(results: Sequence[TuneResult]) -> str:
    """TOML text of the tuned families (replaces everything after ``TUNED_MARKER`` in controllers.toml)."""
    lines = [
        f"{TUNED_MARKER} (written by `auvtrack tune --write`; seed {SEED}, budget {N_SOBOL}+{N_REFINE} per loop) ---"
    ]
    for r in results:
        lines.append("")
        lines.append(
            f"# {r.family} {r.loop}: tuning cost {r.cost:.6g} (PID baseline {r.baseline_cost:.6g}); "
            f"{r.evaluations} candidates, {r.rejected} rejected"
        )
        lines.append(f"[controllers.{r.family}.{r.loop}]")
        for name in _FIELDS[r.family]:
            lines.append(f"{name} = {_fmt(getattr(r.spec, name))}")
    return "\n".join(lines) + "\n"


def write_tuned(results: Sequence[TuneResult], path: Path) -> None:
    """Replace the tuned section of a controller library file."""
    from auvtrack.io import atomic_write_text

    text = path.read_text()
    head = text.split(TUNED_MARKER)[0].rstrip() + "\n\n"
    atomic_write_text(path, head + tuned_section(results))
