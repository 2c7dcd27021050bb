"""The vehicle models the kernel knows, and the compiled dispatch on a model's code.

Adding a model is a module with the functions of :mod:`auvtrack.model.paper5dof`, one branch in each
dispatcher below and its code in the per-model copies (``_batch_loop_for`` in :mod:`auvtrack.sim.kernel`,
``DFFL_BY_MODEL`` in :mod:`auvtrack.control.dffl`). The kernel is compiled per model as a closure over the model's
integer code: numba caches a closure over an integer (keyed by its value) and prunes the branches of the inlined
dispatchers below on that constant, so a run compiles only its model's code. A closure over, or an argument of,
a model's *functions* would not do: numba recompiles those in every process.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from auvtrack.errors import ConfigError
from auvtrack.model import horizontal3dof, paper5dof, remus100
from auvtrack.model.interface import VehicleModel
from auvtrack.model.params import N_PARAMS, VehicleParams
from auvtrack.model.remus_params import N_RP, Remus100Params

MODEL_PAPER5, MODEL_HORIZONTAL3, MODEL_REMUS100 = 0, 1, 2

PAPER_5DOF = VehicleModel(
    name="paper5dof",
    code=MODEL_PAPER5,
    state=paper5dof.STATE,
    dof_start=paper5dof.DOF_START,
    module=paper5dof,
    pack=VehicleParams.pack,
    n_params=N_PARAMS,
    description="Fan et al. (2025) 5-DOF model (paper-notes section 1)",
)
HORIZONTAL_3DOF = VehicleModel(
    name="horizontal3dof",
    code=MODEL_HORIZONTAL3,
    state=horizontal3dof.STATE,
    dof_start=horizontal3dof.DOF_START,
    module=horizontal3dof,
    pack=VehicleParams.pack,
    n_params=N_PARAMS,
    description="surge-sway-yaw reduction of the paper's vehicle",
)
REMUS_100 = VehicleModel(
    name="remus100",
    code=MODEL_REMUS100,
    state=remus100.STATE,
    dof_start=remus100.DOF_START,
    module=remus100,
    pack=Remus100Params.pack,
    n_params=N_RP,
    description="REMUS 100, 6-DOF with roll (Fossen's published model; inputs rpm, stern plane, rudder)",
)
MODELS = {m.name: m for m in (PAPER_5DOF, HORIZONTAL_3DOF, REMUS_100)}
MODEL_CODES = tuple(m.code for m in MODELS.values())


def vehicle_model(name: str | VehicleModel) -> VehicleModel:
    """The registered model of that name (``paper5dof``, ``horizontal3dof``, ``remus100``).

    Parameters
    ----------
    name : str or VehicleModel
        Model name (a model is returned as is).
    """
    if isinstance(name, VehicleModel):
        return name
    if name not in MODELS:
        raise ConfigError("vehicle.model", name, f"unknown vehicle model; known: {', '.join(MODELS)}")
    return MODELS[name]


def model_of(params) -> VehicleModel:
    """The equations a parameter object belongs to (REMUS 100 parameters: ``remus100``; else ``paper5dof``).

    Parameters
    ----------
    params : VehicleParams or Remus100Params
        Vehicle parameters.
    """
    return REMUS_100 if isinstance(params, Remus100Params) else PAPER_5DOF


_N_PAPER5, _N_HORIZONTAL3, _N_REMUS100 = PAPER_5DOF.n_states, HORIZONTAL_3DOF.n_states, REMUS_100.n_states


@njit(cache=True, _nrt=False, inline="always")
def state_size(model):
    """Number of state entries of model ``model``.

    Inlined: where the model's code is a constant (the kernel, compiled per model) so is the size, and LLVM unrolls
    the loops over the state instead of vectorising them for any length (measured in the RK4 stages).

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    """
    if model == MODEL_HORIZONTAL3:
        return _N_HORIZONTAL3
    if model == MODEL_REMUS100:
        return _N_REMUS100
    return _N_PAPER5


@njit(cache=True, inline="always")
def vehicle_rhs(model, s, tau_u, tau_q, tau_r, p, out):
    """d(state)/dt of model ``model`` into ``out``; see the model modules.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model, SI units and radians.
    tau_u, tau_q, tau_r : float
        Surge force [N], pitch and yaw moments [N m].
    p : ndarray, shape (N_PARAMS,)
        Packed vehicle parameters.
    out : ndarray, shape (n_states,)
        Receives the derivative.
    """
    if model == MODEL_HORIZONTAL3:
        horizontal3dof.rhs(s, tau_u, tau_q, tau_r, p, out)
    elif model == MODEL_REMUS100:
        remus100.rhs(s, tau_u, tau_q, tau_r, p, out)
    else:
        paper5dof.rhs(s, tau_u, tau_q, tau_r, p, out)


@njit(cache=True, _nrt=False)
def vehicle_outputs(model, s):
    """The autopilot's view ``(x, y, z, theta, psi, u, v, w, q, r)`` [m, rad, m/s, rad/s] of a model's state.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model.
    """
    if model == MODEL_HORIZONTAL3:
        return horizontal3dof.outputs(s)
    if model == MODEL_REMUS100:
        return remus100.outputs(s)
    return paper5dof.outputs(s)


@njit(cache=True, _nrt=False)
def current_rows(model):
    """State rows ``(x, y, z, u, v, w)`` of model ``model`` (-1 where it has none): where a current enters."""
    if model == MODEL_HORIZONTAL3:
        st = horizontal3dof.STATE
        return st.x, st.y, -1, st.u, st.v, -1
    if model == MODEL_REMUS100:
        sr = remus100.STATE
        return sr.x, sr.y, sr.z, sr.u, sr.v, sr.w
    sp = paper5dof.STATE
    return sp.x, sp.y, sp.z, sp.u, sp.v, sp.w


@njit(cache=True, _nrt=False)
def ground_velocity(model, s):
    """Horizontal velocity over ground ``(x', y')`` [m/s]: the first two rows of the model's own J(eta) nu.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model (its velocities are over ground).
    """
    # one return per branch: the kinematics of the models are tuples of different lengths
    if model == MODEL_HORIZONTAL3:
        k3 = horizontal3dof.kinematics(s)
        return k3[0], k3[1]
    if model == MODEL_REMUS100:
        k6 = remus100.kinematics(s)
        return k6[0], k6[1]
    k5 = paper5dof.kinematics(s)
    return k5[0], k5[1]


@njit(cache=True, _nrt=False)
def vehicle_with_view(model, s, view, out):
    """``out`` = the state ``s`` with its autopilot-view entries replaced by ``view``.

    That is what navigation lets the controllers see; entries outside the view (REMUS roll and roll rate) stay as
    in ``s``.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model.
    view : ndarray, shape (10,)
        ``(x, y, z, theta, psi, u, v, w, q, r)`` [m, rad, m/s, rad/s].
    out : ndarray, shape (n_states,)
        Written.
    """
    for i in range(s.shape[0]):
        out[i] = s[i]
    if model == MODEL_HORIZONTAL3:
        out[0], out[1], out[2], out[3], out[4], out[5] = view[0], view[1], view[4], view[5], view[6], view[9]
    elif model == MODEL_REMUS100:
        out[0], out[1], out[2], out[4], out[5] = view[0], view[1], view[2], view[3], view[4]
        out[6], out[7], out[8], out[10], out[11] = view[5], view[6], view[7], view[8], view[9]
    else:
        for i in range(10):
            out[i] = view[i]


@njit(cache=True, _nrt=False)
def vehicle_attitude(model, s):
    """``(phi, theta, psi, p, q, r)`` [rad, rad/s] of a model's state: the attitude and the body frame's rotation.

    For a model without roll (5-DOF: ``theta' = q``, ``psi' = r / cos(theta)``) the frame still rolls at
    ``p = -r tan(theta)``, which is what turns a current seen from the body.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model.
    """
    if model == MODEL_REMUS100:
        return s[3], s[4], s[5], s[9], s[10], s[11]
    y = vehicle_outputs(model, s)
    # no roll state, but theta' = q and psi' = r / cos(theta) turn the body frame with p = -r tan(theta)
    return 0.0, y[3], y[4], -y[9] * np.tan(y[3]), y[8], y[9]


@njit(cache=True, inline="always")
def input_for_acceleration(model, s, p, k, accel):
    """The input ``k`` (0 tau_u [N], 1 tau_q, 2 tau_r [N m]) that gives its degree of freedom ``accel``.

    Parameters
    ----------
    model : int
        A ``MODEL_*`` code.
    s : ndarray, shape (n_states,)
        State of the model.
    p : ndarray, shape (N_PARAMS,)
        Packed parameters of the controller's model of the vehicle.
    k : int
        Input index.
    accel : float
        Wanted acceleration of the degree of freedom [m/s^2 or rad/s^2].
    """
    if model == MODEL_HORIZONTAL3:
        return horizontal3dof.input_for_acceleration(s, p, k, accel)
    if model == MODEL_REMUS100:
        return remus100.input_for_acceleration(s, p, k, accel)
    return paper5dof.input_for_acceleration(s, p, k, accel)
