"""One stability gate for every controller family, on the plant the kernel simulates (sampled, exact ZOH).

The continuous single-channel certificates of :mod:`auvtrack.control.stability` leave out heave, the derivative
filter, the sample-and-hold and the actuator lags; the paper's depth PID passes them yet limit-cycles in the
kernel. This module builds the **discrete-time linear closed loop of the whole autopilot** exactly as
:func:`auvtrack.sim.kernel._simulate_core` runs it, linearised about straight, level cruise at ``speed``:

* plant: :func:`auvtrack.model.linearize` at the cruise point (with the heave and Munk couplings), states
  ``z, theta, psi, u, v, w, q, r`` (x and y are dropped: nothing feeds back on them without guidance; at
  straight, level cruise the surge (u), vertical (z, theta, w, q) and lateral (psi, v, r) channels decouple, so
  a channel whose loops are all off is dropped, and z when the depth loop is off; their open-loop modes are
  reported: without its loops the paper's vehicle is unstable in pitch-heave and in yaw-sway, Munk moments),
  discretised with the exact zero-order hold ``expm([[A, B], [0, 0]] Ts)`` (the kernel's RK4 approximates it);
* actuators: the first-order lag ``applied_k = a applied_{k-1} + (1 - a) target_k``, ``a = exp(-Ts / T)``,
  applied over ``[k Ts, (k + 1) Ts)``; the stern plane's moment map linearised at the cruise speed
  (``tau_q = g(U0) delta``; the derivative of ``g(u) delta`` in ``u`` vanishes at trim, where delta = 0);
* controllers, from the packed parameter rows (:meth:`Autopilot.pack`, indices ``C_*``): the filtered error rate
  ``ec_k = a_f ec_{k-1} + (e_k - e_{k-1}) / (Tf + Ts)``, the integrator ``I_{k+1} = I_k + Ts Ki e_k`` updated
  after the actuators, the depth outer loop feeding the pitch reference in the same sample, the FLC as its local
  linearisation, DFFL as the finite-difference Jacobian of its compiled law.

Left out, because they are not linear: saturations, anti-windup (inactive while nothing saturates), the
actuators' rate limits, angle wrapping. So the gate certifies local (small-signal) stability of the sampled loop;
a loop it rejects has a growing mode in the kernel, one it accepts still needs the large-signal runs.

Per-loop robustness: each actuator loop (speed -> tau_u, pitch -> tau_q, heading -> tau_r) is broken at that
actuator's command with the other loops closed; the depth outer loop is part of the controller that computes
the plane command, so it is inside the "pitch" loop. ``L = -T`` where ``T`` is the transfer from a signal
injected at the actuator to the command that comes back; ``S = 1 / (1 + L)``. Margins follow python-control's
``stability_margins``: the gain margin is the one closest to 1 (in dB) over the phase crossovers (so a value
below 1 is a gain-reduction margin), the phase margin the smallest in magnitude over the gain crossovers.

Families:

``PID``
    exact; FAPID gains frozen at every vertex of the reachable box (``C_KP_LO`` ... ``C_KD_HI``), all
    combinations over the FAPID loops: **frozen-gain vertex evidence** (the discrete stability conditions are
    not multi-affine in the gains, so the vertices do not prove the box, and frozen gains say nothing about fast
    scheduling).
``FLC``
    the local linearisation ``f ~ fe en + fec ecn`` at the origin (central differences of the compiled
    inference, on the path the loop uses) makes it a PD (absolute) or an incremental PI law; the slope box (the
    ranges of df/den and df/decn over the input universe) contains the FLC's equivalent gains (mean-value
    theorem), and its vertices are checked and reported as evidence, not as a gate.
``DFFL``
    the Jacobian of the compiled law at trim: a static state feedback (plus the reference-rate filters of the
    pitch reference when the depth loop drives it).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize

from auvtrack.control.dffl import dffl_pitch, dffl_surge, dffl_yaw
from auvtrack.control.laws import (
    C_DMEAS,
    C_FLC_INC,
    C_FZ0,
    C_KD,
    C_KD_HI,
    C_KD_LO,
    C_KE,
    C_KEC,
    C_KI,
    C_KI_HI,
    C_KI_LO,
    C_KP,
    C_KP_HI,
    C_KP_LO,
    C_KU,
    C_SIGN,
    C_TABLE,
    C_TF,
    C_TYPE,
    CT_DFFL,
    CT_FAPID,
    CT_FLC,
    CT_OFF,
    CT_PID,
)
from auvtrack.control.spec import LOOPS, Autopilot
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import A_LAG_D, A_LAG_R, A_LAG_U, ActuatorConfig, plane_gain
from auvtrack.model.linearize import cruise_point, linearize
from auvtrack.model.params import VehicleParams

__all__ = [
    "ACTUATOR_LOOPS",
    "PLANT_STATES",
    "ClosedLoop",
    "FlcSlopeBox",
    "GateReport",
    "LoopMargins",
    "OpenLoop",
    "discrete_closed_loop",
    "flc_linearisation",
    "flc_slope_box",
    "gate",
    "loop_margins",
]

#: Plant states kept in the discrete model (kernel indices 2..9 of the 10-state vector).
PLANT_STATES = ("z", "theta", "psi", "u", "v", "w", "q", "r")
_KEEP = np.arange(2, 10)
#: Actuator loops: name -> (actuator index in tau, lag field of the packed actuators, actuator unit name).
ACTUATOR_LOOPS = {"speed": (0, A_LAG_U, "tau_u"), "pitch": (1, A_LAG_D, "delta"), "heading": (2, A_LAG_R, "tau_r")}
_ROW = {name: i for i, name in enumerate(LOOPS)}
_TYPE_NAME = {CT_OFF: "off", CT_PID: "PID", CT_FAPID: "FAPID", CT_FLC: "FLC", CT_DFFL: "DFFL"}
_METHOD = {
    "PID": "PID",
    "FAPID": "FAPID frozen-gain vertices",
    "FLC": "FLC local linearisation",
    "DFFL": "DFFL linearisation",
}
Gains = tuple[float, float, float]


# ----------------------------------------------------------------------------------------------- FLC slopes
def _flc_system(cp_row: np.ndarray, use_table: bool | None) -> tuple[int, bool]:
    return int(cp_row[C_FZ0]), (cp_row[C_TABLE] != 0.0) if use_table is None else bool(use_table)


def _flc_step(bank, s: int, tab: bool) -> float:
    """Finite-difference step in normalised units: a quarter table cell (the table is bilinear inside a cell,
    so the difference is exact there), or 1e-6 of the universe for the exact path."""
    width = float(bank.in_range[s, 0, 1] - bank.in_range[s, 0, 0])
    if tab:
        return 0.25 * width / (bank.tables.shape[1] - 1)
    return 1e-6 * width


def flc_linearisation(cp_row: np.ndarray, bank, use_table: bool | None = None) -> tuple[float, float]:
    """Slopes ``(fe, fec)`` of the FLC's fuzzy system at the origin, in normalised units.

    Central differences of :func:`auvtrack.fuzzy.compiled.fuzzy_eval` on the path the loop uses (``C_TABLE``)
    unless ``use_table`` says otherwise. The loop's local law is then ``v = Ku (fe Ke e + fec Kec ec)``
    (absolute) or ``v_k = v_{k-1} + Ts Ku (fe Ke e + fec Kec ec)`` (incremental), with ``Ku = cp_row[C_KU]``.

    The table path is bilinear, hence differentiable at the origin. The exact path with min-AND and triangular
    ZE terms is not (it has a cone at the origin): the slopes are then those along the axes, and the directional
    gain along ``e = ec`` differs; the slope box (:func:`flc_slope_box`) covers it.

    Parameters
    ----------
    cp_row : ndarray (N_CP,)
        Packed row of an FLC loop.
    bank : FuzzyBank
    use_table : bool, optional
        Override the loop's inference path.
    """
    from auvtrack.fuzzy.compiled import fuzzy_eval

    s, tab = _flc_system(cp_row, use_table)
    h = _flc_step(bank, s, tab)
    fe = (fuzzy_eval(bank, s, h, 0.0, tab) - fuzzy_eval(bank, s, -h, 0.0, tab)) / (2.0 * h)
    fec = (fuzzy_eval(bank, s, 0.0, h, tab) - fuzzy_eval(bank, s, 0.0, -h, tab)) / (2.0 * h)
    return float(fe), float(fec)


@dataclass(frozen=True)
class FlcSlopeBox:
    """Ranges of the partial derivatives of an FLC's fuzzy system over its input universe, and their check.

    Attributes
    ----------
    loop : str
    fe, fec : float
        Slopes at the origin (the local linearisation).
    fe_range, fec_range : (float, float)
        ``[min, max]`` of df/den and df/decn over the universe (table path: exact, from the table's differences;
        exact path: sampled on a 241 x 241 grid, an inner estimate).
    vertex_radii : tuple of float
        Spectral radius of the closed loop with the FLC's gains at each vertex of the box (the other loops at
        their nominal linear laws), in the order (fe_lo, fec_lo), (fe_lo, fec_hi), (fe_hi, fec_lo), (fe_hi, fec_hi).
    stable : bool
        Every vertex has spectral radius < 1 (evidence: the discrete conditions are not multi-affine).
    """

    loop: str
    fe: float
    fec: float
    fe_range: tuple[float, float]
    fec_range: tuple[float, float]
    vertex_radii: tuple[float, ...] = ()
    stable: bool | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields."""
        return {
            "loop": self.loop,
            "fe": self.fe,
            "fec": self.fec,
            "fe_range": list(self.fe_range),
            "fec_range": list(self.fec_range),
            "vertex_radii": list(self.vertex_radii),
            "stable": self.stable,
        }


