"""The main job end to end, as the README's first command runs it: every experiment, figure and file."""

import json
import subprocess
import sys

import pandas as pd

from auvtrack.scenarios.loader import PAPER_EXPERIMENTS, load_scenario


def test_reproduce_writes_every_figure_run_and_the_summary(tmp_path):
    out = tmp_path / "rep"
    proc = subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "reproduce", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figures == sorted(
        [f"{n}.png" for n in PAPER_EXPERIMENTS]
        + [
            "membership_functions.png",
            "control_surfaces.png",
            "surge_time_constant.png",
            "pareto.png",
            "performance_profiles.png",
        ]
    )
    assert all((out / "figures" / f).stat().st_size > 20_000 for f in figures)  # drawn, not empty canvases
    summary = json.loads((out / "summary.json").read_text())
    assert [e["name"] for e in summary["experiments"]] == list(PAPER_EXPERIMENTS)
    for exp in summary["experiments"]:
        sc = load_scenario(f"paper/{exp['name']}")
        assert list(exp["controllers"]) == sc.compare
        for name in sc.compare:
            df = pd.read_parquet(out / "runs" / f"{exp['name']}_{name}.parquet")
            assert len(df) == sc.simulation.n_steps and df["t"].iloc[-1] > 0.99 * sc.simulation.duration - 0.1
    # the printed table names every experiment and the paper's figures beside ours
    for name in PAPER_EXPERIMENTS:
        assert name in proc.stdout
    assert "0.375" in proc.stdout and "0.189" in proc.stdout
