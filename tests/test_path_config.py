"""Bad input to a path of the library: one clear message naming the field, and exit code 2 from the CLI."""

from __future__ import annotations

import subprocess
import sys

import pytest

from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import load_scenario


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("reference.path.radius=-5", "reference.path.radius"),
        ("reference.path.radius=nan", "reference.path.radius"),
        ("reference.path.legs=0", "reference.path.legs"),
        ("reference.path.length=0", "reference.path.length"),
        ("reference.path.turn=left", "reference.path.turn"),
        ("reference.path.grade=0.1", "reference.path.grade"),  # a lawnmower has no grade
        ("reference.path.kind=spiral", "reference.path.kind"),
        ("reference.path.heading_deg=400", "reference.path.heading_deg"),
    ],
)
def test_bad_path_fields_are_named(override, field):
    with pytest.raises(ConfigError) as exc:
        load_scenario("remus100/lawnmower", [override])
    assert exc.value.field == field


def test_graph_paths_run_along_north():
    with pytest.raises(ConfigError) as exc:
        load_scenario("paper/horizontal", ["reference.path.heading_deg=30"])
    assert exc.value.field == "reference.path.heading_deg"


def test_cli_bad_path_exits_2_with_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "run", "remus100/helix", "--set", "reference.path.radius=-1",
         "--out", str(tmp_path / "out")],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "reference.path.radius" in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()