def flc_slope_box(cp_row: np.ndarray, bank, use_table: bool | None = None, *, loop: str = "") -> FlcSlopeBox:
    """Ranges of df/den and df/decn of an FLC's fuzzy system over its whole input universe.

    By the mean-value theorem ``f(en, ecn) = f(0, 0) + grad f(xi) . (en, ecn)`` for a point xi on the segment,
    so the FLC's equivalent gains lie in this box. Table path: the bilinear interpolant's slopes are the table's
    first differences (extremes on the grid lines), so the range is exact. Exact path: first differences of the
    exact inference on a 241 x 241 grid (each a true slope somewhere, by the mean-value theorem): an inner
    estimate of the range.

    Parameters
    ----------
    cp_row : ndarray, shape (N_CP,)
        Packed row of an FLC loop.
    bank : FuzzyBank
        The compiled fuzzy systems.
    use_table : bool, optional
        Override the loop's inference path (``cp_row[C_TABLE]``).
    loop : str
        Name of the loop, recorded in the result.

    Returns
    -------
    FlcSlopeBox
        The slope ranges, in normalised (fuzzy-input) units, with the slopes at the origin.
    """
    from auvtrack.fuzzy.compiled import eval_exact_many

    s, tab = _flc_system(cp_row, use_table)
    (e0, e1), (c0, c1) = bank.in_range[s]
    if tab:
        t = bank.tables[s]
        n = t.shape[0]
        de = np.diff(t, axis=0) / ((e1 - e0) / (n - 1))
        dc = np.diff(t, axis=1) / ((c1 - c0) / (n - 1))
    else:
        n = 241
        ge, gc = np.meshgrid(np.linspace(e0, e1, n), np.linspace(c0, c1, n), indexing="ij")
        out = np.empty(n * n)
        eval_exact_many(bank, s, ge.ravel().copy(), gc.ravel().copy(), out)
        t = out.reshape(n, n)
        de = np.diff(t, axis=0) / ((e1 - e0) / (n - 1))
        dc = np.diff(t, axis=1) / ((c1 - c0) / (n - 1))
    fe, fec = flc_linearisation(cp_row, bank, use_table)
    return FlcSlopeBox(
        loop=loop,
        fe=fe,
        fec=fec,
        fe_range=(float(min(de.min(), fe)), float(max(de.max(), fe))),
        fec_range=(float(min(dc.min(), fec)), float(max(dc.max(), fec))),
    )


