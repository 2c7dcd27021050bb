"""Benchmark of fuzzy inference: auvtrack exact / table paths vs scikit-fuzzy and simpful, side by side.

Run ``python benchmarks/bench_fuzzy.py [--quick]``. Prints a table of per-pair / per-call times and ratios;
the
machines are shared and noisy, so compare the ratios of one run, never assert times.
"""

from __future__ import annotations

import sys

import numpy as np
from numba import njit

from auvtrack.fuzzy import Gaussian, table1
from auvtrack.fuzzy.compiled import eval_exact_many, eval_table_many, fuzzy_eval
from benchmarks.timing import best_time


# no cache=True: a cached caller is not recompiled when compiled.py changes (numba tracks only its own file)
@njit
def _fuzzy_loop(bank, e, ec, use_table):
    """The kernel's way of calling inference: one pair at a time inside compiled code."""
    acc = 0.0
    for n in range(e.shape[0]):
        acc += fuzzy_eval(bank, 0, e[n], ec[n], use_table)
    return acc


def _skfuzzy_sim(system):
    import skfuzzy
    from skfuzzy import control as ctrl

    u = np.linspace(-3, 3, system.resolution)

    def mf(m):
        if isinstance(m, Gaussian):
            return skfuzzy.membership.gaussmf(u, m.c, m.sigma)
        return skfuzzy.membership.trimf(u, [m.a, m.b, m.c])

    e, ec = ctrl.Antecedent(u, "e"), ctrl.Antecedent(u, "ec")
    out = ctrl.Consequent(u, "out", defuzzify_method="centroid")
    for var, sk in ((system.inputs[0], e), (system.inputs[1], ec), (system.output, out)):
        for name, m in var.terms.items():
            sk[name] = mf(m)
    rules = [ctrl.Rule(e[a] & ec[b], out[c]) for a, b, c in system.rules]
    # cache=False: skfuzzy otherwise memoises results by input, and a timing that repeats its inputs measures
    # dictionary look-ups, not inference
    return ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), cache=False)


def _simpful_system(system):
    import simpful as sf

    fs = sf.FuzzySystem(show_banner=False, verbose=False)
    for var in (*system.inputs, system.output):
        sets = []
        for name, m in var.terms.items():
            if isinstance(m, Gaussian):
                sets.append(sf.FuzzySet(function=sf.Gaussian_MF(m.c, m.sigma), term=name))
            else:
                sets.append(sf.FuzzySet(function=sf.Triangular_MF(m.a, m.b, m.c), term=name))
        fs.add_linguistic_variable(var.name, sf.LinguisticVariable(sets, universe_of_discourse=list(var.universe)))
    o = system.output.name
    fs.add_rules([f"IF (e IS {a}) AND (ec IS {b}) THEN ({o} IS {c})" for a, b, c in system.rules])
    return fs, o


