"""The values an evaluation's conditions may take, checked where a spec, a sweep file or an
option gives them: a fault mode, fault probabilities in [0, 1] (above 0 only with a fault to
apply), sensor-noise standard deviations >= 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

#: The fault modes (``env.action_fault``, ``eval.fault``, ``--fault``).
FAULTS = ("none", "delay", "runaway")


def check_condition_values(
    fault: str, probs: Sequence[float], noises: Sequence[float], names: Mapping[str, str]
) -> None:
    """``ValueError`` (one line, the input named as ``names`` calls ``fault``,
    ``fault_probs`` and ``sensor_noise``) unless the values make conditions."""
    if fault not in FAULTS:
        raise ValueError(f"{names['fault']}: must be none, delay or runaway, got {fault!r}")
    if any(not 0 <= p <= 1 for p in probs):
        raise ValueError(
            f"{names['fault_probs']}: probabilities must be in [0, 1], got {_listed(probs)}"
        )
    if any(p > 0 for p in probs) and fault == "none":
        raise ValueError(
            f"{names['fault_probs']}: set {names['fault']} to delay or runaway with it"
        )
    if any(s < 0 for s in noises):
        raise ValueError(f"{names['sensor_noise']}: must be >= 0, got {_listed(noises)}")


def _listed(values: Sequence[float]) -> str:
    return ",".join(f"{v:g}" for v in values)
