"""Replay buffers of K agents in one set of tensors, with DL-DDPG's perturbing insert.

Agent ``k``'s buffer is row ``k`` of every tensor. All agents store the same number of
transitions per step, so they share the write position. Agent ``k`` draws its perturbation
noise and its minibatch indices from its own generator.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import Tensor

from navbench.agents.common.acting import random_indices
from navbench.agents.common.call_chain import packed
from navbench.agents.common.replay_noise import ReplayNoise
from navbench.compiled import AVAILABLE, _jit, floats_at
from navbench.profiling import phase


class PopulationReplay:
    """Circular replay of ``capacity`` transitions per agent.

    Args:
        agents: K.
        capacity: transitions kept per agent (oldest overwritten first).
        obs_dim, act_dim: sizes of s and a.
        generators: one per agent (perturbation noise, then minibatch indices).
        perturb_std: per agent, the std of the Gaussian noise added to s and s' *when a
            transition is stored* (DL-DDPG); 0 stores transitions unchanged (DDPG, TD3). Actions,
            rewards and done flags are always stored untouched.
        device: where the transitions live (the generators stay on the CPU).
        perturb: per agent, its :class:`~navbench.agents.common.replay_noise.ReplayNoise`
            (what it perturbs and whether it clips); default: every component, unclipped, at
            ``perturb_std`` (which ``perturb``, when given, replaces).
    """

    def __init__(
        self,
        agents: int,
        capacity: int,
        obs_dim: int,
        act_dim: int,
        generators: Sequence[torch.Generator],
        perturb_std: Sequence[float],
        device: torch.device | str | None = None,
        perturb: Sequence[ReplayNoise] | None = None,
    ) -> None:
        self.agents = agents
        self.device = torch.device(device or "cpu")
        self.capacity = capacity
        self.generators = list(generators)
        self.perturb = list(perturb or [ReplayNoise(float(std)) for std in perturb_std])
        self.obs = torch.zeros(agents, capacity, obs_dim, device=self.device)
        self.next_obs = torch.zeros(agents, capacity, obs_dim, device=self.device)
        self.action = torch.zeros(agents, capacity, act_dim, device=self.device)
        self.reward = torch.zeros(agents, capacity, device=self.device)
        self.done = torch.zeros(agents, capacity, device=self.device)
        self.position = 0
        self.size = 0
        self._rows = torch.arange(agents, device=self.device)[:, None]
        self._on_cpu = self.device.type == "cpu"
        #: whether minibatches come from the compiled gather, and steps go in by the compiled
        #: scatter (float32 buffers on the CPU)
        self._gather_compiled = self._on_cpu and AVAILABLE and self.obs.dtype == torch.float32
        self._arrays: tuple[np.ndarray, ...] | None = None

    def add(
        self, obs: Tensor, action: Tensor, reward: Tensor, next_obs: Tensor, done: Tensor
    ) -> None:
        """Store M transitions per agent: ``obs`` and ``next_obs`` ``(K, M, obs_dim)``,
        ``action`` ``(K, M, act_dim)``, ``reward`` and ``done`` (terminated, not truncated)
        ``(K, M)``."""
        m = obs.shape[1]
        if m > self.capacity:
            raise ValueError(
                f"buffer_size: {self.capacity} is smaller than one step's {m} transitions"
            )
        if any(noise.std > 0.0 for noise in self.perturb):
            obs, next_obs = obs.clone(), next_obs.clone()
            for k, noise in enumerate(self.perturb):
                if noise.std > 0.0:
                    noise.apply(obs[k], self.generators[k])
                    noise.apply(next_obs[k], self.generators[k])
        fields = (obs, action, reward, next_obs, done)
        if self._gather_compiled and all(map(_packed_rows, fields, self._fields(), (m,) * 5)):
            addresses = tuple(f.data_ptr() for f in fields)
            _scatter(self._views(), addresses, m, self.position, self.capacity)
        else:
            end = self.position + m
            slots: slice | Tensor = (
                slice(self.position, end)
                if end <= self.capacity
                else torch.arange(self.position, end, device=self.device) % self.capacity
            )
            for buffer, values in zip(self._fields(), fields, strict=True):
                buffer[:, slots] = values
        self.position = (self.position + m) % self.capacity
        self.size = min(self.size + m, self.capacity)

    @classmethod
    def for_agents(
        cls,
        configs: Sequence[Any],
        seeds: Sequence[int],
        obs_dim: int,
        act_dim: int,
        device: torch.device | str | None = None,
    ) -> PopulationReplay:
        """The replay of a population: capacity ``buffer_size`` (shared), each agent's replay
        noise (``replay_noise_std``, its target and clipping) and its own REPLAY stream, on
        ``device``; ``ValueError`` naming ``replay_noise_target`` when it does not fit
        ``obs_dim``."""
        from navbench.agents.common.seeding import REPLAY, agent_streams

        noise = [ReplayNoise.of(c, obs_dim) for c in configs]
        streams = agent_streams(seeds, REPLAY)
        capacity = configs[0].buffer_size
        stds = [n.std for n in noise]
        return cls(len(configs), capacity, obs_dim, act_dim, streams, stds, device, noise)

    @property
    def perturb_std(self) -> list[float]:
        """Each agent's replay-noise std (observation units; 0: stored unchanged)."""
        return [noise.std for noise in self.perturb]

    def ready(self, learning_starts: int) -> bool:
        """Whether at least ``learning_starts`` (and at least one) transitions are stored."""
        return self.size >= max(learning_starts, 1)

    def sample(self, batch_size: int) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """``batch_size`` transitions per agent, uniformly with replacement from its own buffer:
        ``(obs, action, reward, next_obs, done)`` with shapes ``(K, B, ...)``."""
        if self.size == 0:
            raise RuntimeError("sample: the replay buffer is empty")
        index = random_indices(self.generators, self.size, batch_size)
        if self._gather_compiled and index.shape[0] == self.agents:
            return self._gathered(index)
        if not self._on_cpu:
            index = index.to(self.device)
        flat = (self._rows * self.capacity + index).view(-1)  # rows of the (K * capacity) view

        def gather(field: Tensor) -> Tensor:
            """The sampled rows of one field, ``(K, B, ...)``."""
            picked = field.view(self.agents * self.capacity, -1).index_select(0, flat)
            return picked.view(self.agents, batch_size, *field.shape[2:])

        return (
            gather(self.obs),
            gather(self.action),
            gather(self.reward),
            gather(self.next_obs),
            gather(self.done),
        )

    def _gathered(self, index: Tensor) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """The rows ``index`` ``(K, B)`` of every agent's buffer, in one compiled pass (a copy:
        ``index_select``'s numbers) into fresh tensors, as :meth:`sample` returns them."""
        agents, batch = self.agents, index.shape[1]
        fields = self._fields()
        picked = tuple(torch.empty((agents, batch, *f.shape[2:]), dtype=f.dtype) for f in fields)
        addresses = tuple(p.data_ptr() for p in picked)
        _gather(index.numpy(), self.capacity, self._views(), addresses)
        return picked  # type: ignore[return-value]

    def _fields(self) -> tuple[Tensor, Tensor, Tensor, Tensor, Tensor]:
        """The buffers in a transition's order: ``(obs, action, reward, next_obs, done)``."""
        return self.obs, self.action, self.reward, self.next_obs, self.done

    def _views(self) -> tuple[np.ndarray, ...]:
        """Numpy views of the buffers, one row per slot ``(K * capacity, width)``, as the
        compiled gather and scatter index them (made again for a copy)."""
        if self._arrays is None:
            rows = self.agents * self.capacity
            self._arrays = tuple(f.view(rows, -1).numpy() for f in self._fields())
        return self._arrays

    def __getstate__(self) -> dict[str, object]:
        """The state for ``copy`` and ``pickle``, without the numpy views of the buffers (a
        copy's would be arrays of their own)."""
        return {**self.__dict__, "_arrays": None}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self.__dict__.setdefault("_arrays", None)  # buffers pickled before the gather existed
        self.__dict__.setdefault("_gather_compiled", False)

    def state_dict(self) -> dict[str, object]:
        """Contents and write position (tensors and ints)."""
        n = self.size
        return {
            "position": self.position,
            "size": n,
            "obs": self.obs[:, :n].clone(),
            "next_obs": self.next_obs[:, :n].clone(),
            "action": self.action[:, :n].clone(),
            "reward": self.reward[:, :n].clone(),
            "done": self.done[:, :n].clone(),
        }

    def load_state_dict(self, state: dict[str, object]) -> None:
        """Restore what :meth:`state_dict` returned."""
        n = int(state["size"])  # type: ignore[call-overload]
        self.position, self.size = int(state["position"]), n  # type: ignore[call-overload]
        for name in ("obs", "next_obs", "action", "reward", "done"):
            getattr(self, name)[:, :n] = state[name]


