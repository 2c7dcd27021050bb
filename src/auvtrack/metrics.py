"""Performance metrics of sampled signals: tracking error, step-response figures, control effort.

Conventions shared by every function here:

- A signal is sampled at times ``t`` [s], strictly increasing but not necessarily uniform. Between samples it
  is taken to be the piecewise-linear interpolant of its samples.
- Integrals use the trapezoidal rule on the samples (``iae`` and ``control_effort`` integrate the absolute
  value of the interpolant exactly, which the trapezoidal rule on ``|e|`` would not where ``e`` changes sign).
- Step-response figures (``tau63``, ``effective_time_constant``, ``overshoot``, ``settling_time``) are
  measured on the window ``[t_step, t_end]``; a window end that falls between samples is interpolated.
- Signal-wide metrics (``rmse``, ``ise``, ``iae``, ``control_effort``, ``control_rms``,
  ``saturation_fraction``) accept a batch of shape ``(..., n)`` and reduce the last axis; they return a
  ``float`` for a 1-D signal.
- A user's bad input (mismatched lengths, too few samples, NaN/inf, unknown option, non-physical value)
  raises :class:`auvtrack.errors.ConfigError` naming the offending parameter.

Units: every time-like result is in seconds; every other result is in the units of the signal (or is a
dimensionless fraction, as stated per function).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.integrals import abs_integral, held_abs_integral

__all__ = [
    "TAU63_LEVEL",
    "Step",
    "StepValues",
    "control_effort",
    "control_rms",
    "cross_track_error",
    "effective_time_constant",
    "iae",
    "ise",
    "normalized_rmse",
    "overshoot",
    "position_error",
    "rmse",
    "saturation_fraction",
    "settling_time",
    "step_metrics",
    "step_segments",
    "tau63",
    "tau63_steps",
]

#: Fraction of a step covered at one time constant of a first-order response, ``1 - 1/e`` (about 0.632).
TAU63_LEVEL = 1.0 - math.exp(-1.0)

_BASELINES = ("reference", "response")


class Step(NamedTuple):
    """One set-point step of a piecewise-constant reference.

    Attributes
    ----------
    t_start : float
        First sample time [s] at which the reference holds its new value.
    t_end : float
        ``t_start`` of the next step, or the last sample time [s] for the last step.
    y_before : float
        Reference value on the sample just before the step [reference units].
    y_after : float
        Reference value from ``t_start`` on [reference units].
    """

    t_start: float
    t_end: float
    y_before: float
    y_after: float


class StepValues(NamedTuple):
    """A figure measured on every step of a reference.

    Attributes
    ----------
    per_step : numpy.ndarray, shape (n_steps,)
        The figure for each step, in the order of :func:`step_segments`; NaN where it is undefined.
    mean : float
        ``numpy.mean(per_step)``: NaN if any step is NaN (use ``numpy.nanmean(per_step)`` to skip them).
    """

    per_step: np.ndarray
    mean: float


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


# ---------------------------------------------------------------------------------------------------------
# tracking error


def _rmse(name: str, error: Any, t: Any) -> float | np.ndarray:
    if t is None:
        e = _signal(name, error, min_len=1, batch=True)
    else:
        tt = _time(t)
        e = _signal_on(name, error, tt, batch=True)
    # Scale by the peak so that e² neither overflows nor underflows; this also makes rmse(c e) = |c| rmse(e)
    # hold to rounding.
    scale = np.max(np.abs(e), axis=-1, keepdims=True)
    safe = np.where(scale > 0, scale, 1.0)
    s2 = (e / safe) ** 2
    ms = np.mean(s2, axis=-1) if t is None else _trapz(s2, tt) / (tt[-1] - tt[0])
    return _out(scale[..., 0] * np.sqrt(ms))


def rmse(error: Any, t: Any = None) -> float | np.ndarray:
    """Root mean square of an error signal.

    Without ``t``: ``sqrt(mean(e_k**2))``, the plain sample mean (right for uniform sampling).
    With ``t``: ``sqrt( (1 / (t[-1] - t[0])) * integral e(t)**2 dt )``, the time-weighted mean, the integral
    taken by the trapezoidal rule on ``e_k**2``; so the first and last samples weigh half an interval each.

    Parameters
    ----------
    error : array_like, shape (n,) or (..., n)
        Error samples [any unit]; at least 1 sample without ``t``, 2 with it.
    t : array_like, shape (n,), optional
        Sample times [s], strictly increasing.

    Returns
    -------
    float or numpy.ndarray, shape (...)
        RMSE [unit of ``error``], >= 0.
    """
    return _rmse("error", error, t)


def normalized_rmse(rmses: Mapping[str, float]) -> dict[str, float]:
    """Sum-to-one normalisation of the RMSEs of the controllers compared in one experiment.

    ``out[name] = rmses[name] / sum(rmses.values())``, as in the paper's tables (each row sums to 1); the
    shares are dimensionless, in [0, 1], and sum to 1 to rounding.

    Parameters
    ----------
    rmses : Mapping[str, float]
        Controller name -> RMSE [any unit, the same for all], each finite and >= 0.

    Returns
    -------
    dict[str, float]
        Controller name -> share, in the order of ``rmses``.

    Raises
    ------
    ConfigError
        If ``rmses`` is empty, an RMSE is NaN, infinite or negative (``field`` is ``rmses[<name>]``), or all
        RMSEs are zero (the shares are undefined). No NaN is ever returned.
    """
    if not isinstance(rmses, Mapping) or len(rmses) == 0:
        raise ConfigError("rmses", rmses, "must be a non-empty mapping controller name -> RMSE")
    values = {}
    for name, v in rmses.items():
        f = _scalar(f"rmses[{name!r}]", v)
        if f < 0:
            raise ConfigError(f"rmses[{name!r}]", v, "an RMSE must be >= 0")
        values[name] = f
    peak = max(values.values())
    if peak == 0:
        raise ConfigError("rmses", dict(rmses), "all RMSEs are zero; the sum-to-one shares are undefined")
    # Divide by the peak first: the sum cannot overflow, and the shares are exactly scale invariant.
    scaled = {k: v / peak for k, v in values.items()}
    total = math.fsum(scaled.values())
    return {k: v / total for k, v in scaled.items()}


def ise(error: Any, t: Any) -> float | np.ndarray:
    """Integral of squared error, ``integral e(t)**2 dt``, by the trapezoidal rule on ``e_k**2``.

    Parameters
    ----------
    error : array_like, shape (n,) or (..., n)
        Error samples [unit].
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.

    Returns
    -------
    float or numpy.ndarray, shape (...)
        ISE [unit² s].
    """
    tt = _time(t)
    e = _signal_on("error", error, tt, batch=True)
    return _out(_trapz(e * e, tt))


def iae(error: Any, t: Any) -> float | np.ndarray:
    """Integral of absolute error, ``integral |e(t)| dt``.

    ``e(t)`` is the piecewise-linear interpolant of the samples and the integral of its absolute value is
    exact: the trapezoidal rule on ``|e_k|`` on every interval where ``e`` keeps its sign, and the two
    triangles ``h (a² + b²) / (2 |a - b|)`` on an interval where it changes sign from ``a`` to ``b``.

    Parameters
    ----------
    error : array_like, shape (n,) or (..., n)
        Error samples [unit].
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.

    Returns
    -------
    float or numpy.ndarray, shape (...)
        IAE [unit s], >= 0.
    """
    tt = _time(t)
    e = _signal_on("error", error, tt, batch=True)
    return _out(abs_integral(e, tt))


def control_effort(u: Any, t: Any) -> float | np.ndarray:
    """Control effort ``integral |u(t)| dt`` of an input held from each sample to the next (zero-order hold).

    The kernel applies input sample k over ``[t_k, t_k + Ts)``, so this is the exact integral of what was applied
    (:func:`auvtrack.integrals.held_abs_integral`; the last sample holds for one more interval), and it equals the
    kernel's ``effort_*`` accumulators.

    Parameters
    ----------
    u : array_like, shape (n,) or (..., n)
        Control samples [N, N m, rad, ... any unit].
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.

    Returns
    -------
    float or numpy.ndarray, shape (...)
        Effort [unit of ``u`` times s], >= 0.
    """
    tt = _time(t)
    uu = _signal_on("u", u, tt, batch=True)
    return _out(held_abs_integral(uu, tt))


def control_rms(u: Any, t: Any = None) -> float | np.ndarray:
    """Root mean square of a control signal, defined as in :func:`rmse` (sample or time-weighted mean).

    Parameters
    ----------
    u : array_like, shape (n,) or (..., n)
        Control samples [unit].
    t : array_like, shape (n,), optional
        Sample times [s]; if given, the time-weighted (trapezoidal) mean is used.

    Returns
    -------
    float or numpy.ndarray, shape (...)
        RMS [unit of ``u``].
    """
    return _rmse("u", u, t)


def saturation_fraction(u: Any, limit: Any, t: Any = None, rtol: float = 1e-9) -> float | np.ndarray:
    """Fraction of the run during which a control signal is at its limit.

    A sample is saturated when ``|u_k| >= limit * (1 - rtol)`` (``rtol`` absorbs rounding in a clipped value).
    Without ``t``: the fraction of samples saturated. With ``t``: the fraction of time, the trapezoidal
    integral of the 0/1 saturation indicator divided by ``t[-1] - t[0]`` (each sample weighs half of each
    adjacent interval).

    Parameters
    ----------
    u : array_like, shape (n,) or (..., n)
        Control samples [unit].
    limit : float or array_like broadcastable to ``u``
        Saturation magnitude [unit of ``u``], > 0 (``inf`` allowed: never saturated).
    t : array_like, shape (n,), optional
        Sample times [s], strictly increasing.
    rtol : float, optional
        Relative tolerance, in [0, 1).

    Returns
    -------
    float or numpy.ndarray, shape (...)
        Fraction in [0, 1], dimensionless.
    """
    if t is None:
        uu = _signal("u", u, min_len=1, batch=True)
    else:
        tt = _time(t)
        uu = _signal_on("u", u, tt, batch=True)
    try:
        lim = np.broadcast_to(np.asarray(limit, dtype=float), uu.shape)
    except (TypeError, ValueError) as exc:
        reason = f"must be a number or broadcastable to u's shape {uu.shape}"
        raise ConfigError("limit", limit, reason) from exc
    if np.isnan(lim).any() or (lim <= 0).any():
        raise ConfigError("limit", limit, "must be > 0")
    rtol = _scalar("rtol", rtol)
    if not 0 <= rtol < 1:
        raise ConfigError("rtol", rtol, "must lie in [0, 1)")
    sat = (np.abs(uu) >= lim * (1.0 - rtol)).astype(float)
    if t is None:
        return _out(np.mean(sat, axis=-1))
    return _out(_trapz(sat, tt) / (tt[-1] - tt[0]))


def cross_track_error(x: Any, y: Any, path_y: Callable[[np.ndarray], Any]) -> np.ndarray:
    """Lateral deviation ``y - y_path(x)`` from a path of the form ``y = f(x)``.

    This is the offset along the y axis at the vehicle's own x, not the perpendicular distance to the path;
    for a path of slope ``f'(x)`` the perpendicular distance is ``|e| / sqrt(1 + f'(x)**2)`` to first order.
    Positive when the vehicle is at larger y than the path (in NED, east of it).

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Vehicle position samples [m], n >= 1.
    path_y : callable
        Vectorised ``y_path(x) -> array of shape (n,)`` (or a scalar) [m].

    Returns
    -------
    numpy.ndarray, shape (n,)
        Cross-track error [m].
    """
    xx = _signal("x", x, min_len=1)
    yy = _signal("y", y, min_len=1)
    if yy.shape != xx.shape:
        raise ConfigError("y", f"{yy.shape[0]} samples", f"must have as many samples as x ({xx.shape[0]})")
    if not callable(path_y):
        raise ConfigError("path_y", path_y, "must be a callable y_path(x)")
    try:
        yp = np.broadcast_to(np.asarray(path_y(xx), dtype=float), xx.shape)
    except (TypeError, ValueError) as exc:
        raise ConfigError("path_y", path_y, f"must return real values of shape {xx.shape}") from exc
    if not np.isfinite(yp).all():
        raise ConfigError("path_y", path_y, "returned non-finite values")
    return yy - yp


def position_error(x: Any, y: Any, x_ref: Any, y_ref: Any, z: Any = None, z_ref: Any = None) -> np.ndarray:
    """Euclidean distance from the vehicle to the reference point, ``sqrt(dx² + dy² [+ dz²])``.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Vehicle position [m] (NED north, east), n >= 1.
    x_ref, y_ref : float or array_like, shape (n,)
        Reference position [m]; a scalar is a fixed point.
    z, z_ref : float or array_like, shape (n,), optional
        Depth [m] (NED, positive down) and its reference; give both or neither. Without them the distance is
        horizontal.

    Returns
    -------
    numpy.ndarray, shape (n,)
        Distance [m], >= 0.
    """
    if (z is None) != (z_ref is None):
        missing = "z_ref" if z_ref is None else "z"
        raise ConfigError(missing, None, "z and z_ref must be given together")
    xx = _signal("x", x, min_len=1)
    pairs = [("x", xx, "x_ref", x_ref), ("y", y, "y_ref", y_ref)]
    if z is not None:
        pairs.append(("z", z, "z_ref", z_ref))
    total = np.zeros_like(xx)
    for name, v, ref_name, ref in pairs:
        vv = _signal(name, v, min_len=1)
        if vv.shape != xx.shape:
            reason = f"must have as many samples as x ({xx.shape[0]})"
            raise ConfigError(name, f"{vv.shape[0]} samples", reason)
        if np.ndim(ref) == 0:
            rr = np.full_like(xx, _scalar(ref_name, ref))
        else:
            rr = _signal(ref_name, ref, min_len=1)
            if rr.shape != xx.shape:
                raise ConfigError(
                    ref_name,
                    f"{rr.shape[0]} samples",
                    f"must be a scalar or have as many samples as x ({xx.shape[0]})",
                )
        total += (vv - rr) ** 2
    return np.sqrt(total)


# ---------------------------------------------------------------------------------------------------------
# step response


def step_segments(t: Any, reference: Any, min_step: float = 1e-9) -> list[Step]:
    """The set-point steps of a sampled piecewise-constant reference.

    A jump is a sample-to-sample change ``|r[k+1] - r[k]| > min_step``; consecutive jumps in the same
    direction (a step spread over several samples) are merged into one step, jumps in opposite directions are
    separate steps. Changes of at most ``min_step`` are treated as constant. A step starts at the first sample
    holding the new value (``t[k+1]`` of its last jump) and ends where the next step starts, or at ``t[-1]``.
    The segment before the first step is not a step and is not returned.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    reference : array_like, shape (n,)
        Reference samples [unit].
    min_step : float, optional
        Smallest jump that counts [unit of ``reference``], >= 0.

    Returns
    -------
    list of Step
        ``(t_start, t_end, y_before, y_after)`` per step, in time order; empty if the reference is constant.
    """
    tt = _time(t)
    r = _signal_on("reference", reference, tt)
    min_step = _scalar("min_step", min_step)
    if min_step < 0:
        raise ConfigError("min_step", min_step, "must be >= 0")
    d = np.diff(r)
    jumps = np.flatnonzero(np.abs(d) > min_step)
    groups: list[tuple[int, int]] = []  # (first jump index, last jump index)
    for k in jumps:
        k = int(k)
        if groups and k == groups[-1][1] + 1 and np.sign(d[k]) == np.sign(d[groups[-1][1]]):
            groups[-1] = (groups[-1][0], k)
        else:
            groups.append((k, k))
    starts = [float(tt[last + 1]) for _, last in groups]
    ends = [*starts[1:], float(tt[-1])]
    return [Step(starts[i], ends[i], float(r[first]), float(r[last + 1])) for i, (first, last) in enumerate(groups)]


def tau63(t: Any, y: Any, t_step: float, y0: float, y1: float, t_end: float | None = None) -> float:
    """Time after ``t_step`` at which the response first covers 63.2 % (1 - 1/e) of the step from y0 to y1.

    With the normalised response ``s(t) = (y(t) - y0) / (y1 - y0)``, this is
    ``min{t >= t_step : s(t) >= 1 - 1/e} - t_step``, the crossing located by linear interpolation between
    samples. For an exact first-order response ``y0 + (y1 - y0)(1 - exp(-(t - t_step)/T))`` it equals T up to
    the interpolation error (at most about ``dt² / (8 T)`` for a step on a sample). Works for downward steps.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    t_step : float
        Time of the step [s], in ``[t[0], t[-1])``.
    y0, y1 : float
        Level before and after the step [unit of ``y``]; ``y1 != y0``.
    t_end : float, optional
        End of the window [s], in ``(t_step, t[-1]]``; default ``t[-1]``.

    Returns
    -------
    float
        tau_63 [s], >= 0; NaN if the level is not reached by ``t_end``.
    """
    tw, yw, t_step, y0, y1 = _step_window(t, y, t_step, y0, y1, t_end)
    s = (yw - y0) / (y1 - y0)
    reached = np.flatnonzero(s >= TAU63_LEVEL)
    if reached.size == 0:
        return math.nan
    k = int(reached[0])
    if k == 0:
        return 0.0
    frac = (TAU63_LEVEL - s[k - 1]) / (s[k] - s[k - 1])
    return float(tw[k - 1] + frac * (tw[k] - tw[k - 1]) - t_step)


def effective_time_constant(t: Any, y: Any, t_step: float, y0: float, y1: float, t_end: float | None = None) -> float:
    """Effective time constant, the normalised area between the target and the response.

    ``tau_eff = integral_{t_step}^{t_end} (y1 - y(t)) / (y1 - y0) dt``, by the trapezoidal rule on the window
    samples. For an exact first-order response with time constant T it is ``T (1 - exp(-L/T))`` with
    ``L = t_end - t_step``, i.e. T once the window is several T long; for a first-order lag with dead time D
    it is T + D; for any stable linear response with unit DC gain it is the first moment
    ``integral t h(t) dt`` of its impulse response h (overshoot counts as negative area, so an underdamped
    response scores lower than its envelope). The paper does not define its "effective time constant"; this
    is the project's reading (see paper-notes, section 5, item 3).

    The window should be long enough for the response to settle, else the value is truncated.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    t_step : float
        Time of the step [s], in ``[t[0], t[-1])``.
    y0, y1 : float
        Level before and after the step [unit of ``y``]; ``y1 != y0``.
    t_end : float, optional
        End of the window [s], in ``(t_step, t[-1]]``; default ``t[-1]``.

    Returns
    -------
    float
        tau_eff [s].
    """
    tw, yw, _, y0, y1 = _step_window(t, y, t_step, y0, y1, t_end)
    return float(_trapz((y1 - yw) / (y1 - y0), tw))


def overshoot(t: Any, y: Any, t_step: float, y0: float, y1: float, t_end: float | None = None) -> float:
    """Peak excursion beyond y1 in the step direction, as a fraction of the step size.

    ``max(0, max_{t_step <= t <= t_end} (y(t) - y1) * sign(y1 - y0) / |y1 - y0|)`` over the window samples.
    For a second-order step response with damping ratio zeta < 1 it is ``exp(-pi zeta / sqrt(1 - zeta²))``
    (sampling can only lower the observed peak).

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    t_step : float
        Time of the step [s], in ``[t[0], t[-1])``.
    y0, y1 : float
        Level before and after the step [unit of ``y``]; ``y1 != y0``.
    t_end : float, optional
        End of the window [s], in ``(t_step, t[-1]]``; default ``t[-1]``.

    Returns
    -------
    float
        Overshoot, dimensionless, >= 0 (0.1 means 10 %).
    """
    _, yw, _, y0, y1 = _step_window(t, y, t_step, y0, y1, t_end)
    excess = (yw - y1) * math.copysign(1.0, y1 - y0) / abs(y1 - y0)
    return max(0.0, float(np.max(excess)))


def settling_time(
    t: Any, y: Any, t_step: float, y0: float, y1: float, band: float = 0.02, t_end: float | None = None
) -> float:
    """Time after ``t_step`` after which ``|y - y1| <= band * |y1 - y0|`` holds until ``t_end``.

    The last exit from the band before ``t_end`` is located by linear interpolation between samples; 0 if the
    response never leaves the band in the window. For an exact first-order response with time constant T the
    2 % settling time is ``T ln(50)``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    t_step : float
        Time of the step [s], in ``[t[0], t[-1])``.
    y0, y1 : float
        Level before and after the step [unit of ``y``]; ``y1 != y0``.
    band : float, optional
        Half-width of the band as a fraction of ``|y1 - y0|``, > 0 (0.02 is the 2 % band) [-].
    t_end : float, optional
        End of the window [s], in ``(t_step, t[-1]]``; default ``t[-1]``.

    Returns
    -------
    float
        Settling time [s], >= 0; NaN if the response is outside the band at ``t_end``.
    """
    tw, yw, t_step, y0, y1 = _step_window(t, y, t_step, y0, y1, t_end)
    band = _scalar("band", band)
    if band <= 0:
        raise ConfigError("band", band, "must be > 0")
    half = band * abs(y1 - y0)
    e = yw - y1
    outside = np.flatnonzero(np.abs(e) > half)
    if outside.size == 0:
        return 0.0
    k = int(outside[-1])
    if k == e.size - 1:
        return math.nan
    edge = math.copysign(half, e[k])
    frac = (e[k] - edge) / (e[k] - e[k + 1])
    return float(tw[k] + frac * (tw[k + 1] - tw[k]) - t_step)


def _steps(t: Any, y: Any, reference: Any, min_step: float, baseline: str):
    """Validated ``t``, ``y`` and the steps of ``reference``, each with its baseline level y0."""
    _check_option("baseline", baseline, _BASELINES)
    tt = _time(t)
    yy = _signal_on("y", y, tt)
    steps = step_segments(tt, reference, min_step)
    if not steps:
        raise ConfigError("reference", "constant reference", "has no step larger than min_step")
    pairs = [(s, s.y_before if baseline == "reference" else float(np.interp(s.t_start, tt, yy))) for s in steps]
    return tt, yy, pairs


def _per_step(fn, t, y, reference, min_step, baseline, **kw) -> StepValues:
    tt, yy, pairs = _steps(t, y, reference, min_step, baseline)
    vals = []
    for s, y0 in pairs:
        if y0 == s.y_after:  # only possible with baseline="response": the response already sits at the target
            vals.append(math.nan)
        else:
            vals.append(fn(tt, yy, s.t_start, y0, s.y_after, t_end=s.t_end, **kw))
    per = np.asarray(vals, dtype=float)
    return StepValues(per, float(np.mean(per)))


def tau63_steps(t: Any, y: Any, reference: Any, *, min_step: float = 1e-9, baseline: str = "reference") -> StepValues:
    """:func:`tau63` of every step of a piecewise-constant reference (steps from :func:`step_segments`).

    Each step is measured on ``[t_start, t_end]`` of its segment with ``y1 = y_after`` and ``y0`` per
    ``baseline``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    reference : array_like, shape (n,)
        Reference samples [unit of ``y``], with at least one step.
    min_step : float, optional
        See :func:`step_segments`.
    baseline : {"reference", "response"}, optional
        ``"reference"``: y0 is the reference before the step (the set-point change). ``"response"``: y0 is the
        response at ``t_start`` (useful when the previous step had not settled).

    Returns
    -------
    StepValues
        ``per_step`` tau_63 [s] (NaN where not reached within the segment) and their ``mean`` [s].
    """
    return _per_step(tau63, t, y, reference, min_step, baseline)


def step_metrics(
    t: Any,
    y: Any,
    reference: Any,
    *,
    band: float = 0.02,
    min_step: float = 1e-9,
    baseline: str = "reference",
) -> dict[str, Any]:
    """Step-response figures of every step of a piecewise-constant reference, as a JSON-friendly dict.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times [s], strictly increasing, n >= 2.
    y : array_like, shape (n,)
        Response samples [unit].
    reference : array_like, shape (n,)
        Reference samples [unit of ``y``], with at least one step.
    band : float, optional
        Half-width of the settling band as a fraction of the step size, > 0 [-] (see :func:`settling_time`).
    min_step : float, optional
        See :func:`step_segments`.
    baseline : {"reference", "response"}, optional
        See :func:`tau63_steps`.

    Returns
    -------
    dict
        ``n_steps`` (int); ``tau63`` (list of float [s]) and ``tau63_mean`` [s];
        ``effective_time_constant`` (list [s]) and ``effective_time_constant_mean`` [s];
        ``overshoot`` (list, fraction) and ``overshoot_max`` (fraction); ``settling_time`` (list [s]) and
        ``settling_time_mean`` [s]. Means are NaN if any step's value is NaN.
    """
    tau = _per_step(tau63, t, y, reference, min_step, baseline)
    teff = _per_step(effective_time_constant, t, y, reference, min_step, baseline)
    os_ = _per_step(overshoot, t, y, reference, min_step, baseline)
    ts = _per_step(settling_time, t, y, reference, min_step, baseline, band=band)
    return {
        "n_steps": int(tau.per_step.size),
        "tau63": tau.per_step.tolist(),
        "tau63_mean": tau.mean,
        "effective_time_constant": teff.per_step.tolist(),
        "effective_time_constant_mean": teff.mean,
        "overshoot": os_.per_step.tolist(),
        "overshoot_max": float(np.max(os_.per_step)),
        "settling_time": ts.per_step.tolist(),
        "settling_time_mean": ts.mean,
    }
