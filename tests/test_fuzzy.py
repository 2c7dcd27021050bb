"""Tests of auvtrack.fuzzy: membership functions, variables, systems, Table 1, the FLC table, banks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from auvtrack import fuzzy
from auvtrack.errors import ConfigError
from auvtrack.fuzzy import (
    FuzzySystem,
    Gaussian,
    LeftShoulder,
    LinguisticVariable,
    RightShoulder,
    Trapezoid,
    Triangle,
    compile_bank,
    seven_terms,
    standard_flc,
    table1,
    table_error,
)
from auvtrack.fuzzy.compiled import (
    FIRING_EPS,
    MAX_TERMS,
    eval_exact,
    eval_exact_many,
    eval_table,
    fuzzy_eval,
    mf_value,
)

# The paper's Table 1, typed in from the paper text (rows E = NB..PB, columns EC = NB..PB), independently of
# auvtrack.fuzzy.table1.
PAPER_DKP = """
NB PB PB PM PM PS Z Z
NM PB PB PM PS PS Z NS
NS PM PM PM PS Z NS NS
Z PM PM PS Z NS NM NM
PS PS PS Z NS NS NM NM
PM PS Z NS NM NM NM NB
PB Z Z NM NM NM NB NB
"""
PAPER_DKI = """
NB NB NB NM NM NS Z Z
NM NB NB NM NS NS Z Z
NS NB NM NS NS Z PS PS
Z NM NM NS Z PS PM PM
PS NM NS Z PS PS PM PB
PM Z Z PS PS PM PB PB
PB Z Z PS PM PM PB PB
"""
PAPER_DKD = """
NB PS NS NB NB NB NM PS
NM PS NS NB NM NM NS Z
NS Z NS NM NM NS NS Z
Z Z NS NS NS NS NS Z
PS Z Z Z Z Z Z Z
PM PB NS PS PS PS PS PB
PB PB PM PM PM PS PS PM
"""
TERMS = ("NB", "NM", "NS", "Z", "PS", "PM", "PB")


def _parse_paper(text: str) -> list[list[str]]:
    rows = [line.split() for line in text.strip().splitlines()]
    assert [r[0] for r in rows] == list(TERMS)
    return [r[1:] for r in rows]


# ----------------------------------------------------------------------------------------------------
# membership
ALL_MFS = [
    Triangle(-1.0, 0.5, 2.0),
    Triangle(0.0, 0.0, 1.0),
    Triangle(-1.0, 1.0, 1.0),
    Gaussian(0.3, 0.7),
    Trapezoid(-2.0, -1.0, 0.5, 2.0),
    Trapezoid(-1.0, -1.0, 0.0, 1.0),
    LeftShoulder(-1.0, 0.5),
    RightShoulder(-0.5, 1.5),
]


@pytest.mark.parametrize("mf", ALL_MFS, ids=lambda m: repr(m))
def test_mf_numpy_matches_compiled(mf):
    rng = np.random.default_rng(3)
    xs = np.concatenate([rng.uniform(-3, 3, 500), np.array(mf.breakpoints()), [-3.0, 3.0]])
    p = mf.packed()
    compiled = np.array([mf_value(p, x) for x in xs])
    if isinstance(mf, Gaussian):  # numpy's vectorised exp may differ from libm's by one ulp
        np.testing.assert_allclose(mf(xs), compiled, rtol=5e-16, atol=0)
    else:
        np.testing.assert_array_equal(mf(xs), compiled)
    assert isinstance(mf(0.1), float)
    assert mf(xs.reshape(-1, 1)).shape == (xs.size, 1)
    assert np.all((mf(xs) >= 0) & (mf(xs) <= 1))


def test_mf_values_by_hand():
    t = Triangle(-1.0, 0.5, 2.0)
    assert t(-1.0) == 0.0 and t(0.5) == 1.0 and t(2.0) == 0.0
    assert t(-0.25) == pytest.approx(0.5) and t(1.25) == pytest.approx(0.5)
    g = Gaussian(1.0, 2.0)
    assert g(3.0) == pytest.approx(math.exp(-0.5))
    z = Trapezoid(0.0, 1.0, 2.0, 4.0)
    assert z(0.5) == 0.5 and z(1.5) == 1.0 and z(3.0) == 0.5 and z(5.0) == 0.0
    assert LeftShoulder(0.0, 2.0)(-5.0) == 1.0 and LeftShoulder(0.0, 2.0)(1.5) == 0.25
    assert RightShoulder(0.0, 2.0)(5.0) == 1.0 and RightShoulder(0.0, 2.0)(0.5) == 0.25


@pytest.mark.parametrize(
    "build, field",
    [
        (lambda: Triangle(0.0, -1.0, 1.0), "triangle.b"),
        (lambda: Triangle(0.0, 1.0, 0.5), "triangle.c"),
        (lambda: Triangle(1.0, 1.0, 1.0), "triangle.c"),
        (lambda: Gaussian(0.0, 0.0), "gaussian.sigma"),
        (lambda: Gaussian(0.0, -1.0), "gaussian.sigma"),
        (lambda: Gaussian(float("nan"), 1.0), "gaussian.c"),
        (lambda: Trapezoid(0.0, 2.0, 1.0, 3.0), "trapezoid.c"),
        (lambda: LeftShoulder(1.0, 1.0), "left_shoulder.b"),
        (lambda: RightShoulder(2.0, 1.0), "right_shoulder.b"),
    ],
)
def test_mf_validation(build, field):
    with pytest.raises(ConfigError) as exc:
        build()
    assert exc.value.field == field


@pytest.mark.parametrize("mf", ALL_MFS, ids=lambda m: repr(m))
def test_mf_alpha_cut_is_the_level_set(mf):
    xs = np.linspace(-3, 3, 6001)
    for t in (0.01, 0.3, 0.9):
        lo, hi = mf.alpha_cut(t)
        inside = (xs >= lo) & (xs <= hi)
        v = mf(xs)
        assert np.all(v[inside] >= t - 1e-12)
        assert np.all(v[~inside] < t + 1e-12)


def test_mf_dict_round_trip():
    for mf in ALL_MFS:
        assert fuzzy.mf_from_dict(json.loads(json.dumps(mf.to_dict()))) == mf
    with pytest.raises(ConfigError):
        fuzzy.mf_from_dict({"type": "sigmoid", "params": {}})
    with pytest.raises(ConfigError):
        fuzzy.mf_from_dict({"type": "gaussian", "params": {"c": 0.0}})


# ------------------------------------------------------------------------------------------------------
# variables
def test_seven_terms_defaults():
    v = seven_terms("e")
    assert v.term_names == TERMS
    assert v.universe == (-3.0, 3.0)
    assert isinstance(v.terms["NB"], Gaussian) and isinstance(v.terms["PB"], Gaussian)
    assert v.terms["NB"].c == -3.0 and v.terms["PB"].c == 3.0
    for k, n in enumerate(TERMS[1:-1], start=1):
        assert v.terms[n] == Triangle(k - 4.0, k - 3.0, k - 2.0)
    # end Gaussians cross their neighbour at 0.5 at the midpoint, as the triangles do
    assert v.terms["NB"](-2.5) == pytest.approx(0.5, abs=1e-12)
    assert v.terms["NM"](-2.5) == pytest.approx(0.5)
    assert v.terms["NB"](-2.0) == pytest.approx(1 / 16)
    # inner region is a partition of unity
    xs = np.linspace(-2, 2, 401)
    np.testing.assert_allclose(v.memberships(xs)[1:-1].sum(axis=0), 1.0, atol=1e-12)


def test_seven_terms_configurable_and_validated():
    v = seven_terms("x", (0.0, 12.0), widths=[1.0, None, 0.5, None, None, None, 3.0])
    assert v.terms["NB"] == Gaussian(0.0, 1.0) and v.terms["PB"] == Gaussian(12.0, 3.0)
    assert v.terms["NS"] == Triangle(3.5, 4.0, 4.5)
    assert v.terms["NM"] == Triangle(0.0, 2.0, 4.0)
    c = seven_terms("x", centres=[-3, -1.5, -0.5, 0, 0.5, 1.5, 3])
    assert c.terms["NS"] == Triangle(-1.5, -0.5, 0.0)
    with pytest.raises(ConfigError) as exc:
        seven_terms("x", centres=[0, 0, 1, 2, 3, 4, 5])
    assert exc.value.field == "x.centres"
    with pytest.raises(ConfigError):
        seven_terms("x", (1.0, -1.0))
    with pytest.raises(ConfigError):
        LinguisticVariable("x", (0.0, 1.0), {f"t{k}": Triangle(0, 0.5, 1) for k in range(MAX_TERMS + 1)})
    with pytest.raises(TypeError):
        v.terms["Q"] = Triangle(0, 1, 2)


def test_memberships_clamp():
    v = seven_terms("e")
    np.testing.assert_array_equal(v.memberships(10.0), v.memberships(3.0))
    assert v.memberships(np.zeros((2, 3))).shape == (7, 2, 3)


# --------------------------------------------------------------------------------------------------------
# Table 1
def test_table1_matches_paper_cell_by_cell():
    for system, text in zip(table1(), (PAPER_DKP, PAPER_DKI, PAPER_DKD), strict=True):
        paper = _parse_paper(text)
        ours = system.rule_table()
        assert len(ours) == 7
        for i in range(7):
            for j in range(7):
                assert ours[i][j] == paper[i][j], (system.name, TERMS[i], TERMS[j])
        assert len(system.rules) == 49


def test_table1_systems_shape():
    kp, ki, kd = table1()
    assert (kp.name, ki.name, kd.name) == ("dKp", "dKi", "dKd")
    for s in (kp, ki, kd):
        assert s.input_ranges == ((-3.0, 3.0), (-3.0, 3.0))
        assert s.output_range == (-3.0, 3.0)
        assert s.defuzzifier == "centroid"
        assert s.output.term_names == TERMS


def _centroid_pl(xs, ys):
    """Exact centroid of the piecewise-linear function through (xs, ys) (closed form per segment)."""
    area = moment = 0.0
    for x0, x1, y0, y1 in zip(xs[:-1], xs[1:], ys[:-1], ys[1:], strict=True):
        h = x1 - x0
        area += h * (y0 + y1) / 2
        moment += h * (y0 * (2 * x0 + x1) + y1 * (x0 + 2 * x1)) / 6
    return moment / area


def test_hand_derived_table1_dkp():
    """dKp at (e, ec) = (0.25, 0): Z fires 0.75 (Z,Z -> Z), PS fires 0.25 (PS,Z -> NS).

    Aggregate (piecewise linear): 0 at -2, 0.25 on [-1.75, -0.75], up to 0.75 at -0.25, 0.75 on [-0.25, 0.25],
    down to 0 at 1. Area 19/16, moment -11/32, centroid -11/38 (computed by hand). Gaussian tail:
    PB(e = 0.25) = 2^-30.25 (2.75 spacings from its centre) fires (PB, Z) -> NM, which adds w on [-3, -2]
    (area w, moment -2.5 w); other tails are <= 2^-36.
    """
    kp = table1(resolution=24001)[0]  # h = 2.5e-4: every kink of the aggregate is a grid node
    w = 2.0**-30.25
    assert kp.evaluate(0.25, 0.0) == pytest.approx((-11 / 32 - 2.5 * w) / (19 / 16 + w), abs=2e-10)
    assert kp.evaluate(0.25, 0.0) == pytest.approx(-11 / 38, abs=2e-9)
    xs = [-2, -1.75, -0.75, -0.25, 0.25, 1]
    assert _centroid_pl(xs, [0, 0.25, 0.25, 0.75, 0.75, 0]) == pytest.approx(-11 / 38, abs=1e-15)
    fired = kp.firing(0.25, 0.0)
    assert [(r["e_term"], r["ec_term"], r["out_term"]) for r in fired[:2]] == [
        ("Z", "Z", "Z"),
        ("PS", "Z", "NS"),
    ]
    assert fired[0]["strength"] == 0.75 and fired[1]["strength"] == 0.25
    assert all(r["strength"] < 1e-9 for r in fired[2:])
    assert sum(r["weight"] for r in fired) == pytest.approx(1.0)


def test_hand_derived_flc():
    """FLC at (0.5, 0): Z,Z -> Z and PS,Z -> PS both fire 0.5; output terms spaced 1/3 on (-1, 1).

    Aggregate: 0 at -1/3, 0.5 on [-1/6, 1/2], 0 at 2/3: symmetric about 1/6, so the centroid is 1/6.
    Area A = 5/12, moment M = A / 6. Gaussian tail: PB(e = 0.5) = exp(-(2.5 h)^2 / (2 sigma^2)) = 2^-25
    exactly
    (sigma = h / (2 sqrt(2 ln 2))), rule (PB, Z) -> PB clips the PB output Gaussian at w = 2^-25, which is >=
    w
    for u >= 1/6 and adds w on (2/3, 1] (area w/3, moment 5w/18). Other tails are <= 2^-36.
    At (-3, 3) the fired rules are symmetric about u = 0, so the output is 0.
    """
    u = standard_flc(resolution=24001)  # kinks of the aggregate on grid nodes
    w = 2.0**-25
    assert u.firing(0.5, 0.0)[2]["strength"] == pytest.approx(w, rel=1e-12)
    assert u.evaluate(0.5, 0.0) == pytest.approx((5 / 72 + 5 * w / 18) / (5 / 12 + w / 3), abs=2e-10)
    assert u.evaluate(-3.0, 3.0) == pytest.approx(0.0, abs=1e-12)
    # height defuzzifier: (0.5 * 0 + 0.5 * 1/3 + w * 1) / (0.5 + 0.5 + w), the PB tail rule at its peak 1
    assert standard_flc(defuzzifier="height").evaluate(0.5, 0.0) == pytest.approx((1 / 6 + w) / (1 + w), abs=1e-10)


def test_height_is_weighted_average_of_peaks():
    kp = table1(defuzzifier="height")[0]
    rng = np.random.default_rng(5)
    for e, ec in rng.uniform(-3, 3, (50, 2)):
        fired = kp.firing(e, ec)
        peaks = {n: mf.peak for n, mf in kp.output.terms.items()}
        expect = sum(r["strength"] * peaks[r["out_term"]] for r in fired) / sum(r["strength"] for r in fired)
        assert kp.evaluate(e, ec) == pytest.approx(expect, abs=1e-12)


def test_flc_table_is_macvicar_whelan():
    u = standard_flc()
    tab = u.rule_table()
    for i in range(7):
        for j in range(7):
            assert tab[i][j] == TERMS[min(max(i + j - 3, 0), 6)]
    assert fuzzy.FLC_TABLE[0] == "NB NB NB NB NM NS Z"
    assert u.output_range == (-1.0, 1.0)


# ---------------------------------------------------------------------------------------------- centroid
# accuracy
def test_centroid_grid_error_bound_and_order():
    """Stated bound (system module doc): the default 201-point grid is within 1e-3 (abs) of a 20001-point
    reference for the Table-1 systems; the error is second order (about 4x smaller per halving of h)."""
    rng = np.random.default_rng(11)
    e = rng.uniform(-3, 3, 3000)
    ec = rng.uniform(-3, 3, 3000)
    refs = [s.evaluate(e, ec) for s in table1(resolution=20001)]
    errs = {}
    for res in (101, 201, 401):
        errs[res] = max(np.abs(s.evaluate(e, ec) - r).max() for s, r in zip(table1(resolution=res), refs, strict=True))
    assert errs[201] < 1e-3
    assert errs[201] / 6.0 < 2e-4
    assert errs[101] / errs[201] > 3.0 and errs[201] / errs[401] > 3.0


# -------------------------------------------------------------------------------------------------------
# evaluate
def test_evaluate_shapes_and_scalars():
    kp = table1()[0]
    assert isinstance(kp.evaluate(0.1, 0.2), float)
    out = kp.evaluate(np.linspace(-1, 1, 6).reshape(2, 3), 0.5)
    assert out.shape == (2, 3)
    np.testing.assert_array_equal(out[1, 2], kp.evaluate(1.0, 0.5))
    assert kp(0.3, -0.2) == kp.evaluate(0.3, -0.2)
    with pytest.raises(ConfigError):
        kp.evaluate(float("nan"), 0.0)


def test_evaluate_matches_python_reference():
    """A slow, obviously-correct numpy Mamdani centroid (same grid, trapezoid) vs the compiled path."""
    kp = table1()[2]
    grid, mu, _ = kp.output_samples()
    rng = np.random.default_rng(2)
    for e, ec in rng.uniform(-3.5, 3.5, (200, 2)):
        me = kp.inputs[0].memberships(e)
        mc = kp.inputs[1].memberships(ec)
        agg = np.zeros_like(grid)
        for i, j, k in kp.rule_indices:
            w = min(me[i], mc[j])
            agg = np.maximum(agg, np.minimum(w, mu[k]))
        ref = np.trapezoid(grid * agg, grid) / np.trapezoid(agg, grid)
        assert kp.evaluate(e, ec) == pytest.approx(ref, abs=1e-10)


def test_kernel_entry_points_agree():
    systems = table1()
    bank = compile_bank(systems, table_size=25)
    for s, sysm in enumerate(systems):
        for e, ec in [(0.3, -1.2), (2.9, 2.9), (-5.0, 0.0)]:
            x = eval_exact(bank, s, e, ec)
            assert x == pytest.approx(sysm.evaluate(e, ec), abs=1e-14)
            assert fuzzy_eval(bank, s, e, ec, False) == x
            assert fuzzy_eval(bank, s, e, ec, True) == eval_table(bank, s, e, ec)


# ----------------------------------------------------------------------------------------------------
# coverage
def test_sparse_rule_base_rejected_naming_region():
    e, ec, out = seven_terms("e"), seven_terms("ec"), seven_terms("u")
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(e, ec, out, rules=[("Z", "Z", "Z")])
    assert exc.value.field == "rules"
    assert "no rule fires" in exc.value.reason and "e in [" in exc.value.reason
    # full table but for one inner cell: the hole around (e, ec) = (1, -1) is found and named
    rows = [r.split() for r in fuzzy.FLC_TABLE]
    rows[4][2] = "-"
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(e, ec, out, table=rows)
    assert "e = 1," in exc.value.reason and "ec = -1;" in exc.value.reason
    assert "e in [0.999, 1.001], ec in [-1.001, -0.999]" in exc.value.reason


def test_coverage_exact_on_shoulders():
    out = seven_terms("u")
    # overlapping shoulders: N + P = 1 everywhere, the 2x2 base covers the box
    x = LinguisticVariable("x", (-1.0, 1.0), {"N": LeftShoulder(-0.5, 0.5), "P": RightShoulder(-0.5, 0.5)})
    rules = [("N", "N", "NB"), ("P", "P", "PB"), ("N", "P", "Z"), ("P", "N", "Z")]
    assert len(FuzzySystem(x, x, out, rules=rules).rules) == 4
    # dropping (N, P) leaves the corner e < 0.5 - 2t, ec > -0.5 + 2t (t = min_firing) uncovered
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(x, x, out, rules=rules[:2] + rules[3:])
    assert "e = -1," in exc.value.reason
    assert "e in [-1, -0.499], ec in [0.499, 1]" in exc.value.reason
    # shoulders that only touch at 0: nothing fires on the line e = 0 (a set of zero area, still found)
    y = LinguisticVariable("y", (-1.0, 1.0), {"N": LeftShoulder(-1.0, 0.0), "P": RightShoulder(0.0, 1.0)})
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(y, y, out, rules=rules, min_firing=1e-9)
    assert "e = 0," in exc.value.reason or "ec = 0;" in exc.value.reason


def test_rule_errors():
    e, ec, out = seven_terms("e"), seven_terms("ec"), seven_terms("u")
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(e, ec, out, table=[r.replace("PB", "PX") for r in fuzzy.FLC_TABLE])
    assert "PX" in str(exc.value)
    with pytest.raises(ConfigError):
        FuzzySystem(e, ec, out, table=fuzzy.FLC_TABLE[:6])
    dup = [(a, b, c) for a, b, c in standard_flc().rules] + [("Z", "Z", "PB")]
    with pytest.raises(ConfigError) as exc:
        FuzzySystem(e, ec, out, rules=dup)
    assert "duplicate" in exc.value.reason
    with pytest.raises(ConfigError):
        FuzzySystem(e, ec, out, table=fuzzy.FLC_TABLE, defuzzifier="mom")
    with pytest.raises(ConfigError):
        FuzzySystem(e, ec, out, table=fuzzy.FLC_TABLE, resolution=2)
    with pytest.raises(ConfigError):
        FuzzySystem(e, ec, out)


def test_triples_and_table_give_the_same_system():
    a = standard_flc()
    b = FuzzySystem(*a.inputs, a.output, rules=list(reversed(a.rules)), name="u")
    assert a.to_dict() == b.to_dict()


# -------------------------------------------------------------------------------------------------
# serialisation
@pytest.mark.parametrize("system", [*table1(), standard_flc(defuzzifier="height")], ids=lambda s: s.name)
def test_dict_round_trip(system):
    d = system.to_dict()
    text = json.dumps(d)
    back = FuzzySystem.from_dict(json.loads(text))
    assert back.to_dict() == d
    assert back.to_dict() == FuzzySystem.from_dict(back.to_dict()).to_dict()
    rng = np.random.default_rng(0)
    e, ec = rng.uniform(-3, 3, (2, 500))
    np.testing.assert_array_equal(back.evaluate(e, ec), system.evaluate(e, ec))
    assert d["operators"] == {"and": "min", "implication": "min", "aggregation": "max"}
    assert d["inputs"][0]["terms"][0] == {
        "name": "NB",
        "type": "gaussian",
        "params": {"c": -3.0, "sigma": d["inputs"][0]["terms"][0]["params"]["sigma"]},
    }


def test_from_dict_rejects_bad_input():
    d = table1()[0].to_dict()
    with pytest.raises(ConfigError) as exc:
        FuzzySystem.from_dict({**d, "operators": {"and": "prod", "implication": "min", "aggregation": "max"}})
    assert exc.value.field == "operators"
    bad = json.loads(json.dumps(d))
    bad["inputs"][0]["terms"][1]["params"]["b"] = 9.0
    with pytest.raises(ConfigError) as exc:
        FuzzySystem.from_dict(bad)
    assert exc.value.field.startswith("inputs[0].terms.NM")


# ------------------------------------------------------------------------------------------------- bank /
# tables
def test_compile_bank_layout():
    systems = [*table1(), standard_flc()]
    bank = compile_bank(systems, table_size=13)
    s_count = len(systems)
    g = systems[0].resolution
    assert bank.in_mf.shape == (s_count, 2, MAX_TERMS, 5)
    assert bank.rules.shape == (s_count, MAX_TERMS, MAX_TERMS)
    assert bank.out_mu.shape == (s_count, MAX_TERMS, g)
    assert bank.tables.shape == (s_count, 13, 13)
    np.testing.assert_array_equal(bank.n_terms, 7)
    assert (bank.rules[:, 7:, :] == -1).all() and (bank.rules[:, :, 7:] == -1).all()
    assert bank.rules[0, 0, 0] == TERMS.index("PB") and bank.rules[2, 5, 1] == TERMS.index("NS")
    for s, sysm in enumerate(systems):
        _, mu, _ = sysm.output_samples()
        for k in range(7):
            j0, j1 = bank.out_support[s, k]
            assert (mu[k, :j0] == 0).all() and (mu[k, j1:] == 0).all() and mu[k, j0] > 0 and mu[k, j1 - 1] > 0
            assert bank.out_centre[s, k] == sysm.output.terms[TERMS[k]].peak
    # the triangles' supports are their feet: NS of dKp on (-3, 3) is (-2, 0) -> grid indices 34..99
    assert tuple(bank.out_support[0, 2]) == (34, 100)
    # tables are the exact values at the nodes
    nodes = np.linspace(-3, 3, 13)
    ee, cc = np.meshgrid(nodes, nodes, indexing="ij")
    for s, sysm in enumerate(systems):
        np.testing.assert_allclose(bank.tables[s], sysm.evaluate(ee, cc), atol=1e-14)
    with pytest.raises(ConfigError):
        compile_bank([table1()[0], table1(resolution=301)[0]])


def test_table_error_shrinks_and_is_measured():
    kp = table1()[0]
    errs = [table_error(kp, n, n_probe=4000)["max_abs"] for n in (25, 49, 97)]
    assert errs[0] > errs[1] > errs[2]
    rep = table_error(kp, 121, n_probe=4000)
    assert rep["max_rel"] == pytest.approx(rep["max_abs"] / 6.0)
    e, ec = rep["argmax"]
    assert abs(kp.evaluate(e, ec, use_table=True, table_size=121) - kp.evaluate(e, ec)) == pytest.approx(rep["max_abs"])
    # independent spot check: table output is never farther from exact than the reported max on random points
    rng = np.random.default_rng(99)
    pe, pc = rng.uniform(-3, 3, (2, 2000))
    diff = np.abs(kp.evaluate(pe, pc, use_table=True, table_size=121) - kp.evaluate(pe, pc))
    assert diff.max() <= rep["max_abs"] * 1.5
    assert rep["max_rel"] < 0.01


def test_firing_eps_is_negligible():
    """Rule strengths <= FIRING_EPS are skipped; a reference that keeps them differs by < 1e-10."""
    kp = table1()[0]
    grid, mu, _ = kp.output_samples()
    rng = np.random.default_rng(4)
    worst = 0.0
    for e, ec in rng.uniform(-1, 1, (100, 2)):  # the middle: where only Gaussian tails reach NB / PB
        me, mc = kp.inputs[0].memberships(e), kp.inputs[1].memberships(ec)
        agg = np.zeros_like(grid)
        for i, j, k in kp.rule_indices:
            agg = np.maximum(agg, np.minimum(min(me[i], mc[j]), mu[k]))
        ref = np.trapezoid(grid * agg, grid) / np.trapezoid(agg, grid)
        worst = max(worst, abs(kp.evaluate(e, ec) - ref))
    assert FIRING_EPS == 1e-12
    assert worst < 1e-10


def test_eval_exact_many_matches_scalar_path():
    kp = table1()[1]
    rng = np.random.default_rng(8)
    e, ec = rng.uniform(-3, 3, (2, 300))
    out = np.empty(300)
    eval_exact_many(kp.bank, 0, e, ec, out)
    np.testing.assert_array_equal(out, [eval_exact(kp.bank, 0, a, b) for a, b in zip(e, ec, strict=True)])
