"""Read scenario files (TOML), apply overrides and validate them.

A scenario is named ``paper/speed`` (a file shipped in the package) or given as a path. A file may name a
controller library with ``controllers_from = "paper/controllers"`` (the default for the shipped files); its
``[controllers]`` table is merged under the file's own ``[controllers]`` (the file wins, loop by loop).

A variant may ``extends = "remus100/alos_waypoints"`` (a shipped name, or a file path, relative to the file that
names it as for ``controllers_from``) and set only what differs:
the base's tables are merged under the variant's, key by key (:func:`resolve_extends`).

Overrides are dotted assignments applied to the raw data before validation, e.g.
``{"simulation.duration": 50}`` or, from the CLI, ``--set simulation.duration=50``.

A loop's ``type`` can change (``--set controllers.FLC.speed.type=PID``, or a file's loop table of another type than
its library's): the loop then keeps the settings the new type has (``derivative_filter``, ``output_limit``, the
gains of a FAPID turned PID...) and drops the others (:func:`auvtrack.control.spec.retype_loop`); a field of
another family given explicitly, in the same file table or override, is still an error.

A scenario becomes runs in the simulation layer below, :func:`auvtrack.sim.build.scenario_runs` (re-exported here).
"""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from auvtrack.config import CliText, plain
from auvtrack.control.spec import LOOP_SPECS, LOOPS, loop_type_of, retype_loop
from auvtrack.errors import ConfigError, unknown_name
from auvtrack.io import locate_data_file, read_toml_file
from auvtrack.scenarios.schema import Scenario
from auvtrack.sim.build import scenario_runs

__all__ = [
    "LIBRARY_KEYS",
    "PAPER_EXPERIMENTS",
    "apply_overrides",
    "load_scenario",
    "merge_controller_library",
    "parse_override",
    "read_anchored",
    "read_toml",
    "scenario_from_dict",
    "scenario_runs",
    "shipped_scenarios",
]

PAPER_EXPERIMENTS = ("speed", "depth", "horizontal", "comprehensive", "added_mass", "waves")


def _package_file(name: str) -> Path | None:
    parts = name.removesuffix(".toml").split("/")
    res = resources.files("auvtrack.scenarios").joinpath(*parts[:-1], parts[-1] + ".toml")
    return Path(str(res)) if res.is_file() else None


def shipped_scenarios() -> list[str]:
    """Names of the scenario files shipped with the package (``paper/...``)."""
    root = Path(str(resources.files("auvtrack.scenarios")))
    return sorted(
        str(p.relative_to(root).with_suffix(""))
        for p in root.rglob("*.toml")
        if p.stem != "controllers" and "campaigns" not in p.relative_to(root).parts
    )


def read_toml(source: str | Path, field: str = "scenario") -> tuple[dict[str, Any], str]:
    """Raw data and path of a scenario (or library) file: a path, or a shipped name such as ``paper/speed``.

    ``field`` names the file in errors (``scenario``, ``controllers_from``).

    Parameters
    ----------
    source : str or Path
        Path, or shipped name.
    field : str
        Config field naming the file in errors (``scenario``, ``controllers_from``).

    Returns
    -------
    data : dict
        The file's tables.
    path : str
        The file read.
    """
    path = locate_data_file(source, field, _package_file, shipped_scenarios)
    return read_toml_file(path, field), str(path)


REFERENCE_KEYS = ("extends", "controllers_from")  # keys that name another file


def read_anchored(source: str | Path, field: str = "scenario") -> tuple[dict[str, Any], str]:
    """:func:`read_toml`, with the files it names (``extends``, ``controllers_from``) found beside it.

    A relative path in those keys is read relative to the file that names it when such a file exists there (else
    as given: relative to the working directory, or a shipped name).

    Parameters
    ----------
    source : str or Path
        Path, or shipped name.
    field : str
        Config field naming the file in errors.
    """
    data, path = read_toml(source, field)
    here = Path(path).parent
    for key in REFERENCE_KEYS:
        ref = data.get(key)
        if isinstance(ref, str) and not Path(ref).is_absolute() and (here / ref).is_file():
            data[key] = str(here / ref)
    return data, path


