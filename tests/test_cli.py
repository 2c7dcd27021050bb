"""The ``auvtrack`` command: reproduce (JSON summary, --only), run (user files, overrides, formats), bad input.

Most tests call the real console entry point :func:`auvtrack.cli.main` in-process (with ``sys.argv`` set), since it
is ``main`` that turns a user's mistake into exit code 2; one test runs it as a subprocess.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from auvtrack.scenarios.loader import load_scenario
from auvtrack.stress import STRESS_SET

SHIPPED = Path(str(resources.files("auvtrack.scenarios").joinpath("paper", "horizontal.toml")))


def _files(path: Path) -> list[str]:
    return sorted(str(p.relative_to(path)) for p in path.rglob("*") if p.is_file()) if path.exists() else []


# --- reproduce ----------------------------------------------------------------------------------------------------


def test_reproduce_json_summary_matches_its_schema(cli, tmp_path):
    out = tmp_path / "out"
    js = tmp_path / "s.json"
    code, stdout, err = cli(
        "reproduce", "--only", "speed", "--only", "depth", "--out", out, "--json", js, "--no-figures"
    )
    assert code == 0, err
    summary = json.loads(js.read_text())
    assert json.loads((out / "summary.json").read_text()) == summary
    assert set(summary) == {"version", "config", "experiments", "suite", "stress"}
    assert summary["suite"]["tasks"] == ["speed", "depth"] and summary["suite"]["reference"] == "PID"
    stress_bases = {c.name for c in STRESS_SET if c.base in ("paper/speed", "paper/depth")}
    assert {r["case"] for r in summary["stress"]} == stress_bases  # --only limits the stress set too
    assert isinstance(summary["version"], str) and summary["version"]
    assert [e["name"] for e in summary["experiments"]] == ["speed", "depth"]
    for exp in summary["experiments"]:
        sc = load_scenario(f"paper/{exp['name']}")
        assert list(exp["controllers"]) == sc.compare
        assert exp["paper"] == sc.paper_nrmse and all(isinstance(v, float) for v in exp["paper"].values())
        for name, row in exp["controllers"].items():
            assert isinstance(row["rmse"], float) and row["rmse"] > 0, name
            if name not in sc.paper_nrmse:  # PIDpaper, DFFL: beside the paper's three, outside their normalisation
                assert row["nrmse"] is None
            else:
                assert isinstance(row["nrmse"], float) and 0 < row["nrmse"] < 1, name
            assert row["tau63"] is None or isinstance(row["tau63"], float)
            assert isinstance(row["tau63"], float) and row["tau63"] > 0  # both are step experiments
            assert row["diverged"] is False
        three = [r["nrmse"] for n, r in exp["controllers"].items() if n in sc.paper_nrmse]
        assert math.fsum(three) == pytest.approx(1.0, abs=1e-12)
        # intervals over the seeded draws, and a verdict for every pair
        draws = exp["draws"]
        n = len(sc.compare)
        assert set(draws["controllers"]) == set(sc.compare) and len(draws["pairs"]) == n * (n - 1) // 2
        assert all(p["verdict"] for p in draws["pairs"])
        # the RMSE is that of the run written beside it, recomputed from the file
        channel = {"speed": ("u_ref", "u"), "depth": ("z_ref", "z")}[exp["name"]]
        for name, row in exp["controllers"].items():
            df = pd.read_parquet(out / "runs" / f"{exp['name']}_{name}.parquet")
            e = df[channel[0]].to_numpy() - df[channel[1]].to_numpy()
            assert row["rmse"] == pytest.approx(math.sqrt(float(np.mean(e**2))), rel=1e-12)
    assert "speed" in stdout and "depth" in stdout  # the table is printed
    assert not (out / "figures").exists()


def test_reproduce_only_runs_what_it_names(cli, tmp_path):
    out = tmp_path / "out"
    code, _, err = cli("reproduce", "--only", "horizontal", "--out", out, "--no-figures")
    assert code == 0, err
    runs = sorted(f"runs/horizontal_{name}.parquet" for name in load_scenario("paper/horizontal").compare)
    assert _files(out) == ["report.html", *runs, "summary.json"]
    summary = json.loads((out / "summary.json").read_text())
    assert [e["name"] for e in summary["experiments"]] == ["horizontal"]
    assert _files(cli.cwd) == []


def test_reproduce_only_bogus_exits_2_and_writes_nothing(cli, tmp_path):
    out = tmp_path / "out"
    js = tmp_path / "s.json"
    code, stdout, err = cli("reproduce", "--only", "speed", "--only", "bogus", "--out", out, "--json", js)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "'bogus'" in lines[0] and "--only" in lines[0]
    assert "Traceback" not in err + stdout
    assert not out.exists() and not js.exists() and _files(cli.cwd) == []


def test_reproduce_bad_format_exits_2(cli, tmp_path):
    code, _, err = cli("reproduce", "--only", "speed", "--out", tmp_path / "out", "--format", "xlsx")
    assert code == 2 and "xlsx" in err and not (tmp_path / "out").exists()


# --- run: the user's own files ------------------------------------------------------------------------------------


def _user_copy(tmp_path: Path, old: str, new: str, name: str = "mine") -> Path:
    text = SHIPPED.read_text()
    assert old in text
    text = text.replace(old, new).replace('name = "horizontal"', f'name = "{name}"')
    path = tmp_path / "in" / f"{name}.toml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text)
    return path


def test_run_a_users_copy_of_a_shipped_scenario(cli, tmp_path):
    src = _user_copy(tmp_path, "duration = 300.0", "duration = 40.0")
    out = tmp_path / "out"
    code, _stdout, err = cli("run", src, "--out", out)
    assert code == 0, err
    compare = load_scenario(src).compare
    assert _files(out) == ["mine.png", *sorted(f"mine_{n}.parquet" for n in compare), "mine_summary.json"]
    df = pd.read_parquet(out / "mine_PID.parquet")
    assert len(df) == 4000 and df["t"].iloc[-1] == pytest.approx(39.99)  # 40 s at 100 Hz: the changed value
    summary = json.loads((out / "mine_summary.json").read_text())
    assert summary["name"] == "mine" and list(summary["controllers"]) == ["PIDpaper", "PID", "FLC", "FAPID", "DFFL"]
    assert (out / "mine.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert _files(cli.cwd) == []


def test_run_set_overrides_and_controller_choice(cli, tmp_path):
    src = _user_copy(tmp_path, "amplitude = 10.0", "amplitude = 4.0")
    out = tmp_path / "out"
    code, _, err = cli("run", src, "--out", out, "--no-figure", "--set", "simulation.duration=20",
                       "--set", "initial.y=-2.5", "-c", "PID")  # fmt: skip
    assert code == 0, err
    assert _files(out) == ["mine_PID.parquet", "mine_summary.json"]
    df = pd.read_parquet(out / "mine_PID.parquet")
    assert len(df) == 2000 and df["y"].iloc[0] == -2.5
    # the edited path amplitude is the one simulated: the reference point follows 4 sin(...)
    x_ref = df["x_ref"].to_numpy()
    np.testing.assert_allclose(df["y_ref"], 4.0 * np.sin(2 * np.pi * (x_ref - 10.0) / 150.0), atol=1e-12)


def test_run_csv_reads_back(cli, tmp_path):
    out = tmp_path / "out"
    code, _, err = cli("run", "paper/speed", "--out", out, "--format", "csv", "--no-figure",
                       "--set", "simulation.duration=10", "--set", "initial.u=0", "-c", "FAPID")  # fmt: skip
    assert code == 0, err
    assert _files(out) == ["speed_FAPID.csv", "speed_summary.json"]
    path = out / "speed_FAPID.csv"
    assert path.read_text().startswith("# auvtrack ")
    df = pd.read_csv(path, comment="#")
    import auvtrack

    r = auvtrack.simulate("paper/speed", "FAPID", overrides={"simulation.duration": 10, "initial.u": 0})
    assert np.ptp(r["u"]) > 0.5  # from rest to 1 m/s: a real transient is written and read back
    assert list(df.columns) == ["t", *r.names]
    assert np.array_equal(df["t"].to_numpy(), r.time)
    for name in ("u", "tau_u", "kp_speed", "e_speed"):
        assert np.array_equal(df[name].to_numpy(), r[name]), name  # full precision round trip


def test_run_unknown_controller_option_exits_2(cli, tmp_path):
    code, _, err = cli("run", "paper/speed", "--out", tmp_path / "out", "-c", "LQR")
    assert code == 2 and "'LQR'" in err and _files(tmp_path / "out") == []


# --- run: bad scenario files --------------------------------------------------------------------------------------

BAD_FILES = {
    # case: (transform of the shipped text, extra --set, words the message must contain)
    "unknown key": (
        lambda s: s.replace("[simulation]", "[simulation]\nstep_size = 3"),
        [],
        ["simulation.step_size", "unknown key", "3"],
    ),
    "unknown top-level key": (lambda s: "bogus_key = 1\n" + s, [], ["bogus_key", "unknown key"]),
    "wrong type": (lambda s: s.replace("duration = 300.0", 'duration = "long"'), [], ["simulation.duration", "'long'"]),
    "missing value": (
        lambda s: s + '\n[reference.depth]\nkind = "steps"\ntimes = [0.0, 50.0]\n',
        [],
        ["reference.depth", "values"],
    ),
    "negative mass": (lambda s: s + "\n[vehicle]\nm = -10.0\n", [], ["vehicle.m", "-10"]),
    "negative duration": (
        lambda s: s.replace("duration = 300.0", "duration = -5.0"),
        [],
        ["simulation.duration", "-5"],
    ),
    "zero wavelength": (
        lambda s: s.replace("wavelength = 150.0", "wavelength = 0.0"),
        [],
        ["reference.path.wavelength", "0"],
    ),
    "malformed TOML": (lambda s: s.replace("[simulation]", "[simulation"), [], ["not valid TOML", "bad.toml"]),
    "unknown controller in compare": (
        lambda s: s.replace('compare = ["PIDpaper", "PID", "FLC", "FAPID", "DFFL"]', 'compare = ["PID", "NOPE"]'),
        [],
        ["compare", "'NOPE'"],
    ),
    "unstable gains": (lambda s: s, ["controllers.PID.heading.ki=500"], ["controllers.PID.heading", "500", "stable"]),
    "negative override": (lambda s: s, ["actuators.tau_r_max=-1"], ["actuators.tau_r_max", "-1"]),
}


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_scenario_file_exits_2_with_one_clear_line(cli, tmp_path, case):
    transform, sets, words = BAD_FILES[case]
    src = tmp_path / "in" / "bad.toml"
    src.parent.mkdir()
    text = transform(SHIPPED.read_text())
    src.write_text(text)
    out = tmp_path / "out"
    args = ["run", src, "--out", out]
    for s in sets:
        args += ["--set", s]
    code, stdout, err = cli(*args)
    assert code == 2, (stdout, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in err + stdout
    assert _files(out) == [] and _files(cli.cwd) == []


def test_missing_value_names_exactly_the_profile(cli, tmp_path):
    src = tmp_path / "bad.toml"
    src.write_text(SHIPPED.read_text() + '\n[reference.depth]\nkind = "steps"\ntimes = [0.0, 50.0]\n')
    code, _, err = cli("run", src, "--out", tmp_path / "out")
    assert code == 2
    assert err.startswith("error: reference.depth.values: ")


def test_missing_file_exits_2(cli, tmp_path):
    code, _, err = cli("run", tmp_path / "nope.toml", "--out", tmp_path / "out")
    assert code == 2 and "nope.toml" in err and "Traceback" not in err


def test_console_entry_point_exit_code_and_stderr(tmp_path):
    """The real process: exit code 2, one line on stderr, nothing written."""
    bad = tmp_path / "bad.toml"
    bad.write_text(SHIPPED.read_text().replace("duration = 300.0", "duration = -5.0"))
    proc = subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "run", str(bad), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: simulation.duration: Input should be greater than 0 (got -5.0)"]
    assert not (tmp_path / "out").exists()


def test_top_level_help_lists_one_summary_per_command(cli):
    code, stdout, _ = cli("--help")
    assert code == 0
    for command in ("reproduce", "run", "certify", "tune", "campaign", "list", "sensitivity"):
        assert command in stdout
    assert "Parameters" not in stdout and "----------" not in stdout  # numpydoc sections stay out of the listing


def test_campaign_help_names_every_shipped_campaign():
    import typing

    from auvtrack.campaign import shipped_campaigns
    from auvtrack.cli_campaign import campaign_command

    hint = typing.get_type_hints(campaign_command, include_extras=True)["target"]
    text = " ".join(getattr(m, "help", "") or "" for m in hint.__metadata__)
    for name in shipped_campaigns():
        assert name in text, name
