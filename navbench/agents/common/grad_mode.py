"""``without_grad``: ``torch.no_grad()`` as a decorator that costs nothing where gradients are
already off.

``@torch.no_grad()`` builds and enters a context object on every call (a few microseconds);
an update that calls a dozen decorated helpers inside its own ``no_grad`` block pays it a dozen
times per step for nothing. Gradients are still off inside every decorated function, as with
``torch.no_grad()``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

import torch

P = ParamSpec("P")
R = TypeVar("R")


def without_grad(function: Callable[P, R]) -> Callable[P, R]:
    """``function`` run with gradients off: called as it is where they already are, inside
    ``torch.no_grad()`` where they are not."""

    @functools.wraps(function)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        if not torch.is_grad_enabled():
            return function(*args, **kwargs)
        with torch.no_grad():
            return function(*args, **kwargs)

    return wrapper
