"""Issue 15: nothing a careless user types crashes the command, escapes ``--out``, or is silently merged.

Each section is one KIND of malformed input. Every case goes through the real console entry point
(:func:`auvtrack.cli.main`, in-process, in an empty working directory) and checks the exit code, that the one
message on stderr names the culprit, that no traceback is printed, and that nothing is written where it should not.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from importlib import resources
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from auvtrack.errors import ConfigError
from auvtrack.scenarios.loader import load_scenario

PAPER = Path(str(resources.files("auvtrack.scenarios").joinpath("paper")))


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


def scenario_file(tmp_path: Path, base: str = "speed", file: str = "s.toml", **replace: str) -> Path:
    """A copy of a shipped paper scenario with lines ``key = ...`` replaced (or appended at the top)."""
    text = (PAPER / f"{base}.toml").read_text()
    lines = text.splitlines()
    for key, line in replace.items():
        hits = [i for i, old in enumerate(lines) if old.split("=")[0].strip() == key]
        if hits:
            lines[hits[0]] = line
        else:
            lines.insert(0, line)
    path = tmp_path / file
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

    need = estimate_bytes(load_scenario("paper/speed").simulation, 1)
    assert need > 0
    run = ("run", "paper/speed", "--controller", "PID", "--no-figure", "--out")
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", str(need / 2**30 / 2))  # half of what it needs: refused
    refused(cli(*run, tmp_path / "a"), "GiB", "AUVTRACK_MAX_MEMORY_GB")
    assert not (tmp_path / "a").exists()
    monkeypatch.setenv("AUVTRACK_MAX_MEMORY_GB", str(need / 2**30 * 2))  # twice: runs
    code, _, err = cli(*run, tmp_path / "b")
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
    short = CAMPAIGN.replace('"simulation.duration" = 5.0', '"simulation.duration" = 0.0001')
    refused(cli("campaign", campaign_file(tmp_path, short), "--out", out), "simulation.duration")
    assert not out.exists()


# ------------------------------------------------------------------ 2./3. damaged campaign folders, foreign chunks
@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished campaign directory (4 runs in 2 chunks) and one of the same file with another seed."""
    from auvtrack.campaign import load_campaign, run_campaign

    root = tmp_path_factory.mktemp("campaigns")
    spec = campaign_file(root)
    run_campaign(load_campaign(spec), root / "done", progress=False)
    other = campaign_file(root, CAMPAIGN.replace("seed = 3", "seed = 4"), name="other.toml")
    run_campaign(load_campaign(other), root / "other", progress=False)
    return root


@pytest.fixture
def camp(finished, tmp_path):
    """A fresh copy of the finished campaign directory, its campaign file, and the other seed's directory."""
    shutil.copytree(finished / "done", tmp_path / "done")
    return tmp_path / "done", finished / "c.toml", finished / "other"


def _snapshot(path: Path) -> dict[str, bytes]:
    return {f: (path / f).read_bytes() for f in _files(path)}


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "not parquet":
        path.write_text("run,controller\n0,PID\n")
    elif how == "directory":
        path.unlink()
        path.mkdir()
        (path / "x").write_text("x")


@pytest.mark.parametrize("how", ["truncated", "empty", "not parquet", "directory"])
def test_damaged_chunk_is_named_on_resume_and_report(cli, camp, how):
    out, spec, _ = camp
    (out / "results.parquet").unlink()  # an interrupted campaign: the chunks are all there is
    chunk = out / "chunks" / "chunk_00001.parquet"
    _damage(chunk, how)
    before = _snapshot(out)
    err = refused(cli("campaign", spec, "--out", out), "chunk_00001.parquet", "delete this chunk")
    assert "Parquet" in err
    refused(cli("campaign", "report", out), "chunk_00001.parquet", "delete this chunk")
    assert _snapshot(out) == before  # nothing written, nothing half-written
    shutil.rmtree(chunk) if chunk.is_dir() else chunk.unlink()  # doing what the message says works
    code, stdout, err = cli("campaign", spec, "--out", out)
    assert code == 0, err
    assert "1 chunk(s) already done, 1 computed" in stdout


