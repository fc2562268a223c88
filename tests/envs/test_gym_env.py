"""gymnasium integration: registration, checkers, the vector env and its twin."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import navbench.envs
from navbench.envs import ENV_ID, IndoorNavEnv, IndoorNavVectorEnv


def test_gymnasium_check_env_passes():
    check_env(gym.make(ENV_ID).unwrapped, skip_render_check=False)
    check_env(gym.make(ENV_ID, render_mode="rgb_array").unwrapped)


def test_stable_baselines3_check_env_passes_without_warnings():
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sb3_check_env(IndoorNavEnv(), warn=True)
    assert [str(w.message) for w in caught] == []


def test_make_vec_returns_the_native_vector_env():
    env = gym.make_vec(ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", n_obstacles=100)
    assert isinstance(env, IndoorNavVectorEnv)
    obs, info = env.reset(seed=0)
    assert obs.shape == (5, 16) and obs.dtype == np.float32
    assert info["position"].shape == (5, 2)
    assert env.observation_space.contains(obs)


def test_render_gives_an_rgb_frame():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0


def _single_rollouts(seeds, actions, **params):
    """Rollouts of one single env per seed, autoreset like gymnasium's NEXT_STEP."""
    out = []
    for seed in seeds:
        env = IndoorNavEnv(**params)
        obs, _ = env.reset(seed=seed)
        pending = False
        rows = [(obs, 0.0, False, False)]
        for a in actions[:, len(out)]:
            if pending:
                obs, _ = env.reset()
                rows.append((obs, 0.0, False, False))
                pending = False
                continue
            obs, r, te, tr, _ = env.step(a)
            rows.append((obs, r, te, tr))
            pending = te or tr
        out.append(rows)
    return out


@pytest.mark.parametrize(
    "params",
    [
        {"n_obstacles": 200},
        {
            "n_obstacles": (100, 200),
            "action_fault": "runaway",
            "action_fault_prob": 0.2,
            "sensor_noise_std": 0.05,
        },
        {"n_obstacles": 150, "action_fault": "delay", "action_fault_prob": 0.3},
    ],
)
def test_vector_env_and_single_env_give_identical_trajectories(params):
    n, steps = 4, 120
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, n, 2))
    vec = IndoorNavVectorEnv(num_envs=n, **params)
    obs, _ = vec.reset(seed=100)
    vec_rows = [[(obs[i], 0.0, False, False)] for i in range(n)]
    for a in actions:
        obs, r, te, tr, _ = vec.step(a)
        for i in range(n):
            vec_rows[i].append((obs[i], r[i], te[i], tr[i]))
    single = _single_rollouts([100 + i for i in range(n)], actions, **params)
    episodes = 0
    for i in range(n):
        for k, (v, s) in enumerate(zip(vec_rows[i], single[i], strict=True)):
            np.testing.assert_array_equal(v[0], s[0], err_msg=f"robot {i} step {k}")
            assert v[1] == s[1] and bool(v[2]) == s[2] and bool(v[3]) == s[3]
            episodes += bool(v[2] or v[3])
    assert episodes >= n  # the comparison crossed autoresets


def test_same_step_autoreset_reports_the_final_observation():
    vec = IndoorNavVectorEnv(num_envs=16, autoreset_mode="SameStep", n_obstacles=200)
    vec.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(60):
        _obs, _, te, tr, info = vec.step(rng.uniform(-1, 1, (16, 2)))
        done = te | tr
        if done.any():
            assert (info["_final_obs"] == done).all()
            assert (
                info["final_info"]["collision"][done].any()
                or tr.any()
                or info["final_info"]["is_success"][done].any()
            )
            # the returned observation is already the next episode's first
            assert (info["steps"][done] == 0).all()
            return
    pytest.fail("no episode ended")


def test_disabled_autoreset_needs_a_masked_reset():
    vec = IndoorNavVectorEnv(num_envs=2, autoreset_mode="Disabled")
    vec.reset(
        seed=0,
        options={
            "scenarios": [
                {"start": [59.0, 30.0], "goal": [5.0, 30.0], "heading": 0.0, "speed": 2.0},
                {"start": [30.0, 30.0], "goal": [5.0, 5.0], "heading": 0.0, "obstacles": []},
            ]
        },
    )
    _, _, te, _, _ = vec.step(np.zeros((2, 2)))
    assert te.tolist() == [True, False]
    with pytest.raises(RuntimeError, match="reset_mask"):
        vec.step(np.zeros((2, 2)))
    vec.reset(options={"reset_mask": np.array([True, False])})
    vec.step(np.zeros((2, 2)))


