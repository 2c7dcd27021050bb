"""Every third-party import is provided by a dependency that ``pyproject.toml`` declares.

A package installed on the machine by hand hides a missing declaration until a new user's fresh install fails
(``cma`` did exactly that). This test walks the source with :mod:`ast`, maps each imported top-level module to the
distribution that provides it (:func:`importlib.metadata.packages_distributions`), and checks that distribution
against the declared requirements: the core ones for the package, the core plus an extra where a subpackage
documents that extra (``auvtrack.gym`` needs ``[rl]``), and the core plus ``[test]`` for the tests and benchmarks.
``.ci/run`` installs into a fresh virtual environment, so an import that is declared nowhere also fails there.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from functools import cache
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
# subpackage of auvtrack -> the extra its docstring tells users to install (the longest prefix wins)
SUBPACKAGE_EXTRAS = {"auvtrack.gym": "rl", "auvtrack.gym.sb3": "sb3", "auvtrack.fmi": "fmi"}
# the trees checked beside the package, and the extra each may use on top of the core dependencies (None: any
# extra, for the tests: a test of an optional extra skips where it is absent)
TREES = {"tests": None, "benchmarks": "test", "examples": "sb3"}


def _normalise(name: str) -> str:
    """PEP 503 name normalisation (``Stable_Baselines3`` and ``stable-baselines3`` are one distribution)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _requirement_name(requirement: str) -> tuple[str, list[str]]:
    """The distribution name of a PEP 508 requirement string, and the extras it asks for."""
    match = re.match(r"\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?", requirement)
    assert match, f"unparseable requirement {requirement!r} in pyproject.toml"
    extras = [e.strip() for e in (match.group(2) or "").split(",") if e.strip()]
    return _normalise(match.group(1)), extras


def declared(extra: str | None = None) -> set[str]:
    """Normalised distribution names the core dependencies (and ``extra``, with its self-references) provide."""
    names: set[str] = set()
    pending = list(PYPROJECT["dependencies"])
    seen_extras: set[str] = set()
    if extra is not None:
        pending += PYPROJECT["optional-dependencies"][extra]
        seen_extras.add(extra)
    while pending:
        name, extras = _requirement_name(pending.pop())
        if name == _normalise(PYPROJECT["name"]):  # "auvtrack[docs]" inside an extra: include that extra
            for e in extras:
                if e not in seen_extras:
                    seen_extras.add(e)
                    pending += PYPROJECT["optional-dependencies"][e]
        else:
            names.add(name)
    return names


def third_party_imports(path: Path, local: set[str]) -> set[str]:
    """Top-level names of the absolute imports in ``path`` that are neither stdlib, auvtrack nor ``local``."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        found.update(n.split(".")[0] for n in names)
    return {n for n in found if n not in sys.stdlib_module_names and n != "auvtrack" and n not in local}


@cache
def _installed() -> dict[str, list[str]]:
    return packages_distributions()  # scans every installed distribution: once per test session


def providers(module: str) -> set[str]:
    """Normalised distributions that install ``module``; for one not installed here, its own name (the usual case,
    e.g. ``stable_baselines3`` -> ``stable-baselines3``), so an optional package absent from this environment is
    still checked against the declarations."""
    return {_normalise(d) for d in _installed().get(module, [])} or {_normalise(module)}


def _missing(files: list[Path], allowed: set[str], local: set[str]) -> list[str]:
    problems = []
    for f in files:
        for module in sorted(third_party_imports(f, local)):
            if not providers(module) & allowed:
                problems.append(f"{f.relative_to(ROOT)}: imports {module!r} (from {sorted(providers(module))})")
    return problems


def _extra_of(path: Path) -> str | None:
    dotted = ".".join(path.relative_to(ROOT / "src").with_suffix("").parts)
    for prefix in sorted(SUBPACKAGE_EXTRAS, key=len, reverse=True):
        if dotted == prefix or dotted.startswith(prefix + "."):
            return SUBPACKAGE_EXTRAS[prefix]
    return None


def test_every_import_of_the_package_is_declared():
    files = sorted((ROOT / "src" / "auvtrack").rglob("*.py"))
    assert len(files) > 50  # the walk found the package
    problems = []
    for extra in {None, *SUBPACKAGE_EXTRAS.values()}:
        group = [f for f in files if _extra_of(f) == extra]
        problems += _missing(group, declared(extra), local=set())
    assert not problems, "undeclared third-party imports (add them to pyproject.toml):\n" + "\n".join(problems)


@pytest.mark.parametrize(("tree", "extra"), TREES.items())
def test_every_import_of_the_tests_benchmarks_and_examples_is_declared(tree, extra):
    files = sorted((ROOT / tree).rglob("*.py"))
    local = {p.stem for p in (ROOT / tree).glob("*.py")} | {p.name for p in ROOT.iterdir() if p.is_dir()}
    allowed = declared(extra) if extra else set().union(*(declared(e) for e in PYPROJECT["optional-dependencies"]))
    problems = _missing(files, allowed, local)
    assert not problems, "undeclared third-party imports (add them to pyproject.toml):\n" + "\n".join(problems)


def test_the_check_would_catch_an_undeclared_import(tmp_path):
    """The check is not vacuous: a module importing ``cma`` fails against a core without it, passes with it."""
    module = tmp_path / "tuner.py"
    module.write_text("import numpy as np\nfrom cma import CMAEvolutionStrategy\n")
    assert third_party_imports(module, set()) == {"numpy", "cma"}
    core = declared()
    assert "cma" in core
    without = core - {"cma"}
    assert not providers("cma") & without and providers("numpy") & without


def test_dependencies_of_the_extras_resolve_through_self_references():
    # test includes auvtrack[docs] and auvtrack[rl]: their packages count as declared for the tests
    assert {"mkdocs", "gymnasium", "pytest"} <= declared("test")
    assert "gymnasium" not in declared()


def _quickstart() -> list[str]:
    """The README's Quickstart commands (the first bash block)."""
    block = re.search(r"## Quickstart.*?```bash\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert block, "README.md has no Quickstart bash block"
    return [line for line in block.group(1).splitlines() if line.strip()]


def test_quickstart_is_two_commands_that_make_their_own_virtual_environment():
    install_run, install_test = _quickstart()
    for command in (install_run, install_test):
        assert command.startswith("python3 -m venv .venv && .venv/bin/python -m pip install -e ")
    assert install_run.endswith(".venv/bin/auvtrack reproduce")


def test_ci_runs_the_readme_test_command_in_a_fresh_virtual_environment():
    """``.ci/run`` creates its venv in a new temporary folder and then runs the README's install and test command."""
    script = (ROOT / ".ci" / "run").read_text()
    assert 'venv="$work/venv"' in script and 'work="$(mktemp -d)"' in script and 'python3 -m venv "$venv"' in script
    install_run, install_test = _quickstart()
    install, test = install_test.removeprefix("python3 -m venv .venv && ").split(" && ")
    ci_lines = [line.replace("-q -e", "-e") for line in script.splitlines() if line.startswith('"$venv/bin/')]
    ci_lines = [line.replace('"$venv/bin/', ".venv/bin/").replace('"', "", 1) for line in ci_lines]
    assert ci_lines[:2] == [install, test]
    # and the first command's run, in the same environment (its install `-e .` is inside `-e ".[test]"`)
    assert ci_lines[2].startswith(install_run.split(" && ")[-1] + " ")