@pytest.mark.parametrize("how", ["truncated", "empty", "not parquet"])
def test_damaged_results_file_is_named(cli, camp, how):
    out, spec, _ = camp
    _damage(out / "results.parquet", how)
    refused(cli("campaign", "report", out), "results.parquet", "delete it")
    assert not (out / "summary.json").exists()
    code, _, err = cli("campaign", spec, "--out", out)  # a rerun re-assembles it from the verified chunks
    assert code == 0, err
    assert len(pd.read_parquet(out / "results.parquet")) == 8


@pytest.mark.parametrize("rows", ["duplicated", "missing"])
def test_chunk_with_duplicated_or_missing_rows(cli, camp, rows):
    out, spec, _ = camp
    (out / "results.parquet").unlink()
    chunk = out / "chunks" / "chunk_00000.parquet"
    table = pq.read_table(chunk)
    table = pa.concat_tables([table, table.slice(0, 1)]) if rows == "duplicated" else table.slice(1)
    pq.write_table(table, chunk)  # keeps the provenance metadata: only the rows are wrong
    err = refused(cli("campaign", spec, "--out", out), "chunk_00000.parquet", "delete this chunk")
    assert ("1 duplicated" if rows == "duplicated" else "1 missing") in err
    refused(cli("campaign", "report", out), "chunk_00000.parquet", "rows")


@pytest.mark.parametrize(
    ("edit", "said"),
    [
        (lambda m: m.pop("campaign"), "missing key(s) campaign"),
        (lambda m: [m.pop("spec_hash"), m.pop("chunk_size")], "spec_hash, chunk_size"),
        (lambda m: m["campaign"].update(runs="many"), "runs"),
        (lambda m: m["campaign"].update(seed=99), "spec hash does not match"),
    ],
)
def test_manifest_with_missing_or_edited_keys(cli, camp, edit, said):
    out, spec, _ = camp
    manifest = json.loads((out / "campaign.json").read_text())
    edit(manifest)
    (out / "campaign.json").write_text(json.dumps(manifest))
    before = _snapshot(out)
    refused(cli("campaign", "report", out), "campaign.json", said, "delete the directory")
    if said != "runs" and "spec hash" not in said:
        refused(cli("campaign", spec, "--out", out), "campaign.json", said)
    assert _snapshot(out) == before


@pytest.mark.parametrize("text", ["", "[1, 2]", "{not json", "\x00\xff"])
def test_unreadable_manifest(cli, camp, text):
    out, spec, _ = camp
    (out / "campaign.json").write_bytes(text.encode("latin-1"))
    refused(cli("campaign", "report", out), "campaign.json", "damaged campaign manifest")
    refused(cli("campaign", spec, "--out", out), "campaign.json", "damaged campaign manifest")


def test_chunk_of_another_campaign_is_refused_not_merged(cli, camp):
    out, spec, other = camp
    (out / "results.parquet").unlink()
    shutil.copy(other / "chunks" / "chunk_00001.parquet", out / "chunks" / "chunk_00001.parquet")
    before = _snapshot(out)
    refused(cli("campaign", spec, "--out", out), "chunk_00001.parquet", "another campaign", "delete this chunk")
    refused(cli("campaign", "report", out), "chunk_00001.parquet", "another campaign")
    assert _snapshot(out) == before and not (out / "results.parquet").exists()