def _merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _merge_controllers(base: Mapping[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """``[controllers]`` of ``top`` merged over those of ``base``, loop by loop.

    A loop of ``top`` that sets another ``type`` than the same loop of ``base`` keeps only the base settings that
    its type has (see the module doc).
    """
    if not isinstance(top, Mapping) or not isinstance(base, Mapping):
        return copy.deepcopy(top)  # not tables: validation names the problem
    out = copy.deepcopy(dict(base))
    for family, loops in top.items():
        below = out.get(family)
        if not (isinstance(loops, Mapping) and isinstance(below, dict)):
            out[family] = copy.deepcopy(loops)
            continue
        merged = dict(below)
        for key, value in loops.items():
            under = merged.get(key)
            if key in LOOPS and isinstance(value, Mapping) and isinstance(under, dict):
                # an unknown type is left for validation to name with its full path (controllers.X.loop.type)
                if "type" in value and loop_type_of(value) in LOOP_SPECS and loop_type_of(value) != loop_type_of(under):
                    under = retype_loop(under, loop_type_of(value))
                merged[key] = _merge(under, value)
            elif isinstance(value, Mapping) and isinstance(under, dict):
                merged[key] = _merge(under, value)
            else:
                merged[key] = copy.deepcopy(value)
        out[family] = merged
    return out


def _is_loop_table(parts: list[str]) -> bool:
    """Whether a dotted path (as parts) names a loop table ``controllers.<family>.<loop>``."""
    return len(parts) >= 3 and parts[-3] == "controllers" and parts[-1] in LOOPS


def parse_override(text: str) -> tuple[str, Any]:
    """``"a.b=1.5"`` -> ("a.b", 1.5); the value is read as TOML (numbers, booleans, strings, arrays).

    The key must be a dotted path of non-empty names (:class:`ConfigError` on ``--set`` otherwise).
    """
    key, value = _cli_override(text)
    return key, value.parsed


def _cli_override(text: str) -> tuple[str, CliText]:
    """Like :func:`parse_override`, the value kept as :class:`auvtrack.config.CliText`.

    :func:`apply_overrides` uses this, so that the value is converted by the type of the field it lands in (read
    as TOML for numbers, booleans and arrays, kept as typed for a string field: ``name=123`` is the text "123").
    """
    if "=" not in text:
        raise ConfigError("--set", text, "must look like key.path=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    _check_key(key, text)
    return key, CliText(raw)


_KEY_PART = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_+-]*")


def _check_key(key: str, shown: str) -> None:
    """A dotted override key of non-empty names (letters, digits, ``_ + -``), else ConfigError on ``--set``."""
    bad = [p for p in key.split(".") if not _KEY_PART.fullmatch(p)]
    if not key or bad:
        raise ConfigError(
            "--set", shown,
            "the key must be a dotted path of non-empty names such as simulation.duration "
            f"({'empty key' if not key else f'bad part {bad[0]!r}'})",
        )  # fmt: skip


def apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any] | Iterable[str] | None) -> dict[str, Any]:
    """A copy of ``data`` with dotted-path overrides applied.

    Parameters
    ----------
    data : dict
        Raw scenario (or campaign) tables; not modified.
    overrides : mapping, iterable of str, or None
        ``{"simulation.duration": 10}`` or ``["simulation.duration=10"]`` (values in the fields' units: SI, or
        degrees where a field says so).

    Returns
    -------
    dict
        The overridden copy (``data`` itself if there are no overrides).
    """
    if not overrides:
        return data
    if isinstance(overrides, str):  # one string is not a list of overrides (it would be read letter by letter)
        overrides = [overrides]
    items = overrides.items() if isinstance(overrides, Mapping) else (_cli_override(o) for o in overrides)
    out = copy.deepcopy(data)
    set_keys: dict[tuple[str, ...], set[str]] = {}  # keys set by an override, per table
    retyped: dict[tuple[str, ...], dict[str, Any]] = {}  # loop tables whose type an override changes
    for key, value in items:
        if not isinstance(key, str):
            raise ConfigError("overrides", key, "an override key must be a dotted string such as simulation.duration")
        _check_key(key, key)
        node = out
        parts = key.split(".")
        for part in parts[:-1]:
            nxt = node.setdefault(part, {})
            if not isinstance(nxt, dict):
                raise ConfigError(key, value, f"{part!r} is not a table")
            node = nxt
        table = tuple(parts[:-1])
        if parts[-1] == "type" and _is_loop_table(parts[:-1]) and "type" not in set_keys.get(table, ()):
            if "type" not in node or loop_type_of(node) != loop_type_of({"type": value}):
                retyped[table] = node
        set_keys.setdefault(table, set()).add(parts[-1])
        node[parts[-1]] = value
    for table, node in retyped.items():  # a loop switched to another type keeps the settings that type has
        if loop_type_of(node) in LOOP_SPECS:
            kept = retype_loop(node, loop_type_of(node), keep=set_keys[table])
            kept["type"] = node["type"]
            node.clear()
            node.update(kept)
    return out


