"""Step-response metrics: the steps of a reference; tau63, effective time constant, overshoot, settling time.

Each figure is measured on one step (:func:`tau63`, ...), on every step of a reference (:func:`tau63_steps`) or
all of them at once (:func:`step_metrics`).

The conventions (windows, interpolation, errors) are those of :mod:`auvtrack.metrics`.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.metrics._common import _check_option, _scalar, _signal_on, _step_window, _time, _trapz

__all__ = [
    "TAU63_LEVEL",
    "Step",
    "StepValues",
    "effective_time_constant",
    "overshoot",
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