def test_chunk_moved_to_another_index_or_without_provenance_is_refused(cli, camp):
    out, spec, _ = camp
    chunks = out / "chunks"
    (out / "results.parquet").unlink()
    shutil.copy(chunks / "chunk_00000.parquet", chunks / "chunk_00001.parquet")  # right campaign, wrong runs
    refused(cli("campaign", spec, "--out", out), "chunk_00001.parquet", "holds chunk 0")
    pd.read_parquet(chunks / "chunk_00000.parquet").to_parquet(chunks / "chunk_00001.parquet")  # metadata lost
    refused(cli("campaign", spec, "--out", out), "chunk_00001.parquet", "no campaign provenance")
    shutil.copy(chunks / "chunk_00000.parquet", chunks / "chunk_00007.parquet")  # beyond the campaign
    (chunks / "chunk_00001.parquet").unlink()
    refused(cli("campaign", spec, "--out", out), "chunk_00007.parquet", "beyond")


def test_chunk_files_carry_spec_hash_and_run_range(camp):
    out, _, other = camp
    manifest = json.loads((out / "campaign.json").read_text())
    for k, runs in ((0, [0, 2]), (1, [2, 4])):
        meta = json.loads(pq.read_schema(out / "chunks" / f"chunk_{k:05d}.parquet").metadata[b"auvtrack.chunk"])
        assert meta["spec_hash"] == manifest["spec_hash"] and meta["chunk"] == k and meta["runs"] == runs
    theirs = json.loads(pq.read_schema(other / "chunks" / "chunk_00000.parquet").metadata[b"auvtrack.chunk"])
    assert theirs["spec_hash"] != manifest["spec_hash"]


# ------------------------------------------------------------------ 4. nothing written outside --out
BAD_NAMES = ["../x", "../../tmp/x", "a/b", "/abs", ".hidden", "", "a b", "x" * 101, "a..b", "..", "c:\\\\x"]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_scenario_name_that_is_not_a_file_name(cli, tmp_path, name):
    f = scenario_file(tmp_path, file=f"bad{BAD_NAMES.index(name)}.toml", **{"name": f"name = {json.dumps(name)}"})
    before = _files(tmp_path)
    err = refused(cli("run", f, "--out", tmp_path / "out", "--no-figure"), "name", "plain file name")
    assert repr(name)[:40] in err
    assert _files(tmp_path) == before  # nothing written, inside or outside --out


@pytest.mark.parametrize("name", ["../x", "sub/x", ".."])
def test_scenario_name_from_set_and_campaign_name(cli, tmp_path, name):
    refused(cli("run", "paper/speed", "--set", f"name={json.dumps(name)}", "--out", tmp_path / "out"), "name")
    text = CAMPAIGN.replace('name = "tiny"', f"name = {json.dumps(name)}")
    refused(cli("campaign", campaign_file(tmp_path, text)), "name", "plain file name")
    assert _files(tmp_path) == ["c.toml"] and not (tmp_path / "x").exists()
    assert _files(cli.cwd) == []  # the default campaigns/<name> was not created


@pytest.mark.parametrize("controller", ["../../evil", "a/b", "x\\y"])
def test_controller_name_that_would_leave_out(cli, tmp_path, controller):
    text = (PAPER / "speed.toml").read_text()
    line = f'compare = ["PID", {json.dumps(controller)}]'
    text = re.sub(r"^compare = .*$", lambda _: line, text, count=1, flags=re.M)
    f = tmp_path / "s.toml"
    f.write_text(text + f"\n[controllers.{json.dumps(controller)}]\ntheta_ref_limit_deg = 30.0\n")
    assert json.dumps(controller) in f.read_text().split("[controllers")[0]  # the compare list was replaced
    refused(cli("run", f, "--out", tmp_path / "out"), f"controller {controller}", "plain file name")
    assert _files(tmp_path) == ["s.toml"]