def replay_updates(
    replay: PopulationReplay, config: Any, update: Callable[[Any], Mapping[str, Tensor]]
) -> Mapping[str, Tensor] | None:
    """``config.updates_per_step`` calls of ``update`` on fresh minibatches of
    ``config.batch_size``, once learning has started (``config.learning_starts``); returns the
    last call's diagnostics (None before learning starts)."""
    if not replay.ready(config.learning_starts):
        return None
    stats = None
    for _ in range(config.updates_per_step):
        with phase("sampling"):
            batch = replay.sample(config.batch_size)
        stats = update(batch)
    return stats


def _packed_rows(values: Tensor, buffer: Tensor, count: int) -> bool:
    """Whether ``values`` are ``count`` packed float32 rows per agent for ``buffer`` (the
    compiled scatter reads them by address)."""
    return packed(values) and values.shape == (buffer.shape[0], count, *buffer.shape[2:])


@_jit
def _scatter(targets, sources, count, position, capacity):  # type: ignore[no-untyped-def]
    """For each field ``f``, agent ``k``'s ``count`` packed float32 rows at address
    ``sources[f]`` into slots ``position, position + 1, ...`` (modulo ``capacity``) of its
    rows of ``targets[f]`` (``(K * capacity, width)``): the slice assignment's copy."""
    for field in range(len(targets)):
        target, source = targets[field], floats_at(sources[field])
        rows, width = target.shape
        for k in range(rows // capacity):
            for i in range(count):
                row, at = k * capacity + (position + i) % capacity, (k * count + i) * width
                for j in range(width):
                    target[row, j] = source[at + j]


@_jit
def _gather(index, capacity, sources, out):  # type: ignore[no-untyped-def]
    """For each field ``f`` (2-D float32 arrays, one row per transition), rows
    ``k * capacity + index[k, i]`` of ``sources[f]`` into the packed float32 rows at address
    ``out[f]`` (agent-major: row ``k * B + i``)."""
    agents, batch = index.shape
    for field in range(len(sources)):
        source, target = sources[field], floats_at(out[field])
        width = source.shape[1]
        for k in range(agents):
            for i in range(batch):
                row, at = k * capacity + index[k, i], (k * batch + i) * width
                for j in range(width):
                    target[at + j] = source[row, j]
