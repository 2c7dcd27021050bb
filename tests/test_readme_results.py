"""The results table in the README is what the code measures (so the README cannot drift from the code)."""

import re
from pathlib import Path

import numpy as np
import pytest

from auvtrack.experiments import results_markdown, run_experiment, summary_json, verdict_markdown
from auvtrack.scenarios.loader import PAPER_EXPERIMENTS
from auvtrack.stress import run_stress, stress_markdown
from auvtrack.suite_report import suite_markdown
from auvtrack.tuning_replicates import format_spread, range_edges, read_record, record_path, spread_report

README = Path(__file__).resolve().parents[1] / "README.md"
NAMES = {"speed": "speed", "depth": "depth", "horizontal": "horizontal", "comprehensive": "comprehensive",
         "added mass x1.2": "added_mass", "waves": "waves"}  # fmt: skip


def _number(cell: str) -> float | None:
    return None if cell.strip() in ("-", "") else float(cell)


def _rows():
    rows, experiment = [], None
    for line in _block("RESULTS-TABLE").splitlines()[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[0]:
            experiment = NAMES[re.sub(r" \(.*$", "", cells[0])]
        mean, lo, hi = (float(x) for x in re.findall(r"[-+0-9.e]+", cells[3]))
        rows.append((experiment, cells[1], float(cells[2]), (mean, lo, hi), _number(cells[4]), _number(cells[5]),
                     _number(cells[6]), _number(cells[7])))  # fmt: skip
    return rows


def _block(marker: str) -> str:
    return README.read_text().split(f"<!-- {marker} -->")[1].split(f"<!-- /{marker} -->")[0].strip()


def test_readme_tables_match_a_fresh_run():
    """The experiments' tables at once: the six run once (the same seeded draws as `auvtrack reproduce`)."""
    outcomes = {name: run_experiment(f"paper/{name}") for name in PAPER_EXPERIMENTS}
    for experiment, outcome in outcomes.items():
        _check_results_rows(experiment, outcome)
    assert _block("RESULTS-TABLE") == results_markdown(list(outcomes.values()))
    assert _block("VERDICTS-TABLE") == verdict_markdown(list(outcomes.values()))
    summary = summary_json(list(outcomes.values()))  # the suite block as reproduce writes it
    assert _block("SUITE-TABLE") == suite_markdown(summary["suite"])


def test_readme_stress_table_matches_a_fresh_run():
    assert _block("STRESS-TABLE") == stress_markdown(run_stress())


def test_readme_tuning_spread_is_the_shipped_record():
    records = read_record(record_path("paper"))
    assert _block("TUNING-SPREAD") == format_spread(spread_report(records), range_edges(records))
    budget = {r["settings"]["budget"] for r in records}
    replicates = 1 + max(r["replicate"] for r in records)
    text = " ".join(README.read_text().split())
    assert f"{replicates} replicates of every stage at a budget of {budget.pop()} admissible candidates" in text


def _check_results_rows(experiment, outcome):
    rows = [r for r in _rows() if r[0] == experiment]
    assert [r[1] for r in rows] == list(outcome.table)
    sc = outcome.scenario
    tau_key = "tau_effective" if sc.paper_tau_kind == "effective" else "tau63"
    for _, controller, rmse, interval, nrmse, paper, tau, paper_tau in rows:
        measured = outcome.table[controller]
        # 4 significant digits in the table: rounding moves a value by at most 5e-4 of itself
        assert rmse == pytest.approx(measured["rmse"], rel=5e-4), controller
        np.testing.assert_allclose(interval, outcome.draws.intervals[controller], rtol=5e-4, err_msg=controller)
        if sc.metric in ("speed", "depth"):  # tau, shown to 0.01 s
            assert tau == pytest.approx(measured[tau_key], abs=0.0051), controller
            assert paper_tau == sc.paper_tau.get(controller), controller
        else:
            assert tau is None and paper_tau is None, controller
        if nrmse is None:
            assert "nrmse" not in measured, controller  # PIDpaper is shown beside the paper's three
        else:
            assert nrmse == pytest.approx(measured["nrmse"], abs=6e-4), controller
        assert paper == outcome.scenario.paper_nrmse.get(controller), controller


def test_readme_python_example_runs(tmp_path, monkeypatch):
    block = README.read_text().split("```python\n")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(block, "README.md", "exec"), namespace)  # the example as a user would paste it
    assert (tmp_path / "depth_fapid.parquet").is_file()
    assert namespace["xdot"].shape == (10,) and namespace["A"].shape == (10, 10)
    assert len(namespace["runs"]) == 5  # PIDpaper, PID, DFFL, FAPID, FLC


def test_readme_operating_envelope_is_the_gates():
    from auvtrack.control.gate import OPERATING_ENVELOPE

    text = " ".join(README.read_text().split())
    found = re.search(r"errors up to ([0-9.]+) rad, ([0-9.]+) m or ([0-9.]+) m/s", text)
    env = OPERATING_ENVELOPE["paper5dof"]
    assert found and [float(x) for x in found.groups()] == [env["heading"][0], env["depth"][0], env["speed"][0]]


def _table(marker: str) -> list[list[str]]:
    """The rows of a generated block, as lists of cells (header included)."""
    lines = [ln for ln in _block(marker).splitlines() if not ln.startswith("|---")]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in lines]


def _column(marker: str, title: str) -> dict[str, str]:
    head, *rows = _table(marker)
    j = head.index(title)
    return {r[0]: r[j] for r in rows}


def _text() -> str:
    return " ".join(README.read_text().split())


