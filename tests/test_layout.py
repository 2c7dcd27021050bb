"""Named layouts of the kernel's packed rows (auvtrack.layout): indices, packing by name, numba, C enums."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from auvtrack.control.laws import CP, CS
from auvtrack.disturbance.waves import WAVE
from auvtrack.guidance.config import GUIDE
from auvtrack.layout import c_enums, entry_names, fields, layout, pack, size, unpack
from auvtrack.model.actuators import ACT, ActuatorConfig
from auvtrack.model.params import VP, paper_auv
from auvtrack.sim.kernel import ACC, LOOP, REF, SIG

DEMO = layout("Demo", [("a", "m", "first"), ("span", 3, "s", "three entries"), ("b", "-", "last")])
ALL = [CP, CS, VP, ACT, WAVE, GUIDE, LOOP, REF, SIG, ACC]


def test_indices_follow_the_declaration_and_spans():
    assert (DEMO.a, DEMO.span, DEMO.b) == (0, 1, 4)
    assert size(DEMO) == 5
    assert entry_names(DEMO) == ("a", "span[0]", "span[1]", "span[2]", "b")


@pytest.mark.parametrize("lay", ALL, ids=lambda lay: type(lay).__name__)
def test_every_kernel_layout_is_contiguous_and_documented(lay):
    starts = [getattr(lay, f.name) for f in fields(lay)]
    ends = [s + f.size for s, f in zip(starts, fields(lay), strict=True)]
    assert starts[0] == 0 and starts[1:] == ends[:-1] and ends[-1] == size(lay)
    assert all(f.unit and f.doc for f in fields(lay))


def test_pack_and_unpack_by_name():
    row = pack(DEMO, {"a": 2.0, "span": [1.0, 2.0, 3.0]})
    assert row.tolist() == [2.0, 1.0, 2.0, 3.0, 0.0]
    back = unpack(DEMO, row)
    assert back["a"] == 2.0 and back["b"] == 0.0 and back["span"].tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(KeyError, match="'c'"):
        pack(DEMO, {"c": 1.0})
    with pytest.raises(KeyError, match="'b'"):
        pack(DEMO, {"a": 1.0, "span": 0.0}, default=None)
    with pytest.raises(ValueError, match="duplicate"):
        layout("Bad", [("a", "m", "x"), ("a", "m", "y")])


def test_configs_pack_their_rows_by_name():
    p = paper_auv()
    row = unpack(VP, p.pack())
    assert row["m11"] == p.m - p.X_udot and row["gmlb"] == pytest.approx(p.GM_L * p.B)
    a = unpack(ACT, ActuatorConfig(tau_u_max=500.0).pack((1.0, 2.0, 3.0)))
    assert a["tauu_max"] == 500.0 and (a["init_u"], a["init_d"], a["init_r"]) == (1.0, 2.0, 3.0)


@njit(cache=False)
def _read_by_name(row):
    return row[DEMO.a] + 10.0 * row[DEMO.span + 2] + 100.0 * row[DEMO.b]


def test_numba_reads_fields_by_name():
    row = np.array([1.0, 0.0, 0.0, 2.0, 3.0])
    assert _read_by_name(row) == 1.0 + 20.0 + 300.0


def test_c_enums_give_the_same_indices():
    text = c_enums(DEMO, "D_", "N_DEMO")
    assert text == "enum { D_A = 0, D_SPAN = 1, D_B = 4, N_DEMO = 5 };\n"


def test_the_navigation_view_is_laid_out_as_the_5dof_state():
    # the EKF evaluates its process model with the 5-DOF model's own kinematics on the view
    from auvtrack.model.paper5dof import STATE
    from auvtrack.navigation.layouts import VIEW

    assert VIEW._fields == STATE._fields
