"""An update's diagnostics, each computed when it is first read.

A TD3 update's critic loss, ``sum_j mean_batch (Q_j - y)^2`` per agent, is three small tensor
operations (about 6 us at K = 1 on an AMD EPYC Zen 5, 1 % of a step) that a training loop which
never reads it (navbench's trainer does not) need not pay. :class:`Diagnostics` holds it as a
function of the update's own tensors and runs it on first access: the same operations on the
same tensors, so the numbers are those an eager computation gives.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping

from torch import Tensor


class Diagnostics(Mapping[str, Tensor]):
    """Per-agent diagnostics ``(K,)`` by name: tensors, or functions of no arguments that make
    them (called once, on first access)."""

    def __init__(self, **entries: Tensor | Callable[[], Tensor]) -> None:
        self._entries = dict(entries)

    def __setitem__(self, name: str, value: Tensor | Callable[[], Tensor]) -> None:
        self._entries[name] = value

    def __getitem__(self, name: str) -> Tensor:
        value = self._entries[name]
        if not isinstance(value, Tensor):
            value = self._entries[name] = value()
        return value

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Diagnostics({dict(self)!r})"
