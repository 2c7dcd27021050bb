"""The decoupled blocks of the linearised loop (surge; heave-pitch-depth; sway-yaw-heading) and the gate's points.

``BLOCK_LOOPS`` names the loops of each block and ``_BLOCK_OF_STATE`` the block of each plant, actuator and
controller state; :func:`fapid_reachable_gains` gives the frozen gains a FAPID loop can reach and
:func:`block_points` combines the varied loops' points block by block.
"""

from __future__ import annotations

import itertools

import numpy as np

from auvtrack.control.laws import CP

__all__ = ["BLOCK_LOOPS", "LOOP_BLOCK", "block_points", "fapid_reachable_gains"]

# Linearised about straight, level flight the plant splits into decoupled blocks: surge; heave-pitch-depth;
# sway-yaw-heading. The loops of each block, and the block of each plant, actuator and controller state (a
# controller state is named "<loop>.<memory>"; see ClosedLoop.unstable_blocks and block_points).
BLOCK_LOOPS = {"speed": ("speed",), "depth": ("depth", "pitch"), "heading": ("heading",)}
_BLOCK_OF_STATE = {
    "u": "speed", "lag.tau_u": "speed",
    "z": "depth", "theta": "depth", "w": "depth", "q": "depth", "lag.delta": "depth",
    "psi": "heading", "v": "heading", "r": "heading", "lag.tau_r": "heading",
    **{loop: block for block, loops in BLOCK_LOOPS.items() for loop in loops},
}  # fmt: skip


# A loop's eigenvalues and margins depend only on the gains of the loops of its own block (BLOCK_LOOPS). So
# the vertices are the product over the varied loops (FAPID, FLC) of one block, and the union over blocks (the
# other blocks at their first point): 46 + 4 points for a FAPID heading and an FLC speed loop, not 46 x 4.

#: Block of each loop (the depth and pitch loops share one); the actuator loops' margins
#: (:attr:`ClosedLoop.open_loops`) are keyed by the loops speed, pitch and heading.
LOOP_BLOCK = {loop: block for block, loops in BLOCK_LOOPS.items() for loop in loops}


def fapid_reachable_gains(row: np.ndarray, bank) -> tuple[np.ndarray, bool]:
    """The gains a FAPID loop can schedule: vertices of their convex hull, or of their box where the projection binds.

    The kernel evaluates the three fuzzy systems of Table 1 at the same ``(e_n, ec_n)``; on the table path each
    is bilinear in the same table cell with the same weights, so the gain vector ``K0 + dK f(e_n, ec_n)`` is a
    convex combination of its values at the cell's four nodes: the convex hull of the gain vectors at the table's
    nodes holds every gain the rule base reaches (exactly: the nodes are reached). Table 1's increments are
    strongly coupled (dKp and dKi move in opposite directions), so this hull is much smaller than the box
    ``K0 +- dK``. The exact path's nodes are the same points of a finer-than-needed sample (an inner estimate
    between the nodes).

    When the kernel's projection box (``CP.kp_lo`` ...) clips a node, the hull is not preserved by the projection;
    the set is then the box of the projected node gains (sound, as the projection is monotone in each gain).

    Parameters
    ----------
    row : ndarray, shape (N_CP,)
        Packed row of a FAPID loop.
    bank : FuzzyBank
        The compiled fuzzy systems.

    Returns
    -------
    gains : ndarray, shape (V, 3)
        Distinct ``(kp, ki, kd)`` vertices, in the loop's units.
    hull : bool
        True for the hull of the reachable gains, False for the box of the projected ones.
    """
    systems = (int(row[CP.fz0]), int(row[CP.fz1]), int(row[CP.fz2]))
    f = np.stack([bank.tables[s].ravel() for s in systems], axis=1)  # (nodes, 3), normalised increments
    k0 = np.array([row[CP.kp], row[CP.ki], row[CP.kd]])
    scale = np.array([row[CP.dkp], row[CP.dki], row[CP.dkd]])
    lo = np.array([row[CP.kp_lo], row[CP.ki_lo], row[CP.kd_lo]])
    hi = np.array([row[CP.kp_hi], row[CP.ki_hi], row[CP.kd_hi]])
    nodes = k0 + scale * f
    if np.all((nodes >= lo) & (nodes <= hi)):
        return nodes[_hull_vertices(f)], True
    clipped = np.clip(nodes, lo, hi)
    axes = [sorted({float(a), float(b)}) for a, b in zip(clipped.min(axis=0), clipped.max(axis=0), strict=True)]
    return np.array(list(itertools.product(*axes))), False


def _hull_vertices(points: np.ndarray) -> np.ndarray:
    """Indices of the vertices of the convex hull of ``points`` (N, d), in the affine span they occupy."""
    from scipy.spatial import ConvexHull, QhullError

    spread = points.max(axis=0) - points.min(axis=0)
    live = spread > 1e-12
    p = (points[:, live] - points.min(axis=0)[live]) / np.where(live, spread, 1.0)[live]
    if p.shape[1] == 0:
        return np.array([0])
    if p.shape[1] == 1:
        return np.unique([int(np.argmin(p[:, 0])), int(np.argmax(p[:, 0]))])
    try:
        return np.sort(ConvexHull(p).vertices)
    except QhullError:  # flat in its span (e.g. two increments proportional): joggled, still input points
        return np.sort(ConvexHull(p, qhull_options="QJ").vertices)


#: A point of the gate: per varied loop, ("gains", (kp, ki, kd)) for a FAPID or ("slopes", (fe, fec)) for an FLC.
Point = dict[str, tuple[str, tuple[float, ...]]]


def block_points(per_loop: dict[str, list[tuple[str, tuple[float, ...]]]]) -> list[tuple[str, Point]]:
    """The gate's points: per block, the product of its varied loops' points; the union over the blocks.

    Parameters
    ----------
    per_loop : dict
        loop -> its points (FAPID gain vertices, FLC slope corners); loops that are not varied are absent.

    Returns
    -------
    list of (block, point)
        The block a point varies ("" for the first point, which also stands for the blocks without a varied loop)
        and the point: every varied loop of every block at its first point except the block's own.
    """
    per_block = []
    for block, loops in BLOCK_LOOPS.items():
        varied = [[(loop, p) for p in per_loop[loop]] for loop in loops if loop in per_loop]
        if varied:
            per_block.append((block, [dict(combo) for combo in itertools.product(*varied)]))
    if not per_block:
        return [("", {})]
    first = {k: v for _, points in per_block for k, v in points[0].items()}
    out: list[tuple[str, Point]] = [("", first)]
    for block, points in per_block:
        out += [(block, {**first, **p}) for p in points[1:]]
    return out
