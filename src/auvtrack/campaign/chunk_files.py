"""The chunk files of a campaign directory: paths, provenance, checked reading, atomic writing, the results table.

A chunk file carries its provenance in its Parquet schema metadata (key ``CHUNK_META``); :func:`read_chunk`
refuses one that does not belong to the campaign, and :func:`assemble` concatenates them into ``RESULTS``. The
directory layout and the checks are described in :mod:`auvtrack.campaign.runner`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from auvtrack._version import __version__
from auvtrack.campaign.plan import CampaignPlan
from auvtrack.errors import ConfigError
from auvtrack.io import atomic_write, output_path

__all__ = [
    "CHUNK_DIR",
    "CHUNK_META",
    "RESULTS",
    "assemble",
    "chunk_path",
    "finished_chunks",
    "read_chunk",
    "verify_chunks",
    "write_chunk",
]

RESULTS = "results.parquet"
CHUNK_DIR = "chunks"


def chunk_path(out: Path, chunk: int) -> Path:
    """Path of the file of chunk ``chunk``.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    chunk : int
        Chunk index.
    """
    return Path(out) / CHUNK_DIR / f"chunk_{chunk:05d}.parquet"


def finished_chunks(out: str | Path) -> set[int]:
    """Indices of the chunks whose files exist in ``out`` (each written atomically: present = complete)."""
    folder = Path(out) / CHUNK_DIR
    done = set()
    for p in folder.glob("chunk_*.parquet"):
        try:
            done.add(int(p.stem.removeprefix("chunk_")))
        except ValueError:
            continue
    return done


# ------------------------------------------------------------------ chunk files and their provenance
CHUNK_META = "auvtrack.chunk"  # Parquet schema metadata key of a chunk file: JSON provenance (module doc)
_DELETE_CHUNK = "delete this chunk file to have it recomputed"


def _chunk_provenance(plan: CampaignPlan, chunk: int) -> dict[str, Any]:
    runs = plan.campaign.chunk_runs(chunk)
    return {"spec_hash": plan.spec_hash, "chunk": chunk, "runs": [runs.start, runs.stop], "version": __version__}


def read_chunk(path: str | Path, plan: CampaignPlan, chunk: int) -> Any:
    """The table of a chunk file after checking it belongs to chunk ``chunk`` of ``plan`` (module doc).

    Raises :class:`ConfigError` naming the file, what is wrong and what to do when the file is not a readable
    Parquet file, carries no or another campaign's provenance, covers other runs, or misses or repeats a row.

    Parameters
    ----------
    path : str or Path
        The chunk file.
    plan : CampaignPlan
        The campaign.
    chunk : int
        The chunk index the file must hold.

    Returns
    -------
    pandas.DataFrame
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    try:
        if not path.is_file():
            raise ValueError("not a regular file")
        table = pq.read_table(path)
    except (pa.ArrowException, ValueError, OSError) as exc:
        if isinstance(exc, PermissionError):
            raise
        raise ConfigError(str(path), None, f"not a readable Parquet file (truncated, empty or damaged: {exc}); "
                          f"{_DELETE_CHUNK}") from None  # fmt: skip
    raw = (table.schema.metadata or {}).get(CHUNK_META.encode())
    try:
        prov = json.loads(raw) if raw is not None else None
    except (json.JSONDecodeError, UnicodeDecodeError):
        prov = None
    if not isinstance(prov, dict):
        raise ConfigError(str(path), None, f"carries no campaign provenance (not written by this campaign); "
                          f"{_DELETE_CHUNK}")  # fmt: skip
    want = _chunk_provenance(plan, chunk)
    if prov.get("spec_hash") != want["spec_hash"]:
        raise ConfigError(
            str(path), None,
            f"was made by another campaign (spec hash {str(prov.get('spec_hash'))[:12]} != {plan.spec_hash[:12]}: "
            f"another seed, scenario or distribution); {_DELETE_CHUNK}",
        )  # fmt: skip
    if prov.get("chunk") != chunk or prov.get("runs") != want["runs"]:
        raise ConfigError(
            str(path), None,
            f"holds chunk {prov.get('chunk')} (runs {prov.get('runs')}), not chunk {chunk} (runs {want['runs']}); "
            f"{_DELETE_CHUNK}",
        )  # fmt: skip
    df = table.to_pandas()
    expected = {(i, ctrl) for i in plan.campaign.chunk_runs(chunk) for ctrl in plan.campaign.controllers}
    if not {"run", "controller"} <= set(df.columns):
        raise ConfigError(str(path), None, f"has no run/controller columns; {_DELETE_CHUNK}")
    pairs = list(zip(df["run"].tolist(), df["controller"].tolist(), strict=True))
    if len(pairs) != len(expected) or set(pairs) != expected:
        dup = len(pairs) - len(set(pairs))
        raise ConfigError(
            str(path), None,
            f"holds {len(pairs)} rows ({dup} duplicated, {len(expected - set(pairs))} missing) where chunk {chunk} "
            f"has {len(expected)} (one per run and controller); {_DELETE_CHUNK}",
        )  # fmt: skip
    return df


