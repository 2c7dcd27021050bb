"""Result.to_parquet writes straight from the arrays with pyarrow: the file reads back as the pandas path's did."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from auvtrack.api import simulate


@pytest.fixture(scope="module")
def result():
    r = simulate("paper/horizontal", "FAPID", overrides=["simulation.duration=20"])
    r.states[-3:] = np.nan  # as after a divergence: NaN must survive the trip
    return r


def _through_pandas(result, path):
    """The former writer: DataFrame -> pyarrow table -> Parquet, with the auvtrack metadata added."""
    table = pa.Table.from_pandas(result.to_pandas(), preserve_index=False)
    meta = {f"auvtrack.{k}": v for k, v in result._metadata().items()}
    pq.write_table(table.replace_schema_metadata({**table.schema.metadata, **meta}), path)
    return path


def test_parquet_reads_back_as_the_pandas_path(result, tmp_path):
    new = result.to_parquet(tmp_path / "new.parquet")
    old = _through_pandas(result, tmp_path / "old.parquet")
    # pandas: the same frame (columns, order, dtypes, values with NaN, RangeIndex) as before and as to_pandas
    pd.testing.assert_frame_equal(pd.read_parquet(new), pd.read_parquet(old))
    frame = result.to_pandas()
    frame.attrs = {}
    pd.testing.assert_frame_equal(pd.read_parquet(new), frame)
    # pyarrow: the same columns and values, and the same auvtrack metadata
    a, b = pq.read_table(new), pq.read_table(old)
    assert a.column_names == b.column_names == ["t", *result.names]
    assert a.replace_schema_metadata(None).equals(b.replace_schema_metadata(None))
    meta_new = {k.decode(): v.decode() for k, v in a.schema.metadata.items()}
    meta_old = {k.decode(): v.decode() for k, v in b.schema.metadata.items() if k.startswith(b"auvtrack.")}
    assert meta_new == meta_old
    assert json.loads(meta_new["auvtrack.units"])["t"] == "s" and meta_new["auvtrack.label"] == "FAPID"
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically
