"""`auvtrack certify`: the discrete-time gate for every family, as JSON, with exit codes and the depth finding."""

import json
import subprocess
import sys


def _certify(*args):
    return subprocess.run(
        [sys.executable, "-m", "auvtrack.cli", "certify", *args], capture_output=True, text=True, timeout=300
    )


def test_every_family_gets_a_verdict_and_margins_on_the_simulated_plant():
    out = _certify("paper/comprehensive", "--json")
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)["controllers"]
    assert set(report) == {"PIDpaper", "PID", "FLC", "FAPID", "DFFL"}
    for name, entry in report.items():
        assert entry["stable"] is True, name
        assert set(entry["margins"]) == {"speed", "pitch", "heading"}, name
        for m in entry["margins"].values():
            assert m["ms"] >= 1.0  # a sensitivity peak is never below 1 (S -> 1 at high frequency)
    assert report["FLC"]["methods"]["heading"] == "FLC slope sector on the operating envelope"
    assert report["FLC"]["flc_sectors"]["heading"]["stable"] is True  # gated at its sector's corners
    assert report["FAPID"]["n_vertices"] > 1  # the reachable gains, not a point
    # the tuned families meet the robustness target, the paper's printed gains need not
    for name in ("PID", "FLC", "FAPID"):
        assert report[name]["passed"] is True, name


def test_paper_radian_reading_of_the_depth_gains_is_unstable_and_the_exit_code_says_so():
    out = _certify("paper/depth_radian", "-c", "PIDpaper", "--json")
    assert out.returncode == 1
    rep = json.loads(out.stdout)["controllers"]["PIDpaper"]
    assert rep["stable"] is False and rep["spectral_radius"] > 1.0
    # its dominant mode is the ~1.4 rad/s pitch-heave oscillation the kernel shows as a limit cycle
    re, im = rep["dominant_continuous"]
    assert re > 0 and 1.2 < abs(im) < 1.6
    ok = _certify("paper/depth", "-c", "PIDpaper", "--json")
    assert ok.returncode == 0 and json.loads(ok.stdout)["controllers"]["PIDpaper"]["stable"] is True


def test_dffl_is_certified_by_its_linearisation():
    out = _certify("paper/waves", "-c", "DFFL", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["controllers"]["DFFL"]["methods"]["heading"].startswith("DFFL")


def test_unknown_controller_is_a_clear_error_with_exit_2():
    out = _certify("paper/depth", "-c", "NOPE")
    assert out.returncode == 2
    assert "NOPE" in out.stderr and "Traceback" not in out.stderr


def test_continuous_certificate_is_still_available():
    out = _certify("paper/depth", "-c", "PIDpaper", "--continuous", "--json")
    assert out.returncode == 0, out.stderr
    cont = json.loads(out.stdout)["controllers"]["PIDpaper"]["continuous"]
    assert "channels" in cont and "depth" in cont["channels"]
