"""The campaign file: what a Monte Carlo robustness campaign varies, and how each run's parameters are drawn.

A campaign file (TOML) names a base scenario (a shipped name such as ``paper/comprehensive`` or a path, relative
paths being read beside the campaign file), fixed ``overrides`` of it, the controllers to compare, the number of
runs, a seed, and the distributions of what varies::

    name = "hydrodynamic"
    scenario = "paper/comprehensive"
    controllers = ["PID", "FLC", "FAPID"]
    runs = 1000
    seed = 20250926
    chunk_size = 200                        # runs per kernel batch (and per Dask task)

    [overrides]                             # fixed dotted overrides of the base scenario
    "simulation.duration" = 300.0

    [vary.vehicle]                          # SCALE FACTORS (> 0) on VehicleParams fields or groups
    X_udot = { dist = "uniform", lo = 0.8, hi = 1.2 }
    damping = { dist = "normal", mean = 1.0, std = 0.1, lo = 0.5, hi = 1.5 }

    [vary.initial]                          # absolute values of the Initial fields (angles in degrees)
    y = { dist = "normal", mean = -5.0, std = 1.0 }

    [vary.waves]                            # absolute values of the Waves fields
    phase_u_deg = { dist = "uniform", lo = 0.0, hi = 360.0 }

    [vary.current]                          # absolute values of the Current fields (both vehicles)
    speed = { dist = "uniform", lo = 0.0, hi = 1.0 }
    direction_deg = { dist = "uniform", lo = 0.0, hi = 360.0 }

    [vary.scenario]                         # any other scenario field, as a dotted path (absolute values)
    "actuators.tau_u_max" = { dist = "uniform", lo = 500.0, hi = 700.0 }
    "vehicle.coefficients" = { dist = "choice", values = ["fossen2021", "prestero2001"] }

Distributions: ``{dist = "uniform", lo, hi}``, ``{dist = "normal", mean, std, lo?, hi?}`` (optionally truncated
to [lo, hi]), ``{dist = "fixed", value}`` (a bare number means fixed) and ``{dist = "choice", values = [...]}``
(each value equally likely; for names such as a coefficient set: the result column records the index of the
value drawn). Vehicle scale factors apply to the fields of the scenario's vehicle: the paper's
:class:`~auvtrack.model.params.VehicleParams` (groups: ``added_mass``, every ``*dot`` derivative, and
``damping``, every linear and quadratic damping derivative, scale all their members by one shared factor; a group
and one of its members cannot both vary) or the REMUS 100's
:class:`~auvtrack.model.remus_params.Remus100Params` (group ``added_mass``: its ``added_mass_scale``).

**Common random numbers.** A run's parameters depend only on ``(seed, run index, parameter name)``: each parameter
draws one uniform number from ``SeedSequence(seed, spawn_key=(run_index, crc32(name)))`` and maps it through the
distribution's inverse CDF. So run i of every controller sees the same vehicle and sea, any chunk can be
regenerated independently (whatever the chunking, on whichever worker), and adding a parameter to a campaign does
not change the draws of the others.

**Noise.** Every run also gets its own seed (result column ``noise_seed``, from ``(seed, run index)`` the same
way), which seeds the sensors' noise (when the base scenario has sensors on and ``sensors.seed`` is not varied)
and a Gauss-Markov current (when it varies in time and ``vary.current.seed`` is not given): the runs of a campaign
see independent noise, and every controller of a run the same.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import zlib
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Discriminator, Field, Tag, field_validator, model_validator
from scipy.special import ndtr, ndtri

from auvtrack.config import Config
from auvtrack.disturbance.current import Current
from auvtrack.errors import ConfigError
from auvtrack.io import FILE_NAME_RULE, is_file_name, locate_data_file, read_toml_file
from auvtrack.model.params import VehicleParams
from auvtrack.model.remus_params import Remus100Params
from auvtrack.scenarios.schema import Initial

# ------------------------------------------------------------------ vehicle coefficient groups
VEHICLE_FIELDS = tuple(f for f in VehicleParams.model_fields if f != "name")
ADDED_MASS = tuple(f for f in VEHICLE_FIELDS if f.endswith("dot"))
DAMPING = ("X_u", "Y_v", "Z_w", "M_q", "N_r", "X_uu", "Y_vv", "Z_ww", "M_qq", "N_rr")
VEHICLE_GROUPS = {"added_mass": ADDED_MASS, "damping": DAMPING}
REMUS_FIELDS = tuple(
    f for f, info in Remus100Params.model_fields.items() if info.annotation in (float, int, "float", "int")
)
REMUS_GROUPS = {"added_mass": ("added_mass_scale",)}
CURRENT_FIELDS = tuple(f for f in Current.model_fields if f != "seed")
INITIAL_FIELDS = tuple(Initial.model_fields)
WAVE_FIELDS = ("amplitude_u", "amplitude_v", "frequency", "phase_u_deg", "phase_v_deg", "x_min", "x_max")
# lower bounds a sampled value must respect (open: > ; closed: >=), checked on the distribution's support
_WAVE_LOWER = {"amplitude_u": (0.0, False), "amplitude_v": (0.0, False), "frequency": (0.0, True)}

_TWO_M53 = 2.0**-53


# ------------------------------------------------------------------ distributions
class Uniform(Config):
    """Uniform on [lo, hi]."""

    dist: Literal["uniform"] = "uniform"
    lo: float = Field(..., description="Lower bound.")
    hi: float = Field(..., description="Upper bound (> lo).")

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if not self.hi > self.lo:
            raise ValueError(f"hi = {self.hi} must be > lo = {self.lo}")
        return self

    def ppf(self, u: float) -> float:
        """Inverse CDF at ``u`` in (0, 1)."""
        return self.lo + (self.hi - self.lo) * u

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest value a draw can take."""
        return self.lo, self.hi

    @property
    def center(self) -> float:
        """A representative value (used to check a dotted path once at load time)."""
        return 0.5 * (self.lo + self.hi)


