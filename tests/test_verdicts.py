"""The one verdict definition (auvtrack.verdicts): margins, the hierarchical bootstrap, and its use by the draws
comparison and the campaign report."""

from __future__ import annotations

import io
import math
import re

import numpy as np
import pytest

from auvtrack import comparison, verdicts
from auvtrack.campaign.report import print_summary
from auvtrack.comparison import DrawComparison, PairVerdict, margin_sensitivity
from auvtrack.errors import ConfigError
from auvtrack.report_html import campaign_report, campaign_verdict
from auvtrack.stats import bootstrap_paired_difference
from auvtrack.verdicts import hierarchical_bootstrap, margin_delta, pair_verdict, verdicts_by_margin


def test_comparison_keeps_its_names_for_the_one_definition():
    assert comparison.pair_verdict is verdicts.pair_verdict  # the comparison decides by the one definition
    assert comparison.RELEVANCE == verdicts.DEFAULT_MARGIN == 0.01
    assert verdicts.MARGINS == (0.005, 0.01, 0.02)


@pytest.mark.parametrize("n", [7, 24, 300])
def test_one_replicate_each_is_exactly_the_paired_bootstrap(n):
    rng = np.random.default_rng(n)
    a, b = 2.0 + rng.normal(0, 0.1, n), 2.0 + rng.normal(0, 0.1, n)
    a[3] = math.nan  # a failed draw drops out of both
    seed = np.random.SeedSequence(5, spawn_key=(9,))
    expected = bootstrap_paired_difference(a, b, n_boot=1500, seed=seed)
    assert hierarchical_bootstrap(a[None, :], b[None, :], n_boot=1500, seed=seed) == expected
    assert hierarchical_bootstrap(a, b, n_boot=1500, seed=seed) == expected  # 1-D: one replicate


def _replicated(rng, offsets_a, offsets_b, n, draw_sd):
    """RMSEs of R tuning replicates on n shared draws: a replicate offset (the tuning's luck) plus paired draw noise."""
    common = 2.0 + rng.normal(0, 0.3, n)  # the draw's difficulty, shared by every controller: cancels in pairs
    a = common + np.asarray(offsets_a)[:, None] + rng.normal(0, draw_sd, (len(offsets_a), n))
    b = common + np.asarray(offsets_b)[:, None] + rng.normal(0, draw_sd, (len(offsets_b), n))
    return a, b


def test_interval_across_replicates_is_wider_than_across_draws_when_replicates_differ():
    rng = np.random.default_rng(1)
    n, draw_sd = 200, 0.01
    spread_a = np.array([-0.2, -0.1, 0.0, 0.1, 0.2])  # known spread of the tuning replicates [m]
    spread_b = np.array([-0.1, 0.0, 0.1, -0.05, 0.05])
    a, b = _replicated(rng, spread_a, spread_b, n, draw_sd)
    mean, lo, hi = hierarchical_bootstrap(a, b, n_boot=4000, seed=2)
    _, dlo, dhi = bootstrap_paired_difference(a.mean(axis=0), b.mean(axis=0), n_boot=4000, seed=2)  # draws only
    assert mean == pytest.approx(a.mean() - b.mean())
    assert hi - lo > 4 * (dhi - dlo)
    # the two-level bootstrap's spread: plug-in variances of each family's replicate means, plus the draws'
    d = a.mean(axis=0) - b.mean(axis=0)
    sd = math.sqrt(np.var(spread_a) / 5 + np.var(spread_b) / 5 + np.var(d) / n)
    assert hi - lo == pytest.approx(2 * 1.96 * sd, rel=0.15)


def test_identical_replicates_add_nothing_to_the_interval():
    rng = np.random.default_rng(3)
    a, b = _replicated(rng, [0.05] * 5, [0.0] * 4, 100, 0.02)
    a[:] = a[0]  # every tuning seed found the same controller
    b[:] = b[0]
    _, lo, hi = hierarchical_bootstrap(a, b, n_boot=4000, seed=4)
    _, dlo, dhi = bootstrap_paired_difference(a[0], b[0], n_boot=4000, seed=4)
    assert hi - lo == pytest.approx(dhi - dlo, rel=0.1)


def test_malformed_samples_name_the_field():
    with pytest.raises(ConfigError, match=r"^b:"):
        hierarchical_bootstrap(np.ones((2, 5)), np.ones((2, 4)))
    with pytest.raises(ConfigError, match=r"^level:"):
        hierarchical_bootstrap(np.ones(5), np.ones(5), level=1.5)
    with pytest.raises(ConfigError, match=r"^margin:"):
        margin_delta(1.0, 1.0, -0.01)


def test_verdict_by_margin_resolves_a_1_5_percent_difference_only_below_2_percent():
    rng = np.random.default_rng(6)
    noise = rng.normal(0, 0.3, 50)
    b = 1.0 + noise
    a = b + 0.015 + rng.normal(0, 1e-4, 50)  # A worse by 1.5 % of the pair's mean, tightly resolved
    r = pair_verdict(a, b, names=("FLC", "PID"), seed=1)
    assert r.by_margin == {"0.5%": "PID better", "1%": "PID better", "2%": "equivalent"}
    assert r.verdict == r.by_margin["1%"] and r.margin == 0.01
    assert r.mean_a == pytest.approx(a.mean()) and r.ci95[0] < r.mean_difference < r.ci95[1]


