"""Property tests (hypothesis) of the fuzzy systems: laws that hold for all inputs."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from auvtrack.fuzzy import FuzzySystem, seven_terms, standard_flc, table1

KP, KI, KD = table1()
FLC = standard_flc()
FLC_H = standard_flc(defuzzifier="height")
SYSTEMS = (KP, KI, KD, FLC, FLC_H)

inside = st.floats(-3.0, 3.0, allow_nan=False)
anywhere = st.floats(-1e6, 1e6, allow_nan=False)
system = st.sampled_from(SYSTEMS)


@settings(max_examples=300, deadline=None)
@given(system, anywhere, anywhere)
def test_output_inside_universe(s, e, ec):
    lo, hi = s.output_range
    y = s.evaluate(e, ec)
    assert lo <= y <= hi


@settings(max_examples=200, deadline=None)
@given(system, st.floats(3.0, 1e9), inside)
def test_clamping_beyond_universe(s, big, ec):
    assert s.evaluate(big, ec) == s.evaluate(3.0, ec)
    assert s.evaluate(-big, ec) == s.evaluate(-3.0, ec)
    assert s.evaluate(ec, big) == s.evaluate(ec, 3.0)
    assert s.evaluate(ec, big, use_table=True) == s.evaluate(ec, 3.0, use_table=True)


@settings(max_examples=300, deadline=None)
@given(inside, inside)
def test_flc_is_odd(e, ec):
    """The MacVicar-Whelan table is antisymmetric, the default MFs and grid symmetric: f(-x) = -f(x)."""
    assert abs(FLC.evaluate(-e, -ec) + FLC.evaluate(e, ec)) < 1e-12
    assert abs(FLC_H.evaluate(-e, -ec) + FLC_H.evaluate(e, ec)) < 1e-12


@settings(max_examples=200, deadline=None)
@given(system, inside, inside)
def test_firing_weights_partition(s, e, ec):
    """The normalised rule weights of ``firing`` sum to 1; the strongest rule pairs the top terms."""
    rows = s.firing(e, ec)
    assert abs(sum(r["weight"] for r in rows) - 1.0) < 1e-12
    me = s.inputs[0].memberships(e)
    mc = s.inputs[1].memberships(ec)
    # every rule base here is the full 7x7 table: the strongest rule is (argmax mu_e, argmax mu_ec)
    assert rows[0]["strength"] == min(me.max(), mc.max())
    assert rows[0]["strength"] >= 0.5 - 1e-12


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=1, max_size=20), st.lists(st.floats(-3, 3), min_size=1, max_size=20))
def test_table_path_inside_universe(es, ecs):
    """The table path interpolates exact node values, so it stays inside the output universe (any shape)."""
    for s in (KP, FLC):
        e = np.array(es)[:, None]
        ec = np.array(ecs)[None, :]
        lo, hi = s.output_range
        t = s.evaluate(e, ec, use_table=True)
        assert t.shape == (len(es), len(ecs))
        assert np.all((t >= lo) & (t <= hi))


@settings(max_examples=50, deadline=None)
@given(st.floats(0.2, 5.0), inside, inside)
def test_scaling_universes_scales_flc(scale, e, ec):
    """Scaling input universes by s is the same as dividing the inputs by s (centres and widths scale)."""
    sc = FuzzySystem(
        seven_terms("e", (-3 * scale, 3 * scale)),
        seven_terms("ec", (-3 * scale, 3 * scale)),
        FLC.output,
        table=[" ".join(r) for r in FLC.rule_table()],
    )
    assert abs(sc.evaluate(e * scale, ec * scale) - FLC.evaluate(e, ec)) < 1e-9