def test_link_inside_out_cannot_send_a_file_elsewhere(cli, tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere.json"
    out.mkdir()
    elsewhere.write_text("keep me")
    (out / "speed_summary.json").symlink_to(elsewhere)
    refused(cli("run", "paper/speed", "--out", out, "--no-figure"), "outside the output directory")
    assert elsewhere.read_text() == "keep me" and _files(out) == ["speed_summary.json"]


def test_output_path_helper():
    from auvtrack.io import output_path

    assert output_path("o", "a.json") == Path("o/a.json")
    assert output_path("o", "chunks", "c.parquet") == Path("o/chunks/c.parquet")
    for parts in (("../a.json",), ("a", ".."), ("x/../../y",), ("",), ("/etc/passwd",)):
        with pytest.raises(ConfigError) as info:
            output_path("o", *parts, field="--thing")
        assert info.value.field == "--thing"


# ------------------------------------------------------------------ 5. wrong types are not coerced
@pytest.mark.parametrize(
    ("line", "field", "said"),
    [
        ("duration = true", "simulation.duration", "not a boolean"),
        ('duration = "5.0"', "simulation.duration", "not a string"),
        ('sample_time = "0.01"', "simulation.sample_time", "not a string"),
        ("substeps = 2.0", "simulation.substeps", "integer"),
        ("substeps = false", "simulation.substeps", "not a boolean"),
        ("description = 5", "description", "valid string"),
    ],
)
def test_wrong_type_in_a_scenario_file(cli, tmp_path, line, field, said):
    f = scenario_file(tmp_path, **{line.split("=")[0].strip(): line})
    assert line in f.read_text()
    refused(cli("run", f, "--out", tmp_path / "out"), field, said)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("line", "field", "said"),
    [
        ('seed = "20250926"', "seed", "not a string"),
        ("runs = true", "runs", "not a boolean"),
        ("chunk_size = 2.0", "chunk_size", "integer"),
        ('X_udot = { dist = "uniform", lo = "0.8", hi = 1.2 }', "vary.vehicle.X_udot", "not a string"),
        ('"simulation.duration" = true', "simulation.duration", "not a boolean"),
    ],
)
def test_wrong_type_in_a_campaign_file(cli, tmp_path, line, field, said):
    key = line.split("=")[0].strip()
    text = "\n".join(line if ln.split("=")[0].strip() == key else ln for ln in CAMPAIGN.splitlines())
    assert line in text
    refused(cli("campaign", campaign_file(tmp_path, text), "--out", tmp_path / "camp"), field, said)
    assert not (tmp_path / "camp").exists()


def test_wrong_type_from_python_and_booleans():
    from auvtrack.scenarios.schema import Simulation, Waves

    for bad in (True, "5.0", None):
        with pytest.raises(ConfigError) as info:
            Simulation(duration=bad)
        assert info.value.field == "duration"
    for bad in (1, "yes", 0.0):
        with pytest.raises(ConfigError, match="true or false") as info:
            Waves(enabled=bad)
    assert Simulation(duration=5).duration == 5.0  # an int is fine for a float


def test_set_text_is_converted_by_the_field_type():
    sc = load_scenario("paper/speed", ["simulation.duration=5", "name=abc", "paper_section=5.1", "description=true"])
    assert sc.simulation.duration == 5.0 and sc.name == "abc"
    assert sc.paper_section == "5.1" and sc.description == "true"  # text fields keep the text as typed
    sc = load_scenario("paper/speed", ["disturbance.waves.enabled=true", 'name="quoted"', "compare=['PID']"])
    assert sc.disturbance.waves.enabled is True and sc.name == "quoted" and sc.compare == ["PID"]
    for bad, field in (("simulation.duration=true", "simulation.duration"), ("simulation.duration='5'", "duration"),
                       ("disturbance.waves.enabled=1", "disturbance.waves.enabled")):  # fmt: skip
        with pytest.raises(ConfigError) as info:
            load_scenario("paper/speed", [bad])
        assert field in info.value.field


