"""Issue 15: nothing a careless user types crashes the command, escapes ``--out``, or is silently merged.

Each section is one KIND of malformed input. Every case goes through the real console entry point
(:func:`auvtrack.cli.main`, in-process, in an empty working directory) and checks the exit code, that the one
message on stderr names the culprit, that no traceback is printed, and that nothing is written where it should not.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import pytest

from auvtrack.cli import main
from auvtrack.scenarios.loader import load_scenario

PAPER = Path(str(resources.files("auvtrack.scenarios").joinpath("paper")))


@pytest.fixture
def cli(monkeypatch, capsys, tmp_path):
    """Run ``auvtrack ARGS`` in-process in an empty working directory; returns (exit code, stdout, stderr)."""
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)

    def call(*args):
        monkeypatch.setattr(sys, "argv", ["auvtrack", *map(str, args)])
        with pytest.raises(SystemExit) as info:
            main()
        out = capsys.readouterr()
        code = info.value.code
        return (0 if code is None else code), out.out, out.err

    call.cwd = cwd
    return call


def _files(path: Path) -> list[str]:
    """Every file under ``path`` (relative), hidden temporaries included."""
    return sorted(str(p.relative_to(path)) for p in path.rglob("*") if p.is_file()) if path.exists() else []


def refused(result, *names: str, code: int = 2) -> str:
    """Assert a refusal: exit ``code``, one ``error:`` line naming every one of ``names``, no traceback."""
    exit_code, stdout, err = result
    assert exit_code == code, (exit_code, stdout, err)
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in err + stdout
    for name in names:
        assert name in err, (name, err)
    return err


def scenario_file(tmp_path: Path, base: str = "speed", name: str = "s.toml", **replace: str) -> Path:
    """A copy of a shipped paper scenario with lines ``key = ...`` replaced (or appended at the top)."""
    text = (PAPER / f"{base}.toml").read_text()
    lines = text.splitlines()
    for key, line in replace.items():
        hits = [i for i, old in enumerate(lines) if old.split("=")[0].strip() == key]
        if hits:
            lines[hits[0]] = line
        else:
            lines.insert(0, line)
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


CAMPAIGN = """name = "tiny"
scenario = "paper/speed"
controllers = ["PID", "FAPID"]
runs = 4
seed = 3
chunk_size = 2

[overrides]
"simulation.duration" = 5.0

[vary.vehicle]
X_udot = { dist = "uniform", lo = 0.8, hi = 1.2 }
"""


def campaign_file(tmp_path: Path, text: str = CAMPAIGN, name: str = "c.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# ------------------------------------------------------------------ 1. runs of unbounded size
@pytest.mark.parametrize(
    "sets",
    [
        ["simulation.duration=1e9"],
        ["simulation.sample_time=1e-7", "simulation.duration=1e4"],
        ["simulation.duration=3.0e6", "simulation.record_every=1"],
    ],
)
def test_oversized_run_is_refused_before_allocating(cli, tmp_path, sets):
    out = tmp_path / "out"
    args = [x for s in sets for x in ("--set", s)]
    err = refused(cli("run", "paper/speed", *args, "--out", out), "simulation.duration", "simulation.sample_time",
                  "simulation.record_every", "GiB", "AUVTRACK_MAX_MEMORY_GB")  # fmt: skip
    assert not out.exists() and _files(cli.cwd) == []
    assert "limit of 4 GiB" in err


def test_oversized_run_in_a_scenario_file(cli, tmp_path):
    f = scenario_file(tmp_path, duration="duration = 5.0e8")
    refused(cli("run", f, "--out", tmp_path / "out"), "simulation.duration", "GiB")
    assert not (tmp_path / "out").exists()


def test_memory_limit_can_be_raised_and_lowered(cli, tmp_path, monkeypatch):
    from auvtrack.sim.limits import estimate_bytes

    sc = load_scenario("paper/speed", ["simulation.duration=20"])
    need = estimate_bytes(sc.simulation, len(sc.compare))
    assert need > 0
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", str(need / 2**30 / 2))  # half of what it needs: refused
    refused(cli("run", "paper/speed", "--set", "simulation.duration=20", "--out", tmp_path / "a", "--no-figure"),
            "GiB", "AUVTRACK_MAX_MEMORY_GB")  # fmt: skip
    assert not (tmp_path / "a").exists()
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", str(need / 2**30 * 2))  # twice: runs
    code, _, err = cli("run", "paper/speed", "--set", "simulation.duration=20", "--out", tmp_path / "b", "--no-figure")
    assert code == 0, err
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", "lots")
    refused(cli("run", "paper/speed", "--out", tmp_path / "c"), "AUVTRACK_MAX_MEMORY_GB", "lots")


def test_estimate_counts_recorded_samples_signals_and_runs():
    from auvtrack.sim.kernel import N_SIG
    from auvtrack.sim.limits import estimate_bytes

    sim = load_scenario("paper/speed").simulation.model_copy(update={"duration": 100.0, "sample_time": 0.05})
    one, three = estimate_bytes(sim, 1), estimate_bytes(sim, 3)
    per_run = three - one
    assert per_run / 2 >= 2000 * (10 + N_SIG) * 8  # 2000 recorded samples of every state and signal, per run
    sparse = sim.model_copy(update={"record_every": 10})
    assert estimate_bytes(sparse, 3) < three / 5
    assert estimate_bytes(sim, 3, record=False) < three / 10  # only the references and accumulators


@pytest.mark.parametrize(("duration", "ts"), [("0.01", "0.05"), ("0.001", "0.5"), ("0.04", "0.05")])
def test_duration_shorter_than_one_sample(cli, tmp_path, duration, ts):
    sets = ["--set", f"simulation.duration={duration}", "--set", f"simulation.sample_time={ts}"]
    refused(cli("run", "paper/speed", *sets, "--out", tmp_path / "out"), "simulation.duration", duration)
    assert not (tmp_path / "out").exists()


def test_oversized_campaign_is_refused_before_its_directory_exists(cli, tmp_path):
    text = CAMPAIGN.replace('"simulation.duration" = 5.0', '"simulation.duration" = 1.0e8')
    out = tmp_path / "camp"
    refused(cli("campaign", campaign_file(tmp_path, text), "--out", out), "simulation.duration", "GiB", "chunk")
    assert not out.exists()
    short = CAMPAIGN.replace('"simulation.duration" = 5.0', '"simulation.duration" = 0.01')
    refused(cli("campaign", campaign_file(tmp_path, short), "--out", out), "simulation.duration")
    assert not out.exists()
