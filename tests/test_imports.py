"""Every module imports on its own, first, in a fresh interpreter (no import cycles hidden by import order), and
no module imports a higher layer (GUIDE.md, Architecture), checked from the source with ``ast``."""

import ast
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import auvtrack

MODULES = sorted(m.name for m in pkgutil.walk_packages(auvtrack.__path__, "auvtrack."))


def test_there_are_modules_to_check():
    assert "auvtrack.sim.runner" in MODULES and "auvtrack.scenarios.loader" in MODULES


@pytest.mark.parametrize("module", MODULES)
def test_module_imports_first(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr


# Layers of GUIDE.md ("Architecture"), lowest first: a module may import its own layer and the ones below, never a
# higher one. Keys are the first name below ``auvtrack`` (a subpackage or a top-level module; "" is
# ``auvtrack/__init__.py``). A module missing here fails the test: place it when you add it.
LAYERS = {
    # 0: leaves every layer may use
    "_version": 0, "errors": 0, "io": 0, "config": 0, "stats": 0, "integrals": 0, "figures": 0, "layout": 0,
    "report_html": 0, "compile_notice": 0, "verbosity": 0, "verdicts": 0, "suite_stats": 0,
    # 1: the vehicle, fuzzy inference, guidance laws and references, disturbances (each with its config)
    "model": 1, "fuzzy": 1, "guidance": 1, "disturbance": 1,
    # 2: controller specs and laws, certificates and the gate; sensors and the navigation filter
    "control": 2, "navigation": 2,
    # 3: the closed-loop kernel, batch runner, Result, a scenario turned into runs; metrics of a Result and the
    # failure definition over its summary
    "sim": 3, "metrics": 3, "failures": 3,
    # 4: scenario files, campaigns, experiments and what compares or tunes over them
    "scenarios": 4, "campaign": 4, "experiments": 4, "comparison": 4, "sensitivity": 4, "tuning": 4, "export": 4,
    "fmi": 4, "tuning_replicates": 4, "stress": 4, "suite_report": 4,
    # the Gymnasium environment: a scenario with a policy in some of its loops
    "gym": 4,
    # 5: figures
    "plots": 5,
    # 6: the command line and the top-level API (auvtrack.simulate)
    "cli": 6, "cli_campaign": 6, "cli_fmu": 6, "cli_tables": 6, "cli_usage": 6, "api": 6, "": 6,
}  # fmt: skip

# Run-time imports of a higher layer that are allowed, each with its reason: (module, imported module) -> why.
LAYER_EXCEPTIONS = {
    ("auvtrack.sim", "auvtrack.api"): "auvtrack.sim.simulate/simulate_all were public before simulate moved up to "
    "auvtrack.api (it reads scenario files); the lazy module __getattr__ keeps the old names working",
}

SRC = Path(auvtrack.__file__).parent


def _module_name(path: Path, src: Path) -> str:
    parts = ("auvtrack", *path.relative_to(src).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _run_time_imports(tree: ast.AST, module: str, is_package: bool):
    """(line, imported module) of every import that runs: module level, function-local, or importlib.import_module
    of a literal name; the bodies of ``if TYPE_CHECKING:`` are skipped."""
    package = module if is_package else module.rpartition(".")[0]

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.orelse:
                    yield from visit_one(stmt)
            else:
                yield from visit_one(child)

    def visit_one(node):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against this module's package
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([base] if base else [])])
            for alias in node.names:  # `from auvtrack import metrics` imports auvtrack.metrics
                yield node.lineno, f"{base}.{alias.name}" if base == "auvtrack" else base
        elif (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Attribute)
            and node.func.attr == "import_module"
            and node.args
            and isinstance(node.args[0], ast.Constant)
            and isinstance(node.args[0].value, str)
        ):
            yield node.lineno, node.args[0].value
        yield from visit(node)

    yield from visit(tree)


def _layer_key(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_violations(src: Path = SRC) -> list[str]:
    """Every run-time import of a higher layer under ``src`` (not listed in LAYER_EXCEPTIONS), as text."""
    found = []
    for path in sorted(src.rglob("*.py")):
        module = _module_name(path, src)
        own = _layer_key(module)
        assert own in LAYERS, f"{module}: place {own!r} in a layer of LAYERS"
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for line, target in sorted(set(_run_time_imports(tree, module, path.name == "__init__.py"))):
            if target != "auvtrack" and not target.startswith("auvtrack."):
                continue
            other = _layer_key(target)
            assert other in LAYERS, f"{module}:{line} imports {target}: place {other!r} in a layer of LAYERS"
            if LAYERS[other] > LAYERS[own] and (module, target) not in LAYER_EXCEPTIONS:
                found.append(f"{module}:{line} (layer {LAYERS[own]}) imports {target} (layer {LAYERS[other]})")
    return found


def test_layers_import_downwards_only():
    violations = layer_violations()
    assert not violations, "imports of a higher layer (GUIDE.md, Architecture):\n" + "\n".join(violations)


def test_layer_check_sees_every_kind_of_import(tmp_path):
    # a small package: each kind of upward import is found, a TYPE_CHECKING one is not
    (tmp_path / "sim").mkdir()
    (tmp_path / "sim" / "__init__.py").write_text("")
    (tmp_path / "sim" / "a.py").write_text(
        "from typing import TYPE_CHECKING\n"
        "import importlib\n"
        "from auvtrack.scenarios.schema import Scenario\n"
        "import auvtrack.plots\n"
        "from auvtrack import cli\n"
        "from ..experiments import run\n"
        "from . import b\n"
        "if TYPE_CHECKING:\n"
        "    from auvtrack.campaign import spec\n"
        "def f():\n"
        "    from auvtrack.tuning import tune\n"
        "    return importlib.import_module('auvtrack.comparison')\n"
    )
    (tmp_path / "model.py").write_text("from auvtrack.errors import ConfigError\nfrom auvtrack.control import spec\n")
    found = {v.split(" imports ")[1].split(" ")[0] for v in layer_violations(tmp_path)}
    assert found == {
        "auvtrack.scenarios.schema", "auvtrack.plots", "auvtrack.cli", "auvtrack.experiments", "auvtrack.tuning",
        "auvtrack.comparison", "auvtrack.control",
    }  # fmt: skip
