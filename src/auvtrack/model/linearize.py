"""Linearisation, cruise point and trim of a vehicle model, derived from its equations (never re-typed).

``A = df/dx`` and ``B = df/dtau`` come from forward-mode dual numbers through the model's own compiled ``rhs``
(:meth:`auvtrack.model.interface.VehicleModel.jacobians`): exact to rounding, including the quadratic damping
``d(u) u = (a + b|u|) u`` whose derivative ``a + 2 b |u|`` is continuous at ``u = 0``. Trim inputs come from the
same ``rhs`` (the inputs enter affinely).
"""

from __future__ import annotations

import numpy as np

from auvtrack.model.dynamics import derivatives
from auvtrack.model.interface import N_INPUTS, VehicleModel
from auvtrack.model.paper5dof import STATE
from auvtrack.model.params import VehicleParams
from auvtrack.model.registry import PAPER_5DOF, vehicle_model


def cruise_point(params: VehicleParams, speed: float, heading: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Equilibrium of straight, level flight at surge speed ``speed`` [m/s] and heading ``heading`` [rad].

    Parameters
    ----------
    params : VehicleParams
        The vehicle.
    speed : float
        Surge speed U0 [m/s].
    heading : float
        Heading psi [rad].

    Returns
    -------
    state : ndarray, shape (10,)
    tau : ndarray, shape (3,)
        The trim inputs :func:`trim_inputs` (``[d11(U0) U0, 0, 0]``: the thrust that holds the speed).
    """
    state = np.zeros(len(STATE))
    state[STATE.psi] = heading
    state[STATE.u] = speed
    return state, trim_inputs(params, state)


def trim_inputs(params: VehicleParams, state, model: str | VehicleModel = PAPER_5DOF) -> np.ndarray:
    """Inputs that hold the body velocities of ``state`` steady (the trim of a trimmed start).

    Derived from :func:`auvtrack.model.derivatives`, not re-typed: the inputs enter the velocity equations
    affinely, so ``tau = argmin |f_nu(state, 0) + B_nu tau|`` (least squares; exact when the velocities can be
    held by the three actuated degrees of freedom, e.g. straight flight at any speed and pitch).

    Parameters
    ----------
    params : VehicleParams
    state : array_like, shape (n_states,)
        The model's state (5-DOF: ``[x, y, z, theta, psi, u, v, w, q, r]``; m, rad, m/s, rad/s).
    model : str or VehicleModel
        The vehicle model.

    Returns
    -------
    ndarray, shape (3,)
        ``[tau_u, tau_q, tau_r]`` in N, N m, N m.
    """
    vm = vehicle_model(model)
    x = np.asarray(state, dtype=float)
    k = vm.dof_start
    free = derivatives(x, np.zeros(N_INPUTS), params, vm)[k:]
    columns = np.stack([derivatives(x, np.eye(N_INPUTS)[j], params, vm)[k:] - free for j in range(N_INPUTS)], axis=1)
    tau, *_ = np.linalg.lstsq(columns, -free, rcond=None)
    return tau


def linearize(
    params: VehicleParams,
    state=None,
    tau=None,
    *,
    speed: float | None = None,
    model: str | VehicleModel = PAPER_5DOF,
) -> tuple[np.ndarray, np.ndarray]:
    """Jacobians A (n x n) and B (n x 3) of a vehicle model (default: the paper's 5-DOF, 10 x 10 and 10 x 3).

    Parameters
    ----------
    params : VehicleParams
    state : array_like, shape (n_states,), optional
        Operating point. Default: rest (all zeros), or the 5-DOF cruise point if ``speed`` is given.
    tau : array_like, shape (3,), optional
        Input at the operating point (the models are affine in tau, so it does not change A or B).
    speed : float, optional
        Shortcut for the cruise equilibrium at this surge speed [m/s] (5-DOF model).
    model : str or VehicleModel
        The vehicle model.

    Returns
    -------
    A : ndarray, shape (n_states, n_states)
    B : ndarray, shape (n_states, 3)
    """
    vm = vehicle_model(model)
    if state is None:
        state = cruise_point(params, speed)[0] if speed is not None else np.zeros(vm.n_states)
    x = np.asarray(state, dtype=float)
    if x.shape != (vm.n_states,):
        raise ValueError(f"state must have shape ({vm.n_states},), got {x.shape}")
    u = np.zeros(N_INPUTS) if tau is None else np.asarray(tau, dtype=float)
    return vm.jacobians(vm.pack(params), x, u)