# ------------------------------------------------------------------------------------------ the closed loop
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

    def frequency_response(self, omega: np.ndarray, sample_time: float) -> np.ndarray:
        """``L(exp(j omega Ts))`` at angular frequencies ``omega`` [rad/s], shape like ``omega``.

        Evaluated in modal form, ``-sum_i r_i / (z - lambda_i)`` (O(n) per frequency instead of a linear solve,
        which made the margins the gate's bottleneck), or by a solve per frequency when ``a`` is nearly defective.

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
        n = self.a.shape[0]
        m = z[:, None, None] * np.eye(n)[None] - self.a[None]
        rhs = np.broadcast_to(self.b.reshape(1, n, 1), (z.size, n, 1))
        x = np.linalg.solve(m, rhs)[..., 0]
        return -(x @ self.c.ravel())


# Linearised about straight, level flight the plant splits into decoupled blocks: surge; heave-pitch-depth;
# sway-yaw-heading. The loops of each block, and the block of each plant, actuator and controller state (a
# controller state is named "<loop>.<memory>"; see ClosedLoop.unstable_blocks and _fapid_vertices).
BLOCK_LOOPS = {"speed": ("speed",), "depth": ("depth", "pitch"), "heading": ("heading",)}
_BLOCK_OF_STATE = {
    "u": "speed", "lag.tau_u": "speed",
    "z": "depth", "theta": "depth", "w": "depth", "q": "depth", "lag.delta": "depth",
    "psi": "heading", "v": "heading", "r": "heading", "lag.tau_r": "heading",
    **{loop: block for block, loops in BLOCK_LOOPS.items() for loop in loops},
}  # fmt: skip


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

    def unstable_blocks(self) -> tuple[str, ...]:
        """The decoupled blocks that hold an eigenvalue on or outside the unit circle.

        Blocks: ``"speed"``; ``"depth"`` (heave, pitch and the depth/pitch loops); ``"heading"``. They do not
        interact in the linearisation about straight, level flight, so an eigenvector has (numerically) zero entries
        outside its block: the block with the largest share of it is the culprit.
        """
        lam, vec = np.linalg.eig(self.a)
        found = []
        for i in np.nonzero(np.abs(lam) >= 1.0)[0]:
            share: dict[str, float] = {}
            for name, x in zip(self.state_names, np.abs(vec[:, i]), strict=True):
                block = _BLOCK_OF_STATE.get(name) or _BLOCK_OF_STATE.get(name.split(".")[0], "other")
                share[block] = share.get(block, 0.0) + float(x)
            found.append(max(share, key=share.__getitem__))
        return tuple(dict.fromkeys(found))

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


class _Lin:
    """Rows of linear maps over the closed-loop state, built in kernel order."""

    def __init__(self) -> None:
        self.names: list[str] = []

    def add(self, name: str) -> int:
        self.names.append(name)
        return len(self.names) - 1


def _pid_gains(row: np.ndarray, loop: str, gains: Mapping[str, Gains] | None) -> Gains:
    if gains is not None and loop in gains:
        kp, ki, kd = gains[loop]
        return float(kp), float(ki), float(kd)
    if row[C_TYPE] == CT_FAPID:  # the gains at e = ec = 0 (f(0, 0) = 0): K0 projected into the box
        return (
            float(np.clip(row[C_KP], row[C_KP_LO], row[C_KP_HI])),
            float(np.clip(row[C_KI], row[C_KI_LO], row[C_KI_HI])),
            float(np.clip(row[C_KD], row[C_KD_LO], row[C_KD_HI])),
        )
    return float(row[C_KP]), float(row[C_KI]), float(row[C_KD])


def _dffl_jacobian(loop: str, row: np.ndarray, pc: np.ndarray, s0: np.ndarray, speed: float) -> np.ndarray:
    """d(command)/d(state, ref, ref', ref'') of a compiled DFFL law at trim: shape (13,)."""
    base = np.concatenate([s0, [speed if loop == "speed" else 0.0, 0.0, 0.0]])

    def law(x: np.ndarray) -> float:
        s = np.ascontiguousarray(x[:10])
        if loop == "speed":
            return dffl_surge(row, pc, s, x[10], x[11])
        if loop == "pitch":
            return dffl_pitch(row, pc, s, x[10], x[11], x[12])
        return dffl_yaw(row, pc, s, x[10], x[11], x[12])

    jac = np.zeros(base.size)
    for i in range(base.size):
        h = 1e-6 * max(1.0, abs(base[i]))
        xp, xm = base.copy(), base.copy()
        xp[i] += h
        xm[i] -= h
        jac[i] = (law(xp) - law(xm)) / (2.0 * h)
    return jac


def _zoh(a_c: np.ndarray, b_c: np.ndarray, ts: float) -> tuple[np.ndarray, np.ndarray]:
    n, m = b_c.shape
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a_c, b_c
    e = scipy.linalg.expm(big * ts)
    return e[:n, :n], e[:n, n:]


def discrete_closed_loop(
    autopilot: Autopilot,
    plant: VehicleParams,
    actuators: ActuatorConfig,
    *,
    sample_time: float,
    speed: float,
    gains: Mapping[str, Gains] | None = None,
    model: VehicleParams | None = None,
    flc_slopes: Mapping[str, tuple[float, float]] | None = None,
) -> ClosedLoop:
    """The linear discrete closed loop of ``autopilot`` on ``plant`` at cruise speed ``speed``, as the kernel runs it.

    Parameters
    ----------
    autopilot : Autopilot
    plant : VehicleParams
    actuators : ActuatorConfig
    sample_time : float
        Controller sample time Ts [s].
    speed : float
        Cruise speed U0 [m/s] of the operating point (straight, level, heading 0).
    gains : mapping loop -> (kp, ki, kd), optional
        Frozen gains of PID/FAPID loops (FAPID vertices); default: the packed gains (FAPID: K0 in its box).
    model : VehicleParams, optional
        The controller's model of the vehicle (DFFL); default: ``plant``.
    flc_slopes : mapping loop -> (fe, fec), optional
        Slopes of FLC loops in place of their local linearisation (slope-box vertices).

    Returns
    -------
    ClosedLoop
    """
    from auvtrack.control.bank import default_bank

    if not (sample_time > 0 and math.isfinite(sample_time)):
        raise ConfigError("sample_time", sample_time, "must be a finite number > 0")
    if not (speed > 0 and math.isfinite(speed)):
        raise ConfigError("speed", speed, "must be a cruise speed > 0 [m/s] (the planes need way on)")
    ts = float(sample_time)
    bank, edges = default_bank(input_width=autopilot.mf_width)
    ctl = autopilot.pack(actuators, edges)
    act = actuators.pack()
    pc = (model or plant).pack()
    types = {loop: int(ctl[_ROW[loop], C_TYPE]) for loop in LOOPS}
    g0 = float(plane_gain(act, speed))
    if types["pitch"] != CT_OFF and abs(g0) < 1e-9:
        raise ConfigError("speed", speed, "gives the stern plane no authority (speed-squared map)")
    units = np.array([1.0, g0, 1.0])  # applied input per actuator unit

    # --- state layout
    lin = _Lin()
    for name in PLANT_STATES:
        lin.add(name)
    lag_idx: dict[str, int] = {}
    alpha = {}
    for loop, (_, lag_field, unit) in ACTUATOR_LOOPS.items():
        if types[loop] != CT_OFF and act[lag_field] > 0.0:
            lag_idx[loop] = lin.add(f"lag.{unit}")
            alpha[loop] = math.exp(-ts / act[lag_field])
    mem: dict[str, dict[str, int]] = {}
    for loop in LOOPS:
        typ = types[loop]
        if typ in (CT_PID, CT_FAPID):
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in ("I", "e_prev", "ec", "y_prev", "dy")}
        elif typ == CT_FLC:
            keys = ("e_prev", "ec", "v_prev") if ctl[_ROW[loop], C_FLC_INC] != 0.0 else ("e_prev", "ec")
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in keys}
        elif typ == CT_DFFL and loop == "pitch" and types["depth"] != CT_OFF:
            mem[loop] = {k: lin.add(f"{loop}.{k}") for k in ("r_prev", "rd", "rdd")}
        else:
            mem[loop] = {}
    n = len(lin.names)
    eye = np.eye(n)
    ip = {name: i for i, name in enumerate(PLANT_STATES)}

    def unit_row(i: int) -> np.ndarray:
        return eye[i].copy()

    f = np.zeros((n, n))
    g = np.zeros((n, 3))
    h = np.zeros((3, n))
    used_gains: dict[str, Gains] = {}
    start: dict[str, Any] = {"units": units}

    # --- controllers in kernel order; signals are rows over X_k
    s0, tau0 = cruise_point(plant, speed)
    start["cruise"] = s0
    measurement = {"speed": "u", "depth": "z", "pitch": "theta", "heading": "psi"}
    theta_ref = np.zeros(n)  # depth off: the pitch reference is the (constant) reference input
    for loop in LOOPS:
        typ = types[loop]
        row = ctl[_ROW[loop]]
        y = unit_row(ip[measurement[loop]])
        e = theta_ref - y if loop == "pitch" else -y  # constant references: deviation of the error
        m = mem[loop]
        tf = float(row[C_TF])
        af, bf = tf / (tf + ts), 1.0 / (tf + ts)
        if typ == CT_OFF:
            continue
        if typ == CT_DFFL:
            jac = _dffl_jacobian(loop, row, pc, s0, speed)
            v = jac[_KEEP] @ eye[: len(PLANT_STATES)]
            if m:  # the pitch reference's filtered rates (laws.reference_rates)
                rd = af * unit_row(m["rd"]) + bf * (theta_ref - unit_row(m["r_prev"]))
                rdd = af * unit_row(m["rdd"]) + bf * (rd - unit_row(m["rd"]))
                v = v + jac[10] * theta_ref + jac[11] * rd + jac[12] * rdd
                f[m["r_prev"]], f[m["rd"]], f[m["rdd"]] = theta_ref, rd, rdd
                start[loop] = [(f"{loop}.r_prev", theta_ref)]
            h[ACTUATOR_LOOPS[loop][0]] = v
            continue
        ec = af * unit_row(m["ec"]) + bf * (e - unit_row(m["e_prev"]))
        f[m["e_prev"]], f[m["ec"]] = e, ec
        start[loop] = [(f"{loop}.e_prev", e)]
        if typ == CT_FLC:
            fe, fec = (flc_slopes or {}).get(loop) or flc_linearisation(row, bank)
            ku, ke, kec = float(row[C_KU]), float(row[C_KE]), float(row[C_KEC])
            law = ku * (fe * ke * e + fec * kec * ec)
            if "v_prev" in m:
                v = unit_row(m["v_prev"]) + ts * law
                f[m["v_prev"]] = v
                used_gains[loop] = (ku * fec * kec, ku * fe * ke, 0.0)  # velocity-form PI: (kp, ki, kd)
            else:
                v = law
                used_gains[loop] = (ku * fe * ke, 0.0, ku * fec * kec)
        else:
            kp, ki, kd = _pid_gains(row, loop, gains)
            used_gains[loop] = (kp, ki, kd)
            dy = af * unit_row(m["dy"]) + bf * (y - unit_row(m["y_prev"]))
            f[m["y_prev"]], f[m["dy"]] = y, dy
            start[loop].append((f"{loop}.y_prev", y))
            rate = -dy if row[C_DMEAS] != 0.0 else ec
            v = kp * e + unit_row(m["I"]) + kd * rate
            f[m["I"]] = unit_row(m["I"]) + ts * ki * e
        out = row[C_SIGN] * v
        if loop == "depth":
            theta_ref = out
        else:
            h[ACTUATOR_LOOPS[loop][0]] = out

    # --- actuators and plant: s_{k+1} = Phi s_k + Gamma tau_k, tau_k = units * lag_k (or the target itself)
    a_c, b_c = linearize(plant, speed=speed)
    phi, gam = _zoh(a_c[np.ix_(_KEEP, _KEEP)], b_c[_KEEP], ts)
    npl = len(PLANT_STATES)
    f[:npl, :npl] = phi
    for loop, (j, _, _) in ACTUATOR_LOOPS.items():
        if types[loop] == CT_OFF:
            continue
        if loop in lag_idx:
            li, al = lag_idx[loop], alpha[loop]
            f[li, li] = al
            g[li, j] = (1.0 - al) / units[j]
            f[:npl, li] += gam[:, j] * units[j] * al
            g[:npl, j] += gam[:, j] * (1.0 - al)
        else:
            g[:npl, j] = gam[:, j]

    active = [loop for loop in ACTUATOR_LOOPS if types[loop] != CT_OFF]
    cols = [ACTUATOR_LOOPS[loop][0] for loop in active]

    # --- drop the plant channels no loop acts on (they decouple from the rest at straight, level cruise)
    keep = _kept_states(types, f, h[cols], npl)
    dropped = [i for i in range(npl) if i not in keep]
    dropped_modes = np.linalg.eigvals(a_c[np.ix_(_KEEP[dropped], _KEEP[dropped])]) if dropped else np.zeros(0)
    sel = np.array(keep + list(range(npl, n)), dtype=int)
    f, g, h = f[np.ix_(sel, sel)], g[sel], h[:, sel]
    for loop in LOOPS:
        if loop in start:
            start[loop] = [(name, row[sel]) for name, row in start[loop]]
    start["plant"] = _KEEP[keep]
    names = tuple(lin.names[i] for i in sel)
    a_cl = f + g[:, cols] @ h[cols]
    open_loops = {}
    for loop in active:
        j = ACTUATOR_LOOPS[loop][0]
        others = [c for c in cols if c != j]
        a_j = f + g[:, others] @ h[others]
        open_loops[loop] = OpenLoop(loop, a_j, g[:, j].copy(), h[j].copy())
    return ClosedLoop(
        a=a_cl,
        state_names=names,
        f=f,
        g=g,
        h=h,
        open_loops=open_loops,
        sample_time=ts,
        speed=float(speed),
        gains=used_gains,
        trim_command=np.asarray(tau0, dtype=float),
        dropped_states=tuple(PLANT_STATES[i] for i in dropped),
        dropped_modes=dropped_modes,
        _start=start,
    )


