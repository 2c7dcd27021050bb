"""`auvtrack certify`: per-channel verdicts as JSON, exit codes, and the depth-cascade finding."""

import json
import subprocess
import sys


def _certify(*args):
    return subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "certify", *args], capture_output=True, text=True, timeout=120
    )


def test_fapid_of_the_paper_experiments_is_certified_frozen_and_reports_every_channel():
    out = _certify("paper/comprehensive", "-c", "FAPID", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    channels = report["channels"]
    assert set(channels) == {"surge", "pitch", "yaw", "depth"}
    for name, ch in channels.items():
        assert ch["frozen_stable"] is True, name
        assert ch["verdict"] in ("certified", "frozen-only", "evidence")
    # the FAPID surge box is the tuned reachable box, not a point
    box = channels["surge"]["box"]
    assert box["kp"][1] > box["kp"][0]


def test_paper_depth_baseline_is_unstable_with_heave_and_the_exit_code_says_so():
    without = _certify("paper/depth", "-c", "PID", "--json")
    with_heave = _certify("paper/depth", "-c", "PID", "--json", "--heave")
    assert without.returncode == 0
    assert json.loads(without.stdout)["channels"]["depth"]["verdict"] != "UNSTABLE"
    assert with_heave.returncode == 1
    assert json.loads(with_heave.stdout)["channels"]["depth"]["verdict"] == "UNSTABLE"


def test_unknown_controller_is_a_clear_error_with_exit_2():
    out = _certify("paper/depth", "-c", "NOPE")
    assert out.returncode == 2
    assert "NOPE" in out.stderr and "Traceback" not in out.stderr


def test_controller_without_pid_loops_cannot_be_certified():
    out = _certify("paper/waves", "-c", "DFFL")
    # DFFL replaces speed, pitch and heading; the depth outer loop is a PID but its inner loop is DFFL
    assert out.returncode == 2
    assert "certify" in out.stderr
