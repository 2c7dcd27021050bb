"""The operating envelope: the errors and error rates a loop must handle, over which the FLC is gated.

A Mamdani surface is not linear: its slopes vary over the input universe, and near the universe's edge they
vanish or turn negative (the paper's 7 x 7 rule base, Table 2 form, has slopes from -0.14 to 1.12 over
[-3, 3]^2). A gate that checks only the slopes at the origin admits a controller that, at the errors it meets in
operation, has a different (possibly destabilising) gain. So the FLC is gated over the part of its universe that
the loop's operating envelope maps into, ``|e_n| <= min(3, ke E)``, ``|ec_n| <= min(3, kec EC)``; ``(E, EC)`` are
the envelope's error and error-rate magnitudes below.

The magnitudes are the errors of the shipped experiments: the paper's speed steps of 1 m/s, depth steps that
the paper PID tracks with errors up to 3 m (99th percentile, paper/depth; the error rate of its cascade
0.5 m/s), and path headings with up to 1 rad of error (paper/comprehensive: 0.84 rad at most); REMUS 100's
half-speed steps and currents halve the speed and heading scales. They also centre the tuning's ranges of
``ke`` and ``kec`` (:data:`auvtrack.tuning.PAPER_SUITE`), so that the tuning and the gate use one definition.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["OPERATING_ENVELOPE", "operating_envelope"]

_PAPER = MappingProxyType({"speed": (1.0, 0.5), "depth": (3.0, 0.5), "heading": (1.0, 0.2)})

#: Per vehicle model: loop -> (error magnitude, error-rate magnitude) in SI (m/s and m/s^2; m and m/s; rad and
#: rad/s).
OPERATING_ENVELOPE = MappingProxyType({
    "paper5dof": _PAPER,
    "horizontal3dof": _PAPER,
    "remus100": MappingProxyType({"speed": (0.5, 0.2), "depth": (3.0, 0.5), "heading": (0.5, 0.1)}),
})  # fmt: skip


def operating_envelope(model_name: str) -> MappingProxyType:
    """The operating envelope of a vehicle model (see module doc).

    Parameters
    ----------
    model_name : str
        A registered vehicle model's name (:data:`auvtrack.model.registry.MODELS`).

    Returns
    -------
    mapping
        loop -> (error magnitude, error-rate magnitude), SI.
    """
    return OPERATING_ENVELOPE[model_name]
