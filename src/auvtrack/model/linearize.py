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


_INPUT_STEPS = np.array([1000.0, 0.1, 0.1])  # rpm, rad, rad: the scale of a nonlinear model's inputs


def relative_state(state, model: str | VehicleModel, current=None) -> np.ndarray:
    """The state with its body velocities relative to the water: ``nu - R(Theta)^T v_c`` (a copy).

    Parameters
    ----------
    state : array_like, shape (n_states,)
        The model's state (absolute velocities).
    model : str or VehicleModel
        The vehicle model.
    current : array_like, shape (3,), optional
        Ocean current in NED [m/s] (None: still water, the state is returned as is).
    """
    return _shifted_by_current(state, vehicle_model(model), current, -1.0)


def ground_state(state, model: str | VehicleModel, current=None) -> np.ndarray:
    """The state with its body velocities over ground: ``nu_r + R(Theta)^T v_c`` (a copy).

    The inverse of :func:`relative_state`. A scenario's initial body velocities are relative to the water; the
    model's state is over ground.

    Parameters
    ----------
    state : array_like, shape (n_states,)
        The model's state with its body velocities relative to the water [m/s].
    model : str or VehicleModel
        The vehicle model.
    current : array_like, shape (3,), optional
        Ocean current in NED [m/s] (None: still water, the state is returned as is).
    """
    return _shifted_by_current(state, vehicle_model(model), current, 1.0)


def _shifted_by_current(state, vm: VehicleModel, current, sign: float) -> np.ndarray:
    """A copy of ``state`` with ``sign * R(Theta)^T v_c`` added to its body velocities (-1: absolute -> relative)."""
    from auvtrack.disturbance.current import body_current

    x = np.array(state, dtype=float)
    if current is None or not np.any(current):
        return x
    names = vm.state_names
    angles = [float(x[names.index(a)]) if a in names else 0.0 for a in ("phi", "theta", "psi")]
    for name, value in zip(("u", "v", "w"), body_current(*(float(c) for c in current), *angles), strict=True):
        if name in names:
            x[names.index(name)] += sign * value
    return x


def trim_inputs(params, state, model: str | VehicleModel = PAPER_5DOF, *, current=None, packed=None) -> np.ndarray:
    """Inputs that hold the body velocities of ``state`` steady (the trim of a trimmed start).

    Derived from the model's own ``rhs``, not re-typed. In a current the trim holds the flow relative to the
    water steady (the velocities of ``state``, over ground, minus the current): a scenario's trimmed start is the
    trim at its initial velocities through the water (:func:`ground_state` makes the state over ground). For a
    model whose inputs enter affinely (the paper's) ``tau = argmin |f_nu(state, 0) + B_nu tau|`` (least squares;
    exact when the velocities can be held by the three actuated degrees of freedom, e.g. straight flight at any
    speed and pitch); otherwise (REMUS: thrust ~ n|n|, fin lift ~ U^2 delta) :func:`scipy.optimize.least_squares`
    from that linear guess.

    Parameters
    ----------
    params : VehicleParams or Remus100Params
        The vehicle (ignored when ``packed`` is given).
    state : array_like, shape (n_states,)
        The model's state (5-DOF: ``[x, y, z, theta, psi, u, v, w, q, r]``; m, rad, m/s, rad/s), velocities over
        ground.
    model : str or VehicleModel
        The vehicle model.
    current : array_like, shape (3,), optional
        Ocean current in NED [m/s].
    packed : ndarray, optional
        Packed parameters instead of ``params``.

    Returns
    -------
    ndarray, shape (3,)
        The inputs in the model's units (paper: ``[tau_u, tau_q, tau_r]`` in N, N m, N m; REMUS: rpm, rad, rad).
    """
    vm = vehicle_model(model)
    p = vm.pack(params) if packed is None else np.asarray(packed, dtype=float)
    x = relative_state(state, vm, current)
    k = vm.dof_start

    def accel(tau):
        return derivatives(x, np.asarray(tau, dtype=float), p, vm)[k:]

    affine = getattr(vm.module, "INPUTS_AFFINE", True)
    steps = np.ones(N_INPUTS) if affine else _INPUT_STEPS  # secant columns of the right size for a nonlinear model
    free = accel(np.zeros(N_INPUTS))
    columns = np.stack([(accel(steps[j] * np.eye(N_INPUTS)[j]) - free) / steps[j] for j in range(N_INPUTS)], axis=1)
    tau, *_ = np.linalg.lstsq(columns, -free, rcond=None)
    if affine:
        return tau
    # hold the degrees of freedom the inputs drive (u, q, r); the others (sway, heave, roll under the propeller's
    # torque) settle by themselves, and a least-squares compromise over them would bend the actuated ones
    rows = [r - k for r in vm.module.INPUT_ROWS]
    fit = _multistart(lambda z: accel(z * steps)[rows], tau / steps)
    return fit.x * steps


