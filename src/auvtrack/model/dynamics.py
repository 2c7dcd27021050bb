"""d(state)/dt for users: one state or a batch, any registered vehicle model (default: the paper's 5-DOF).

The equations live once, as Fossen's terms in the model's module (:mod:`auvtrack.model.paper5dof`); this is the
same compiled ``rhs`` the closed-loop kernel integrates, over arrays.

State order of the 5-DOF model ``[x, y, z, theta, psi, u, v, w, q, r]`` (NED, z positive down, radians, m/s,
rad/s); input order ``[tau_u, tau_q, tau_r]`` (N, N m, N m).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from auvtrack.model.interface import INPUT_NAMES, INPUT_UNITS, N_INPUTS, VehicleModel
from auvtrack.model.registry import MODEL_CODES, PAPER_5DOF, vehicle_model, vehicle_rhs

STATE_NAMES = PAPER_5DOF.state_names
STATE_UNITS = PAPER_5DOF.state_units
N_STATES = PAPER_5DOF.n_states
__all__ = ["INPUT_NAMES", "INPUT_UNITS", "N_INPUTS", "N_STATES", "STATE_NAMES", "STATE_UNITS", "derivatives"]


def _derivatives_batch_for(model):
    """The batch loop of :func:`derivatives` compiled for one model (only its right-hand side is compiled)."""

    @njit(cache=True)
    def derivatives_batch(states, taus, params, out):
        for i in range(states.shape[0]):
            vehicle_rhs(model, states[i], taus[i, 0], taus[i, 1], taus[i, 2], params[i], out[i])

    return derivatives_batch


_DERIVATIVES_BATCH = {m: _derivatives_batch_for(m) for m in MODEL_CODES}


def _as_param_matrix(params, n: int, size: int) -> np.ndarray:
    if hasattr(params, "pack"):  # a parameter object of any model
        params = params.pack()
    elif isinstance(params, list | tuple) and params and all(hasattr(x, "pack") for x in params):
        if len(params) != n:
            raise ValueError(f"got {len(params)} parameter sets for {n} states")
        params = np.stack([x.pack() for x in params])
    arr = np.asarray(params, dtype=float)
    if arr.shape == (size,):
        return np.broadcast_to(arr, (n, size))
    if arr.shape == (n, size):
        return arr
    raise ValueError(f"params must be a parameter object, a list of them, or packed arrays; got shape {arr.shape}")


def derivatives(state, tau, params, model: str | VehicleModel = PAPER_5DOF) -> np.ndarray:
    """Time derivative of the state of a vehicle model (default: the paper's 5-DOF, paper-notes section 1).

    A pure function of its arguments, for one state or a batch.

    Parameters
    ----------
    state : array_like, shape (n_states,) or (N, n_states)
        The model's state (5-DOF: ``[x, y, z, theta, psi, u, v, w, q, r]``) in m, rad, m/s, rad/s.
    tau : array_like, shape (3,) or (N, 3)
        ``[tau_u, tau_q, tau_r]`` in N, N m, N m. A single input is used for every state of a batch.
    params : VehicleParams, Remus100Params, a list of them, or packed arrays (n_params,) / (N, n_params)
        The vehicle(s), for the model's parameter packing.
    model : str or VehicleModel
        The vehicle model (``"paper5dof"``, ``"horizontal3dof"`` or ``"remus100"``).

    Returns
    -------
    ndarray, same shape as ``state``
        d(state)/dt.
    """
    vm = vehicle_model(model)
    n_states = vm.n_states
    s = np.asarray(state, dtype=float)
    single = s.ndim == 1
    s2 = np.ascontiguousarray(np.atleast_2d(s))
    if s2.shape[1] != n_states:
        raise ValueError(f"state must have {n_states} entries per row, got shape {s.shape}")
    n = s2.shape[0]
    t = np.asarray(tau, dtype=float)
    if t.shape == (N_INPUTS,):
        t2 = np.broadcast_to(t, (n, N_INPUTS))
    elif t.shape == (n, N_INPUTS):
        t2 = t
    else:
        raise ValueError(f"tau must have shape (3,) or ({n}, 3), got {t.shape}")
    p2 = _as_param_matrix(params, n, vm.n_params)
    out = np.empty_like(s2)
    _DERIVATIVES_BATCH[vm.code](s2, np.ascontiguousarray(t2), np.ascontiguousarray(p2), out)
    return out[0] if single else out
