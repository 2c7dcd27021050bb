"""Bad input on the command line, by kind: one line naming the field and the value, exit 2, nothing written, bounded.

Each case failed on the code before issue 22: it ran without bound, wrote output before failing, was silently
accepted or replaced, blamed the wrong field, or printed a multi-line usage panel.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvtrack.errors import ConfigError
from auvtrack.guidance.paths import MAX_TABLE_POINTS
from auvtrack.guidance.paths import Path as PathSpec
from auvtrack.scenarios import load_scenario
from auvtrack.sim.limits import MAX_DRAWS


def _one_line_error(code: int, out: str, err: str) -> str:
    """The single error line of a refused command (and nothing else on stderr, no traceback)."""
    assert code == 2, (code, out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err + out
    return lines[0]


def _nothing_written(cwd: Path) -> None:
    assert list(cwd.iterdir()) == [], sorted(p.name for p in cwd.rglob("*"))


# ---------------------------------------------------------------------------------------- unbounded work
@pytest.mark.parametrize(
    "args",
    [
        ["run", "paper/speed", "--draws", "1000000000"],
        ["reproduce", "--only", "speed", "--draws", "1000000000"],
        ["sensitivity", "--only", "speed", "--draws", "1000000000"],
        ["run", "paper/speed", "--draws", str(MAX_DRAWS + 1)],
    ],
)
def test_a_huge_number_of_draws_is_refused_up_front(cli, args):
    line = _one_line_error(*cli(*args))
    assert "--draws" in line and args[-1] in line and "auvtrack campaign" in line
    _nothing_written(cli.cwd)


def test_draws_within_the_bound_but_over_the_memory_limit_are_refused_with_the_estimate(cli):
    # 9000 draws of the comprehensive experiment sample 9000 references of 20,000 steps: about 12 GiB
    line = _one_line_error(*cli("run", "paper/comprehensive", "--draws", "9000"))
    assert "--draws" in line and "9000" in line and "GiB" in line and "AUVTRACK_MAX_MEMORY_GB" in line
    _nothing_written(cli.cwd)


def test_the_memory_limit_of_the_draws_follows_the_environment(cli, monkeypatch):
    # 50 MiB: the nominal runs fit (about 30 MiB recorded), 200 draws' references (about 0.25 GiB) do not
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", "0.05")
    line = _one_line_error(*cli("run", "paper/speed", "--draws", "200", "--no-figure"))
    assert "--draws" in line and "200" in line and "limit of 0.05 GiB" in line


@pytest.mark.parametrize(("field", "value"), [("radius", 1e-6), ("radius", 0.5), ("wavelength", 1e-3)])
def test_a_path_finer_than_a_metre_is_refused_when_read(field, value):
    kind = "lemniscate" if field == "radius" else "sinusoid"
    with pytest.raises(ConfigError) as info:
        load_scenario("paper/horizontal", {"reference.path.kind": kind, f"reference.path.{field}": value})
    assert f"reference.path.{field}" in str(info.value) and repr(value) in str(info.value)


def test_the_arc_length_table_is_bounded_for_a_long_run_on_a_small_path():
    path = PathSpec(kind="lemniscate", radius=1.0)
    x, _, _ = path.at_arc_length(np.array([0.0, 100.0]))  # a short span is fine
    assert np.all(np.isfinite(x))
    span = MAX_TABLE_POINTS  # 50 points per 0.5 m of the parameter: 100 per metre, over the cap
    with pytest.raises(ConfigError) as info:
        path.at_arc_length(np.array([float(span)]))
    msg = str(info.value)
    assert msg.startswith("simulation.duration / reference.path.speed:") and "arc-length table" in msg
    assert "reference.path.radius" in msg  # the lemniscate's scale is the other knob


def test_an_oversized_scenario_file_is_refused_without_reading_it(cli, tmp_path):
    big = tmp_path / "big.toml"
    with big.open("wb") as f:  # sparse: 17 MiB on paper, nothing on disk
        f.truncate(17 * 2**20)
    line = _one_line_error(*cli("run", big))
    assert "scenario" in line and "16 MiB" in line and "big.toml" in line


# ---------------------------------------------------------------------------------------- output left behind
@pytest.mark.parametrize("bad", ["dir", "below_a_file", "too_long"])
def test_sensitivity_checks_its_json_path_before_any_work(cli, tmp_path, bad):
    blocker = tmp_path / "blocker"
    blocker.write_text("a file")
    json_file = {"dir": tmp_path, "below_a_file": blocker / "x.json", "too_long": tmp_path / ("x" * 300 + ".json")}
    line = _one_line_error(*cli("sensitivity", "--only", "speed", "--draws", "2", "--json", json_file[bad]))
    assert "--json" in line
    _nothing_written(cli.cwd)  # out/sensitivity was not made


def test_an_out_directory_whose_name_is_too_long_is_named_before_any_work(cli):
    line = _one_line_error(*cli("run", "paper/speed", "--out", "x" * 300, "--draws", "0"))
    assert "--out" in line and "255" in line
    _nothing_written(cli.cwd)


# ---------------------------------------------------------------------------------------- silently accepted
@pytest.mark.parametrize(
    ("args", "option", "shown"),
    [
        (["--speed", "0"], "--speed", "0.0"),  # was certified at 1 m/s instead
        (["--speed", "nan"], "--speed", "nan"),
        (["--speed", "-1.5"], "--speed", "-1.5"),
        (["--ms-max", "nan"], "--ms-max", "nan"),  # was printed as "limit nan"
        (["--ms-max", "inf"], "--ms-max", "inf"),
        (["--ms-max", "0.9"], "--ms-max", "0.9"),  # |S| -> 1 at high frequency: no loop has Ms < 1
        (["--tf", "-0.5"], "--tf", "-0.5"),  # was accepted and ignored without --continuous
        (["--tf", "0.1"], "--tf", "0.1"),
        (["--heave"], "--heave", "True"),
        (["--no-heave"], "--heave", "False"),
        (["--continuous", "--tf", "-1"], "--tf", "-1.0"),
        (["--continuous", "--tf", "inf"], "--tf", "inf"),
    ],
)
def test_certify_refuses_options_that_are_invalid_or_cannot_take_effect(cli, args, option, shown):
    line = _one_line_error(*cli("certify", "paper/speed", "-c", "PID", *args))
    assert option in line and shown in line


def test_certify_takes_a_valid_speed_and_the_continuous_options_together(cli):
    code, out, err = cli("certify", "paper/speed", "-c", "PID", "--speed", "1.5", "--continuous", "--tf", "0.05")
    assert code == 0, err
    assert "U0 = 1.5 m/s" in out


def _campaign(tmp_path: Path, table: str, key: str) -> Path:
    f = tmp_path / "c.toml"
    f.write_text(
        'name = "c"\nscenario = "paper/speed"\ncontrollers = ["PID"]\nruns = 4\nseed = 1\n'
        f'[vary.{table}]\n{key} = {{ dist = "uniform", lo = 1.0, hi = 2.0 }}\n'
    )
    return f


@pytest.mark.parametrize("key", ["phi_deg", "p"])
def test_a_campaign_varying_an_initial_state_the_vehicle_lacks_is_refused_up_front(cli, tmp_path, key):
    line = _one_line_error(*cli("campaign", _campaign(tmp_path, "initial", key), "--out", cli.cwd / "c"))
    assert f"vary.initial.{key}" in line and "paper5dof" in line
    _nothing_written(cli.cwd)


def test_a_campaign_varying_a_state_the_vehicle_has_is_planned(tmp_path):
    from auvtrack.campaign.plan import build_plan
    from auvtrack.campaign.spec import load_campaign

    plan = build_plan(load_campaign(_campaign(tmp_path, "initial", "theta_deg")))
    assert plan.campaign.vary.initial.keys() == {"theta_deg"}


@pytest.mark.parametrize(
    ("override", "why"),
    [
        ("controllers.FLC.pitch.type=off", "compared_loops"),  # FLC runs the PID's pitch loop in paper/depth
        ("controllers.FAPID.pitch.type=off", "compared_loops"),
        ("controllers.PID.roll.kp=1.0", None),  # not a loop at all: validation names it
    ],
)
def test_an_override_of_a_loop_that_is_not_compared_is_an_error(override, why):
    with pytest.raises(ConfigError) as info:
        load_scenario("paper/depth", [override])
    key = override.split("=")[0]
    assert key.rsplit(".", 1)[0] in str(info.value)
    if why:
        assert why in str(info.value) and "cannot take effect" in str(info.value)


def test_an_override_of_a_loop_the_scenario_does_not_run_is_an_error(cli):
    line = _one_line_error(*cli("run", "paper/speed", "--set", "controllers.PID.heading.kp=1", "--draws", "0"))
    assert "controllers.PID.heading.kp" in line and "does not run the heading loop" in line
    _nothing_written(cli.cwd)


def test_the_same_override_takes_effect_once_its_loop_is_compared():
    sc = load_scenario("paper/comprehensive", ['compared_loops=["heading", "pitch"]', "controllers.FLC.pitch.type=off"])
    assert sc.autopilot("FLC").pitch.type == "off"
    assert sc.autopilot("PID").pitch.type == "PID"


# ---------------------------------------------------------------------------------------- the right culprit
def test_a_misspelt_preset_is_blamed_not_the_actuators(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(
        'name = "s"\ncontrollers_from = "remus100/controllers"\n[vehicle]\npreset = "REMUS100"\n'
        "[actuators]\nrpm_max = 1500.0\n"
    )
    with pytest.raises(ConfigError) as info:
        load_scenario(f)
    msg = str(info.value)
    assert msg.startswith("vehicle.preset:") and "'REMUS100'" in msg and "did you mean 'remus100'" in msg
    assert "rpm_max" not in msg


@pytest.mark.skipif(not Path("/proc/self/mem").exists(), reason="needs Linux's /proc/self/mem (reads fail with EIO)")
def test_an_unreadable_extends_names_the_field_and_the_file(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('extends = "/proc/self/mem"\n')
    with pytest.raises(ConfigError) as info:
        load_scenario(f)
    assert str(info.value).startswith("extends: cannot be read") and "/proc/self/mem" in str(info.value)


@pytest.mark.parametrize("where", ["override", "file"])
def test_an_unknown_controller_type_names_its_full_path(tmp_path, where):
    if where == "override":
        source, overrides = "paper/speed", ["controllers.PID.speed.type=pidd"]
    else:
        source, overrides = tmp_path / "s.toml", None
        source.write_text('extends = "paper/speed"\n[controllers.PID.speed]\ntype = "pidd"\n')
    with pytest.raises(ConfigError) as info:
        load_scenario(source, overrides)
    assert str(info.value).startswith("controllers.PID.speed.type: must be one of") and "'pidd'" in str(info.value)


@pytest.mark.parametrize(("override", "field"), [("vehicle.z_g=-5", "vehicle.z_g"), ("vehicle.m=-1", "vehicle.m")])
def test_a_vehicle_field_is_named_once(override, field):
    with pytest.raises(ConfigError) as info:
        load_scenario("remus100/depth_heading", [override])
    assert str(info.value).startswith(f"{field}:") and "vehicle.vehicle" not in str(info.value)


def test_a_misspelt_scenario_name_suggests_the_close_ones(cli):
    line = _one_line_error(*cli("run", "paper/sped"))
    assert "did you mean 'paper/speed'" in line and len(line) < 200


# ---------------------------------------------------------------------------------------- option errors
@pytest.mark.parametrize(
    ("args", "named", "shown"),
    [
        (["run", "paper/speed", "--draws", "many"], "--draws", "'many'"),
        (["run", "paper/speed", "--draws=many"], "--draws", "'many'"),
        (["certify", "--ms-max", "big"], "--ms-max", "'big'"),
        (["export-c", "paper/speed", "--out", "x"], "--controller", "missing"),
        (["run"], "SCENARIO", "missing"),
        (["run", "paper/speed", "--drawz", "3"], "--drawz", "--draws"),
        (["bogus"], "bogus", "auvtrack --help"),
    ],
)
def test_a_usage_error_is_one_line_naming_the_option_and_the_value(cli, args, named, shown):
    line = _one_line_error(*cli(*args))
    assert named in line and shown in line and "╭" not in line


def test_a_gym_env_of_an_enormous_duration_is_refused_before_allocating():
    pytest.importorskip("gymnasium")
    from auvtrack.gym import make

    with pytest.raises(ConfigError) as info:  # was a numpy MemoryError for 745 GiB of references
        make("paper/speed", controlled="speed", overrides={"simulation.duration": 1e9})
    assert "simulation.duration" in str(info.value) and "GiB" in str(info.value)


def test_a_misspelt_controller_in_an_override_is_named_with_a_suggestion():
    with pytest.raises(ConfigError) as info:  # was "controllers.PIDD.speed.kp: not a field of a type = 'off' loop"
        load_scenario("paper/speed", ["controllers.PIDD.speed.kp=1"])
    assert str(info.value).startswith("controllers.PIDD: unknown controller; did you mean 'PID'")


def test_an_override_may_still_add_a_family_by_giving_its_loop_a_type():
    sc = load_scenario(
        "paper/speed",
        ["controllers.PID2.speed.type=PID", "controllers.PID2.speed.kp=100", "controllers.PID2.speed.ki=10"],
    )
    assert sc.controllers["PID2"].speed.kp == 100.0


def test_heave_cannot_take_effect_without_a_depth_loop(cli):
    line = _one_line_error(*cli("certify", "paper/horizontal", "-c", "PID", "--heave", "--continuous"))
    assert "--heave" in line and "no depth loop" in line


@pytest.mark.parametrize("command", [["export-c", "paper/speed", "-c", "PIDD"], ["run", "paper/speed", "-c", "PIDD"]])
def test_every_command_suggests_the_controller_meant(cli, command):
    line = _one_line_error(*cli(*command, "--out", cli.cwd / "o"))
    assert "did you mean 'PID'" in line
    _nothing_written(cli.cwd)


def test_a_directory_given_as_a_scenario_is_named_as_one(cli, tmp_path):
    line = _one_line_error(*cli("run", tmp_path))
    assert "is a directory" in line and str(tmp_path) in line


def test_an_unknown_name_far_from_every_shipped_one_points_to_the_list(cli):
    line = _one_line_error(*cli("run", "zzzz"))
    assert "auvtrack list" in line and len(line) < 160
