"""A held-out scenario of the lattice room as plain data (JSON-able): what a simulator outside
navbench needs to drive it (``examples/deploy/drive.py``): the room, its cylinders, the robot,
its start and its goal."""

from __future__ import annotations

from typing import Any


def scenario_of(
    seed: int, env_params: dict[str, Any] | None = None, env: str = "navbench/IndoorNav-v0"
) -> dict[str, Any]:
    """Scenario ``seed`` of the lattice room ``env`` with ``env_params``, as navbench evaluate
    plays it (robot ``i`` of an evaluation plays seed ``1_000_000_000 + i``): lengths in m,
    angles in rad. ``ValueError`` naming the field for another world, or for a room with
    faults or sensor noise (their draws are navbench's own)."""
    from navbench.envs import make
    from navbench.envs.registration import resolve

    name = resolve(env)
    if name != "navbench/IndoorNav-v0":
        raise ValueError(f"env: {name} is not the lattice room; only its scenarios export")
    params = dict(env_params or {})
    if params.get("sensor_noise_std"):
        raise ValueError("sensor_noise_std: its draws are navbench's own; export a clean scenario")
    if params.get("action_fault", "none") != "none":
        raise ValueError("action_fault: its draws are navbench's own; export a clean scenario")
    vector = make(name, num_envs=1, autoreset_mode="Disabled", **params)
    try:
        vector.reset(seed=[int(seed)])
        return _scenario(vector.core, vector.config, name, int(seed))
    finally:
        vector.close()


def _scenario(core: Any, cfg: Any, name: str, seed: int) -> dict[str, Any]:
    return {
        "world": name,
        "seed": int(seed),
        "arena_size_m": list(cfg.arena_size),
        "obstacle_radius_m": cfg.obstacle_radius,
        "obstacles_m": core.obstacles[0].tolist(),
        "robot_radius_m": cfg.robot_radius,
        "goal_tolerance_m": cfg.goal_tolerance,
        "max_steps": cfg.max_steps,
        "start_m": core.position[0].tolist(),
        "heading_rad": float(core.heading[0]),
        "goal_m": core.goal[0].tolist(),
    }


__all__ = ["scenario_of"]
