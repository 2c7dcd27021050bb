"""Input checks shared by the metrics, and the trapezoidal rule.

Each check returns the validated value or raises :class:`auvtrack.errors.ConfigError` naming the offending
parameter: a signal (``_signal``, ``_signal_on``), sample times (``_time``), a scalar, an option, the window of
a step figure (``_step_window``). ``_out`` shapes a result, ``_trapz`` integrates along the last axis.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError

# ---------------------------------------------------------------------------------------------------------
# validation helpers


def _signal(name: str, x: Any, *, min_len: int = 2, batch: bool = False) -> np.ndarray:
    """``x`` as a finite float array, 1-D (or ``(..., n)`` if ``batch``) with at least ``min_len`` samples."""
    if np.iscomplexobj(x):
        raise ConfigError(name, "complex array", "must be real")
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, type(x).__name__, "must be an array of real numbers") from exc
    if a.ndim == 0 or (not batch and a.ndim != 1):
        reason = "must be (..., n)" if batch else "must be 1-D"
        raise ConfigError(name, f"array of shape {a.shape}", reason)
    if a.shape[-1] < min_len:
        raise ConfigError(name, f"{a.shape[-1]} sample(s)", f"needs at least {min_len} samples")
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = idx[0] if len(idx) == 1 else idx
        raise ConfigError(name, f"{a[idx]} at index {where}", "must be finite")
    return a


def _time(t: Any, name: str = "t") -> np.ndarray:
    """``t`` as a finite, strictly increasing 1-D float array of at least 2 samples [s]."""
    a = _signal(name, t)
    d = np.diff(a)
    if (d <= 0).any():
        i = int(np.argmax(d <= 0))
        shown = f"{name}[{i + 1}]={float(a[i + 1])!r} after {name}[{i}]={float(a[i])!r}"
        raise ConfigError(name, shown, "must be strictly increasing")
    return a


def _same_length(name: str, a: np.ndarray, t: np.ndarray) -> None:
    if a.shape[-1] != t.shape[0]:
        raise ConfigError(name, f"{a.shape[-1]} samples", f"must have as many samples as t ({t.shape[0]})")


def _scalar(name: str, v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError) as exc:
        raise ConfigError(name, v, "must be a real number") from exc
    if not math.isfinite(f):
        raise ConfigError(name, v, "must be finite")
    return f


def _out(x: Any) -> float | np.ndarray:
    """A 0-d result as a Python float, a batched result as an array."""
    return float(x) if np.ndim(x) == 0 else np.asarray(x)


def _trapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Trapezoidal integral of ``y`` (..., n) over ``t`` (n,) along the last axis."""
    return np.sum(0.5 * (y[..., 1:] + y[..., :-1]) * np.diff(t), axis=-1)


def _signal_on(name: str, x: Any, t: np.ndarray, *, batch: bool = False) -> np.ndarray:
    a = _signal(name, x, batch=batch)
    _same_length(name, a, t)
    return a


def _step_window(t: Any, y: Any, t_step: Any, y0: Any, y1: Any, t_end: Any):
    """Validate the arguments of a step figure; return the window samples and the scalars."""
    t = _time(t)
    y = _signal_on("y", y, t)
    t_step = _scalar("t_step", t_step)
    y0 = _scalar("y0", y0)
    y1 = _scalar("y1", y1)
    if y1 == y0:
        raise ConfigError("y1", y1, "must differ from y0 (a step of zero size)")
    if not t[0] <= t_step < t[-1]:
        raise ConfigError("t_step", t_step, f"must lie in [t[0], t[-1]) = [{t[0]!r}, {t[-1]!r})")
    t_end = t[-1] if t_end is None else _scalar("t_end", t_end)
    if not t_step < t_end <= t[-1]:
        raise ConfigError("t_end", t_end, f"must lie in (t_step, t[-1]] = ({t_step!r}, {t[-1]!r}]")
    inside = (t > t_step) & (t < t_end)
    tw = np.concatenate(([t_step], t[inside], [t_end]))
    yw = np.concatenate(([np.interp(t_step, t, y)], y[inside], [np.interp(t_end, t, y)]))
    return tw, yw, t_step, y0, y1


def _check_option(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if value not in allowed:
        raise ConfigError(name, value, f"unknown option; choose one of {', '.join(allowed)}")
    return value