def _multistart(residual, z0, lower=None):
    """:func:`scipy.optimize.least_squares` from ``z0`` and from first inputs 0.5, 1 and 1.5 (scaled): the best.

    A propeller law can dip below zero thrust at low rpm and is flat at zero (reverse branch), so one start can
    end in a local minimum without thrust.
    """
    from scipy.optimize import least_squares

    bounds = (-np.inf, np.inf) if lower is None else (lower, np.inf)
    fits = []
    for start in (z0[0], 0.5, 1.0, 1.5):
        z = np.array(z0, dtype=float)
        z[0] = start if lower is None else max(start, lower[0] + 1e-3)
        fits.append(least_squares(residual, z, bounds=bounds, xtol=1e-15, ftol=1e-15, gtol=1e-15))
    return min(fits, key=lambda f: f.cost)


def trim_point(
    params, model: str | VehicleModel, speed: float, *, heading: float = 0.0, depth: float = 0.0, current=None
) -> tuple[np.ndarray, np.ndarray]:
    """Straight, level flight at surge speed ``speed`` through the water: the state and the inputs that hold it.

    Solves for the inputs and the states a steady straight flight may take (pitch and heave velocity for the
    weight, roll and sway for a propeller's torque) that make every velocity derivative and the depth rate zero
    (:func:`scipy.optimize.least_squares`); a neutrally buoyant, symmetric vehicle trims level.

    Parameters
    ----------
    params : VehicleParams or Remus100Params
        The vehicle.
    model : str or VehicleModel
        The vehicle model.
    speed : float
        Surge speed relative to the water [m/s].
    heading : float
        Heading [rad].
    depth : float
        Depth [m].
    current : array_like, shape (3,), optional
        Ocean current in NED [m/s]; the returned state's velocities are absolute (relative + current).

    Returns
    -------
    state : ndarray, shape (n_states,)
    tau : ndarray, shape (3,)
    """
    from scipy.optimize import least_squares

    vm = vehicle_model(model)
    names = vm.state_names
    p = vm.pack(params)
    base = np.zeros(vm.n_states)
    base[names.index("u")] = speed
    base[names.index("psi")] = heading
    if "z" in names:
        base[names.index("z")] = depth
    # the states a steady straight flight may take besides the inputs: pitch and heave (trim of the weight),
    # roll and sway (REMUS: the heel under the propeller's torque)
    free = [names.index(n) for n in ("theta", "w", "phi", "v") if n in names and ("theta" in names or n == "v")]
    level = "z" in names

    def state_of(z):
        x = base.copy()
        x[free] = z[3:]
        return x

    def residual(z):
        rate = derivatives(state_of(z), z[:3] * scale, p, vm)
        res = list(rate[vm.dof_start :])
        if level:
            res.append(rate[names.index("z")])
        return np.array(res)

    scale = np.ones(3) if getattr(vm.module, "INPUTS_AFFINE", True) else _INPUT_STEPS
    guess = trim_inputs(None, base, vm, packed=p) / scale
    z0 = np.concatenate([guess, np.zeros(len(free))])
    if getattr(vm.module, "INPUTS_AFFINE", True):
        fit = least_squares(residual, z0, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    else:  # forward thrust only
        lower = np.full(z0.size, -np.inf)
        lower[0] = 0.0
        fit = _multistart(residual, z0, lower)
    return _shifted_by_current(state_of(fit.x), vm, current, 1.0), fit.x[:3] * scale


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
    if state is None and speed is not None and vm is not PAPER_5DOF:
        state, tau = trim_point(params, vm, speed)
    if state is None:
        state = cruise_point(params, speed)[0] if speed is not None else np.zeros(vm.n_states)
    x = np.asarray(state, dtype=float)
    if x.shape != (vm.n_states,):
        raise ValueError(f"state must have shape ({vm.n_states},), got {x.shape}")
    u = np.zeros(N_INPUTS) if tau is None else np.asarray(tau, dtype=float)
    return vm.jacobians(vm.pack(params), x, u)