class Normal(Config):
    """Normal(mean, std), optionally truncated to [lo, hi] (either bound may be omitted)."""

    dist: Literal["normal"] = "normal"
    mean: float
    std: float = Field(..., gt=0, description="Standard deviation (> 0).")
    lo: float | None = Field(None, description="Truncation lower bound (none: unbounded).")
    hi: float | None = Field(None, description="Truncation upper bound (none: unbounded).")

    @model_validator(mode="after")
    def _window(self) -> Normal:
        if self.lo is not None and self.hi is not None and not self.hi > self.lo:
            raise ValueError(f"hi = {self.hi} must be > lo = {self.lo}")
        a, b = self._ab()
        mass = ndtr(b) - ndtr(a) if a < 0 else ndtr(-a) - ndtr(-b)
        if not mass > 0.0:
            raise ValueError(f"the truncation [{self.lo}, {self.hi}] holds no probability of this normal")
        return self

    def _ab(self) -> tuple[float, float]:
        a = -math.inf if self.lo is None else (self.lo - self.mean) / self.std
        b = math.inf if self.hi is None else (self.hi - self.mean) / self.std
        return a, b

    def ppf(self, u: float) -> float:
        """Inverse CDF of the (truncated) normal at ``u`` in (0, 1)."""
        a, b = self._ab()
        if a > 0:  # the window lies in the upper tail: work on the mirrored side, where ndtr keeps its precision
            pa, pb = ndtr(-b), ndtr(-a)
            z = -float(ndtri(pb - u * (pb - pa)))
        else:
            pa, pb = ndtr(a), ndtr(b)
            z = float(ndtri(pa + u * (pb - pa)))
        x = self.mean + self.std * z
        return float(np.clip(x, *self.support))  # guard the last ulp at the bounds

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest value a draw can take."""
        return (-math.inf if self.lo is None else self.lo), (math.inf if self.hi is None else self.hi)

    @property
    def center(self) -> float:
        """A representative value (the mean, clipped into the truncation window)."""
        return float(np.clip(self.mean, *self.support))


class Fixed(Config):
    """Always ``value`` (a bare number in the file means the same)."""

    dist: Literal["fixed"] = "fixed"
    value: float

    def ppf(self, u: float) -> float:
        """The value, whatever ``u``."""
        return self.value

    @property
    def support(self) -> tuple[float, float]:
        """(value, value)."""
        return self.value, self.value

    @property
    def center(self) -> float:
        """The value."""
        return self.value


class Choice(Config):
    """One of ``values``, each equally likely (the draw, and its result column, is the index of the value)."""

    dist: Literal["choice"] = "choice"
    values: list[str | int | float] = Field(..., min_length=1, description="The values to choose from.")

    def ppf(self, u: float) -> float:
        """Index of the value at ``u`` in (0, 1)."""
        return float(min(int(u * len(self.values)), len(self.values) - 1))

    def value(self, index: float) -> str | float:
        """The value of a drawn index."""
        return self.values[int(index)]

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest index."""
        return 0.0, float(len(self.values) - 1)

    @property
    def center(self) -> float:
        """The first value's index."""
        return 0.0