def verify_chunks(out: str | Path, plan: CampaignPlan) -> set[int]:
    """Check every chunk file of a campaign directory with :func:`read_chunk`; returns the finished chunks.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    set of int
        Indices of the finished chunks.
    """
    done = finished_chunks(out)
    for k in sorted(done):
        if k >= plan.campaign.n_chunks:
            n = plan.campaign.n_chunks
            reason = f"is beyond the campaign's {n} chunk(s); {_DELETE_CHUNK}"
            raise ConfigError(str(chunk_path(Path(out), k)), None, reason)
        read_chunk(chunk_path(Path(out), k), plan, k)
    return done


def write_chunk(out: str | Path, chunk: int, table: Any, plan: CampaignPlan) -> Path:
    """Write one chunk's table atomically (temporary file, then rename), with its provenance (module doc).

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    chunk : int
        Chunk index.
    table : pandas.DataFrame
        The chunk's table (:func:`run_chunk`).
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    Path
        The chunk file written.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrow = pa.Table.from_pandas(table, preserve_index=False)
    meta = {CHUNK_META: json.dumps(_chunk_provenance(plan, chunk))}
    arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **meta})
    target = output_path(out, CHUNK_DIR, chunk_path(Path(out), chunk).name)  # stays inside out, links followed
    return atomic_write(target, lambda p: pq.write_table(arrow, p))


def assemble(out: str | Path, plan: CampaignPlan) -> Any:
    """Concatenate every chunk file into ``results.parquet`` after checking each (run, controller) is there once.

    Parameters
    ----------
    out : str or Path
        The campaign directory.
    plan : CampaignPlan
        The campaign.

    Returns
    -------
    pandas.DataFrame
        The whole campaign table, sorted by run and controller (also written to ``results.parquet``).
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = Path(out)
    c = plan.campaign
    missing = sorted(set(range(c.n_chunks)) - finished_chunks(out))
    if missing:
        raise ConfigError(str(out / CHUNK_DIR), None, f"campaign incomplete: chunk(s) {missing[:10]} missing; "
                          "rerun the campaign to compute them")  # fmt: skip
    df = pd.concat([read_chunk(chunk_path(out, k), plan, k) for k in range(c.n_chunks)], ignore_index=True)
    order = {name: i for i, name in enumerate(c.controllers)}
    df = df.sort_values(["run", "controller"], key=lambda s: s.map(order) if s.name == "controller" else s)
    df = df.reset_index(drop=True)
    pairs = set(zip(df["run"], df["controller"], strict=True))
    if len(df) != c.runs * len(c.controllers) or len(pairs) != len(df):  # read_chunk checked each: cannot happen
        raise RuntimeError(f"campaign table has {len(df)} rows for {c.runs} runs x {len(c.controllers)} controllers")
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = {"auvtrack.spec_hash": plan.spec_hash, "auvtrack.version": __version__,
            "auvtrack.campaign": json.dumps(c.model_dump(mode="json"))}  # fmt: skip
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    atomic_write(output_path(out, RESULTS), lambda p: pq.write_table(table, p))
    return df
