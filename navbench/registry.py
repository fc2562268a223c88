"""One small registry, used for environments and algorithms, open to plugins.

A plugin package adds an entry without touching navbench by declaring an entry point in the
registry's group (``navbench.envs`` or ``navbench.algos``): the entry point's object is
registered under the entry point's name, described by its ``description`` attribute (an
algorithm's :class:`~navbench.agents.registry.AlgoSpec`) or else the first line of its
docstring. Entry points are loaded lazily, the first time a name is looked up or listed.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Generic, TypeVar

T = TypeVar("T")


@dataclass(frozen=True)
class Entry(Generic[T]):
    """A registered object with its name and a one-line description."""

    name: str
    value: T
    description: str = ""


class Registry(Generic[T]):
    """Named objects of one kind (``kind`` is used in error messages, e.g. ``"env"``)."""

    def __init__(
        self, kind: str, group: str, accepts: Callable[[object], bool] | None = None
    ) -> None:
        self.kind = kind
        self.group = group
        self.accepts = accepts  # plugins whose object fails this are skipped with a warning
        self._entries: dict[str, Entry[T]] = {}
        self._plugins_loaded = False

    def register(self, name: str, value: T, description: str = "", *, replace: bool = False) -> T:
        """Register ``value`` under ``name``; returns ``value``. Re-registering a name raises
        ``ValueError`` unless ``replace=True``."""
        if not name or not isinstance(name, str):
            raise ValueError(f"{self.kind} name: must be a non-empty string, got {name!r}")
        if name in self._entries and not replace:
            raise ValueError(f"{self.kind} {name!r} is already registered")
        self._entries[name] = Entry(name, value, description)
        return value

    def get(self, name: str) -> T:
        """The object registered as ``name``; ``KeyError`` listing the known names otherwise."""
        return self.entry(name).value

    def entry(self, name: str) -> Entry[T]:
        """The :class:`Entry` registered as ``name``; a ``module:attr`` name imports the
        module first (as gymnasium's ``module:id``; see :meth:`_import`)."""
        self._load_plugins()
        if name not in self._entries and ":" in name:
            self._import(name)
        try:
            return self._entries[name]
        except KeyError:
            known = ", ".join(sorted(self._entries)) or "none"
            raise KeyError(f"unknown {self.kind} {name!r}; known: {known}") from None

    def __contains__(self, name: object) -> bool:
        try:
            self.entry(str(name))
        except KeyError:
            return False
        return True

    def _import(self, name: str) -> None:
        """Register ``module:attr``: import the module, then take what it registered as
        ``attr``, or else its attribute ``attr`` (an object of this registry's kind), under
        the whole name, so a spec that names it loads again in a fresh process."""
        module, _, attr = name.rpartition(":")
        try:
            imported = importlib.import_module(module)
        except ImportError as error:
            message = f"unknown {self.kind} {name!r}: cannot import {module} ({error})"
            raise KeyError(message) from None
        if attr in self._entries:
            found = self._entries[attr]
            self._entries[name] = Entry(name, found.value, found.description)
            return
        value = getattr(imported, attr, None)
        if value is None or (self.accepts is not None and not self.accepts(value)):
            raise KeyError(f"unknown {self.kind} {name!r}: {module} has no {self.kind} {attr!r}")
        self.register(name, value, _describe(value, name))

    def __iter__(self) -> Iterator[Entry[T]]:
        self._load_plugins()
        return iter(sorted(self._entries.values(), key=lambda e: e.name))

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return [e.name for e in self]

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True
        for point in entry_points(group=self.group):
            if point.name in self._entries:  # refused: a plugin never replaces what is there
                warnings.warn(
                    f"skipping {self.kind} plugin {point.name!r} ({point.value}): the name is "
                    f"taken (by navbench or an earlier plugin); register it under another name",
                    stacklevel=2,
                )
                continue
            try:
                value = point.load()
                if self.accepts is not None and not self.accepts(value):
                    raise TypeError(f"{type(value).__name__} is not a navbench {self.kind}")
            except Exception as error:  # a broken plugin must not break navbench
                warnings.warn(
                    f"skipping {self.kind} plugin {point.name!r} ({point.value}): {error}",
                    stacklevel=2,
                )
                continue
            self.register(point.name, value, _describe(value, point.value))


def _describe(value: object, where: str) -> str:
    """A plugin's one-line description: its own ``description``, else its docstring's first
    line (a class's docstring only if the object is that class), else where it came from."""
    own = getattr(value, "description", None)
    if isinstance(own, str) and own.strip():
        return own.strip().splitlines()[0]
    doc = (value.__doc__ or "") if isinstance(value, type) or callable(value) else ""
    lines = doc.strip().splitlines()
    return lines[0] if lines else f"plugin {where}"
