"""The paper's Theorem 1 set (Fan et al. 2025, Section 3.4), kept only for comparison: it is not a certificate."""

from __future__ import annotations

__all__ = ["paper_theorem1_set"]


def paper_theorem1_set(kp: float, ki: float, kd: float, d: float) -> bool:
    """Membership of the paper's Theorem 1 set ``S = {Kp > 0, Ki > 0, Kd > -d, (d + Kd) Kp > Ki}``.

    Kept only for comparison: ``S`` drops the inertia ``m`` from the Routh condition (the yaw loop needs
    ``(d + Kd) Kp > m Ki``) and is not convex. Do not use it as a certificate.

    Parameters
    ----------
    kp, ki, kd : float
        PID gains.
    d : float
        Linear damping magnitude of the channel (e.g. ``-N_r`` [N m s/rad]).
    """
    return bool(kp > 0 and ki > 0 and kd > -d and (d + kd) * kp > ki)
