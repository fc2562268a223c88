"""torch's thread count: the choice made by timing the loop, and that it changes no number."""

import pytest
import torch

from navbench.agents import ALGOS
from navbench.training.threads import (
    ThreadChoice,
    candidate_counts,
    configure_torch_threads,
    fastest,
)
from navbench.training.trainer import PopulationTrainer

ENV = {
    "arena_size": (24.0, 24.0),
    "n_obstacles": (0, 12),
    "min_start_goal_distance": 10.0,
    "max_steps": 40,
}
#: the paper's layer widths and the end-to-end run's batch: products big enough to be split
PAPER_SIZED = {"hidden": (128, 128), "learning_starts": 128, "batch_size": 128}


class FakeMachine:
    """A clock and a thread setting: a step costs ``cost[threads]`` seconds of the clock."""

    def __init__(self, cost):
        self.cost, self.now, self.threads, self.history = dict(cost), 0.0, 1, []

    def set_threads(self, n):
        self.threads = n
        self.history.append(n)

    def clock(self):
        return self.now

    def step(self):
        self.now += self.cost[self.threads]
        return self.threads


def _choice(machine, **kwargs):
    return ThreadChoice(set_threads=machine.set_threads, clock=machine.clock, **kwargs)


def test_a_trial_alternates_blocks_and_keeps_the_faster_count():
    machine = FakeMachine({1: 2.0, 2: 1.0})
    choice = _choice(machine, counts=(1, 2), block=4, rounds=3, recheck=100)
    ran = [choice.timed(machine.step) for _ in range(24)]
    assert ran == [1] * 4 + [2] * 8 + [1] * 8 + [2] * 4  # 1 2 | 2 1 | 1 2: no count goes first
    assert choice.settled and choice.chosen == 2 and machine.threads == 2
    assert choice.trials == [{1: 2.0, 2: 1.0}]


def test_more_threads_must_beat_fewer_by_the_margin():
    machine = FakeMachine({1: 1.0, 2: 0.99})  # 1 % faster on two threads: noise, keep one
    choice = _choice(machine, counts=(1, 2), block=2, rounds=1, margin=0.03)
    for _ in range(4):
        choice.timed(machine.step)
    assert choice.chosen == 1 and machine.threads == 1
    assert fastest({1: 1.0, 2: 0.9, 4: 0.89}, 0.03) == 2
    assert fastest({1: 1.0, 2: 0.9, 4: 0.8}, 0.03) == 4


def test_steps_that_do_not_learn_take_no_part():
    machine = FakeMachine({1: 1.0, 2: 5.0})
    choice = _choice(machine, counts=(1, 2), block=2, rounds=1)
    for _ in range(10):
        choice.timed(machine.step, counts=False)
    assert choice.chosen is None and machine.history == []  # warm-up steps: nothing set
    for _ in range(4):
        choice.timed(machine.step)
    assert choice.chosen == 1


def test_the_choice_is_checked_again_when_the_machine_changes():
    machine = FakeMachine({1: 1.0, 2: 2.0})
    choice = _choice(machine, counts=(1, 2), block=2, rounds=1, recheck=10)
    for _ in range(4 + 10):
        choice.timed(machine.step)
    assert choice.chosen == 1 and choice.settled
    machine.cost = {1: 3.0, 2: 1.0}  # the host gave the second core back
    for _ in range(4):
        choice.timed(machine.step)
    assert choice.chosen == 2 and len(choice.trials) == 2


def test_retired_agents_bring_a_new_trial_at_the_next_learning_step():
    machine = FakeMachine({1: 1.0, 2: 2.0})
    choice = _choice(machine, counts=(1, 2), block=2, rounds=1, recheck=1_000)
    for _ in range(4):
        choice.timed(machine.step)
    choice.again()
    machine.cost = {1: 3.0, 2: 1.0}
    for _ in range(4):
        choice.timed(machine.step)
    assert choice.chosen == 2 and len(choice.trials) == 2


def test_a_lone_candidate_is_chosen_at_once():
    machine = FakeMachine({1: 1.0})
    choice = _choice(machine, counts=(1,))
    assert choice.settled and choice.chosen == 1 and machine.history == [1]
    choice.timed(machine.step)
    assert choice.trials == [] and machine.history == [1]