def test_every_shipped_scenario_and_campaign_still_loads(cli):
    from auvtrack.campaign import build_plan, load_campaign, shipped_campaigns
    from auvtrack.scenarios.loader import shipped_scenarios

    code, stdout, err = cli("list")
    assert code == 0 and err == ""
    listed = set(stdout.split())
    assert set(shipped_scenarios()) <= listed and set(shipped_campaigns()) <= listed and len(shipped_scenarios()) >= 6
    for name in shipped_campaigns():
        assert build_plan(load_campaign(name), check_stability=False).campaign.runs >= 1


# ------------------------------------------------------------------ 6./7. controller libraries, --set keys
def _library(tmp_path: Path, text: str, name: str = "lib.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _using(tmp_path: Path, lib: Path) -> Path:
    return scenario_file(tmp_path, controllers_from=f"controllers_from = {json.dumps(str(lib))}")


@pytest.mark.parametrize("table", ["[controller.PID.speed]", "[controlers.FLC]", "[PID.speed]", "[tuned]"])
def test_misspelt_table_in_a_library_is_refused(cli, tmp_path, table):
    good = (PAPER / "controllers.toml").read_text()
    lib = _library(tmp_path, good + f'\n{table}\ntype = "PID"\n')
    head = table.strip("[]").split(".")[0]
    err = refused(cli("run", _using(tmp_path, lib), "--out", tmp_path / "out"), "lib.toml", repr(head))
    assert "unknown top-level key" in err and not (tmp_path / "out").exists()
    lib.write_text(good)  # the same library without the misspelt table runs
    assert load_scenario(_using(tmp_path, lib)).controllers.keys() == load_scenario("paper/speed").controllers.keys()


@pytest.mark.parametrize("n", [1, 2, 3])
def test_library_cycle_is_named(cli, tmp_path, n):
    libs = [tmp_path / f"lib{i}.toml" for i in range(n)]
    for i, lib in enumerate(libs):
        lib.write_text(f"controllers_from = {json.dumps(str(libs[(i + 1) % n]))}\n")
    err = refused(cli("run", _using(tmp_path, libs[0]), "--out", tmp_path / "out"), "cycle", "lib0.toml")
    assert "known: (empty)" not in err and err.count("lib0.toml") >= 2  # the cycle is spelled out


def test_chained_library_without_cycle_merges_and_names_a_missing_file(cli, tmp_path):
    paper = PAPER / "controllers.toml"
    top = _library(tmp_path, f'controllers_from = {json.dumps(str(paper))}\n[controllers.Mine.speed]\ntype = "PID"\n'
                   "kp = 50.0\nki = 5.0\nkd = 0.0\n")  # fmt: skip
    sc = load_scenario(_using(tmp_path, top))
    assert "Mine" in sc.controllers and "PID" in sc.controllers
    top.write_text('controllers_from = "nowhere/lib"\n')
    refused(cli("run", _using(tmp_path, top), "--out", tmp_path / "out"), "controllers_from", "nowhere/lib")
    top.write_text("controllers_from = 5\n")
    refused(cli("run", _using(tmp_path, top), "--out", tmp_path / "out"), "controllers_from", "must be a string")


@pytest.mark.parametrize("arg", ["=5", " =5", ".duration=5", "simulation.=5", "a..b=1", "simulation duration=5"])
def test_set_key_must_be_a_dotted_path(cli, tmp_path, arg):
    err = refused(cli("run", "paper/speed", "--set", arg, "--out", tmp_path / "out"), "--set", repr(arg))
    assert "dotted path" in err and "unknown key" not in err
    assert not (tmp_path / "out").exists()


def test_set_without_equals_and_unknown_key_still_named(cli, tmp_path):
    refused(
        cli("run", "paper/speed", "--set", "simulation.duration", "--out", tmp_path / "o"), "--set", "key.path=value"
    )
    refused(cli("run", "paper/speed", "--set", "simulation.durtion=5", "--out", tmp_path / "o"),
            "simulation.durtion", "unknown key")  # fmt: skip


# ------------------------------------------------------------------ 8. every output location checked before writing
def test_reproduce_json_under_a_file_is_refused_before_running(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    out = tmp_path / "out"
    err = refused(
        cli("reproduce", "--only", "speed", "--out", out, "--json", blocker / "s.json"), "--json", "is a file"
    )
    assert "File exists" not in err
    assert not out.exists() and blocker.read_text() == "keep me"


@pytest.mark.parametrize("where", ["json is a directory", "out under a file", "out is a file"])
def test_reproduce_output_locations(cli, tmp_path, where):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    args = {
        "json is a directory": ["--out", tmp_path / "out", "--json", tmp_path],
        "out under a file": ["--out", blocker / "out"],
        "out is a file": ["--out", blocker],
    }[where]
    refused(cli("reproduce", "--only", "speed", "--no-figures", *args), "--json" if "json" in where else "--out")
    assert _files(tmp_path) == ["file"] and blocker.read_text() == "keep me"


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_an_os_error(cli, tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        refused(cli("run", "paper/speed", "--out", locked / "out"), "Permission denied", str(locked), code=1)
    finally:
        locked.chmod(0o700)


def test_run_out_under_a_file_is_refused_up_front(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("keep me")
    refused(cli("run", "paper/speed", "--out", blocker / "sub" / "out"), "--out", "is a file")
    assert _files(tmp_path) == ["file"]


@pytest.mark.parametrize("scheduler", ["nonsense://host:1", "tcp://"])
def test_unreachable_scheduler_leaves_no_campaign_directory(cli, tmp_path, scheduler):
    out = tmp_path / "camp"
    refused(cli("campaign", campaign_file(tmp_path), "--out", out, "--scheduler", scheduler), "--scheduler", scheduler)
    assert not out.exists() and _files(cli.cwd) == []


def test_campaign_out_under_a_file(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    refused(cli("campaign", campaign_file(tmp_path), "--out", blocker / "camp"), "--out", "is a file")
    assert _files(tmp_path) == ["c.toml", "file"]


# ------------------------------------------------------------------ 9. deeply nested input
@pytest.mark.parametrize(("depth", "open_", "close"), [(5000, "[", "]"), (100_000, "[", "]"), (3000, "{a=", "}")])
def test_deeply_nested_scenario_file(cli, tmp_path, depth, open_, close):
    f = tmp_path / "deep.toml"
    f.write_text(
        f'name = "deep"\n[simulation]\nduration = {open_ * depth}{"1" if "{" in open_ else ""}{close * depth}\n'
    )
    refused(cli("run", f, "--out", tmp_path / "out"), "scenario", "deep.toml", "nested too deeply")
    assert not (tmp_path / "out").exists()


def test_deeply_nested_campaign_file_manifest_and_set(cli, tmp_path):
    deep = "[" * 5000 + "]" * 5000
    refused(cli("campaign", campaign_file(tmp_path, CAMPAIGN + f"\nx = {deep}\n")), "campaign", "nested too deeply")
    out = tmp_path / "camp"
    out.mkdir()
    (out / "campaign.json").write_text("[" * 100_000 + "]" * 100_000)
    refused(cli("campaign", "report", out), "campaign.json", "nested too deeply")
    refused(cli("run", "paper/speed", "--set", f"simulation.duration={deep}", "--out", tmp_path / "o"),
            "simulation.duration")  # fmt: skip
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(("value", "word"), [("185", "string"), (True, "boolean")])
def test_vehicle_coefficients_have_strict_types_too(value, word):
    from auvtrack.model import make_vehicle, paper_auv

    with pytest.raises(ConfigError, match=f"vehicle.m: must be a number, not a {word}"):
        make_vehicle({**paper_auv().model_dump(), "m": value})
    assert make_vehicle({**paper_auv().model_dump(), "m": 185}).m == 185.0  # an integer is a number
