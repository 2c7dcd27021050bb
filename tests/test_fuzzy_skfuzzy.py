"""Parity of the Table-1 systems with scikit-fuzzy's Mamdani centroid (test-only dependency).

Discretisation: scikit-fuzzy works on discrete universe arrays. Every universe (e, ec, output) is
``np.linspace(-3, 3, 2401)`` (spacing 0.0025), so that every term centre and triangle foot (the integers
-3..3)
is a node: the antecedent degrees that skfuzzy interpolates from the sampled MFs are then exact for the
triangles
and within ~1e-7 for the Gaussians. Our systems use ``resolution=2401``: the same output grid. The only
remaining
differences are our trapezoidal centroid vs skfuzzy's per-segment piecewise-linear centroid (O(h^2) ~ 1e-6)
and
our FIRING_EPS = 1e-12 cut of Gaussian tails (< 1e-11). The MFs on the skfuzzy side are built with
``skfuzzy.membership.gaussmf`` / ``trimf`` from the parameters of our variables.

Speed: ``ControlSystemSimulation.compute()`` takes ~10-40 ms, so 150 points per system go through it (one
reused
simulation per system); the other 350 use skfuzzy's lower-level building blocks (``interp_membership`` for the
antecedents, ``np.fmin``/``np.fmax`` aggregation, ``skfuzzy.defuzz(..., "centroid")``).
"""

from __future__ import annotations

import numpy as np
import pytest

skfuzzy = pytest.importorskip("skfuzzy")
from skfuzzy import control as ctrl  # noqa: E402

from auvtrack.fuzzy import Gaussian, Triangle, table1  # noqa: E402

# skfuzzy 0.5 on numpy >= 2.4 warns inside its own aggregation (controlsystem.py); not ours to fix
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional arguments:DeprecationWarning")

N_COMPUTE = 150
N_TOTAL = 500
UNIVERSE = np.linspace(-3.0, 3.0, 2401)


def _sk_mf(mf, x):
    if isinstance(mf, Gaussian):
        return skfuzzy.membership.gaussmf(x, mf.c, mf.sigma)
    assert isinstance(mf, Triangle)
    return skfuzzy.membership.trimf(x, [mf.a, mf.b, mf.c])


def _sk_simulation(system):
    e = ctrl.Antecedent(UNIVERSE, "e")
    ec = ctrl.Antecedent(UNIVERSE, "ec")
    out = ctrl.Consequent(UNIVERSE, "out", defuzzify_method="centroid")
    for var, sk in ((system.inputs[0], e), (system.inputs[1], ec), (system.output, out)):
        for name, mf in var.terms.items():
            sk[name] = _sk_mf(mf, UNIVERSE)
    rules = [ctrl.Rule(e[a] & ec[b], out[c]) for a, b, c in system.rules]
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))


def _sk_lowlevel(system, e, ec):
    agg = np.zeros_like(UNIVERSE)
    me = {n: skfuzzy.interp_membership(UNIVERSE, _sk_mf(mf, UNIVERSE), e) for n, mf in system.inputs[0].terms.items()}
    mc = {n: skfuzzy.interp_membership(UNIVERSE, _sk_mf(mf, UNIVERSE), ec) for n, mf in system.inputs[1].terms.items()}
    out = {n: _sk_mf(mf, UNIVERSE) for n, mf in system.output.terms.items()}
    for a, b, c in system.rules:
        agg = np.fmax(agg, np.fmin(np.fmin(me[a], mc[b]), out[c]))
    return skfuzzy.defuzz(UNIVERSE, agg, "centroid")


@pytest.mark.parametrize("index", [0, 1, 2], ids=["dKp", "dKi", "dKd"])
def test_table1_matches_skfuzzy_centroid(index):
    system = table1(resolution=UNIVERSE.size)[index]
    rng = np.random.default_rng(100 + index)
    pts = rng.uniform(-3.0, 3.0, (N_TOTAL, 2))
    ours = system.evaluate(pts[:, 0], pts[:, 1])
    sim = _sk_simulation(system)
    theirs = np.empty(N_TOTAL)
    for k, (e, ec) in enumerate(pts):
        if k < N_COMPUTE:
            sim.input["e"] = e
            sim.input["ec"] = ec
            sim.compute()
            theirs[k] = sim.output["out"]
        else:
            theirs[k] = _sk_lowlevel(system, e, ec)
    lo, hi = system.output_range
    err = np.abs(ours - theirs) / (hi - lo)
    assert err.max() < 1e-3, (system.name, err.max(), pts[np.argmax(err)])
    # the two skfuzzy routes agree (compute() also inserts the clip crossings into the output universe before
    # its centroid, ``find_memberships``; that refinement moves the result by ~1e-6)
    for e, ec in pts[:5]:
        sim.input["e"] = e
        sim.input["ec"] = ec
        sim.compute()
        assert _sk_lowlevel(system, e, ec) == pytest.approx(sim.output["out"], abs=1e-5)