LIBRARY_KEYS = ("controllers", "controllers_from", "description")


def _read_in_chain(source: str, field: str, chain: tuple[Path, ...]) -> tuple[dict[str, Any], str, Path]:
    """Read a file that another names through ``field``: ``(data, path, resolved path)``; a cycle is an error."""
    data, path = read_anchored(source, field=field)
    real = Path(path).resolve()
    if real in chain:
        cycle = " -> ".join(p.name for p in (*chain, real))
        raise ConfigError(str(path), None, f"files name each other in a cycle through {field} ({cycle})")
    return data, path, real


def _library_controllers(source: Any, chain: tuple[Path, ...]) -> dict[str, Any]:
    """The ``[controllers]`` of a library file, with the libraries it names itself merged under it."""
    if not isinstance(source, str):
        raise ConfigError("controllers_from", source, "must be a string (a library file or shipped name)")
    lib_data, path, real = _read_in_chain(source, "controllers_from", chain)
    unknown = [k for k in lib_data if k not in LIBRARY_KEYS]
    if unknown:
        raise ConfigError(
            str(path), unknown[0],
            f"unknown top-level key in a controller library (allowed: {', '.join(LIBRARY_KEYS)}; "
            "controllers go in [controllers.NAME] tables)",
        )  # fmt: skip
    controllers = lib_data.get("controllers", {})
    if not isinstance(controllers, dict):
        raise ConfigError(str(path), controllers, "[controllers] must be a table of controller families")
    parent = lib_data.get("controllers_from")
    if parent is None:
        return controllers
    return _merge_controllers(_library_controllers(parent, (*chain, real)), controllers)


def merge_controller_library(data: Mapping[str, Any]) -> dict[str, Any]:
    """Raw scenario data with its ``controllers_from`` library merged under its own ``[controllers]``.

    A library file holds only ``[controllers.NAME]`` tables, an optional ``description`` and an optional
    ``controllers_from`` naming a library it builds on (merged under it, the nearer file winning); any other key,
    or libraries that name each other in a cycle, is a :class:`ConfigError` naming the library file.
    """
    data = dict(data)
    lib = plain(data.pop("controllers_from", None))
    if lib is not None:
        data["controllers"] = _merge_controllers(_library_controllers(lib, ()), data.get("controllers", {}))
    return data


