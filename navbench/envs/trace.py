"""What one episode looked like (its world and the robot's path), for pictures."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class EpisodeTrace:
    """What one episode looked like: its world and the robot's path.

    Positions in m, speeds in m/s (``path[k]``, ``speeds[k]`` after ``k`` steps), ``dt`` in s.
    """

    obstacles: NDArray[np.float64]
    start: NDArray[np.float64]
    goal: NDArray[np.float64]
    path: NDArray[np.float64]
    speeds: NDArray[np.float64]
    outcome: str = ""
    dt: float = 1.0
    pedestrians: NDArray[np.float64] | None = None  # (steps + 1, P, 2) in a dynamic world
    map_index: int | None = None  # a map world: the episode's map (index in config.maps)
