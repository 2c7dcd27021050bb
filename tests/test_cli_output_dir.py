"""`--out` must be a directory: refused up front, with exit code 2, before any simulation."""

import subprocess
import sys


def test_out_that_is_a_file_is_refused_before_any_work(tmp_path):
    target = tmp_path / "not_a_dir"
    target.write_text("keep me")
    for cmd in (["reproduce", "--only", "speed"], ["run", "paper/speed"]):
        out = subprocess.run(
            [sys.executable, "-m", "auvtrack.cli", *cmd, "--out", str(target)], capture_output=True, text=True
        )
        assert out.returncode == 2 and "--out" in out.stderr and "Traceback" not in out.stderr
        assert target.read_text() == "keep me"
