"""One definition of a failed run, which every summary counts (campaigns, ``auvtrack run --draws``, ``reproduce``).

A run fails in one or more of four ways, judged from its summary (the kernel's accumulators as named by
:func:`auvtrack.sim.result.summarize_accumulators`; no trajectory needed, so campaigns can count them):

``divergence``
    The kernel stopped the run: a NaN, or a state beyond the physical bounds of :mod:`auvtrack.sim.kernel`.
``path lost``
    The RMS of the tracked error (sqrt((y - f(x))^2 + (z_ref - z)^2); the depth error alone without a path) over
    the late window, the last quarter of the samples (``kernel.LATE_FRACTION``), exceeds ``PATH_LOST_DISTANCE``
    (5 m). Only the late window counts: shipped experiments start up to 10 m off their path and recover, so the
    start transient is not a loss. 5 m is twice the largest late-window error of any healthy shipped closed-loop
    run (2.47 m, the paper's depth experiment read per radian; 2.41 m on the REMUS lawnmower; 2.36 m on the
    comprehensive experiment, waves included); the FLC of the controllers the hydrodynamic campaign ran before the
    slope-sector gate (tests/data/pinned_controllers.toml) has 9.6 m in its run 671.
``sustained oscillation``
    The RMS of the wrapped heading error over the late window exceeds ``OSCILLATION_HEADING`` (20 deg), i.e. a
    heading swinging by about +-28 deg or more (a sine's amplitude is sqrt(2) times its RMS) a quarter of the run
    after the start. Healthy shipped closed-loop runs stay below 10 deg (9.6 deg at most: the paper PID on the
    comprehensive experiment, in waves); that FLC's run 671 (``tests/test_failures.py``), a +-150 deg
    oscillation, has 118 deg. A heading error that large cannot be a transient of the start any more, and a
    reference path has no turn that a tracker lags by 20 deg for a quarter of the run.
``saturation``
    An actuator (thrust, plane, rudder) is at its limit more than ``SATURATION_CAP`` (25 %) of the samples: the
    controller is then not in the regime it was designed and certified for (the anti-windup holds it), and what it
    tracks is the actuator's limit. The tuning rejects such candidates with the same cap (:mod:`auvtrack.tuning`).

Open-loop manoeuvres (``type = "open"`` or the zig-zag: the shipped ``fin_step``, ``turning_circle`` and
``zigzag``) hold an actuator at a chosen deflection by design and track nothing: their "saturation" or heading
error is the manoeuvre itself, so read their counts accordingly (the healthy-run checks of ``tests/test_failures.py``
leave them out).

The thresholds were measured on the nominal shipped runs (``tests/test_failures.py``); the REMUS DFFL is the one
compared family they flag there: its heading loop oscillates (26 to 31 deg late-window RMS on ``alos_waypoints``
and ``depth_heading``, with the rudder saturated 55 to 58 % of the time) and its rudder is saturated 25 to 27 % of
the time on the lawnmower.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

__all__ = [
    "FAILURE_KINDS",
    "OSCILLATION_HEADING",
    "PATH_LOST_DISTANCE",
    "SATURATION_CAP",
    "count_failures",
    "failure_kinds",
    "failure_label",
]

FAILURE_KINDS = ("divergence", "path lost", "sustained oscillation", "saturation")
PATH_LOST_DISTANCE = 5.0  # m, late-window RMS of the tracked error (module doc)
OSCILLATION_HEADING = math.radians(20.0)  # rad, late-window RMS of the wrapped heading error (module doc)
SATURATION_CAP = 0.25  # fraction of the samples with one actuator at its limit (module doc; the tuning's cap)
_ACTUATORS = ("tau_u", "tau_q", "tau_r")


def failure_kinds(summary: Mapping[str, Any]) -> tuple[str, ...]:
    """The ways a run failed, in the order of ``FAILURE_KINDS``; empty if it did not fail.

    Parameters
    ----------
    summary : mapping
        The run's summary (:func:`auvtrack.sim.result.summarize_accumulators`): ``diverged`` (bool),
        ``late_rms_tracked_error`` [m], ``late_rms_e_heading`` [rad] and ``saturated_tau_u``, ``saturated_tau_q``,
        ``saturated_tau_r`` (fractions of the samples [-]).

    Returns
    -------
    tuple of str
        A subset of ``FAILURE_KINDS``. A diverged run is only ``divergence``: what it measured before it stopped
        is not judged.
    """
    if bool(summary["diverged"]):
        return ("divergence",)
    kinds = []
    # NaN (no late window) compares False: nothing to judge
    if summary["late_rms_tracked_error"] > PATH_LOST_DISTANCE:
        kinds.append("path lost")
    if summary["late_rms_e_heading"] > OSCILLATION_HEADING:
        kinds.append("sustained oscillation")
    if any(summary[f"saturated_{a}"] > SATURATION_CAP for a in _ACTUATORS):
        kinds.append("saturation")
    return tuple(kinds)


def failure_label(kinds: Iterable[str]) -> str:
    """The kinds of one run as one string for a table column: ``"path lost, sustained oscillation"``; ``""`` if none.

    Parameters
    ----------
    kinds : iterable of str
        Failure kinds (:func:`failure_kinds`).
    """
    return ", ".join(kinds)


def count_failures(kinds_per_run: Iterable[Iterable[str]]) -> dict[str, int]:
    """Failure counts over runs: ``{"failed": runs with any kind, <kind>: runs with that kind, ...}``.

    Parameters
    ----------
    kinds_per_run : iterable of iterable of str
        The kinds of each run (:func:`failure_kinds`), or their :func:`failure_label` strings.

    Returns
    -------
    dict
        ``"failed"`` then every kind of ``FAILURE_KINDS`` (0 included), in that order; a run with two kinds counts
        once in ``"failed"`` and once under each kind.
    """
    out = {"failed": 0, **dict.fromkeys(FAILURE_KINDS, 0)}
    for kinds in kinds_per_run:
        found = [k.strip() for k in kinds.split(",")] if isinstance(kinds, str) else list(kinds)
        found = [k for k in found if k]
        out["failed"] += bool(found)
        for k in found:
            out[k] += 1
    return out