def _dist_tag(v: Any) -> str:
    if isinstance(v, Mapping):
        return str(v.get("dist", "missing"))
    return str(getattr(v, "dist", "missing"))


Distribution = Annotated[
    Annotated[Uniform, Tag("uniform")]
    | Annotated[Normal, Tag("normal")]
    | Annotated[Fixed, Tag("fixed")]
    | Annotated[Choice, Tag("choice")],
    Discriminator(
        _dist_tag,
        custom_error_type="distribution",
        custom_error_message="must be a number or a table with dist = 'uniform', 'normal', 'fixed' or 'choice'",
    ),
]


def _as_dists(values: Any) -> Any:
    """Bare numbers -> fixed distributions (before validation)."""
    if not isinstance(values, Mapping):
        return values
    return {k: ({"dist": "fixed", "value": v} if isinstance(v, int | float) and not isinstance(v, bool) else v)
            for k, v in values.items()}  # fmt: skip


def flatten(data: Mapping[str, Any], prefix: str = "", leaf=None) -> dict[str, Any]:
    """Nested tables -> dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``); ``leaf(value)`` stops descending.

    Parameters
    ----------
    data : mapping
        Nested tables.
    prefix : str
        Dotted path of ``data`` itself (prepended to every key).
    leaf : callable, optional
        ``leaf(value) -> bool``: treat a mapping as a value (e.g. a distribution table) instead of descending into it.

    Returns
    -------
    dict
        ``{dotted key: value}``.
    """
    out: dict[str, Any] = {}
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, Mapping) and not (leaf and leaf(value)):
            out.update(flatten(value, path, leaf))
        else:
            out[path] = value
    return out


def _is_dist_table(value: Any) -> bool:
    return isinstance(value, Mapping) and "dist" in value


