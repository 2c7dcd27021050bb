"""The decoupled blocks of the linearised loop (surge; heave-pitch-depth; sway-yaw-heading) and the FAPID vertices.

``BLOCK_LOOPS`` names the loops of each block and ``_BLOCK_OF_STATE`` the block of each plant, actuator and
controller state; ``_fapid_vertices`` lists the frozen-gain vertices the gate checks, block by block.
"""

from __future__ import annotations

import itertools

import numpy as np

from auvtrack.control.gate._common import _ROW, Gains
from auvtrack.control.laws import CP, CT_FAPID

__all__ = ["BLOCK_LOOPS"]

# Linearised about straight, level flight the plant splits into decoupled blocks: surge; heave-pitch-depth;
# sway-yaw-heading. The loops of each block, and the block of each plant, actuator and controller state (a
# controller state is named "<loop>.<memory>"; see ClosedLoop.unstable_blocks and _fapid_vertices).
BLOCK_LOOPS = {"speed": ("speed",), "depth": ("depth", "pitch"), "heading": ("heading",)}
_BLOCK_OF_STATE = {
    "u": "speed", "lag.tau_u": "speed",
    "z": "depth", "theta": "depth", "w": "depth", "q": "depth", "lag.delta": "depth",
    "psi": "heading", "v": "heading", "r": "heading", "lag.tau_r": "heading",
    **{loop: block for block, loops in BLOCK_LOOPS.items() for loop in loops},
}  # fmt: skip


# A loop's eigenvalues and margins depend only on the gains of the loops of its own block (BLOCK_LOOPS). So
# the vertices are the product over the FAPID loops of one block, and the union over blocks (the other blocks at
# their first vertex): 8 + 8 + 8 configurations for three FAPID loops instead of 8^3 = 512, with the same result.


def _fapid_vertices(ctl: np.ndarray, types: dict[str, int]) -> list[dict[str, Gains]]:
    per_block = []
    for block in BLOCK_LOOPS.values():
        per_loop = []
        for loop in block:
            if types[loop] != CT_FAPID:
                continue
            row = ctl[_ROW[loop]]
            axes = [
                sorted({float(row[lo]), float(row[hi])})
                for lo, hi in ((CP.kp_lo, CP.kp_hi), (CP.ki_lo, CP.ki_hi), (CP.kd_lo, CP.kd_hi))
            ]
            per_loop.append([(loop, v) for v in itertools.product(*axes)])
        if per_loop:
            per_block.append([dict(combo) for combo in itertools.product(*per_loop)])
    if not per_block:
        return [{}]
    first = {k: v for block in per_block for k, v in block[0].items()}
    return [{**first, **vertex} for block in per_block for vertex in block]
