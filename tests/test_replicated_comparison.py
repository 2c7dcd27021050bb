"""Verdicts across tuning replicates: the library's replicates run on every draw and widen the interval."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from auvtrack.comparison import compare_over_draws, replicate_name, replicate_names
from auvtrack.scenarios.loader import load_scenario
from auvtrack.verdicts import hierarchical_bootstrap

SHORT = {"simulation.duration": 60.0}


PINNED = (Path(__file__).parent / "data" / "pinned_controllers.toml").as_posix()  # a library without replicates


def _with_replicates(tmp_path, gains):
    """paper/speed (60 s) on a library without replicates, plus PID replicates r1.. at the given (kp, ki)."""
    lines = ['extends = "paper/speed"', f'controllers_from = "{PINNED}"', 'compare = ["PID", "FAPID"]', ""]
    for k, (kp, ki) in enumerate(gains, start=1):
        lines += [f"[controllers.PID_r{k}.speed]", 'type = "PID"', f"kp = {kp}", f"ki = {ki}", ""]
    path = tmp_path / "speed_replicates.toml"
    path.write_text("\n".join(lines))
    return load_scenario(path, SHORT)


def test_replicate_names_follow_the_library():
    assert replicate_name("PID", 0) == "PID" and replicate_name("FLC", 3) == "FLC_r3"
    sc = load_scenario("paper/speed")
    assert replicate_names(sc, "PIDpaper") == ["PIDpaper"]  # the paper's gains are not a tuning
    assert replicate_names(sc, "PID")[0] == "PID"


def test_every_replicate_runs_on_every_draw_and_the_value_is_their_mean(tmp_path):
    sc = _with_replicates(tmp_path, [(150.0, 60.0), (400.0, 300.0)])
    assert replicate_names(sc, "PID") == ["PID", "PID_r1", "PID_r2"]
    cmp = compare_over_draws(sc, n_draws=4, n_boot=200)
    alone = {
        name: compare_over_draws(sc, [name], n_draws=4, n_boot=200, replicates=False).values[name]
        for name in ("PID", "PID_r1", "PID_r2")
    }
    rep = cmp.replicate_values["PID"]
    assert rep.shape == (3, 4)
    np.testing.assert_allclose(rep, np.stack([alone[n] for n in ("PID", "PID_r1", "PID_r2")]), rtol=1e-12)
    np.testing.assert_allclose(cmp.values["PID"], rep.mean(axis=0), rtol=1e-12)
    assert cmp.replicate_values["FAPID"].shape[1] == 4
    d = cmp.to_dict()["controllers"]["PID"]
    assert d["replicates"] == 3 and d["replicate_means"] == pytest.approx(rep.mean(axis=1).tolist())


def test_the_interval_across_replicates_is_wider_than_across_draws_alone(tmp_path):
    sc = _with_replicates(tmp_path, [(150.0, 60.0), (400.0, 300.0)])
    pooled = compare_over_draws(sc, n_draws=6, n_boot=500)
    single = compare_over_draws(sc, n_draws=6, n_boot=500, replicates=False)
    rep = pooled.replicate_values["PID"]
    assert np.ptp(rep.mean(axis=1)) > 0.01 * rep.mean()  # the replicates differ by more than the margin
    width = {k: c.intervals["PID"][2] - c.intervals["PID"][1] for k, c in (("pooled", pooled), ("single", single))}
    assert width["pooled"] > 2 * width["single"]
    pair = next(p for p in pooled.pairs if {p.a, p.b} == {"PID", "FAPID"})
    lo, hi = pair.ci95
    expected = hierarchical_bootstrap(rep, pooled.replicate_values["FAPID"], n_boot=500, seed=pooled.seed)
    assert (pair.mean_difference, lo, hi) == pytest.approx(expected, rel=1e-12)


def test_without_replicates_the_interval_is_the_paired_bootstrap_as_before(tmp_path):
    from auvtrack.stats import bootstrap_paired_difference

    sc = load_scenario("paper/speed", SHORT)
    cmp = compare_over_draws(sc, ["PIDpaper", "DFFL"], n_draws=5, n_boot=300)
    expected = bootstrap_paired_difference(cmp.values["PIDpaper"], cmp.values["DFFL"], n_boot=300, seed=cmp.seed)
    p = cmp.pairs[0]
    assert (p.mean_difference, *p.ci95) == pytest.approx(expected, rel=1e-12)
