"""Step one loop's controller by hand: ``init()`` and ``step(state, ...) -> (u, state)`` over the kernel's law.

The closed-loop kernel runs the compiled laws of :mod:`auvtrack.control.laws` on packed arrays. A user who wants to
drive one controller from their own loop (another simulator, hardware in the loop, a notebook) gets the same code
here, with the controller's state explicit: :meth:`LoopController.step` returns a new state and never changes the
one it was given. PID, FAPID and FLC loops; DFFL reads the whole vehicle state and the reference's derivatives, so
it is left to the kernel.

Example::

    ctl = LoopController.build(PIDSpec(kp=100.0, ki=20.0), loop="speed")
    state = ctl.init()
    u, state = ctl.step(state, error=0.5, measurement=1.0, sample_time=0.01)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from auvtrack.control.laws import N_CS, loop_command, loop_update
from auvtrack.control.spec import LOOPS, Autopilot, FAPIDSpec, FLCSpec, LoopSpec, PIDSpec
from auvtrack.errors import ConfigError
from auvtrack.model.actuators import ActuatorConfig


@dataclass(frozen=True)
class LoopController:
    """One loop's controller with explicit state (see module doc).

    Attributes
    ----------
    spec : LoopSpec
        The controller.
    loop : str
        ``"speed"`` (e [m/s] -> tau_u [N]), ``"depth"`` (e [m] -> theta_ref [rad]), ``"pitch"`` (e [rad] ->
        tau_q [N m]) or ``"heading"`` (e [rad] -> tau_r [N m]): sets the sign, the output limit and angle wrapping.
    row : ndarray, shape (N_CP,)
        The packed parameter row the kernel would use.
    bank : FuzzyBank
        The fuzzy systems of FAPID and FLC.
    """

    spec: LoopSpec
    loop: str
    row: np.ndarray
    bank: object

    @classmethod
    def build(
        cls,
        spec: LoopSpec,
        loop: str = "speed",
        *,
        actuators: ActuatorConfig | None = None,
        theta_ref_limit_deg: float = 30.0,
        trim: float = 0.0,
        mf_width: float = 1.0,
    ) -> LoopController:
        """The controller of ``loop`` packed exactly as :meth:`Autopilot.pack` packs it for the kernel.

        Parameters
        ----------
        spec : PIDSpec, FAPIDSpec or FLCSpec
            The loop's controller.
        loop : str
            Which loop (see class doc).
        actuators : ActuatorConfig, optional
            Gives the default output limit (default: the paper's actuators).
        theta_ref_limit_deg : float
            Pitch-reference limit of the depth loop [deg].
        trim : float
            The output that holds trim [output units]: the integrator's initial value (bumpless start).
        mf_width : float
            Width of the fuzzy input membership functions relative to the default.
        """
        from auvtrack.control.bank import default_bank

        if loop not in LOOPS:
            raise ConfigError("loop", loop, f"must be one of {', '.join(LOOPS)}")
        if not isinstance(spec, PIDSpec | FAPIDSpec | FLCSpec):
            kind = getattr(spec, "type", spec)
            raise ConfigError("type", kind, "only PID, FAPID and FLC loops can be stepped by hand (DFFL: kernel)")
        autopilot = Autopilot(**{loop: spec}, theta_ref_limit_deg=theta_ref_limit_deg, mf_width=mf_width)
        bank, edges = default_bank(input_width=mf_width)
        block = autopilot.pack(actuators or ActuatorConfig(), edges, {loop: trim})
        return cls(spec=spec, loop=loop, row=block[LOOPS.index(loop)].copy(), bank=bank)

    def init(self) -> np.ndarray:
        """A fresh controller state (float64 array of ``N_CS``; the first step initialises it bumplessly)."""
        return np.zeros(N_CS)

    def step(
        self,
        state: np.ndarray,
        error: float,
        measurement: float,
        sample_time: float,
        applied: float | None = None,
    ) -> tuple[float, np.ndarray]:
        """One sample of the law: the command, and the state after the integrator update.

        Parameters
        ----------
        state : ndarray, shape (N_CS,)
            The state returned by the previous step (or :meth:`init`); not modified.
        error : float
            ``reference - measurement`` [loop input unit; angles wrapped by the law for heading].
        measurement : float
            The measured output [same unit] (for derivative-on-measurement).
        sample_time : float
            Ts [s].
        applied : float, optional
            What the actuator could apply of the command [output units], for anti-windup; default: the command.

        Returns
        -------
        (float, ndarray)
            The command [output units, clamped to the loop's limit] and the new state.
        """
        cs = np.array(state, dtype=float, copy=True)
        u = float(loop_command(self.row, cs, self.bank, float(error), float(measurement), float(sample_time)))
        loop_update(self.row, cs, u if applied is None else float(applied), float(sample_time))
        return u, cs
