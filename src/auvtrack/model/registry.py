"""The vehicle models the kernel knows, and the compiled dispatch on a model's code.

Adding a model is a module with the functions of :mod:`auvtrack.model.paper5dof` and one branch in each
dispatcher below (the kernel is compiled once for all models; the branch on a constant code costs nothing
measurable against the model's arithmetic). Numba cannot cache a kernel that closes over, or receives, a
model's functions (closures and dispatcher arguments are recompiled in every process), so dispatch on an
integer code is what keeps the cold start cached.
"""

from __future__ import annotations

from numba import njit

from auvtrack.errors import ConfigError
from auvtrack.model import horizontal3dof, paper5dof
from auvtrack.model.interface import VehicleModel
from auvtrack.model.params import VehicleParams

MODEL_PAPER5, MODEL_HORIZONTAL3 = 0, 1

PAPER_5DOF = VehicleModel(
    name="paper5dof",
    code=MODEL_PAPER5,
    state=paper5dof.STATE,
    dof_start=paper5dof.DOF_START,
    module=paper5dof,
    pack=VehicleParams.pack,
    description="Fan et al. (2025) 5-DOF model (paper-notes section 1)",
)
HORIZONTAL_3DOF = VehicleModel(
    name="horizontal3dof",
    code=MODEL_HORIZONTAL3,
    state=horizontal3dof.STATE,
    dof_start=horizontal3dof.DOF_START,
    module=horizontal3dof,
    pack=VehicleParams.pack,
    description="surge-sway-yaw reduction of the paper's vehicle",
)
MODELS = {m.name: m for m in (PAPER_5DOF, HORIZONTAL_3DOF)}


def vehicle_model(name: str | VehicleModel) -> VehicleModel:
    """The registered model of that name (``paper5dof``, ``horizontal3dof``).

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
    else:
        paper5dof.rhs(s, tau_u, tau_q, tau_r, p, out)


@njit(cache=True, inline="always")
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
    return paper5dof.outputs(s)


@njit(cache=True, inline="always")
def surge_sway_rows(model):
    """State rows of the surge and sway velocities of model ``model`` (where body accelerations enter)."""
    if model == MODEL_HORIZONTAL3:
        return horizontal3dof.STATE.u, horizontal3dof.STATE.v
    return paper5dof.STATE.u, paper5dof.STATE.v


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
    return paper5dof.input_for_acceleration(s, p, k, accel)
