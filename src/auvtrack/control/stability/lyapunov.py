"""Arbitrarily fast scheduling: a common quadratic Lyapunov function at the vertices of a gain box (LMI, cvxpy).

cvxpy and scipy are imported on first solve, not at import.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvtrack.control.stability._common import _check_tf, _finite
from auvtrack.control.stability.boxes import GainBox, _channel_vertices
from auvtrack.control.stability.depth import depth_cascade_matrix
from auvtrack.control.stability.statespace import _IllPosedError, _pid_closed_loop, _plant_ss
from auvtrack.errors import ConfigError
from auvtrack.model.params import VehicleParams

__all__ = ["LyapunovReport", "common_lyapunov"]


@dataclass(frozen=True)
class LyapunovReport:
    """Result of the common-quadratic-Lyapunov-function search.

    Attributes
    ----------
    status : str
        ``"certified"`` (P found and verified), ``"infeasible"`` (the solver proved no CQLF exists, up to its
        tolerance), ``"unverified"`` (the solver returned a P that failed the numeric check),
        ``"ill_posed"`` (a vertex loop has no state-space form: ``m11 + Kd <= 0``), ``"unstable_vertex"``
        (a vertex loop is unstable, so no Lyapunov function can exist),
        ``"solver_failure"``.
    certified : bool
        ``status == "certified"``.
    P : ndarray or None, shape (n, n)
        The Lyapunov matrix ``V(x) = x' P x`` in the states of :func:`loop_state_matrix` /
        :func:`depth_cascade_matrix`, normalised so that ``min eig(P) = 1``.
    n_vertices : int
    max_lyap_eig : float
        ``max_i max eig(A_i' P + P A_i)`` (< 0 for a certificate), P normalised as above.
    decay_rate_bound : float
        Guaranteed exponential decay rate of ``V`` [1/s]: ``V' <= -2 alpha V`` with
        ``alpha = min_i -max eig(P^-1/2 (A_i' P + P A_i) P^-1/2) / 2``, valid for any switching.
    condition : float
        ``max eig(P) / min eig(P)``.
    solver : str
        Solver that produced the answer.
    message : str
    """

    status: str
    certified: bool
    P: np.ndarray | None
    n_vertices: int
    max_lyap_eig: float = math.nan
    decay_rate_bound: float = math.nan
    condition: float = math.nan
    solver: str = ""
    message: str = ""

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-able values (P as nested lists)."""

        def f(x):
            return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)

        return {
            "status": self.status,
            "certified": bool(self.certified),
            "P": None if self.P is None else [[float(v) for v in row] for row in self.P],
            "n_vertices": int(self.n_vertices),
            "max_lyap_eig": f(self.max_lyap_eig),
            "decay_rate_bound": f(self.decay_rate_bound),
            "condition": f(self.condition),
            "solver": self.solver,
            "message": self.message,
        }


def _verify_cqlf(mats: Sequence[np.ndarray], p: np.ndarray) -> tuple[bool, float, float, float]:
    p = 0.5 * (p + p.T)
    ev_p = np.linalg.eigvalsh(p)
    if not ev_p[0] > 0:
        return False, math.nan, math.nan, math.nan
    p = p / ev_p[0]
    ev_p = ev_p / ev_p[0]
    w, v = np.linalg.eigh(p)
    p_mhalf = v @ np.diag(w**-0.5) @ v.T
    worst, alpha = -math.inf, math.inf
    for a in mats:
        q = a.T @ p + p @ a
        worst = max(worst, float(np.max(np.linalg.eigvalsh(0.5 * (q + q.T)))))
        qn = p_mhalf @ q @ p_mhalf
        alpha = min(alpha, -float(np.max(np.linalg.eigvalsh(0.5 * (qn + qn.T)))) / 2.0)
    return worst < 0, worst, alpha, float(ev_p[-1])


def _solve_cqlf(mats: Sequence[np.ndarray], solver: str) -> LyapunovReport:
    import cvxpy as cp
    import scipy.linalg

    n = mats[0].shape[0]
    # A common diagonal similarity (balancing the mean matrix) keeps CQLF existence, conditions the LMI.
    _, (scale, _) = scipy.linalg.matrix_balance(np.mean(mats, axis=0), permute=False, separate=True)
    t = np.diag(scale)
    t_inv = np.diag(1.0 / scale)
    scaled = [t_inv @ a @ t for a in mats]
    # Homogeneous strict LMI  P > 0, A'P + PA < 0  <=>  I <= P <= c I, A'P + PA <= -I  (scale P up);
    # minimising c picks a well-conditioned P; this problem is feasible iff the strict one is.
    p_var = cp.Variable((n, n), symmetric=True)
    c = cp.Variable()
    eye = np.eye(n)
    cons = [p_var >> eye, p_var << c * eye]
    cons += [a.T @ p_var + p_var @ a << -eye for a in scaled]
    prob = cp.Problem(cp.Minimize(c), cons)
    order = [solver.upper()] + [s for s in ("CLARABEL", "SCS") if s != solver.upper()]
    last_msg = ""
    for name in order:
        if name not in cp.installed_solvers():
            last_msg += f"{name} not installed; "
            continue
        try:
            prob.solve(solver=name)
        except cp.error.SolverError as exc:
            last_msg += f"{name}: {exc}; "
            continue
        status = prob.status
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            return LyapunovReport(
                "infeasible",
                False,
                None,
                len(mats),
                solver=name,
                message=f"{name}: {status}; no CQLF at the vertices",
            )
        if status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and p_var.value is not None:
            p = t_inv.T @ p_var.value @ t_inv  # back to the original coordinates
            ok, worst, alpha, cond = _verify_cqlf(mats, p)
            p = 0.5 * (p + p.T)
            p = p / np.linalg.eigvalsh(p)[0] if np.linalg.eigvalsh(p)[0] > 0 else p
            if ok:
                return LyapunovReport(
                    "certified", True, p, len(mats), worst, alpha, cond, name, f"{name}: {status}; P verified"
                )
            last_msg += f"{name}: {status} but P failed verification (max eig {worst:.3g}); "
            continue
        last_msg += f"{name}: {status}; "
    status = "unverified" if "verification" in last_msg else "solver_failure"
    return LyapunovReport(status, False, None, len(mats), solver=order[-1], message=last_msg.strip())


def _vertex_matrices(
    channel: str, box: GainBox, params, speed, tf, inner, heave, inner_derivative
) -> tuple[list[np.ndarray], np.ndarray]:
    verts, _ = _channel_vertices(channel, box, inner)
    if channel == "depth":
        mats = [
            depth_cascade_matrix(
                g[:3], g[3:], params, speed=speed, tf=tf, heave=heave, inner_derivative=inner_derivative
            )
            for g in verts
        ]
        return mats, verts
    ap, bp, cp_ = _plant_ss(channel, params, _finite("speed", speed))
    mats = [_pid_closed_loop(ap, bp, cp_, *g, _check_tf(tf)) for g in verts]
    return mats, verts


def common_lyapunov(
    channel: str,
    box: GainBox,
    params: VehicleParams,
    *,
    speed: float = 0.0,
    tf: float = 0.0,
    inner: GainBox | Sequence[float] | None = None,
    heave: bool = False,
    inner_derivative: str = "error",
    solver: str = "CLARABEL",
) -> LyapunovReport:
    """Search a common quadratic Lyapunov function of the loop at all vertices of a gain box (LMI).

    Finds ``P = P' > 0`` with ``A_i' P + P A_i < 0`` at every vertex matrix ``A_i`` (cvxpy; Clarabel, then SCS
    as fall-back), then verifies the returned ``P`` with numpy eigenvalues before calling it a certificate.

    **Why the vertices cover the box, for arbitrarily fast scheduling.** The closed-loop state matrix is
    multi-affine in the gains (affine for pitch/yaw and for ``tf > 0``; in ``(1/(m11+Kd), Kp, Ki)`` for the
    ideal-derivative surge loop; in the six gains of the depth cascade, where each gain appears at most to the
    first power). Hence ``A(K)`` lies in the convex hull of the vertex matrices for every ``K`` in the box,
    and ``A(K)' P + P A(K) < 0`` there too: ``V = x' P x`` decreases along ``x' = A(K(t)) x`` for *any*
    measurable gain schedule inside the box. This is the certificate the paper's Theorem 1 does not give.

    Caveat (depth, ``tf = 0``): the ideal inner derivative differentiates ``theta_ref``, which contains the
    scheduled outer gains; the realised loop then has extra ``dK/dt`` terms that ``A(K)`` omits. With a
    derivative filter (``tf > 0``) the model is exact. For the single loops ``e = -y`` does not contain gains,
    so ``tf = 0`` is exact.

    Parameters
    ----------
    channel : {"surge", "pitch", "yaw", "depth"}
    box : GainBox
        Gain box (for "depth": the outer loop's box; ``inner`` gives the inner loop's box or fixed gains).
    params : VehicleParams
    speed, tf, inner, heave, inner_derivative
        As in :func:`check_vertices`.
    solver : str
        First cvxpy solver to try ("CLARABEL" or "SCS").

    Returns
    -------
    LyapunovReport
    """
    if not isinstance(solver, str) or solver.upper() not in ("CLARABEL", "SCS"):
        raise ConfigError("solver", solver, "must be 'CLARABEL' or 'SCS'")
    try:
        mats, _ = _vertex_matrices(channel, box, params, speed, tf, inner, heave, inner_derivative)
    except _IllPosedError:
        return LyapunovReport("ill_posed", False, None, 0, message="a vertex has m11 + Kd <= 0 (ill-posed loop)")
    unstable = [i for i, a in enumerate(mats) if not np.all(np.linalg.eigvals(a).real < 0)]
    if unstable:
        return LyapunovReport(
            "unstable_vertex",
            False,
            None,
            len(mats),
            message=f"{len(unstable)} vertex loop(s) unstable: no Lyapunov function can exist",
        )
    return _solve_cqlf(mats, solver)
