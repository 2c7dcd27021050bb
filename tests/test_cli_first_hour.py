"""What a new user sees of the command line: flags shown as flags, suggestions for misspelt names, a list that
fits 80 columns, tables with only the columns a run fills, and -v / -q through stdlib logging."""

from __future__ import annotations

import logging
import re

import pytest


def test_help_shows_flags_without_a_value_type(cli, monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    for args in (["--help"], ["export-c", "--help"], ["run", "--help"], ["reproduce", "--help"]):
        code, out, _ = cli(*args)
        assert code == 0
        assert "<bool>" not in out, args
        assert re.search(r"--help\s+Show this message", out)
    _, out, _ = cli("run", "--help")
    assert "<int>" in out  # options that take a value still show its type


@pytest.mark.parametrize(
    ("args", "suggestion"),
    [
        (["run", "paper/speed", "-c", "PDI", "--draws", "0"], "did you mean 'PID'"),
        (["reproduce", "--only", "sped"], "did you mean 'speed'"),
        (["certify", "paper/speed", "-c", "FAPD"], "did you mean 'FAPID'"),
        (["campaign", "campaigns/hydrodynamc"], "did you mean 'campaigns/hydrodynamic'"),
    ],
)
def test_a_misspelt_name_gets_a_suggestion(cli, args, suggestion):
    code, _, err = cli(*args)
    assert code == 2 and suggestion in err and len(err.strip().splitlines()) == 1


def test_list_shows_scenarios_and_campaigns_within_80_columns_without_breaking_words(cli, monkeypatch):
    from auvtrack.campaign.spec import load_campaign, shipped_campaigns
    from auvtrack.scenarios.loader import load_scenario, shipped_scenarios

    monkeypatch.setenv("COLUMNS", "80")
    code, out, _ = cli("list")
    assert code == 0
    assert max(len(line) for line in out.splitlines()) <= 80
    words = set(out.split())
    for name in shipped_scenarios():
        assert name in words and set(load_scenario(name).description.split()) <= words
    for name in shipped_campaigns():
        assert name in words and set(load_campaign(name).description.split()) <= words


def test_a_remus_run_has_no_paper_columns_and_a_paper_run_has_them(cli):
    code, out, err = cli("run", "remus100/fin_step", "--draws", "0", "--no-figure")
    assert code == 0, err
    assert "paper" not in out.split("wrote")[0].lower() and "nRMSE" not in out
    code, out, err = cli("run", "paper/speed", "--draws", "0", "--no-figure")
    assert code == 0, err
    assert "ours beside the paper" in out and "paper nRMSE" in out and "mean [95% CI]" not in out
    assert re.search(r"FLC\s.*\s0\.3\d\d\s.*0\.343", out)  # our share beside the paper's, both over the three


def test_a_subset_of_the_paper_controllers_gets_no_share_beside_the_papers(cli):
    # a sum-to-one share over PID and FLC alone (0.495 / 0.505) is not the paper's share over three controllers
    code, out, err = cli("run", "paper/speed", "-c", "PID", "-c", "FLC", "--draws", "0", "--no-figure")
    assert code == 0, err
    rows = [line for line in out.splitlines() if " FLC " in line]
    assert rows and "0.505" not in rows[0] and "0.343" in rows[0]


def test_verbosity_goes_through_stdlib_logging(cli):
    code, _, err = cli("-v", "run", "paper/speed", "-c", "PID", "--draws", "0", "--no-figure")
    assert code == 0
    assert re.search(r"INFO auvtrack\.io: wrote .*speed_PID\.parquet", err)
    assert logging.getLogger("auvtrack").level == logging.INFO
    code, _, err = cli("run", "paper/speed", "-c", "PID", "--draws", "0", "--no-figure")
    assert code == 0 and "INFO" not in err  # warnings only by default
    code, _, err = cli("-q", "run", "paper/speed", "-c", "PID", "--draws", "0", "--no-figure")
    assert code == 0 and "INFO" not in err and logging.getLogger("auvtrack").level == logging.ERROR
    code, _, err = cli("-q", "-v", "list")
    assert code == 2 and "--quiet" in err


def test_quiet_draws_no_progress_bar(cli):
    from auvtrack.verbosity import configure, quiet

    code, out, _ = cli("-q", "reproduce", "--only", "speed", "--draws", "0", "--no-figures")
    assert code == 0 and "simulating" not in out and "0/1" not in out
    assert quiet()
    configure()  # leave the process as the other tests expect it
    assert not quiet()


def _compiling_stand_in():
    """A fresh numba function compiled on the first call (numba's cache is off for it): a cold start in small."""
    from numba import njit

    @njit(cache=False)
    def twice(x):
        return 2 * x

    twice(1)
    return []


@pytest.mark.parametrize("quiet", [False, True])
def test_every_command_announces_a_compilation_unless_quiet(cli, monkeypatch, quiet):
    from auvtrack.compile_notice import MESSAGE
    from auvtrack.scenarios import loader

    monkeypatch.setattr(loader, "shipped_scenarios", _compiling_stand_in)  # `auvtrack list` now compiles
    code, _, err = cli(*(["-q"] if quiet else []), "list")
    assert code == 0
    assert err.count(MESSAGE) == (0 if quiet else 1)
    monkeypatch.setattr(loader, "shipped_scenarios", lambda: [])  # nothing compiles: nothing is said
    code, _, err = cli("list")
    assert code == 0 and MESSAGE not in err
