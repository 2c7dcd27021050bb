"""Labelled results: columns, units, file round-trips, exact repeatability (batch == single, run == rerun)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

import auvtrack
from auvtrack.model import STATE_NAMES, STATE_UNITS, paper_auv
from auvtrack.scenarios import load_scenario, scenario_runs
from auvtrack.sim.kernel import SIGNAL_NAMES
from auvtrack.sim.runner import run_batch_specs

SHORT = {"simulation.duration": 20.0, "initial.u": 0.0}  # from rest: a step to 1 m/s at t = 0


@pytest.fixture(scope="module")
def result():
    return auvtrack.simulate("paper/speed", "PID", overrides=SHORT)


def test_columns_and_units(result):
    df = result.to_pandas()
    assert list(df.columns) == ["t", *STATE_NAMES, *SIGNAL_NAMES]
    assert len(df) == 2000  # 20 s at 100 Hz
    units = df.attrs["units"]
    assert units["t"] == "s" and units["psi"] == "rad" and units["u"] == "m/s" and units["r"] == "rad/s"
    assert units["tau_u"] == "N" and units["tau_q"] == "N m" and units["u_ref"] == "m/s"
    assert dict(zip(STATE_NAMES, STATE_UNITS, strict=True)).items() <= units.items()
    assert df.attrs["version"] == auvtrack.__version__
    np.testing.assert_array_equal(df["u"].to_numpy(), result.states[:, 5])
    np.testing.assert_array_equal(df["t"].to_numpy(), np.arange(2000) * 0.01)


def test_named_access(result):
    assert np.array_equal(result["psi"], result.states[:, 4])
    assert np.array_equal(result["u"], result.states[:, 5])
    assert np.array_equal(result["tau_u"], result.signals[:, SIGNAL_NAMES.index("tau_u")])
    assert np.array_equal(result["t"], result.time)
    assert result["u_ref"][0] == 1.0  # the first plateau of the shipped profile
    with pytest.raises(KeyError) as info:
        result["speed"]
    text = str(info.value)
    assert "'speed'" in text and "psi" in text and "tau_u" in text


def test_csv_round_trip(result, tmp_path):
    path = result.to_csv(tmp_path / "run.csv")
    header = path.read_text().splitlines()[0]
    assert header.startswith("# auvtrack ") and auvtrack.__version__ in header
    units = json.loads(header.split("units ", 1)[1])
    assert units["psi"] == "rad"
    back = pd.read_csv(path, comment="#")
    assert list(back.columns) == list(result.to_pandas().columns)
    # pandas writes floats with repr precision: the numbers come back bit for bit
    np.testing.assert_array_equal(back.to_numpy(), result.to_pandas().to_numpy())
    assert not list(tmp_path.glob(".*.tmp"))  # no temporary file left behind


def test_parquet_round_trip(result, tmp_path):
    path = result.to_parquet(tmp_path / "run.parquet")
    table = pq.read_table(path)
    meta = {k.decode(): v.decode() for k, v in table.schema.metadata.items()}
    assert meta["auvtrack.version"] == auvtrack.__version__
    assert meta["auvtrack.label"] == "PID"
    assert json.loads(meta["auvtrack.units"])["tau_u"] == "N"
    assert json.loads(meta["auvtrack.config"])["simulation"]["duration"] == 20.0
    back = pd.read_parquet(path)
    np.testing.assert_array_equal(back.to_numpy(), result.to_pandas().to_numpy())


def test_batch_equals_single_exactly():
    sc = load_scenario("paper/speed", SHORT)
    runs = scenario_runs(sc)  # PID, FLC, FAPID
    base = runs[0]
    x0 = base.x0.copy()
    x0[5] = 0.3
    runs = [
        *runs,
        replace(base, label="drifted", plant=paper_auv().with_added_mass_scale(1.2)),
        replace(base, label="moving", x0=x0),
    ]
    batch = run_batch_specs(runs, sc.simulation)
    for spec, b in zip(runs, batch, strict=True):
        alone = run_batch_specs([spec], sc.simulation)[0]
        assert b.label == alone.label
        assert np.array_equal(b.states, alone.states)
        assert np.array_equal(b.signals, alone.signals)
        assert b.summary.keys() == alone.summary.keys()
        for k, v in b.summary.items():  # NaN (no path: no position error) must match NaN
            assert v == alone.summary[k] or (v != v and alone.summary[k] != alone.summary[k]), k
    # the runs really differ (so the comparison is not vacuous)
    assert not np.array_equal(batch[0].states, batch[3].states)
    assert not np.array_equal(batch[0].states, batch[1].states)


def test_same_scenario_twice_identical():
    a = auvtrack.simulate_all("paper/speed", overrides=SHORT)
    b = auvtrack.simulate_all("paper/speed", overrides=SHORT)
    for ra, rb in zip(a, b, strict=True):
        assert np.array_equal(ra.states, rb.states)
        assert np.array_equal(ra.signals, rb.signals)
        assert np.array_equal(ra.time, rb.time)


def test_summary_saturation_fraction():
    # u_ref = 3 m/s needs (70 + 300) * 3 = 1110 N > 700 N: the thrust sits at its limit most of the run
    res = auvtrack.simulate(
        "paper/speed",
        "PID",
        overrides={"reference.speed.values": [3.0] * 4, "simulation.duration": 100.0, "actuators": {}},  # ideal
    )
    at_limit = float(np.mean(np.abs(res["tau_u"]) >= 700.0))
    assert at_limit > 0.5
    assert res.summary["saturated_tau_u"] == pytest.approx(at_limit, abs=0.01)


def test_position_errors_are_nan_without_a_path_and_finite_with_one():
    import auvtrack

    speed = auvtrack.simulate("paper/speed", "PID", overrides={"simulation.duration": 5.0})
    horizontal = auvtrack.simulate("paper/horizontal", "PID", overrides={"simulation.duration": 5.0})
    assert np.isnan(speed.summary["rms_position_error"]) and np.isnan(speed.summary["rms_lateral_error"])
    assert np.isfinite(horizontal.summary["rms_position_error"]) and horizontal.summary["rms_position_error"] > 0
