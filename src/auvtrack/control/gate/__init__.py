"""One stability gate for every controller family, on the plant the kernel simulates (sampled, exact ZOH).

The continuous single-channel certificates of :mod:`auvtrack.control.stability` leave out heave, the derivative
filter, the sample-and-hold and the actuator lags; the paper's depth PID passes them yet limit-cycles in the
kernel. This module builds the **discrete-time linear closed loop of the whole autopilot** exactly as
:func:`auvtrack.sim.kernel.run_batch` runs it, linearised about straight, level cruise at ``speed``:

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
    exact.
``FAPID``
    frozen gains at every vertex of the convex hull of the gains its rule base can reach (the table nodes' gain
    vectors: the bilinear table makes every reachable gain a convex combination of them), combined over the
    FAPID loops block by block; where the kernel's projection box clips a node, the box of the projected gains.
    **Frozen-gain vertex evidence**: the discrete stability conditions are not multi-affine in the gains, so the
    vertices do not prove the set, and frozen gains say nothing about fast scheduling.
``FLC``
    frozen slopes at the corners of its slope sector on the operating envelope: the ranges of df/den and
    df/decn over the part of the input universe that the loop's envelope (:mod:`~auvtrack.control.gate.envelope`)
    maps into contain its equivalent gains there (mean-value theorem), so it is gated as a PD (absolute) or
    incremental PI law at those four corners, under the same stability and Ms standard. An absolute FLC's
    command reach (``ku max |f|``) below the loop's command limit is reported.
``DFFL``
    the Jacobian of the compiled law at trim: a static state feedback (plus the reference-rate filters of the
    pitch reference when the depth loop drives it).

Modules (every name other code uses is re-exported here, so ``from auvtrack.control.gate import ...`` is the API):

* :mod:`~auvtrack.control.gate._common`: the plant states kept, the actuator loops, the packed rows' indices;
* :mod:`~auvtrack.control.gate.blocks`: the decoupled blocks of the loops, the FAPID reachable gains, the points;
* :mod:`~auvtrack.control.gate.envelope`: the operating envelope the FLC is gated over;
* :mod:`~auvtrack.control.gate.flc`: the FLC's local linearisation, its slope sector and command reach;
* :mod:`~auvtrack.control.gate.margins`: one loop broken at its actuator, its frequency response and margins;
* :mod:`~auvtrack.control.gate.closed_loop`: :class:`ClosedLoop`, the linear discrete closed loop;
* :mod:`~auvtrack.control.gate.discretise`: :func:`discrete_closed_loop`, the loop assembled as the kernel runs it;
* :mod:`~auvtrack.control.gate.report`: :func:`gate` and its :class:`GateReport`.
"""

from __future__ import annotations

from auvtrack.control.gate._common import ACTUATOR_LOOPS, PLANT_STATES
from auvtrack.control.gate.blocks import BLOCK_LOOPS as BLOCK_LOOPS
from auvtrack.control.gate.closed_loop import ClosedLoop
from auvtrack.control.gate.discretise import discrete_closed_loop
from auvtrack.control.gate.envelope import OPERATING_ENVELOPE
from auvtrack.control.gate.flc import FlcSlopeBox, flc_command_reach, flc_linearisation, flc_slope_box
from auvtrack.control.gate.margins import LoopMargins, OpenLoop, loop_margins
from auvtrack.control.gate.report import GateReport, gate

__all__ = [
    "ACTUATOR_LOOPS",
    "OPERATING_ENVELOPE",
    "PLANT_STATES",
    "ClosedLoop",
    "FlcSlopeBox",
    "GateReport",
    "LoopMargins",
    "OpenLoop",
    "discrete_closed_loop",
    "flc_command_reach",
    "flc_linearisation",
    "flc_slope_box",
    "gate",
    "loop_margins",
]
