"""How a key nobody knows is told: the nearest known key (a likely typo) and the known keys,
in the one wording every spec section, algorithm and world uses; a name nobody knows (a run's,
an experiment's) gets the nearest known one alike."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

#: Where the spec's fields are described, named after every unknown spec key.
SCHEMA_HINT = "navbench spec schema --fields"


def unknown_key(key: str, known: Iterable[str], owner: str, see: str | None = SCHEMA_HINT) -> str:
    """The message for ``key``, which ``owner`` (a section, an algorithm, a world) does not
    have: ``unknown key for OWNER; did you mean KEY? (its keys: ...; see ...)``, the "did you
    mean" only when a known key is close."""
    keys = list(known)
    meant = did_you_mean(key, keys)
    where = f"; see {see}" if see else ""
    return f"unknown key for {owner}{meant} (its keys: {', '.join(keys)}{where})"


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """``"; did you mean NEAREST?"`` for the known name nearest ``name`` (a likely typo: a key,
    a run's or an experiment's name), or "" where none is close."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f"; did you mean {close[0]}?" if close else ""
