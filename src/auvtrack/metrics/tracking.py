"""Tracking-error metrics: RMSE and its sum-to-one shares, ISE, IAE, the cross-track and position errors.

The conventions (sampling, integrals, batches, errors) are those of :mod:`auvtrack.metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from auvtrack.errors import ConfigError
from auvtrack.integrals import abs_integral
from auvtrack.metrics._common import _out, _scalar, _signal, _signal_on, _time, _trapz

__all__ = ["cross_track_error", "iae", "ise", "normalized_rmse", "position_error", "rmse"]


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