class Vary(Config):
    """What varies from run to run (see the module doc); keys become the result columns ``<table>.<key>``."""

    vehicle: dict[str, Distribution] = Field(
        default_factory=dict,
        description="Scale factors (> 0) on VehicleParams fields or the groups added_mass, damping.",
    )
    initial: dict[str, Distribution] = Field(default_factory=dict, description="Initial state fields (absolute).")
    waves: dict[str, Distribution] = Field(default_factory=dict, description="Wave fields (absolute).")
    current: dict[str, Distribution] = Field(default_factory=dict, description="Ocean current fields (absolute).")
    scenario: dict[str, Distribution] = Field(
        default_factory=dict, description="Any other scenario field as a dotted path (absolute)."
    )

    @field_validator("vehicle", "initial", "waves", "current", mode="before")
    @classmethod
    def _numbers(cls, v: Any) -> Any:
        return _as_dists(v)

    @field_validator("scenario", mode="before")
    @classmethod
    def _dotted(cls, v: Any) -> Any:
        return _as_dists(flatten(v, leaf=_is_dist_table)) if isinstance(v, Mapping) else v

    def check(self) -> None:
        """Raise :class:`ConfigError` (full ``vary.<table>.<key>`` field) for an unknown or unsafe entry."""
        known = set(VEHICLE_FIELDS) | set(VEHICLE_GROUPS) | set(REMUS_FIELDS)
        for key, dist in self.vehicle.items():
            if key not in known:
                raise ConfigError(
                    f"vary.vehicle.{key}", None,
                    f"unknown coefficient; use a VehicleParams field ({', '.join(VEHICLE_FIELDS)}), a group "
                    f"({', '.join(VEHICLE_GROUPS)}) or a Remus100Params field ({', '.join(REMUS_FIELDS)})",
                )  # fmt: skip
            if not dist.support[0] > 0:
                raise ConfigError(
                    f"vary.vehicle.{key}", dist.support[0],
                    "a scale factor must stay > 0: give a lower bound > 0 (for a normal, a truncation lo > 0)",
                )  # fmt: skip
        for group, members in VEHICLE_GROUPS.items():
            both = [m for m in members if m in self.vehicle]
            if group in self.vehicle and both:
                raise ConfigError(f"vary.vehicle.{both[0]}", None, f"is already scaled by the group {group!r}")
        for key in self.initial:
            if key not in INITIAL_FIELDS:
                raise ConfigError(f"vary.initial.{key}", None, f"unknown field; known: {', '.join(INITIAL_FIELDS)}")
        for key, dist in self.waves.items():
            if key not in WAVE_FIELDS:
                raise ConfigError(f"vary.waves.{key}", None, f"unknown field; known: {', '.join(WAVE_FIELDS)}")
            if key in _WAVE_LOWER:
                bound, strict = _WAVE_LOWER[key]
                lo = dist.support[0]
                if lo < bound or (strict and lo == bound):
                    raise ConfigError(
                        f"vary.waves.{key}",
                        lo,
                        f"draws must stay {'>' if strict else '>='} {bound}: bound the distribution",
                    )
        for key, dist in self.current.items():
            if key not in CURRENT_FIELDS:
                raise ConfigError(f"vary.current.{key}", None, f"unknown field; known: {', '.join(CURRENT_FIELDS)}")
            for end in dist.support:  # both ends of the draws must make a valid current
                try:
                    Current(**{key: end})
                except ConfigError as exc:
                    raise ConfigError(f"vary.current.{key}", end, f"draws must make a valid current: {exc}") from None
        for table in ("vehicle", "initial", "waves", "current"):
            for key, dist in getattr(self, table).items():
                if isinstance(dist, Choice):
                    raise ConfigError(f"vary.{table}.{key}", None, "a choice is for vary.scenario (names, sets)")
        for key in self.scenario:
            head = key.split(".", 1)[0]
            if head in ("simulation", "name", "compare", "controllers_from"):
                raise ConfigError(f"vary.scenario.{key}", None, "is shared by every run and cannot vary")

    def columns(self) -> dict[str, Uniform | Normal | Fixed]:
        """Every varied parameter by its result column name (``vehicle.X_udot``, ``waves.frequency``...)."""
        out: dict[str, Any] = {}
        for table in ("vehicle", "initial", "waves", "current", "scenario"):
            for key, dist in getattr(self, table).items():
                out[f"{table}.{key}"] = dist
        return out