def _kept_states(types: dict[str, int], f: np.ndarray, h: np.ndarray, npl: int) -> list[int]:
    """Plant states (indices into PLANT_STATES) the closed loop needs.

    At straight, level cruise the plant splits into three decoupled channels: surge (u), kept if the speed loop
    is on; vertical (theta, w, q, and z if the depth loop is on), kept if the pitch or depth loop is; lateral
    (psi, v, r), kept if the heading loop is. Then, until nothing changes, every state that a kept state, a
    controller memory or a command depends on is added (so nothing is dropped that feeds back).
    """
    idx = {name: i for i, name in enumerate(PLANT_STATES)}
    want: set[str] = set()
    if types["speed"] != CT_OFF:
        want.add("u")
    if types["pitch"] != CT_OFF or types["depth"] != CT_OFF:
        want |= {"theta", "w", "q"}
    if types["depth"] != CT_OFF:
        want.add("z")
    if types["heading"] != CT_OFF:
        want |= {"psi", "v", "r"}
    keep = {idx[k] for k in want}
    n = f.shape[0]
    while True:
        rows = sorted(keep) + list(range(npl, n))
        reads = np.any(np.abs(f[rows, :npl]) > 0.0, axis=0) | np.any(np.abs(h[:, :npl]) > 0.0, axis=0)
        grown = keep | {int(i) for i in np.nonzero(reads)[0]}
        if grown == keep:
            return sorted(keep)
        keep = grown


