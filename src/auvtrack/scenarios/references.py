"""Reference signals of a scenario (compatibility names).

:class:`Profile` (set-point profiles in time) lives in :mod:`auvtrack.guidance.profiles` and :class:`Path` (the
horizontal path) in :mod:`auvtrack.guidance.paths`, beside the compiled path the kernel evaluates; both are
re-exported here so that ``from auvtrack.scenarios.references import Path, Profile`` keeps working.
"""

from auvtrack.guidance.paths import Path
from auvtrack.guidance.profiles import Profile

__all__ = ["Path", "Profile"]
