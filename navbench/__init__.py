"""navbench: an experiment manager and benchmark for deep-RL indoor robot navigation."""

from __future__ import annotations

__version__ = "0.1.0"