def test_readme_claims_follow_the_verdicts_table():
    text = _text()
    fapid = _column("VERDICTS-TABLE", "PID vs FAPID")
    n_eq = sum(v.startswith("equivalent") for v in fapid.values())
    assert f"FAPID is equivalent to the PID it is built on in {n_eq} of the {len(fapid)} experiments" in text
    assert [k for k, v in fapid.items() if not v.startswith("equivalent")] == ["speed"]
    assert fapid["speed"].startswith("FAPID better") and "at 2%: equivalent" in fapid["speed"]
    paper = _column("VERDICTS-TABLE", "PIDpaper vs PID")
    n_beaten = sum(v.startswith("PID better") for v in paper.values())
    assert f"beaten by the same PID retuned in {n_beaten} of the {len(paper)} experiments" in text
    assert paper["depth"].startswith("equivalent")
    flc = _column("VERDICTS-TABLE", "PID vs FLC")
    assert [k for k, v in flc.items() if v.startswith("FLC better")] == ["comprehensive"]
    assert {k for k, v in flc.items() if v.startswith("PID better")} == {"speed", "horizontal", "added_mass", "waves"}
    assert flc["depth"].startswith("not distinguishable")
    assert f"wins only the comprehensive 3-D case** (by {re.search(r'([0-9.]+) %', flc['comprehensive'])[1]} %)" in text
    dffl = _column("VERDICTS-TABLE", "PID vs DFFL")
    assert [k for k, v in dffl.items() if v.startswith("DFFL better")] == ["comprehensive"]
    assert all(v.startswith("PID better") for k, v in dffl.items() if k not in ("comprehensive", "depth"))
    assert f"(by {re.search(r'([0-9.]+) %', dffl['comprehensive'])[1]} % over the PID)" in text
    depth = _table("VERDICTS-TABLE")[1:]
    depth = next(r for r in depth if r[0] == "depth")[1:]
    assert all(c == "-" or c.startswith(("equivalent", "not distinguishable")) for c in depth)


def test_readme_claims_follow_the_stress_table():
    rows = {(r[0], r[1]): r for r in _table("STRESS-TABLE")[1:]}
    failing = {k for k, r in rows.items() if not r[5].startswith("0.0 %")}
    assert failing == {("added_mass_x1.5", "PIDpaper"), ("sensor_noise", "PIDpaper"), ("cross_current", "DFFL")}
    assert all(rows[k][5].startswith("100.0 %") for k in failing)  # "in every run"
    kinds = {k: rows[k][5].split(": ", 1)[1] for k in failing}
    assert kinds == {("added_mass_x1.5", "PIDpaper"): "sustained oscillation",
                     ("sensor_noise", "PIDpaper"): "saturation", ("cross_current", "DFFL"): "path lost"}  # fmt: skip
    large = {r[3] for k, r in rows.items() if k[0] == "depth_large_steps"}
    assert len({round(float(x), 2) for x in large}) == 1  # every controller scores the same


def test_readme_convergence_claim_is_the_records():
    from auvtrack.tuning_replicates import spread_report

    data = Path(__file__).resolve().parents[1] / "docs" / "data"
    agreed = {}
    for budget, records in (
        (96, read_record(data / "tuning_paper_b96.json")),
        (192, read_record(data / "tuning_paper_b192.json")),
        (384, read_record(record_path("paper"))),
    ):
        assert {r["settings"]["budget"] for r in records} == {budget}
        spreads = spread_report(records)
        agreed[budget] = (sum(bool(s.agree) for s in spreads), len(spreads))
    text = _text()
    assert (
        f"at 96 admissible candidates per stage {agreed[96][0]} of the {agreed[96][1]} stages agreed within 1 %, "
        f"at 192 {agreed[192][0]} of {agreed[192][1]}, at 384 all {agreed[384][1]}" in text
    )
    assert agreed[384][0] == agreed[384][1]


def test_readme_claims_on_the_tuned_controllers():
    from auvtrack.control.bank import default_bank
    from auvtrack.control.gate.flc import flc_command_reach
    from auvtrack.scenarios.loader import load_scenario

    text = _text()
    sc = load_scenario("paper/comprehensive")
    fapid = [sc.controllers[n] for n in ("FAPID", *(f"FAPID_r{k}" for k in range(1, 5)))]
    speed = [f.speed.dkp / f.speed.kp for f in fapid]
    assert 0.2 <= min(speed) and max(speed) <= 0.34
    assert "dKp/Kp0 between 0.2 and 0.34 in every replicate" in text
    heading = [getattr(f.heading, f"d{g}") / getattr(f.heading, g) for f in fapid for g in ("kp", "ki", "kd")]
    assert max(heading) < 0.01 and "heading increments below 1 % of K0" in text
    # the FLC's heading command reach, as `auvtrack certify paper/comprehensive -c FLC` reports it
    bank, edges = default_bank()
    row = sc.autopilot("FLC").pack(sc.actuators, edges)[3]
    share = flc_command_reach(row, bank) / sc.actuators.tau_r_max
    assert f"cannot command more than {100 * share:.0f} % of the rudder's range" in text
    # DFFL has the lowest mean of every controller in the comprehensive case
    comprehensive = [r for r in _rows() if r[0] == "comprehensive"]
    assert (
        min(comprehensive, key=lambda r: r[3][0])[1] == "DFFL"
        and "DFFL tracks best of all in the comprehensive" in text
    )
    # the range edges the claim names are in the shipped tuning's table
    edges = _column("TUNING-SPREAD", "at a range edge")
    assert "ki at hi (5 of 5)" in edges["PID speed"] and "Ki at 30 times the paper's in every replicate" in text
    flc = [v for k, v in edges.items() if k.startswith("FLC")]
    assert sum("kec at lo" in v for v in flc) >= 2  # "in most stages"