class Campaign(Config):
    """A Monte Carlo robustness campaign (see the module doc for the file format)."""

    name: str = Field(..., min_length=1, description="Name of the campaign (also the default output directory).")
    description: str = ""
    scenario: str = Field(..., min_length=1, description="Base scenario: a shipped name or a path.")
    overrides: dict[str, Any] = Field(default_factory=dict, description="Fixed dotted overrides of the scenario.")
    controllers: list[str] = Field(..., min_length=1, description="Controller families to compare.")
    runs: int = Field(..., ge=1, le=10_000_000, description="Number of sampled runs (each run: every controller).")
    seed: int = Field(..., ge=0, description="Seed of the sampling (and of the bootstrap).")
    chunk_size: int = Field(200, ge=1, description="Runs per kernel batch / Dask task.")
    metrics: list[str] = Field(
        default_factory=list, description="Metrics summarized and plotted (default: the scenario's tracked error)."
    )
    worst_cases: int = Field(1, ge=0, le=20, description="Worst runs per controller re-simulated by the report.")
    bootstrap: int = Field(2000, ge=100, le=1_000_000, description="Bootstrap resamples of the paired differences.")
    vary: Vary = Field(default_factory=Vary)

    @field_validator("name")
    @classmethod
    def _file_name(cls, v: str) -> str:
        if not is_file_name(v):  # the default output directory is campaigns/<name>
            raise ValueError(FILE_NAME_RULE)
        return v

    @field_validator("overrides", mode="before")
    @classmethod
    def _flat(cls, v: Any) -> Any:
        return flatten(v) if isinstance(v, Mapping) else v

    @field_validator("controllers")
    @classmethod
    def _unique(cls, v: list[str]) -> list[str]:
        if len(set(v)) != len(v):
            raise ValueError(f"controllers must be distinct (got {v})")
        return v

    @model_validator(mode="after")
    def _vary_known(self) -> Campaign:
        self.vary.check()  # checked here, at the top level, so the error names the full field path
        return self

    @property
    def n_chunks(self) -> int:
        """Number of chunks of ``chunk_size`` runs."""
        return math.ceil(self.runs / self.chunk_size)

    def chunk_runs(self, chunk: int) -> range:
        """Run indices of chunk ``chunk``."""
        if not 0 <= chunk < self.n_chunks:
            raise IndexError(f"chunk {chunk} out of range (0..{self.n_chunks - 1})")
        return range(chunk * self.chunk_size, min(self.runs, (chunk + 1) * self.chunk_size))


# ------------------------------------------------------------------ sampling
def _uniform01(seed: int, run: int, column: str) -> float:
    """One uniform number in (0, 1) from (seed, run index, parameter name), independent of everything else."""
    ss = np.random.SeedSequence(seed, spawn_key=(run, zlib.crc32(column.encode())))
    x = int(ss.generate_state(1, np.uint64)[0])
    return ((x >> 11) + 0.5) * _TWO_M53  # 53 random bits, centred: never exactly 0 or 1


def sample_run(campaign: Campaign, run: int) -> dict[str, float]:
    """The sampled parameters of run ``run``: ``{column: value}`` (vehicle entries are scale factors).

    Depends only on ``(campaign.seed, run, column)`` (common random numbers, see the module doc).

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    run : int
        Run index, ``0 <= run < campaign.runs``.

    Raises
    ------
    IndexError
        If ``run`` is out of range.
    """
    if not 0 <= run < campaign.runs:
        raise IndexError(f"run {run} out of range (0..{campaign.runs - 1})")
    out = {col: dist.ppf(_uniform01(campaign.seed, run, col)) for col, dist in campaign.vary.columns().items()}
    out[NOISE_SEED] = run_noise_seed(campaign.seed, run)
    return out


NOISE_SEED = "noise_seed"  # the result column of each run's seed of the sensors' noise and a varying current


def run_noise_seed(seed: int, run: int) -> int:
    """The seed of run ``run``'s random sequences (sensor noise, a Gauss-Markov current).

    53 bits of ``SeedSequence(seed, spawn_key=(run, crc32("noise_seed")))``, the same for every controller of the run.

    Parameters
    ----------
    seed : int
        The campaign's seed.
    run : int
        Run index.
    """
    ss = np.random.SeedSequence(seed, spawn_key=(run, zlib.crc32(NOISE_SEED.encode())))
    return int(ss.generate_state(1, np.uint64)[0] >> np.uint64(11))


