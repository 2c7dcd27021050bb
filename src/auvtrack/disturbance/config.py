"""All disturbances of a scenario (``[disturbance]``), composed of the configs beside each disturbance model."""

from __future__ import annotations

from auvtrack.config import Config
from auvtrack.disturbance.waves import Waves


class Disturbance(Config):
    """All disturbances of a scenario."""

    waves: Waves = Waves()