def test_env_registry_is_a_view_of_gymnasiums():
    names = navbench.envs.ENVS.names()
    assert {"navbench/IndoorNav-v0", "navbench/IndoorNavDynamic-v0"} <= set(names)
    assert all(gym.registry[n].vector_entry_point is not None for n in names)
    # navbench 0.1's short name still resolves
    env = navbench.envs.make("IndoorNav-v0", num_envs=3, n_obstacles=10)
    assert env.num_envs == 3 and env.config.n_obstacles == 10
    assert navbench.envs.resolve("IndoorNav-v0") == "navbench/IndoorNav-v0"
    with pytest.raises(
        KeyError, match=r"unknown environment 'Nope' .*known: .*navbench/IndoorNav-v0"
    ):
        navbench.envs.make("Nope")
    # an env without a vector entry point cannot be trained on, and says so
    with pytest.raises(KeyError, match=r"Pendulum-v1' \(has no vector entry point\)"):
        navbench.envs.resolve("Pendulum-v1")
    assert "CartPole-v1" not in names  # gymnasium's own worlds are not listed


def test_paused_robots_keep_their_state_until_reset():
    vec = IndoorNavVectorEnv(num_envs=4, autoreset_mode="SameStep", n_obstacles=50)
    obs, _ = vec.reset(seed=3)
    free = IndoorNavVectorEnv(num_envs=4, autoreset_mode="SameStep", n_obstacles=50)
    free.reset(seed=3)
    vec.pause([1, 2])
    position = vec.core.position.copy()
    rng = np.random.default_rng(1)
    for _ in range(30):
        action = rng.uniform(-1, 1, (4, 2))
        paused_obs, reward, te, tr, _ = vec.step(action)
        free_obs, free_reward, *_ = free.step(action)
        assert np.array_equal(paused_obs[[1, 2]], obs[[1, 2]])
        assert not reward[[1, 2]].any() and not (te | tr)[[1, 2]].any()
        # the robots still stepping do exactly what they would have done
        assert np.array_equal(paused_obs[[0, 3]], free_obs[[0, 3]])
        assert np.array_equal(reward[[0, 3]], free_reward[[0, 3]])
    assert np.array_equal(vec.core.position[[1, 2]], position[[1, 2]])
    vec.reset(options={"reset_mask": np.array([False, True, False, False])})
    vec.step(rng.uniform(-1, 1, (4, 2)))
    assert not np.array_equal(vec.core.position[1], position[1])  # a reset robot moves again
    assert np.array_equal(vec.core.position[2], position[2])


@pytest.mark.parametrize("mode", ["NextStep", "Disabled"])
def test_a_pause_holds_in_every_autoreset_mode(mode):
    vec = IndoorNavVectorEnv(num_envs=3, autoreset_mode=mode, n_obstacles=200)
    vec.reset(seed=5)
    rng = np.random.default_rng(2)
    others = np.array([False, True, True])

    def step():
        out = vec.step(rng.uniform(-1, 1, (3, 2)))
        finished = (out[2] | out[3]) & others
        if mode == "Disabled" and finished.any():  # the others go on; robot 0 is left alone
            vec.reset(options={"reset_mask": finished})
        return out

    for _ in range(300):  # drive until robot 0 finishes an episode
        _, _, te, tr, _ = step()
        if (te | tr)[0]:
            break
    else:
        pytest.fail("robot 0 never finished")
    vec.pause([0])
    steps = vec.core.steps[0]
    for _ in range(5):  # a finished, paused robot is neither stepped nor reset
        _, reward, te, tr, info = step()
        assert reward[0] == 0.0 and not (te | tr)[0]
        assert all(terms[0] == 0.0 for terms in info["reward_terms"].values())
    assert vec.core.steps[0] == steps
    vec.reset(options={"reset_mask": np.array([True, False, False])})
    vec.step(rng.uniform(-1, 1, (3, 2)))
    assert vec.core.steps[0] == 1  # reset: it runs again
