"""Monte Carlo robustness campaigns: sampled vehicles and seas, run in chunks here or on a Dask cluster.

:func:`load_campaign` reads a campaign file (:mod:`auvtrack.campaign.spec` documents the format),
:func:`run_campaign` runs it resumably into a directory (:mod:`auvtrack.campaign.runner`), and
:func:`summarize` / :func:`report` compare the controllers on the paired runs (:mod:`auvtrack.campaign.report`).
"""

from auvtrack.campaign.report import bootstrap_paired_difference, load_results, report, summarize
from auvtrack.campaign.runner import (
    CampaignOutcome,
    CampaignPlan,
    build_plan,
    build_specs,
    run_campaign,
    run_chunk,
)
from auvtrack.campaign.spec import (
    Campaign,
    campaign_from_dict,
    load_campaign,
    sample_run,
    sample_table,
    shipped_campaigns,
)

__all__ = [
    "Campaign",
    "CampaignOutcome",
    "CampaignPlan",
    "bootstrap_paired_difference",
    "build_plan",
    "build_specs",
    "campaign_from_dict",
    "load_campaign",
    "load_results",
    "report",
    "run_campaign",
    "run_chunk",
    "sample_run",
    "sample_table",
    "shipped_campaigns",
    "summarize",
]
