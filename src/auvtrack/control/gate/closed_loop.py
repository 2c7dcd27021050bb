"""The linear discrete closed loop of an autopilot (:class:`ClosedLoop`): eigenvalues, start state, simulation.

Built by :func:`auvtrack.control.gate.discretise.discrete_closed_loop`; it holds the closed-loop matrix, the
open-actuator form ``(f, g, h)``, one :class:`~auvtrack.control.gate.margins.OpenLoop` per actuator loop and
what is needed to start it as the kernel starts a run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from auvtrack.control.gate._common import ACTUATOR_LOOPS, Gains
from auvtrack.control.gate.blocks import _BLOCK_OF_STATE
from auvtrack.control.gate.margins import OpenLoop
from auvtrack.control.spec import LOOPS

__all__ = ["ClosedLoop"]


@dataclass(frozen=True)
class ClosedLoop:
    """The linear discrete closed loop of an autopilot, at the sample times of the kernel.

    The state ``X_k`` holds the plant deviations from cruise at ``t_k`` (``PLANT_STATES``), the actuator lag
    states applied over the previous sample, and the controllers' memories (integrator, previous error, filtered
    rate, previous measurement, filtered measurement rate; the incremental FLC's previous output; the pitch
    reference's rate filters for DFFL). ``X_{k+1} = a X_k``. With all actuators open,
    ``X_{k+1} = f X_k + g c_k`` and the commands are ``h X_k``.

    Attributes
    ----------
    a : ndarray (n, n)
    state_names : tuple of str
    f, g, h : ndarray (n, n), (n, 3), (3, n)
    open_loops : dict of OpenLoop
        One per active actuator loop (``"speed"``, ``"pitch"``, ``"heading"``).
    sample_time, speed : float
        Ts [s] and the cruise speed U0 [m/s].
    gains : dict
        The (kp, ki, kd) used for every PID-type loop (FLC: the equivalent PD/PI gains in the loop's units).
    trim_command : ndarray (3,)
        The cruise trim of the actuators (tau_u [N], tau_q [N m], tau_r [N m]).
    dropped_states : tuple of str
        Plant states left out because no active loop acts on them and nothing kept depends on them (e.g. psi, v, r
        without a heading loop; z without a depth loop).
    dropped_modes : ndarray
        Continuous-time eigenvalues [1/s] of the dropped part of the plant (not excited in straight, level flight;
        e.g. the Munk moment makes the paper's vehicle directionally unstable without a heading loop).
    """

    a: np.ndarray
    state_names: tuple[str, ...]
    f: np.ndarray
    g: np.ndarray
    h: np.ndarray
    open_loops: dict[str, OpenLoop]
    sample_time: float
    speed: float
    gains: dict[str, Gains]
    trim_command: np.ndarray
    dropped_states: tuple[str, ...] = ()
    dropped_modes: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _start: dict[str, Any] = field(default_factory=dict, repr=False)

    def _mode_blocks(self) -> tuple[np.ndarray, list[str]]:
        """Eigenvalues and, for each, the block with the largest participation in its mode.

        Blocks: ``"speed"``; ``"depth"`` (heave, pitch and the depth/pitch loops); ``"heading"``. For the paper's
        vehicle they do not interact in the linearisation about straight, level flight, so a mode has (numerically)
        nothing outside its block; the REMUS 100 couples them (the CG below the CO, the propeller's torque). A
        mode's block is the one with the largest participation ``|w_k v_k|`` (left and right eigenvectors): unlike
        the eigenvector alone it does not depend on the states' units (rpm against rad).
        """
        lam, left, right = scipy.linalg.eig(self.a, left=True, right=True)
        blocks = []
        for i in range(lam.size):
            share: dict[str, float] = {}
            for name, x in zip(self.state_names, np.abs(left[:, i].conj() * right[:, i]), strict=True):
                block = _BLOCK_OF_STATE.get(name) or _BLOCK_OF_STATE.get(name.split(".")[0], "other")
                share[block] = share.get(block, 0.0) + float(x)
            blocks.append(max(share, key=share.__getitem__))
        return lam, blocks

    def unstable_blocks(self) -> tuple[str, ...]:
        """The decoupled blocks that hold an eigenvalue on or outside the unit circle (see :meth:`block_radius`)."""
        lam, blocks = self._mode_blocks()
        return tuple(dict.fromkeys(b for z, b in zip(lam, blocks, strict=True) if abs(z) >= 1.0))

    def block_radius(self, block: str) -> float:
        """Largest eigenvalue modulus of the modes of one block (``"speed"``, ``"depth"`` or ``"heading"``).

        A mode belongs to the block with the largest participation in it; 0 when the block has no mode.
        """
        lam, blocks = self._mode_blocks()
        return float(max((abs(z) for z, b in zip(lam, blocks, strict=True) if b == block), default=0.0))

    def eigenvalues(self) -> np.ndarray:
        """Closed-loop eigenvalues (z-plane)."""
        return np.linalg.eigvals(self.a)

    @property
    def spectral_radius(self) -> float:
        """Largest eigenvalue modulus; the loop is (locally) stable iff it is < 1."""
        return float(np.max(np.abs(self.eigenvalues()))) if self.a.size else 0.0

    def dominant_eigenvalue(self) -> complex:
        """The eigenvalue of largest modulus (z-plane; the one with positive imaginary part of a pair)."""
        ev = self.eigenvalues()
        r = np.abs(ev)
        top = ev[np.isclose(r, r.max(), rtol=1e-9, atol=0.0)]
        return complex(top[np.argmax(top.imag)])

    def continuous_equivalent(self, z: complex) -> complex:
        """``log(z) / Ts`` [1/s]: the s-plane eigenvalue a sampled mode ``z`` corresponds to."""
        return complex(np.log(complex(z)) / self.sample_time)

    def start_state(self, x0: np.ndarray, *, trimmed: bool = True) -> np.ndarray:
        """The closed-loop state at k = 0 of a kernel run started at the 10-state ``x0``.

        The kernel initialises each loop at its first sample: previous error and measurement = the current ones,
        filtered rates zero. ``trimmed``: integrators (and incremental FLC outputs) and actuators start at the
        cruise trim, i.e. at zero deviation (valid for offsets in z and psi only, whose trim is the cruise trim);
        otherwise (a cold start) they start at zero, i.e. at minus the trim.

        Parameters
        ----------
        x0 : ndarray, shape (10,)
            Vehicle start state ``[x, y, z, theta, psi, u, v, w, q, r]``
            [m, m, m, rad, rad, m/s, m/s, m/s, rad/s, rad/s].
        trimmed : bool
            Start integrators, incremental FLC outputs and actuators at the cruise trim (else at zero).

        Returns
        -------
        ndarray, shape (n,)
            Deviation of the closed-loop state from cruise, in the units of :attr:`state_names`.
        """
        x0 = np.asarray(x0, dtype=float)
        s0 = self._start["cruise"]
        X = np.zeros(len(self.state_names))
        kept = self._start["plant"]
        X[: kept.size] = (x0 - s0)[kept]
        idx = {name: i for i, name in enumerate(self.state_names)}
        if not trimmed:
            for loop, (j, _, unit) in ACTUATOR_LOOPS.items():
                trim = self.trim_command[j]
                if f"{loop}.I" in idx:
                    X[idx[f"{loop}.I"]] = -trim
                if f"{loop}.v_prev" in idx:
                    X[idx[f"{loop}.v_prev"]] = -trim
                if f"lag.{unit}" in idx:
                    X[idx[f"lag.{unit}"]] = -trim / self._start["units"][j]
        # loop memories in kernel order: a loop's error may depend on the loops before it (depth -> pitch)
        for loop in LOOPS:
            rows = self._start.get(loop)
            if rows is None:
                continue
            for name, row in rows:
                X[idx[name]] = row @ X
        return X

    def simulate(self, x_start: np.ndarray, n_steps: int) -> np.ndarray:
        """States ``X_0 .. X_{n-1}`` of the linear closed loop, shape (n_steps, n).

        Parameters
        ----------
        x_start : ndarray, shape (n,)
            Closed-loop state at k = 0 (e.g. :meth:`start_state`).
        n_steps : int
            Number of samples.
        """
        out = np.empty((n_steps, x_start.size))
        x = np.asarray(x_start, dtype=float).copy()
        for k in range(n_steps):
            out[k] = x
            x = self.a @ x
        return out
