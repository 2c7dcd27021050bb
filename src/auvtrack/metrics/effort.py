"""Control-effort metrics: the integral of the held input, its RMS and the fraction of the run at the limit.

The conventions (sampling, integrals, batches, errors) are those of :mod:`auvtrack.metrics`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.integrals import held_abs_integral
from auvtrack.metrics._common import _out, _scalar, _signal, _signal_on, _time, _trapz
from auvtrack.metrics.tracking import _rmse

__all__ = ["control_effort", "control_rms", "saturation_fraction"]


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
