"""One actuator loop broken at its command: its frequency response and its robustness margins.

:class:`OpenLoop` is the discrete state space of the broken loop and evaluates ``L(exp(j omega Ts))``;
:func:`loop_margins` finds its peak sensitivity, gain and phase margins (a :class:`LoopMargins`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

__all__ = ["LoopMargins", "OpenLoop", "loop_margins"]


@dataclass(frozen=True)
class OpenLoop:
    """Discrete state space ``x+ = a x + b w``, ``y = c x`` of one loop broken at its actuator command.

    ``w`` is the signal injected in place of the command (command units: N, N m, N m), ``y`` the command the
    controllers compute. The loop transfer function is ``L(z) = -c (zI - a)^-1 b`` (negative-feedback form).
    """

    loop: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray

    @functools.cached_property
    def _modal(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Eigenvalues and residues ``(c V)_i (V^-1 b)_i`` of the loop, if ``a`` is well diagonalisable."""
        lam, vec = np.linalg.eig(self.a)
        if np.linalg.cond(vec) > 1e8:
            return None
        residues = (self.c.ravel() @ vec) * np.linalg.solve(vec, self.b.ravel())
        return lam, residues

    @functools.cached_property
    def _schur(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Complex Schur form ``a = Q T Q^H``: ``(T, Q^H b, Q^T c)``, for loops that are not diagonalisable."""
        t, q = scipy.linalg.schur(self.a.astype(complex), output="complex")
        return t, q.conj().T @ self.b.ravel(), q.T @ self.c.ravel()

    def frequency_response(self, omega: np.ndarray, sample_time: float) -> np.ndarray:
        """``L(exp(j omega Ts))`` at angular frequencies ``omega`` [rad/s], shape like ``omega``.

        Evaluated in modal form, ``-sum_i r_i / (z - lambda_i)`` (O(n) per frequency instead of a linear solve,
        which made the margins the gate's bottleneck), or, when ``a`` is nearly defective, by back substitution in
        its Schur form over all frequencies at once (O(n^2) per frequency; a stacked LU solve per frequency took
        24 ms for the 1,000-point grid of a loop, most of the gate's time).

        Parameters
        ----------
        omega : ndarray
            Angular frequencies [rad/s].
        sample_time : float
            Sample time Ts [s].

        Returns
        -------
        ndarray of complex, shape like ``omega``
            The loop transfer function on the unit circle [-].
        """
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        z = np.exp(1j * omega * sample_time)
        modal = self._modal
        if modal is not None:
            lam, residues = modal
            return -(residues[None, :] / (z[:, None] - lam[None, :])).sum(axis=1)
        # The grid and the root search's single points give the same bits (elementwise products summed per row, not
        # a matrix product whose kernel depends on the number of rows), so the signs they see at a bracket agree.
        n = self.a.shape[0]
        t, u, w = self._schur
        y = np.empty((z.size, n), dtype=complex)  # (z I - T) y = Q^H b, row by row from the bottom
        for i in range(n - 1, -1, -1):
            y[:, i] = (u[i] + (y[:, i + 1 :] * t[i, i + 1 :]).sum(axis=1)) / (z - t[i, i])
        return -(y * w).sum(axis=1)


@dataclass(frozen=True)
class LoopMargins:
    """Robustness of one actuator loop broken at its command, the other loops closed.

    Attributes
    ----------
    loop : str
    ms : float
        Peak sensitivity ``max |1 / (1 + L)|`` over the unit circle (inf if ``1 + L`` vanishes).
    gain_margin : float
        Ratio; the phase-crossover margin closest to 1 (python-control's choice); inf if L never crosses the
        negative real axis.
    phase_margin : float
        Degrees; the gain-crossover margin smallest in magnitude; inf if |L| never crosses 1.
    crossover : float
        Gain-crossover frequency of that phase margin [rad/s] (nan if none).
    """

    loop: str
    ms: float
    gain_margin: float
    phase_margin: float
    crossover: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (inf and nan as strings)."""
        return {k: _json_float(v) if isinstance(v, float) else v for k, v in self.__dict__.items()}


def _json_float(x: float) -> float | str:
    return x if math.isfinite(x) else str(x)


def loop_margins(open_loop: OpenLoop, sample_time: float, *, n_grid: int = 800) -> LoopMargins:
    """Margins of one broken loop: a dense grid of ``omega Ts`` in (0, pi], crossings refined with Brent's method.

    Parameters
    ----------
    open_loop : OpenLoop
    sample_time : float
        Ts [s]; frequencies run up to the Nyquist frequency pi / Ts.
    n_grid : int
        Grid points (log-spaced from 1e-6 to pi in omega Ts, plus a linear grid near pi).
    """
    ts = float(sample_time)
    wts = np.unique(np.concatenate([np.geomspace(1e-6, math.pi, n_grid), np.linspace(0.5, math.pi, n_grid // 4)]))
    w = wts / ts

    def resp(x: float) -> complex:
        return complex(open_loop.frequency_response(np.array([x]), ts)[0])

    lw = open_loop.frequency_response(w, ts)
    # gain crossovers |L| = 1
    mag = np.abs(lw) - 1.0
    pms, wcs = [], []
    for i in np.nonzero(np.sign(mag[:-1]) * np.sign(mag[1:]) < 0)[0]:
        wc = scipy.optimize.brentq(lambda x: abs(resp(x)) - 1.0, w[i], w[i + 1], xtol=1e-14, rtol=1e-13)
        pms.append(float(np.remainder(np.degrees(np.angle(resp(wc))), 360.0) - 180.0))
        wcs.append(wc)
    # phase crossovers: Im L = 0 with Re L < 0 (and the Nyquist frequency, where L is real)
    im = lw.imag
    gms = []
    for i in np.nonzero(np.sign(im[:-1]) * np.sign(im[1:]) < 0)[0]:
        wp = scipy.optimize.brentq(lambda x: resp(x).imag, w[i], w[i + 1], xtol=1e-14, rtol=1e-13)
        val = resp(wp)
        if val.real < 0:
            gms.append(1.0 / abs(val))
    nyq = resp(math.pi / ts)
    if nyq.real < 0:
        gms.append(1.0 / abs(nyq.real) if nyq.real != 0 else math.inf)
    # sensitivity peak
    dist = np.abs(1.0 + lw)
    i = int(np.argmin(dist))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    res = scipy.optimize.minimize_scalar(
        lambda x: abs(1.0 + resp(x)), bounds=(lo, hi), method="bounded", options={"xatol": 1e-12}
    )
    dmin = min(float(dist[i]), float(res.fun))
    ms = 1.0 / dmin if dmin > 0 else math.inf
    finite_gms = [x for x in gms if math.isfinite(x) and x > 0]
    gm = min(finite_gms, key=lambda x: abs(math.log(x))) if finite_gms else math.inf
    if pms:
        k = int(np.argmin(np.abs(pms)))
        pm, wc = pms[k], wcs[k]
    else:
        pm, wc = math.inf, math.nan
    return LoopMargins(open_loop.loop, float(ms), float(gm), float(pm), float(wc))