def sample_table(campaign: Campaign, runs: Iterable[int] | None = None):
    """The sampled parameters of many runs as a DataFrame indexed by run (for inspection and tests).

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    runs : iterable of int, optional
        Run indices; default every run.

    Returns
    -------
    pandas.DataFrame
        One row per run (index ``run``), one column per varied parameter, as in :func:`sample_run`.
    """
    import pandas as pd

    idx = list(range(campaign.runs) if runs is None else runs)
    return pd.DataFrame([sample_run(campaign, i) for i in idx], index=pd.Index(idx, name="run"))


# ------------------------------------------------------------------ reading files
def _package_campaign(name: str) -> Path | None:
    from importlib import resources

    stem = name.removesuffix(".toml")
    stem = stem if stem.startswith("campaigns/") else f"campaigns/{stem}"
    res = resources.files("auvtrack.scenarios").joinpath(*stem.split("/")[:-1], stem.split("/")[-1] + ".toml")
    return Path(str(res)) if res.is_file() else None


def shipped_campaigns() -> list[str]:
    """Names of the example campaigns shipped with the package (``campaigns/...``)."""
    from importlib import resources

    root = Path(str(resources.files("auvtrack.scenarios"))) / "campaigns"
    return sorted(f"campaigns/{p.stem}" for p in root.glob("*.toml"))


def campaign_from_dict(data: Mapping[str, Any], base_dir: str | Path | None = None) -> Campaign:
    """Validate raw campaign data; a relative scenario path is resolved against ``base_dir`` if it exists there.

    Parameters
    ----------
    data : mapping
        Raw campaign tables (as read from TOML).
    base_dir : str or Path, optional
        Directory of the campaign file.

    Returns
    -------
    Campaign

    Raises
    ------
    ConfigError
        If a field is missing, unknown or invalid.
    """
    data = dict(data)
    sc = data.get("scenario")
    if isinstance(sc, str) and base_dir is not None:
        beside = Path(base_dir) / sc
        if not Path(sc).is_absolute() and beside.is_file():
            data["scenario"] = str(beside.resolve())
    return Campaign(**data)


def load_campaign(source: str | Path, overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Campaign:
    """Read and validate a campaign file (a path, or a shipped name such as ``"campaigns/hydrodynamic"``).

    ``overrides`` are dotted assignments applied before validation, e.g. ``{"runs": 20}`` or
    ``{"overrides.simulation.duration": 10}``. A malformed file raises :class:`ConfigError` naming the field.

    Parameters
    ----------
    source : str or Path
        Campaign file path, or a shipped name.
    overrides : mapping or iterable of str, optional
        Dotted assignments (``{"runs": 20}`` or ``["runs=20"]``).

    Returns
    -------
    Campaign
    """
    from auvtrack.scenarios.loader import apply_overrides

    path = locate_data_file(source, "campaign", _package_campaign, shipped_campaigns)
    data = read_toml_file(path, "campaign")
    return campaign_from_dict(apply_overrides(data, overrides), base_dir=path.parent)


def spec_hash(campaign: Campaign, scenario_data: Mapping[str, Any]) -> str:
    """SHA-256 of everything that determines the numbers of a campaign.

    Covers the controllers, runs, seed, distributions and the fully resolved base scenario (after overrides and
    its controller library), not the chunk size (results do not depend on it), the name or the report settings.

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    scenario_data : mapping
        The fully resolved base scenario data.

    Returns
    -------
    str
        Hex digest (64 characters).
    """
    keyed = {
        "controllers": campaign.controllers,
        "runs": campaign.runs,
        "seed": campaign.seed,
        "vary": campaign.vary.model_dump(mode="json"),
        "scenario": copy.deepcopy(dict(scenario_data)),
    }
    text = json.dumps(keyed, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()