def test_candidates_and_bad_settings():
    assert candidate_counts(1) == (1,)
    assert candidate_counts(2) == (1, 2)
    assert candidate_counts(16) == (1, 8, 16)
    with pytest.raises(ValueError, match="need counts >= 1, block >= 1"):
        ThreadChoice(counts=(0, 2))
    with pytest.raises(ValueError, match="counts \\(\\)"):
        ThreadChoice(counts=())
    with pytest.raises(ValueError, match="block 0"):
        ThreadChoice(block=0)
    with pytest.raises(ValueError, match=r"margin 1\.5: need 0 <= margin < 1"):
        ThreadChoice(margin=1.5)


def test_the_run_logs_the_count_chosen_not_the_counts_tried():
    from types import SimpleNamespace

    from navbench.training.tracked_loop import TrackedLoop

    logged = []
    choice = ThreadChoice(counts=(1, 3), set_threads=lambda n: None)
    loop = SimpleNamespace(
        trainer=SimpleNamespace(thread_choice=choice),
        buffer=SimpleNamespace(add=lambda run, rows: logged.extend(rows)),
        parent="parent",
        threads_logged=None,
    )
    before = float(torch.get_num_threads())  # the count set before the first trial
    TrackedLoop._log_threads(loop, 10)
    choice._plan = [3, 1]  # a trial under way: the counts it tries are not logged
    TrackedLoop._log_threads(loop, 20)
    choice._plan, choice.chosen, choice.trials = [], 3, [{1: 2.0, 3: 1.0}]
    TrackedLoop._log_threads(loop, 30)
    TrackedLoop._log_threads(loop, 40)  # nothing new: not logged again
    choice.trials.append({1: 2.0, 3: 1.5})  # a recheck kept the count: logged, to show it ran
    TrackedLoop._log_threads(loop, 50)
    expected = [(before, 10), (3.0, 30), (3.0, 50)]
    assert logged == [("torch_threads", value, step) for value, step in expected]


def _state(trainer):
    state = trainer.population.state_dict()
    return [t for v in state.values() for t in (v if isinstance(v, list) else [v])]


def _trained(algo, threads, choice=None, steps=200):
    configure_torch_threads(2, threads)  # numba's pool first: its start resets OpenMP's count
    cfg = ALGOS.get(algo).make_config(**PAPER_SIZED)
    trainer = PopulationTrainer([cfg] * 2, [5, 6], ENV, robots_per_agent=2, algo=algo)
    trainer.thread_choice = choice
    trainer.run(episodes=10_000, should_stop=lambda: trainer.progress.vector_steps >= steps)
    if choice is None:
        assert torch.get_num_threads() == threads  # it learnt on the threads it was given
    return trainer


@pytest.mark.parametrize("algo", ["td3", "sac", "dl-ddpg"])
def test_one_thread_and_two_learn_the_same_numbers(algo):
    before = torch.get_num_threads()
    try:
        one, two = _trained(algo, 1), _trained(algo, 2)
        choosing = _trained(algo, 1, ThreadChoice(counts=(1, 2), block=5, rounds=2, recheck=20))
    finally:
        torch.set_num_threads(before)
    assert one.population.updates == two.population.updates > 100
    assert len(choosing.thread_choice.trials) >= 2  # it switched back and forth while learning
    for a, b, c in zip(_state(one), _state(two), _state(choosing), strict=True):
        if isinstance(a, torch.Tensor):
            assert torch.equal(a, b) and torch.equal(a, c)


def test_a_run_chooses_its_threads_unless_its_spec_names_them():
    from navbench.spec.loading import build_spec
    from navbench.training.run import new_trainer

    base = {"env": ENV, "algo": {"name": "td3", "hidden": [16, 16]}, "train": {"seeds": [0]}}
    assert isinstance(new_trainer(build_spec(base)).thread_choice, ThreadChoice)
    fixed = {**base, "train": {"seeds": [0], "threads": 1}}
    assert new_trainer(build_spec(fixed)).thread_choice is None
