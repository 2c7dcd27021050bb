"""Every module imports on its own, first, in a fresh interpreter (no import cycles hidden by import order)."""

import pkgutil
import subprocess
import sys

import pytest

import auvtrack

MODULES = sorted(m.name for m in pkgutil.walk_packages(auvtrack.__path__, "auvtrack."))


def test_there_are_modules_to_check():
    assert "auvtrack.sim.runner" in MODULES and "auvtrack.scenarios.loader" in MODULES


@pytest.mark.parametrize("module", MODULES)
def test_module_imports_first(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