def run(quick: bool = False) -> dict:
    """Measure the timings; returns a dict of microseconds per pair/call (``*_us_*``) and ratios."""
    n = 20_000 if quick else 100_000
    n_ext = 20 if quick else 100
    repeat = 3 if quick else 5
    kp = table1()[0]
    bank = kp.compile_table(121)
    rng = np.random.default_rng(0)
    e = rng.uniform(-3, 3, n)
    ec = rng.uniform(-3, 3, n)
    out = np.empty(n)
    eval_exact_many(bank, 0, e[:10], ec[:10], out[:10])  # compile / load cache
    eval_table_many(bank, 0, e[:10], ec[:10], out[:10])
    _fuzzy_loop(bank, e[:10], ec[:10], True)
    _fuzzy_loop(bank, e[:10], ec[:10], False)
    kp.evaluate(0.1, 0.2)

    res: dict = {"n_pairs": n, "resolution": kp.resolution, "table_size": 121}
    res["fuzzy_exact_us_per_pair"] = best_time(lambda: eval_exact_many(bank, 0, e, ec, out), repeat) / n * 1e6
    res["fuzzy_exact_loop_us_per_pair"] = best_time(lambda: _fuzzy_loop(bank, e, ec, False), repeat) / n * 1e6
    res["fuzzy_table_us_per_pair"] = best_time(lambda: eval_table_many(bank, 0, e, ec, out), repeat) / n * 1e6
    res["fuzzy_table_loop_us_per_pair"] = best_time(lambda: _fuzzy_loop(bank, e, ec, True), repeat) / n * 1e6
    m = 2000 if quick else 10000

    def single():
        for k in range(m):
            kp.evaluate(e[k], ec[k])

    res["fuzzy_evaluate_scalar_us_per_call"] = best_time(single, repeat) / m * 1e6
    res["fuzzy_evaluate_array_us_per_pair"] = best_time(lambda: kp.evaluate(e, ec), repeat) / n * 1e6

    try:
        sim = _skfuzzy_sim(kp)

        def sk():
            for k in range(n_ext):
                sim.input["e"] = e[k]
                sim.input["ec"] = ec[k]
                sim.compute()

        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sk()
            res["skfuzzy_us_per_call"] = best_time(sk, 1 if quick else 2) / n_ext * 1e6
    except ImportError:
        res["skfuzzy_us_per_call"] = float("nan")
    try:
        fs, o = _simpful_system(kp)

        def sp():
            for k in range(n_ext):
                fs.set_variable("e", e[k])
                fs.set_variable("ec", ec[k])
                fs.Mamdani_inference([o])

        sp()
        res["simpful_us_per_call"] = best_time(sp, 1 if quick else 2) / n_ext * 1e6
    except ImportError:
        res["simpful_us_per_call"] = float("nan")
    ex = res["fuzzy_exact_us_per_pair"]
    res["ratio_skfuzzy_over_exact"] = res["skfuzzy_us_per_call"] / ex
    res["ratio_simpful_over_exact"] = res["simpful_us_per_call"] / ex
    res["ratio_exact_over_table"] = ex / res["fuzzy_table_us_per_pair"]
    res["ratio_scalar_evaluate_over_exact"] = res["fuzzy_evaluate_scalar_us_per_call"] / ex
    return res


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    res = run(quick="--quick" in argv)
    print(
        f"fuzzy inference, Table-1 dKp (resolution {res['resolution']}, table {res['table_size']}^2), "
        f"{res['n_pairs']} random pairs"
    )
    rows = [
        ("exact, batched (eval_exact_many)", res["fuzzy_exact_us_per_pair"]),
        ("exact, inside a numba loop (fuzzy_eval)", res["fuzzy_exact_loop_us_per_pair"]),
        ("table, batched (eval_table_many)", res["fuzzy_table_us_per_pair"]),
        ("table, inside a numba loop (fuzzy_eval)", res["fuzzy_table_loop_us_per_pair"]),
        ("FuzzySystem.evaluate, scalar call", res["fuzzy_evaluate_scalar_us_per_call"]),
        ("FuzzySystem.evaluate, array of pairs", res["fuzzy_evaluate_array_us_per_pair"]),
        ("scikit-fuzzy ControlSystemSimulation.compute", res["skfuzzy_us_per_call"]),
        ("simpful Mamdani_inference", res["simpful_us_per_call"]),
    ]
    print(f"{'path':48s} {'us / pair':>12s} {'ns / pair':>12s}")
    for name, us in rows:
        print(f"{name:48s} {us:12.4f} {us * 1e3:12.1f}")
    print(
        f"ratios: skfuzzy / exact = {res['ratio_skfuzzy_over_exact']:.0f}x, simpful / exact = "
        f"{res['ratio_simpful_over_exact']:.0f}x, exact / table = {res['ratio_exact_over_table']:.0f}x, "
        f"scalar evaluate / batched exact = {res['ratio_scalar_evaluate_over_exact']:.0f}x"
    )


if __name__ == "__main__":
    main()
