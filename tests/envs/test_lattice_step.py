"""The lattice room's step in one compiled call gives the composed step's numbers bit for bit
(observations, rewards, flags, info and the whole state after thousands of random steps), and
worlds that override a hook keep the composed step."""

import numpy as np
import pytest

import navbench  # noqa: F401 (registers the worlds)
from navbench.envs import IndoorNavVectorEnv, lattice_step, make
from navbench.envs.cell_kernels import AVAILABLE
from navbench.envs.indoor import IndoorNavCore
from navbench.envs.lattice_step import prepared

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="the one-call step is compiled code")


def _bits(value):
    """``value`` (arrays, dicts of them) as comparable bytes: -0.0 and NaN payloads count."""
    if isinstance(value, dict):
        return {k: _bits(v) for k, v in value.items()}
    array = np.ascontiguousarray(value)
    return (array.dtype.str, array.shape, array.tobytes())


#: A room where every number the one call reads differs from the others (a swapped constant
#: shows), not square, small enough for robots to reach their goals, with reward weights that
#: are integers (0: the composed step's +0.0, not -0.0).
DISTINCT = {
    "arena_size": (23.0, 17.0), "n_obstacles": 12, "dt": 0.7, "robot_radius": 0.3,
    "max_speed": 1.9, "max_accel": 1.3, "max_turn": 0.6, "goal_tolerance": 1.7,
    "min_start_goal_distance": 4.0, "obstacle_radius": 0.45, "lattice_pitch": 2.6,
    "sensor_range": 6.5, "n_rays": 9, "max_steps": 37,
    "reward": {"progress": 1.3, "proximity": 0, "proximity_distance": 0.8, "success": 41.0,
               "collision": 77.0, "time": 0},
}  # fmt: skip


def _rollout(fused, robots, steps, mode="SameStep", pause=(), **params):
    env = IndoorNavVectorEnv(num_envs=robots, autoreset_mode=mode, **params)
    env.core.fused_step = fused
    env.reset(seed=list(range(robots)))
    if pause:
        env.pause(np.array(pause))
    rng = np.random.default_rng(7)
    record = []
    for _ in range(steps):
        actions = rng.uniform(-1.3, 1.3, (robots, 2)).astype(np.float32)  # some beyond [-1, 1]
        obs, reward, terminated, truncated, info = env.step(actions)
        record.append(_bits({"obs": obs, "reward": reward, "terminated": terminated,
                             "truncated": truncated, **info}))  # fmt: skip
    return record, env


def _same_state(a, b):
    return _bits(_plain(a.state_dict())) == _bits(_plain(b.state_dict()))


def _plain(state, prefix=""):
    """A state dict flattened to arrays by key path (generator states as their text)."""
    flat = {}
    for key, value in state.items() if isinstance(state, dict) else enumerate(state):
        path = f"{prefix}/{key}"
        if isinstance(value, dict | list | tuple) and not isinstance(value, np.ndarray):
            flat.update(_plain(value, path))
        else:
            flat[path] = np.asarray(value if isinstance(value, np.ndarray) else str(value))
    return flat


@pytest.mark.parametrize(
    "params",
    [
        {"n_obstacles": [100, 200]},  # the paper's room: many collisions and restarts
        {},  # the default room
        {"sensor_noise_std": 0.05, "action_fault": "runaway", "action_fault_prob": 0.2},
        {"action_fault": "delay", "action_fault_prob": 0.3, "max_steps": 40},  # timeouts too
        {**DISTINCT, "sensor_noise_std": 0.03},
    ],
)
def test_one_call_steps_give_the_composed_steps_numbers(params, monkeypatch):
    calls = _count_one_calls(monkeypatch)
    fused, fused_env = _rollout(True, 8, 600, **params)
    assert calls["n"] > 500  # the one call ran (every step but the few that restart robots)
    composed, composed_env = _rollout(False, 8, 600, **params)
    assert calls["n"] <= 600  # and not for the composed rollout
    assert fused == composed
    assert _same_state(fused_env, composed_env)
    if "goal_tolerance" in params:  # the small room's episodes end in all three ways
        ended = [step["final_info"] for step in composed if "final_info" in step]
        for outcome in ("is_success", "collision", "steps"):
            flags = [np.frombuffer(end[outcome][2], dtype=end[outcome][0]) for end in ended]
            hit = [f >= 37 if outcome == "steps" else f for f in flags]  # steps: timeouts
            assert any(h.any() for h in hit), outcome


def _count_one_calls(monkeypatch):
    """Counts the calls of the one-call step from here on."""
    calls = {"n": 0}
    one_call = lattice_step.step

    def counted(*args):
        calls["n"] += 1
        return one_call(*args)

    monkeypatch.setattr(lattice_step, "step", counted)
    return calls


def test_paused_robots_and_next_step_restarts_keep_the_numbers():
    """Paused robots are not stepped (an index list, not all robots); NextStep calls that
    restart robots take the composed step, the others the one call: both mixed."""
    for mode, pause in (("SameStep", (1, 4)), ("NextStep", ())):
        fused, fused_env = _rollout(True, 6, 400, mode=mode, pause=pause, n_obstacles=[60, 90])
        composed, composed_env = _rollout(False, 6, 400, mode=mode, pause=pause,
                                          n_obstacles=[60, 90])  # fmt: skip
        assert fused == composed
        assert _same_state(fused_env, composed_env)


def test_a_big_world_spread_over_threads_gives_the_same_numbers():
    fused, _ = _rollout(True, 1024, 12, n_obstacles=[100, 200])
    composed, _ = _rollout(False, 1024, 12, n_obstacles=[100, 200])
    assert fused == composed


def test_worlds_that_override_a_hook_keep_the_composed_step():
    dynamic = make("navbench/IndoorNavDynamic-v0", num_envs=2, n_pedestrians=2)
    mapped = make("navbench/IndoorNavMap-v0", num_envs=2, map="willow")
    for env in (dynamic, mapped):
        env.reset(seed=[0, 1])
        assert prepared(env.core, IndoorNavCore) is None
    lattice = IndoorNavVectorEnv(num_envs=2)
    lattice.reset(seed=[0, 1])
    lattice.core.cells.compiled = False  # the numpy reference cells: no compiled step
    assert prepared(lattice.core, IndoorNavCore) is None


def test_a_robot_named_twice_takes_the_composed_step():
    """The one call writes each robot once per step; a step naming a robot twice keeps the
    composed step's fancy-indexed writes (its robot moves once)."""
    cores = []
    for fused in (True, False):
        env = IndoorNavVectorEnv(num_envs=3)
        env.core.fused_step = fused
        env.reset(seed=[0, 1, 2])
        env.core.step(np.full((3, 2), 0.5), robots=np.array([2, 0, 2]))
        env.core.step(np.full((3, 2), 0.5), robots=np.array([-1, 2]))  # increasing, and twice
        cores.append(env.core)
    assert cores[0].steps.tolist() == cores[1].steps.tolist() == [1, 0, 2]
    assert _bits(cores[0].position) == _bits(cores[1].position)