def resolve_extends(data: Mapping[str, Any], chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Raw scenario data with the scenario it ``extends`` (a file or shipped name) merged under it.

    A variant names its base and sets only what differs, e.g. ``extends = "remus100/alos_waypoints"`` and a
    ``[sensors]`` table: tables merge key by key, the variant winning; other values, lists included, replace the
    base's. Bases may extend others; a cycle is a :class:`ConfigError` naming the file.

    Parameters
    ----------
    data : mapping
        Raw scenario data (its ``extends`` key, if any, is consumed).
    chain : tuple of Path
        Files already on the way here (cycle detection).
    """
    data = dict(data)
    source = plain(data.pop("extends", None))
    if source is None:
        return data
    if not isinstance(source, str):
        raise ConfigError("extends", source, "must be a string (a scenario file or shipped name)")
    base, _, real = _read_in_chain(source, "extends", chain)
    return _merge(resolve_extends(base, (*chain, real)), data)


def scenario_from_dict(data: Mapping[str, Any]) -> Scenario:
    """Validate raw scenario data (after merging the scenario it extends and its controller library)."""
    return Scenario(**merge_controller_library(resolve_extends(data)))


def load_scenario(source: str | Path, overrides: Mapping[str, Any] | Iterable[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file (path or shipped name such as ``"paper/speed"``).

    Parameters
    ----------
    source : str or Path
        Path, or shipped name.
    overrides : mapping, iterable of str, or None
        Dotted assignments (see :func:`apply_overrides`).

    Returns
    -------
    Scenario
    """
    data, _ = read_anchored(source)
    base = resolve_extends(data)
    _check_override_families(base, overrides)
    scenario = scenario_from_dict(apply_overrides(base, overrides))
    check_overrides_take_effect(scenario, overrides)
    return scenario


def _check_override_families(data: Mapping[str, Any], overrides: Mapping[str, Any] | Iterable[str] | None) -> None:
    """An override of ``controllers.NAME.*`` names a family of the scenario or its library, or it adds one.

    A new family is added by giving its loop a type (``controllers.NEW.speed.type = "PID"``); any other key of an
    unknown family is a misspelt name (``controllers.PIDD.speed.kp``), refused with the close matches.
    """
    items = _override_items(overrides)
    if not any(k.startswith("controllers.") for k, _ in items):
        return
    known = set(merge_controller_library(data).get("controllers", {}))
    added = {k.split(".")[1] for k, _ in items if k.startswith("controllers.") and k.endswith(".type")}
    for key, _ in items:
        parts = key.split(".")
        if len(parts) >= 3 and parts[0] == "controllers" and parts[1] not in known | added:
            raise unknown_name(f"{parts[0]}.{parts[1]}", parts[1], known, "controller")


def _override_items(overrides: Mapping[str, Any] | Iterable[str] | None) -> list[tuple[str, Any]]:
    if not overrides:
        return []
    if isinstance(overrides, str):
        overrides = [overrides]
    if isinstance(overrides, Mapping):
        return [(k, v) for k, v in overrides.items() if isinstance(k, str)]
    return [(k, plain(v)) for k, v in map(_cli_override, overrides)]


def check_overrides_take_effect(scenario: Scenario, overrides: Mapping[str, Any] | Iterable[str] | None) -> None:
    """Refuse a controller override that the scenario would silently ignore (:class:`ConfigError` on its key).

    A scenario runs only its ``loops``, and a family other than the baseline replaces the PID only in its
    ``compared_loops`` (:meth:`Scenario.autopilot`): an override of any other loop would change nothing.

    Parameters
    ----------
    scenario : Scenario
        The scenario after the overrides.
    overrides : mapping, iterable of str, or None
        The overrides as given to :func:`load_scenario`.
    """
    for key, value in _override_items(overrides):
        parts = key.split(".")
        if len(parts) < 4 or parts[0] != "controllers" or parts[2] not in LOOPS:
            continue
        family, loop = parts[1], parts[2]
        if loop not in scenario.loops:
            raise ConfigError(key, value, f"cannot take effect: {scenario.name} does not run the {loop} loop "
                              f"(loops = {scenario.loops})")  # fmt: skip
        if family != "PID" and loop not in scenario.compared_loops:
            raise ConfigError(
                key, value,
                f"cannot take effect: every family runs the baseline PID in the {loop} loop of {scenario.name} "
                f"(compared_loops = {scenario.compared_loops}); set controllers.PID.{loop}.* or add {loop!r} to "
                "compared_loops",
            )  # fmt: skip
