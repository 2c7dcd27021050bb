"""Sound stability certificates for the (fuzzy-scheduled) PID loops of the AUV.

The paper's Theorem 1 (Fan et al. 2025, Section 3.4) is unsound (paper-notes section 5): its set ``S`` drops
the inertia factor ``m`` from the Routh condition and is not convex, so "a convex combination of stable PIDs
is stable" fails, and frozen-time stability does not make a time-varying loop stable. This module
replaces it by

1. **exact frozen-gain tests** of the linearised loops: the closed-loop characteristic polynomial and a Routh
   array evaluated in exact rational arithmetic (:func:`loop_polynomial`, :func:`pid_loop_is_stable`);
2. **gain boxes**: the FAPID of :func:`auvtrack.control.laws.scheduled_gains` can only produce gains in the
   box ``K0 + dK_scale * [out_lo, out_hi]`` (intersected with its projection box); for the single loops with
   an ideal derivative the Routh conditions are multi-affine in ``(Kp, Ki, Kd)``, so the box is stable iff its
   8 vertices are (:func:`check_vertices`);
3. **arbitrarily fast scheduling**: a common quadratic Lyapunov function (CQLF) of the closed-loop state
   matrices at all vertices, found by an LMI feasibility problem and verified numerically
   (:func:`common_lyapunov`);
4. the **depth cascade** (outer depth PID around the closed inner pitch PID and the kinematics
   ``z' = -U0 theta``), for which no closed formula exists: eigenvalues of the assembled state matrix, a
   vertex-and-grid check labelled as numeric evidence, and the CQLF (which *is* a proof, see below).

Linearised loop models (SI units; ``e = reference - y``, the reference is 0 for a stability analysis)::

    surge  G(s) = 1 / (m11 s + d11),          d11 = -X_u - 2 X_u|u| |U0|     (input tau_u [N], output u [m/s])
    pitch  G(s) = 1 / (m55 s^2 + d55 s + k),  d55 = -M_q, k = GM_L B        (tau_q [N m] -> theta [rad])
    yaw    G(s) = 1 / (s (m66 s + d66)),      d66 = -N_r                    (tau_r [N m] -> psi [rad])
    PID    C(s) = Kp + Ki / s + Kd s          (tf = 0, the paper's ideal form)
           C(s) = Kp + Ki / s + Kd s / (tf s + 1)   (tf > 0, the kernel's first-order derivative filter)

The surge damping is the derivative of ``(a + b|u|) u`` at ``U0`` (as :func:`auvtrack.model.linearize`). At
cruise (``q = r = 0``) the pitch and yaw damping are the linear terms only; the cruise couplings of pitch with
heave (Munk moment) and of yaw with sway are *not* in the single-channel models; the depth cascade can include
heave (``heave=True``).

The controller state used for the Lyapunov analysis is the kernel's: the integrator holds ``I = int(Ki e dt)``
(not ``Ki int(e dt)``), so with time-varying gains the closed loop is ``x' = A(K(t)) x`` with ``A`` affine (or
multi-affine) in the gains. The certificates are for the continuous-time linearised model; the sampled
kernel, saturations and anti-windup are outside them.

Modules (every public name is re-exported here, so ``from auvtrack.control.stability import ...`` is the API):

* :mod:`~auvtrack.control.stability.polynomial`: plant and closed-loop characteristic polynomials;
* :mod:`~auvtrack.control.stability.routh`: exact Routh tests, slacks, poles and margins of one loop;
* :mod:`~auvtrack.control.stability.statespace`: closed-loop state matrices of one loop;
* :mod:`~auvtrack.control.stability.depth`: the depth cascade;
* :mod:`~auvtrack.control.stability.boxes`: gain boxes and the vertex check;
* :mod:`~auvtrack.control.stability.lyapunov`: the common quadratic Lyapunov function;
* :mod:`~auvtrack.control.stability.theorem1`: the paper's Theorem 1 set, for comparison only;
* :mod:`~auvtrack.control.stability.certificate`: :func:`certify` and its reports;
* ``_common``: input checks and plant coefficients shared by the modules above.
"""

from __future__ import annotations

from auvtrack.control.stability._common import CHANNELS
from auvtrack.control.stability.boxes import (
    GainBox,
    VertexReport,
    box_vertices,
    check_vertices,
    project_into_box,
    reachable_box,
)
from auvtrack.control.stability.certificate import CertificateReport, ChannelCertificate, certify
from auvtrack.control.stability.depth import depth_cascade_is_stable, depth_cascade_matrix, depth_cascade_poles
from auvtrack.control.stability.lyapunov import LyapunovReport, common_lyapunov
from auvtrack.control.stability.polynomial import loop_polynomial, plant_coefficients
from auvtrack.control.stability.routh import (
    StabilityMargin,
    closed_loop_poles,
    pid_loop_is_stable,
    routh_array,
    routh_is_stable,
    routh_slacks,
    stability_margin,
)
from auvtrack.control.stability.statespace import loop_state_matrix
from auvtrack.control.stability.theorem1 import paper_theorem1_set

__all__ = [
    "CHANNELS",
    "CertificateReport",
    "ChannelCertificate",
    "GainBox",
    "LyapunovReport",
    "StabilityMargin",
    "VertexReport",
    "box_vertices",
    "certify",
    "check_vertices",
    "closed_loop_poles",
    "common_lyapunov",
    "depth_cascade_is_stable",
    "depth_cascade_matrix",
    "depth_cascade_poles",
    "loop_polynomial",
    "loop_state_matrix",
    "paper_theorem1_set",
    "pid_loop_is_stable",
    "plant_coefficients",
    "project_into_box",
    "reachable_box",
    "routh_array",
    "routh_is_stable",
    "routh_slacks",
    "stability_margin",
]
