"""Fast figures (auvtrack.figures): decimation keeps what a line shows; the pool writes the same files; reproduce
writes every figure."""

from __future__ import annotations

import io
import sys

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.figure import Figure

from auvtrack.figures import (
    FigureWriter,
    columns_of,
    decimate_path,
    decimate_series,
    envelope_indices,
    save_figure,
)

PNG = b"\x89PNG\r\n\x1a\n"


def _noisy(n: int = 40_000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.01
    y = np.sin(0.05 * t) + 0.05 * rng.standard_normal(n)
    y[n // 3] = 3.0  # one-sample spikes
    y[3 * n // 4 + 1] = -2.5
    return t, y


def _columns(t: np.ndarray, n_columns: int) -> np.ndarray:
    return np.minimum(((t - t[0]) / (t[-1] - t[0]) * n_columns).astype(int), n_columns - 1)


# --------------------------------------------------------------------------------------- decimation
def test_decimation_keeps_first_last_global_and_per_column_extrema():
    t, y = _noisy()
    n_columns = 990
    keep = envelope_indices(t, [y], n_columns)
    assert keep.size < t.size / 8 and np.all(np.diff(keep) > 0)  # sorted, unique, much shorter
    assert keep[0] == 0 and keep[-1] == t.size - 1
    td, yd = decimate_series(t, y, n_columns)
    np.testing.assert_array_equal(td, t[keep])
    assert yd.max() == y.max() == 3.0 and yd.min() == y.min() == -2.5  # the spikes stay
    col, col_d = _columns(t, n_columns), _columns(td, n_columns)
    for k in np.unique(col):
        assert yd[col_d == k].max() == y[col == k].max()
        assert yd[col_d == k].min() == y[col == k].min()


def test_short_series_and_unsorted_abscissae_are_untouched():
    t, y = _noisy(3000)
    td, yd = decimate_series(t, y, 990)  # 3000 <= 4 x 990
    assert td is t and yd is y
    t_back = t[::-1].copy()  # not non-decreasing: no columns to cut
    assert envelope_indices(t_back, [y], 10).size == t.size
    with pytest.raises(ValueError):
        envelope_indices(t, [y[:-1]], 10)


def test_decimation_keeps_nan_breaks():
    t, y = _noisy()
    y[25_000:] = np.nan  # a diverged run: the record is NaN after the divergence
    td, yd = decimate_series(t, y, 500)
    finite = np.isfinite(yd)
    assert np.nanmax(yd) == np.nanmax(y) and np.nanmin(yd) == np.nanmin(y)
    assert td[finite][-1] == t[24_999]  # the last finite sample stays, then the line breaks
    assert not finite[-1] and td[-1] == t[-1]


def test_path_decimation_keeps_each_coordinates_extrema():
    s = np.linspace(0.0, 300.0, 30_000)
    x, y = s, 10.0 * np.sin(2 * np.pi * s / 150.0)
    y[777] = 25.0
    xd, yd = decimate_path([x, y], 990)
    assert xd.size < x.size / 4
    assert (xd[0], xd[-1]) == (x[0], x[-1]) and yd.max() == 25.0 and yd.min() == y.min()
    assert np.all(np.diff(xd) > 0)  # in sample order


def _render(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    fig = Figure(figsize=(9, 3))
    ax = fig.add_subplot()
    ax.plot(x, y, lw=1.0)
    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=110)
    return np.frombuffer(buf.getvalue(), np.uint8).astype(int)


def test_decimated_line_looks_the_same():
    t, y = _noisy()
    fig = Figure(figsize=(9, 3))
    full, dec = _render(t, y), _render(*decimate_series(t, y, columns_of(fig)))
    diff = np.abs(full - dec)
    assert np.mean(diff) < 1.0 and np.mean(diff > 64) < 0.002  # antialiasing at a few pixels, nothing visible


# --------------------------------------------------------------------------------------- the pool
def _figures() -> list[Figure]:
    t, y = _noisy()
    out = []
    for k in range(3):
        fig = Figure(figsize=(6, 3), layout="constrained")
        ax = fig.add_subplot()
        ax.plot(*decimate_series(t, y + k, columns_of(fig)), label=f"series {k}")
        ax.legend(loc="best")
        ax.set_title(f"figure {k}")
        out.append(fig)
    fig3 = Figure(figsize=(5, 4), layout="constrained")  # a 3-D axes and a colour bar pickle too
    ax3 = fig3.add_subplot(projection="3d")
    ax3.plot(t[:500], y[:500], -t[:500])
    out.append(fig3)
    return out


@pytest.mark.parametrize("method", ["forkserver", "spawn"])
def test_pool_writes_the_same_files_as_serial(tmp_path, method):
    if method not in __import__("multiprocessing").get_all_start_methods():
        pytest.skip(f"no {method} on {sys.platform}")
    from auvtrack.plots.paper import static_figure

    serial = [save_figure(f, tmp_path / "serial" / f"f{k}.png") for k, f in enumerate(_figures())]
    serial.append(save_figure(static_figure("surge_time_constant"), tmp_path / "serial" / "built.png"))
    with FigureWriter(workers=2, start_method=method) as writer:
        assert writer.parallel
        for k, f in enumerate(_figures()):
            writer.submit(f, tmp_path / "pool" / f"f{k}.png")
        writer.submit_build(tmp_path / "pool" / "built.png", static_figure, "surge_time_constant")  # built there
        written = writer.wait()
    assert written == [
        *(tmp_path / "pool" / f"f{k}.png" for k in range(len(serial) - 1)),
        tmp_path / "pool" / "built.png",
    ]
    for a, b in zip(serial, written, strict=True):
        assert a.read_bytes() == b.read_bytes() and a.read_bytes().startswith(PNG)
    assert not list(tmp_path.rglob(".*.tmp"))  # atomic writes leave nothing behind


def test_writer_falls_back_to_serial(tmp_path):
    with FigureWriter(workers=2, start_method="no-such-method") as writer:  # the pool cannot start
        assert not writer.parallel
        writer.submit(_figures()[0], tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes().startswith(PNG)
    with FigureWriter(expected=1) as one:  # one figure: no pool
        assert one.workers == 0 and not one.parallel
        one.submit(_figures()[0], tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    with FigureWriter(workers=2) as writer:  # a builder that does not pickle is called here
        writer.submit_build(tmp_path / "c.png", lambda: _figures()[0])
        assert writer.wait() == [tmp_path / "c.png"]
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "c.png").read_bytes()


def test_worker_error_is_raised(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(OSError), FigureWriter(workers=2) as writer:
        writer.submit(_figures()[0], blocker / "a.png")  # its directory cannot be made
        writer.wait()


# --------------------------------------------------------------------------------------- reproduce
def test_reproduce_writes_every_figure(tmp_path, monkeypatch, capsys):
    from auvtrack.cli import main

    out = tmp_path / "rep"
    monkeypatch.setattr(sys, "argv", ["auvtrack", "reproduce", "--only", "speed", "--draws", "0", "--out", str(out)])
    with pytest.raises(SystemExit) as info:
        main()
    assert info.value.code in (0, None), capsys.readouterr().err
    names = sorted(p.name for p in (out / "figures").iterdir())
    assert names == ["control_surfaces.png", "membership_functions.png", "speed.png", "surge_time_constant.png"]
    for name in names:
        data = (out / "figures" / name).read_bytes()
        assert data.startswith(PNG) and len(data) > 20_000  # drawn, not an empty canvas
