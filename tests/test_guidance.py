"""Pursuit guidance (paper Section 4.3) and heading-error wrapping through the kernel."""

from __future__ import annotations

import math

import numpy as np
import pytest

import auvtrack
from auvtrack.guidance.pursuit import pursuit_heading

PI = math.pi


@pytest.mark.parametrize(
    ("x", "y", "xr", "yr", "expected"),
    [
        (0.0, 0.0, 10.0, 0.0, 0.0),  # north (x ahead)
        (0.0, 0.0, 0.0, 10.0, PI / 2),  # east
        (0.0, 0.0, 10.0, 10.0, PI / 4),  # first quadrant
        (0.0, 0.0, -10.0, 10.0, 3 * PI / 4),  # second
        (0.0, 0.0, -10.0, -10.0, -3 * PI / 4),  # third
        (0.0, 0.0, 10.0, -10.0, -PI / 4),  # fourth
        (0.0, 0.0, -10.0, 0.0, PI),  # behind: atan2(+0, -10) = +pi, the (-pi, pi] convention
        (5.0, -3.0, 5.0 + math.sqrt(3.0), -2.0, PI / 6),  # offset origin, 30 deg
        (1.0, 1.0, 1.0, -4.0, -PI / 2),
    ],
)
def test_pursuit_heading_hand_values(x, y, xr, yr, expected):
    assert pursuit_heading(x, y, xr, yr, 123.0, 0.5) == pytest.approx(expected, abs=1e-15)


def test_min_distance_holds_the_previous_reference():
    prev = 0.7
    # nearer than min_distance (0.5 m): hold
    assert pursuit_heading(0.0, 0.0, 0.3, 0.3, prev, 0.5) == prev
    assert pursuit_heading(2.0, 2.0, 2.0, 2.0, prev, 0.5) == prev  # on the point: atan2 would be meaningless
    # at and beyond min_distance: the bearing
    assert pursuit_heading(0.0, 0.0, 0.0, -0.5, prev, 0.5) == pytest.approx(-PI / 2)
    assert pursuit_heading(0.0, 0.0, -0.6, 0.0, prev, 0.5) == pytest.approx(PI)
    # a larger min_distance holds farther out
    assert pursuit_heading(0.0, 0.0, 3.0, 0.0, prev, 5.0) == prev


def test_kernel_heading_reference_is_the_pursuit_bearing():
    """In paper/horizontal the recorded psi_ref is atan2(y_r - y, x_r - x) at every sample (computed here)."""
    r = auvtrack.simulate("paper/horizontal", "PID")
    bearing = np.arctan2(r["y_ref"] - r["y"], r["x_ref"] - r["x"])
    far = np.hypot(r["y_ref"] - r["y"], r["x_ref"] - r["x"]) >= 0.5
    assert far.all()
    np.testing.assert_allclose(r["psi_ref"], bearing, rtol=0, atol=1e-12)
    # and the heading error is wrap(psi_ref - psi)
    wrapped = np.angle(np.exp(1j * (r["psi_ref"] - r["psi"])))
    np.testing.assert_allclose(r["e_heading"], wrapped, rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    ("psi0", "target", "sign"), [(-179.0, 179.0, -1.0), (179.0, -179.0, 1.0), (170.0, -100.0, 1.0)]
)
def test_heading_error_wraps_and_the_vehicle_turns_the_short_way(psi0, target, sign):
    r = auvtrack.simulate(
        "paper/speed",
        "PID",
        overrides={
            "loops": ["heading"],
            "compared_loops": [],
            # gains of their own, stable at the 1 m/s this runs at: the wrap is under test, not a tuning
            "controllers.PID.heading": {"type": "PID", "kp": 160.0, "ki": 7.0, "kd": 90.0},
            "guidance.mode": "none",
            "initial.psi_deg": psi0,
            "reference.heading_deg": {"kind": "constant", "value": target},
            "simulation.duration": 60.0,
        },
    )
    short = (target - psi0 + 180.0) % 360.0 - 180.0  # the short way, in degrees
    assert abs(short) < 180.0 and np.sign(short) == sign
    e = np.degrees(r["e_heading"])
    assert e[0] == pytest.approx(short, abs=1e-9)
    psi = np.degrees(r["psi"])  # the state is not wrapped: it shows which way the vehicle turned
    assert np.sign(r["r"][5]) == sign
    assert psi[-1] == pytest.approx(psi0 + short, abs=0.5)
    # never swung the long way round: psi stays between the start and the target (plus a small overshoot)
    lo, hi = sorted((psi0, psi0 + short))
    assert psi.min() > lo - 0.5 * abs(short) - 1.0 and psi.max() < hi + 0.5 * abs(short) + 1.0


def test_every_guidance_mode_has_a_kernel_code_and_packs_its_row():
    from typing import get_args

    from auvtrack.guidance import Guidance, Path
    from auvtrack.guidance.config import GUIDE, GUIDE_CODES, N_GUID
    from auvtrack.guidance.paths import PATH_NONE, PATH_SINUSOID

    modes = get_args(Guidance.model_fields["mode"].annotation)
    assert set(modes) == set(GUIDE_CODES) and len(set(GUIDE_CODES.values())) == len(modes)
    row = Guidance(mode="pursuit", min_distance=2.0).pack(Path(kind="sinusoid", amplitude=3.0, wavelength=40.0))
    assert row.shape == (N_GUID,) and row[GUIDE.mode] == GUIDE_CODES["pursuit"] and row[GUIDE.min_dist] == 2.0
    assert row[GUIDE.path_kind] == PATH_SINUSOID and row[GUIDE.path_wl] == 40.0
    assert Guidance().pack()[GUIDE.path_kind] == PATH_NONE