def test_verdict_is_not_distinguishable_when_the_interval_straddles_the_margin():
    assert verdicts_by_margin("A", "B", -0.015, 0.001, 1.0, 1.0) == {
        "0.5%": "not distinguishable",
        "1%": "not distinguishable",
        "2%": "equivalent",
    }
    assert verdicts.verdict("A", "B", math.nan, 1.0) == "not distinguishable (no finite pairs)"


def _comparison(lo, hi, mean_a=1.0, mean_b=1.0):
    cmp = DrawComparison(scenario="s", metric="m", seed=0, values={"A": np.ones(3), "B": np.ones(3)})
    cmp.effort = {"A": np.ones(3), "B": np.ones(3)}
    cmp.activity = {"A": np.ones(3), "B": np.ones(3)}
    cmp.intervals = {"A": (mean_a, 0, 0), "B": (mean_b, 0, 0)}
    by = verdicts_by_margin("A", "B", lo, hi, mean_a, mean_b)
    cmp.pairs = [PairVerdict("A", "B", 0.5 * (lo + hi), (lo, hi), by["1%"], by)]
    return cmp


def test_margin_sensitivity_lists_the_verdict_at_each_margin_from_the_draws():
    out = margin_sensitivity({"exp": _comparison(0.012, 0.014), "other": _comparison(-0.03, -0.025)})
    assert out["exp"]["A vs B"] == {"0.5%": "B better", "1%": "B better", "2%": "equivalent"}
    assert set(out["other"]["A vs B"].values()) == {"A better"}  # 2.5 % or more: no margin changes it
    pair = _comparison(0.012, 0.014).to_dict()["pairs"][0]
    assert pair["verdict"] == "B better" and pair["verdict_by_margin"]["2%"] == "equivalent"


# --------------------------------------------------------------- campaigns: reproduce's margin and wording
def _campaign_summary(mean_pid, mean_fapid, lo, hi):
    def stats(mean):
        return {"mean": mean, "std": 0.04, **{f"p{p}": mean for p in (5, 25, 50, 75, 95)}, "max": mean + 0.1}

    ctrl = {
        name: {"runs": 1000, "failed": 0, "diverged": 0, "failure_rate": 0.0, "metrics": {"rms_tracking_3d": stats(m)}}
        for name, m in (("PID", mean_pid), ("FAPID", mean_fapid))
    }
    pair = {"a": "PID", "b": "FAPID", "metric": "rms_tracking_3d", "pairs": 1000, "mean_diff": 0.5 * (lo + hi),
            "ci_low": lo, "ci_high": hi}  # fmt: skip
    return {"runs": 1000, "controllers": ctrl, "paired": [pair], "complete": True, "spec_hash": "0" * 64}


def _report_verdict(summary):
    html = campaign_report(summary, campaign={"name": "c", "scenario": "s", "seed": 1})
    table = html[html.index('id="paired"') :]
    row = table[table.index("<tbody") : table.index("</tbody>")]
    return re.findall(r"<td[^>]*>([^<]*)</td>\s*</tr>", row)[0].strip()


def _printed(summary):
    from rich.console import Console

    out = io.StringIO()
    print_summary(summary, console=Console(file=out, width=200))
    return out.getvalue()


def test_campaign_difference_of_0_03_percent_is_equivalent():
    # finding 8: PID - FAPID = -0.0006 m on 2.188 m, resolved, used to print "A lower"
    s = _campaign_summary(2.1880, 2.1886, -0.0007, -0.0005)
    assert campaign_verdict(-0.0007, -0.0005, 2.1880, 2.1886, a="PID", b="FAPID") == "equivalent"
    assert _report_verdict(s) == "equivalent"
    assert "equivalent" in _printed(s) and "lower" not in _printed(s)


def test_campaign_difference_of_5_percent_names_the_better_controller():
    s = _campaign_summary(2.08, 2.19, -0.12, -0.10)  # PID lower by 0.11 m, 5 % of the pair's mean
    assert _report_verdict(s) == "PID better"
    assert "PID better" in _printed(s)
    assert campaign_verdict(0.10, 0.12, 2.08, 2.19, a="PID", b="FAPID") == "FAPID better"
    assert campaign_verdict(None, math.nan, 2.08, 2.19) == "not distinguishable (no finite pairs)"


def test_replicates_of_one_protocol_run_are_resampled_together():
    # run k of the protocol tunes PID_k and, on top of it, FAPID_k: a replicate effect shared by both, and FAPID
    # 2 % better than its own PID in every cell. Resampled independently the replicate effects do not cancel.
    rng = np.random.default_rng(4)
    run_effect = rng.normal(0.0, 0.05, size=(5, 1))
    pid = 1.0 + run_effect + rng.normal(0.0, 0.001, size=(5, 24))
    fapid = 0.98 * pid
    lo_ind, hi_ind = hierarchical_bootstrap(fapid, pid, seed=1)[1:]
    hi = hierarchical_bootstrap(fapid, pid, seed=1, paired_replicates=True)[2]
    assert lo_ind < 0.0 < hi_ind  # independent: "not distinguishable"
    assert hi < -0.01 * 0.98  # jointly: FAPID better by more than the 1 % margin
    with pytest.raises(ConfigError, match="paired replicates"):
        hierarchical_bootstrap(fapid, pid[:3], paired_replicates=True)