# ------------------------------------------------------------------------------------------------- margins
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


# ---------------------------------------------------------------------------------------------------- gate
@dataclass(frozen=True)
class GateReport:
    """Verdict of the discrete gate on one autopilot.

    Attributes
    ----------
    stable : bool
        Every vertex's closed loop has spectral radius < 1.
    spectral_radius : float
        Largest spectral radius over the vertices.
    dominant_eigenvalue : complex
        The z-plane eigenvalue of largest modulus at the worst vertex.
    dominant_continuous : complex
        Its continuous equivalent ``log(z) / Ts`` [1/s].
    margins : dict of LoopMargins
        Per actuator loop, the worst over the vertices field by field (largest Ms, gain margin closest to 1,
        smallest phase margin and its crossover).
    n_vertices : int
    worst_vertex : dict
        Frozen (kp, ki, kd) of the FAPID loops at the vertex of largest spectral radius (empty: no FAPID).
    methods : dict
        Per active loop (speed, depth, pitch, heading): how it was certified.
    flc_evidence : dict of FlcSlopeBox
    ms_max : float
    passed : bool
        ``stable`` and every loop's Ms <= ms_max.
    sample_time, speed : float
    notes : tuple of str
        What the linear certificate leaves out.
    unstable_blocks : tuple of str
        At the worst vertex, the decoupled blocks with an unstable mode: ``"speed"``, ``"depth"`` (the depth and
        pitch loops with heave and pitch) or ``"heading"`` (:meth:`ClosedLoop.unstable_blocks`).
    """

    stable: bool
    spectral_radius: float
    dominant_eigenvalue: complex
    dominant_continuous: complex
    margins: dict[str, LoopMargins]
    n_vertices: int
    worst_vertex: dict[str, Gains]
    methods: dict[str, str]
    flc_evidence: dict[str, FlcSlopeBox]
    ms_max: float
    passed: bool
    sample_time: float
    speed: float
    notes: tuple[str, ...] = ()
    unstable_blocks: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex numbers as [re, im], inf as a string)."""
        z, s = self.dominant_eigenvalue, self.dominant_continuous
        return {
            "stable": self.stable,
            "passed": self.passed,
            "spectral_radius": self.spectral_radius,
            "dominant_eigenvalue": [z.real, z.imag],
            "dominant_continuous": [s.real, s.imag],
            "margins": {k: m.to_dict() for k, m in self.margins.items()},
            "n_vertices": self.n_vertices,
            "worst_vertex": {k: list(v) for k, v in self.worst_vertex.items()},
            "methods": dict(self.methods),
            "flc_evidence": {k: e.to_dict() for k, e in self.flc_evidence.items()},
            "ms_max": self.ms_max,
            "sample_time": self.sample_time,
            "speed": self.speed,
            "notes": list(self.notes),
        }

    def summary(self) -> str:
        """One paragraph for a person."""
        verdict = "PASSED" if self.passed else ("FAILED (unstable)" if not self.stable else "FAILED (Ms too large)")
        s = self.dominant_continuous
        parts = [
            f"Discrete gate {verdict} at Ts = {self.sample_time:g} s, U0 = {self.speed:g} m/s over {self.n_vertices} "
            f"vertex(es): spectral radius {self.spectral_radius:.6f}, dominant mode s = {s.real:.4g} "
            f"{'+' if s.imag >= 0 else '-'} {abs(s.imag):.4g}j 1/s."
        ]
        for m in self.margins.values():
            parts.append(
                f"{m.loop}: Ms {m.ms:.3g} (limit {self.ms_max:g}), GM {m.gain_margin:.3g}, PM {m.phase_margin:.3g} deg "
                f"at {m.crossover:.3g} rad/s."
            )
        parts.append("Methods: " + ", ".join(f"{k} {v}" for k, v in self.methods.items()) + ".")
        for e in self.flc_evidence.values():
            parts.append(
                f"FLC {e.loop} slope box fe {e.fe_range[0]:.3g}..{e.fe_range[1]:.3g}, fec {e.fec_range[0]:.3g}.."
                f"{e.fec_range[1]:.3g}: vertices {'stable' if e.stable else 'NOT all stable'} (evidence)."
            )
        parts.append("Not covered: saturations, anti-windup, rate limits, angle wrapping, fast gain scheduling.")
        return " ".join(parts)


# A loop's eigenvalues and margins depend only on the gains of the loops of its own block (BLOCK_LOOPS). So
# the vertices are the product over the FAPID loops of one block, and the union over blocks (the other blocks at
# their first vertex): 8 + 8 + 8 configurations for three FAPID loops instead of 8^3 = 512, with the same result.


def _fapid_vertices(ctl: np.ndarray, types: dict[str, int]) -> list[dict[str, Gains]]:
    per_block = []
    for block in BLOCK_LOOPS.values():
        per_loop = []
        for loop in block:
            if types[loop] != CT_FAPID:
                continue
            row = ctl[_ROW[loop]]
            axes = [
                sorted({float(row[lo]), float(row[hi])})
                for lo, hi in ((C_KP_LO, C_KP_HI), (C_KI_LO, C_KI_HI), (C_KD_LO, C_KD_HI))
            ]
            per_loop.append([(loop, v) for v in itertools.product(*axes)])
        if per_loop:
            per_block.append([dict(combo) for combo in itertools.product(*per_loop)])
    if not per_block:
        return [{}]
    first = {k: v for block in per_block for k, v in block[0].items()}
    return [{**first, **vertex} for block in per_block for vertex in block]


def _worst(margins: list[LoopMargins]) -> LoopMargins:
    pm_k = min(margins, key=lambda m: m.phase_margin)
    gms = [m.gain_margin for m in margins if math.isfinite(m.gain_margin) and m.gain_margin > 0]
    gm = min(gms, key=lambda x: abs(math.log(x))) if gms else math.inf
    return LoopMargins(margins[0].loop, max(m.ms for m in margins), gm, pm_k.phase_margin, pm_k.crossover)


def gate(
    autopilot: Autopilot,
    plant: VehicleParams,
    actuators: ActuatorConfig,
    *,
    sample_time: float,
    speed: float,
    ms_max: float = 2.0,
    model: VehicleParams | None = None,
) -> GateReport:
    """The discrete-time linear gate of a whole autopilot on the simulated plant (see the module doc).

    Parameters
    ----------
    autopilot, plant, actuators
        What the kernel runs.
    sample_time : float
        Ts [s].
    speed : float
        Cruise speed U0 [m/s].
    ms_max : float
        Largest admissible peak sensitivity of every actuator loop (2 is a common robustness target).
    model : VehicleParams, optional
        The DFFL's model of the vehicle (default: ``plant``).
    """
    from auvtrack.control.bank import default_bank

    bank, edges = default_bank(input_width=autopilot.mf_width)
    ctl = autopilot.pack(actuators, edges)
    types = {loop: int(ctl[_ROW[loop], C_TYPE]) for loop in LOOPS}
    methods = {loop: _METHOD[_TYPE_NAME[t]] for loop, t in types.items() if t != CT_OFF}
    kw = dict(sample_time=sample_time, speed=speed, model=model)
    best: tuple[float, ClosedLoop, dict[str, Gains]] | None = None
    per_loop: dict[str, list[LoopMargins]] = {}
    vertices = _fapid_vertices(ctl, types)
    stable = True
    for vertex in vertices:
        cl = discrete_closed_loop(autopilot, plant, actuators, gains=vertex or None, **kw)
        rho = cl.spectral_radius
        stable &= rho < 1.0
        if best is None or rho > best[0]:
            best = (rho, cl, vertex)
        for name, ol in cl.open_loops.items():
            per_loop.setdefault(name, []).append(loop_margins(ol, cl.sample_time))
    assert best is not None
    rho, worst_cl, worst_vertex = best
    margins = {name: _worst(ms) for name, ms in per_loop.items()}
    evidence: dict[str, FlcSlopeBox] = {}
    for loop, typ in types.items():
        if typ != CT_FLC:
            continue
        box = flc_slope_box(ctl[_ROW[loop]], bank, loop=loop)
        radii = []
        for fe, fec in itertools.product(box.fe_range, box.fec_range):
            cl = discrete_closed_loop(autopilot, plant, actuators, flc_slopes={loop: (fe, fec)}, **kw)
            radii.append(cl.spectral_radius)
        evidence[loop] = FlcSlopeBox(
            loop, box.fe, box.fec, box.fe_range, box.fec_range, tuple(radii), bool(max(radii) < 1.0)
        )
    z = worst_cl.dominant_eigenvalue()
    passed = bool(stable and all(m.ms <= ms_max for m in margins.values()))
    notes = [
        "linearised about straight, level cruise; saturations, anti-windup, rate limits and angle wrapping are "
        "not in the linear certificate",
    ]
    if worst_cl.dropped_states:
        modes = ", ".join(f"{complex(m).real:.3g}{complex(m).imag:+.3g}j" for m in worst_cl.dropped_modes)
        notes.append(
            f"plant states no loop acts on were left out ({', '.join(worst_cl.dropped_states)}); their open-loop "
            f"modes [1/s]: {modes} (not excited in straight, level flight)"
        )
    if any(t == CT_FAPID for t in types.values()):
        notes.append("FAPID: frozen-gain vertex evidence (not a proof for the box or for fast scheduling)")
    if any(t == CT_FLC for t in types.values()):
        notes.append("FLC: local linearisation at the origin; the slope-box vertices are evidence, not a gate")
    return GateReport(
        stable=bool(stable),
        spectral_radius=float(rho),
        dominant_eigenvalue=z,
        dominant_continuous=worst_cl.continuous_equivalent(z),
        margins=margins,
        n_vertices=len(vertices),
        worst_vertex=worst_vertex,
        methods=methods,
        flc_evidence=evidence,
        ms_max=float(ms_max),
        passed=passed,
        sample_time=float(sample_time),
        speed=float(speed),
        notes=tuple(notes),
        unstable_blocks=() if stable else worst_cl.unstable_blocks(),
    )
