"""The campaign directory and its manifest: create it, check it before resuming, rebuild the plan from it.

A directory holds one campaign (its spec hash and chunk size are in the manifest ``MANIFEST``); see
:mod:`auvtrack.campaign.runner` for its layout.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from auvtrack._version import __version__
from auvtrack.campaign.chunk_files import CHUNK_DIR, verify_chunks
from auvtrack.campaign.plan import CampaignPlan, plan_from_payload
from auvtrack.campaign.spec import spec_hash
from auvtrack.errors import ConfigError
from auvtrack.io import atomic_write_text, check_output_dir, output_path

__all__ = [
    "MANIFEST",
    "MANIFEST_KEYS",
    "check_directory",
    "create_directory",
    "plan_from_directory",
    "prepare_directory",
    "read_manifest",
]

MANIFEST = "campaign.json"
MANIFEST_KEYS = ("spec_hash", "chunk_size", "n_chunks", "runs", "controllers", "campaign", "scenario")
_MANIFEST_FIX = "restore it, or delete the directory and run the campaign again"


def read_manifest(out: str | Path) -> dict[str, Any]:
    """The manifest of a campaign directory (:class:`ConfigError` naming the file if it is absent or damaged)."""
    path = Path(out) / MANIFEST
    if not path.is_file():
        raise ConfigError("directory", str(out), f"is not a campaign directory (no {MANIFEST})")
    try:
        data = json.loads(path.read_text())
    except RecursionError:
        raise ConfigError(str(path), None, f"damaged campaign manifest (nested too deeply); {_MANIFEST_FIX}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), None, f"damaged campaign manifest (not JSON: {exc}); {_MANIFEST_FIX}") from None
    if not isinstance(data, dict):
        raise ConfigError(str(path), None, f"damaged campaign manifest (not a JSON object); {_MANIFEST_FIX}")
    missing = [k for k in MANIFEST_KEYS if k not in data]
    if missing:
        raise ConfigError(
            str(path), None, f"damaged campaign manifest: missing key(s) {', '.join(missing)}; {_MANIFEST_FIX}"
        )
    return data


def prepare_directory(out: str | Path, plan: CampaignPlan) -> set[int]:
    """Create or check the campaign directory; returns the chunks already finished there.

    Refuses (:class:`ConfigError`) a directory that holds another campaign (a different spec hash), was made
    with another chunk size, or is not empty and not a campaign directory.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    set of int
        Indices of the finished chunks (empty for a new directory).
    """
    done = check_directory(out, plan)
    if done is None:
        create_directory(out, plan)
    return done or set()


def check_directory(out: str | Path, plan: CampaignPlan) -> set[int] | None:
    """Check the campaign directory without writing anything: the verified finished chunks, or None if it is new.

    Raises :class:`ConfigError` as :func:`prepare_directory` does, and for a path that cannot be a directory.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.
    """
    out = Path(out)
    manifest_path = out / MANIFEST
    c = plan.campaign
    check_output_dir(out, "--out")
    if manifest_path.is_file():
        old = read_manifest(out)
        if old.get("spec_hash") != plan.spec_hash:
            raise ConfigError(
                "out", str(out),
                f"holds results of a different campaign (spec hash {str(old.get('spec_hash'))[:12]} != "
                f"{plan.spec_hash[:12]}); choose another output directory or delete this one",
            )  # fmt: skip
        if old.get("chunk_size") != c.chunk_size:
            raise ConfigError(
                "chunk_size", c.chunk_size,
                f"differs from the chunk size {old.get('chunk_size')} of the campaign already in {out}; "
                "rerun with that chunk size to continue it",
            )  # fmt: skip
        return verify_chunks(out, plan)  # before computing anything: a damaged or foreign chunk is named now
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError("out", str(out), "exists and is not a campaign directory (choose a new or empty one)")
    return None


def create_directory(out: str | Path, plan: CampaignPlan) -> None:
    """Write the manifest and the chunk folder of a new campaign directory (checked by :func:`check_directory`).

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.
    """
    out, c = Path(out), plan.campaign
    manifest = {
        "spec_hash": plan.spec_hash,
        "name": c.name,
        "chunk_size": c.chunk_size,
        "n_chunks": c.n_chunks,
        "runs": c.runs,
        "controllers": c.controllers,
        "version": __version__,
        "campaign": c.model_dump(mode="json"),
        "scenario": plan.scenario_data,
    }
    atomic_write_text(output_path(out, MANIFEST), json.dumps(manifest, indent=1, default=str))
    (out / CHUNK_DIR).mkdir(parents=True, exist_ok=True)


def plan_from_directory(out: str | Path) -> CampaignPlan:
    """The plan recorded in a campaign directory's manifest (for the report and re-simulations)."""
    m = read_manifest(out)
    path = Path(out) / MANIFEST
    try:
        plan = plan_from_payload({"campaign": m["campaign"], "scenario": m["scenario"], "hash": m["spec_hash"]})
    except (ConfigError, TypeError) as exc:
        raise ConfigError(str(path), None, f"damaged campaign manifest ({exc}); {_MANIFEST_FIX}") from None
    if spec_hash(plan.campaign, plan.scenario_data) != plan.spec_hash:
        raise ConfigError(str(path), None, f"damaged campaign manifest (its spec hash does not match the campaign it "
                          f"records: edited by hand?); {_MANIFEST_FIX}")  # fmt: skip
    return plan
