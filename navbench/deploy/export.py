"""A navbench policy as a stand-alone model: ONNX (for ONNX Runtime) or TorchScript, the
deterministic actor only (SAC's: its mean action), checked against the policy before it is
kept.

The model takes ``obs`` ``(batch, obs_dim)`` float32 and gives ``action`` ``(batch, 2)`` in
[-1, 1], any batch size. It carries its metadata (:func:`export_metadata`: the observation
layout and action limits, the world and its parameters, the algorithm, the source, navbench's
version), as ONNX ``metadata_props`` (``navbench.<key>``) or as TorchScript extra files
(``navbench/<key>``). Before the file is written, the exported model and the navbench policy
act on observations from real episodes of the policy's world (:func:`episode_observations`);
where they differ by more than :data:`TOLERANCE`, nothing is written.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from navbench.agents.policy import Policy
from navbench.atomic import atomic_write_bytes
from navbench.deploy.layout import observation_layout

#: ``navbench.env_params_note`` of an export whose policy file leaves parameters out (``{}``:
#: the keys filled in).
DEFAULTS_NOTE = (
    "the policy file does not name {}: env_params hold the world's defaults there, which the "
    "export was checked in and which are not necessarily the training's"
)
#: The formats :func:`export_policy` writes.
FORMATS = ("onnx", "torchscript")
#: The largest |difference| (per action component) allowed between export and policy.
TOLERANCE = 1e-5
#: How many observations the check compares on.
CHECKED_OBSERVATIONS = 10_000
#: The ONNX operator set the exports use (>= 17: LayerNormalization and the like, and what
#: current ONNX Runtime builds run).
OPSET = 18
#: First scenario seed of the check's episodes (disjoint from training, validation and
#: evaluation scenarios).
CHECK_SEED_BASE = 4_000_000_000


class ExportError(RuntimeError):
    """The export cannot be made or did not match the policy (one line)."""


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_policy` wrote: the file, its format, and the largest |difference|
    from the policy over ``checked`` observations."""

    path: Path
    format: str
    max_abs_diff: float
    checked: int


class ActorModule(torch.nn.Module):
    """A policy's actor as a torch module, computing exactly what :class:`Policy` does:
    the layers' ``addmm`` with the hidden activation between, a gaussian head's mean, then
    ``tanh`` or a clip to [-1, 1]."""

    def __init__(self, policy: Policy) -> None:
        super().__init__()
        arch = policy.architecture
        self.weights = torch.nn.ParameterList(
            torch.nn.Parameter(w.clone(), requires_grad=False) for w in policy.weights
        )
        self.relu = arch.activation == "relu"
        self.act_dim = policy.act_dim
        self.tanh_squash = arch.squash == "tanh"

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Actions ``(batch, act_dim)`` for observations ``(batch, obs_dim)``."""
        x = obs
        layers = len(self.weights) // 2
        for i in range(layers):
            x = torch.addmm(self.weights[2 * i + 1].reshape(1, -1), x, self.weights[2 * i])
            if i < layers - 1:
                x = torch.relu(x) if self.relu else torch.tanh(x)
        x = x[:, : self.act_dim]
        return torch.tanh(x) if self.tanh_squash else x.clamp(-1.0, 1.0)


#: The file suffixes that name a TorchScript export when no format is given.
TORCHSCRIPT_SUFFIXES = (".pt", ".pth")


def export_format(given: str | None, out: Path | None) -> str:
    """The format of an export to ``out``: ``given``, else TorchScript for a ``.pt`` / ``.pth``
    name and ONNX otherwise; ``ExportError`` for an unknown format or one the name contradicts
    (an ONNX file named ``.pt``)."""
    named = None if out is None else out.suffix.lower()
    given = None if given is None else given.lower()  # as the name's suffix: ONNX, onnx
    if given is None:
        return "torchscript" if named in TORCHSCRIPT_SUFFIXES else "onnx"
    if given not in FORMATS:
        raise ExportError(f"--format: expected one of {', '.join(FORMATS)}, got {given!r}")
    if (given == "onnx" and named in TORCHSCRIPT_SUFFIXES) or (
        given == "torchscript" and named == ".onnx"
    ):
        named_as = "a TorchScript" if given == "onnx" else "an ONNX"
        raise ExportError(
            f"--out: {out.name} names {named_as} file; with --format {given} name it "
            f"{out.stem}{'.onnx' if given == 'onnx' else '.pt'}, or leave --format out"
        )
    return given


def export_metadata(policy: Policy, source: str = "") -> dict[str, str]:
    """The metadata an export carries, as strings (JSON for structured values): the observation
    layout and action limits (``layout``), the world (``env``) and its parameters
    (``env_params``), the algorithm, the actor's architecture, the seed, the source (a run id
    or a file) and navbench's version. ``env_params`` holds every parameter of the world: a
    policy file that leaves some out (navbench 0.1's name none; a policy saved from Python
    may name a few) gets the world's defaults for them, the parameters its checks ran in, so
    that a robot's loop can check its room, with ``env_params_note`` naming those keys."""
    import navbench
    from navbench.envs.mapworld.occupancy import MapError

    try:
        env, params = policy_world(policy)
        layout = observation_layout(env, params)
        defaults = world_defaults(env)
        filled = [key for key in defaults if key not in params]
        params = {**defaults, **params}
    except MapError as error:  # its map moved: export has no option to give another
        where = str(error).split("; give a map YAML")[0]
        raise ExportError(
            f"POLICY: its world's map cannot be read ({where}); export builds that world to"
            " check the file on its observations: put the map back where its path leads"
            " (a relative one from the working folder or the training's), or export from a"
            " folder where it does"
        ) from None
    except (ValueError, KeyError, TypeError) as error:  # a world its metadata names wrongly
        reason = error.args[0] if isinstance(error, KeyError) and error.args else error
        raise ExportError(
            f"POLICY: the world its metadata names cannot be built: {reason}"
        ) from None
    if layout.obs_dim != policy.obs_dim or policy.act_dim != 2:
        raise ExportError(
            f"policy: an actor of {policy.obs_dim} inputs and {policy.act_dim} outputs does "
            f"not fit {env}'s {layout.obs_dim} observations and 2 actions"
        )
    return {
        "navbench_version": navbench.__version__,
        "algo": policy.algo,
        "architecture": json.dumps(policy.architecture.to_dict()),
        "seed": str(policy.metadata.get("seed", "")),
        "source": source,
        "env": env,
        "env_params": json.dumps(params, default=str),
        **({"env_params_note": DEFAULTS_NOTE.format(", ".join(filled))} if filled else {}),
        "layout": json.dumps(layout.describe()),
        "inputs": f"obs: float32 (batch, {policy.obs_dim})",
        "outputs": f"action: float32 (batch, {policy.act_dim}) in [-1, 1]",
    }


def world_defaults(env: str) -> dict[str, Any]:
    """Every parameter of navbench world ``env`` at its default (empty for another world, or
    one that takes no defaults alone)."""
    import dataclasses

    from navbench.envs.registration import world_config

    config_class = world_config(env)
    try:
        return {} if config_class is None else dataclasses.asdict(config_class())
    except (TypeError, ValueError):  # a required parameter (a map, say)
        return {}


def policy_world(policy: Policy) -> tuple[str, dict[str, Any]]:
    """The world a policy was trained in and its parameters (a policy file of navbench 0.1
    names no parameters: the world's defaults); a relative map entry that the working folder
    lacks is found in the folder the policy was trained in."""
    from navbench.envs.mapworld.launch_folder import LAUNCH_DIR_KEY, search_also
    from navbench.envs.registration import resolve
    from navbench.training.checkpoints import env_params_from_file

    search_also(policy.metadata.get(LAUNCH_DIR_KEY))
    env = resolve(str(policy.metadata.get("env") or "IndoorNav-v0"))
    return env, env_params_from_file(policy.metadata.get("env_params") or {})


def episode_observations(
    policy: Policy,
    count: int = CHECKED_OBSERVATIONS,
    robots: int = 100,
    seed_base: int = CHECK_SEED_BASE,
) -> NDArray[np.float32]:
    """``count`` observations ``(count, obs_dim)`` the policy meets driving its own world:
    ``robots`` robots on scenarios from ``seed_base`` on, each observation as the env gives
    it, step after step (finished robots restart on new scenarios). ``ExportError`` when its
    world draws no episodes (a map too small for them)."""
    from navbench.envs import make
    from navbench.envs.mapworld.occupancy import MapError

    env_name, params = policy_world(policy)
    env = make(env_name, num_envs=robots, **params)
    try:
        obs, _ = env.reset(seed=[seed_base + i for i in range(robots)])
        seen = [obs]
        while sum(len(o) for o in seen) < count:
            obs, *_ = env.step(policy(obs))
            seen.append(obs)
    except MapError as error:
        raise ExportError(f"POLICY: its world draws no episodes: {error}") from None
    finally:
        env.close()
    return np.concatenate(seen)[:count].astype(np.float32)


def export_policy(
    policy: Policy | str | Path,
    out: str | Path,
    fmt: str | None = None,
    source: str = "",
    observations: NDArray[np.float32] | None = None,
) -> ExportResult:
    """Export ``policy`` (a :class:`~navbench.agents.policy.Policy` or its file) to ``out`` as
    ``fmt`` (:data:`FORMATS`; None: by the name, as ``navbench export``'s ``--format``:
    :func:`export_format`) with its metadata, after checking the export against the policy on
    ``observations`` (default: :func:`episode_observations`); the file is written atomically,
    and not at all when the check fails (:class:`ExportError`, one line, as for a missing
    ``onnx`` package or a format the name contradicts)."""
    out = Path(out)
    fmt = export_format(fmt, out)
    if not isinstance(policy, Policy):
        from navbench.training.checkpoints import load_policy

        source = source or str(policy)
        try:
            policy = load_policy(policy)
        except (OSError, ValueError, KeyError) as error:  # as the command says it, in one line
            raise ExportError(f"POLICY: {source}: {error}") from None
    if fmt == "onnx":
        _onnx_packages()  # a missing package is told before any episode runs
    metadata = export_metadata(policy, source)
    obs = episode_observations(policy) if observations is None else observations
    module = ActorModule(policy).eval()
    with _quiet_exporter():
        if fmt == "onnx":
            data = _onnx_bytes(module, policy.obs_dim, metadata)
            actions = _run_onnx(data, obs)
        else:
            data = _torchscript_bytes(module, policy.obs_dim, metadata)
            loaded = torch.jit.load(io.BytesIO(data))
            actions = loaded(torch.as_tensor(obs)).detach().numpy()
    diff = float(np.max(np.abs(actions - policy(obs))))
    if not diff <= TOLERANCE:
        raise ExportError(
            f"{out}: the {fmt} export differs from the policy by up to {diff:.2e} "
            f"(allowed {TOLERANCE:g}) on {len(obs)} observations; not written"
        )
    atomic_write_bytes(out, data)
    return ExportResult(out, fmt, diff, len(obs))


@contextlib.contextmanager
def _quiet_exporter() -> Iterator[None]:
    """Keep torch's exporter from printing progress, absent-torchvision notices and its own
    deprecation warnings (TorchScript is deprecated in torch, and still what robots load)."""
    logger = logging.getLogger("torch.onnx")
    level = logger.level
    logger.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
            warnings.simplefilter("ignore", category=FutureWarning)
            warnings.simplefilter("ignore", category=DeprecationWarning)
            yield
    finally:
        logger.setLevel(level)


def _onnx_packages() -> None:
    """:class:`ExportError` naming the first of onnx, onnxscript (torch's exporter needs it)
    and onnxruntime (the check runs it) that is not installed."""
    import importlib

    for name in ("onnx", "onnxscript", "onnxruntime"):
        try:
            importlib.import_module(name)
        except ImportError:
            raise ExportError(
                f"--format onnx: the {name} package is not installed; "
                "pip install 'navbench[deploy]'"
            ) from None


def _onnx_bytes(module: ActorModule, obs_dim: int, metadata: dict[str, str]) -> bytes:
    import onnx

    example = torch.zeros(2, obs_dim)
    batch = torch.export.Dim("batch")
    program = torch.onnx.export(
        module,
        (example,),
        input_names=["obs"],
        output_names=["action"],
        dynamic_shapes={"obs": {0: batch}},
        opset_version=OPSET,
        dynamo=True,
    )
    model = program.model_proto
    for key, value in metadata.items():
        model.metadata_props.add(key=f"navbench.{key}", value=value)
    onnx.checker.check_model(model)
    return bytes(model.SerializeToString())


def _run_onnx(data: bytes, obs: NDArray[np.float32]) -> NDArray[np.float32]:
    import onnxruntime

    session = onnxruntime.InferenceSession(data, providers=["CPUExecutionProvider"])
    return np.asarray(session.run(["action"], {"obs": obs})[0])


def _torchscript_bytes(module: ActorModule, obs_dim: int, metadata: dict[str, str]) -> bytes:
    traced = torch.jit.trace(module, torch.zeros(2, obs_dim))
    buffer = io.BytesIO()
    extra = {f"navbench/{key}": value for key, value in metadata.items()}
    torch.jit.save(traced, buffer, _extra_files=extra)
    return buffer.getvalue()


def target_policy(
    target: str, seed: int | None, tracking_uri: str | None, out: Path
) -> tuple[Policy, str]:
    """The navbench policy ``target`` names (a policy file, a trainer checkpoint, a training
    run id, ``latest`` or ``latest:<run name>``; of its ``seed``, default its first) and what
    to record as its source; :class:`ExportError` (one line) for anything else."""
    from navbench.evaluation.targets import resolve_target
    from navbench.tracking import TrackingError

    try:
        resolved = resolve_target(target, tracking_uri, out)
    except (TrackingError, ValueError, OSError) as error:  # evaluate's name for the argument
        message = str(error)
        if message.startswith("TARGET: "):
            message = "POLICY: " + message.removeprefix("TARGET: ")
        raise ExportError(message) from None
    policies = [a for a in resolved.agents if isinstance(a.controller, Policy)]
    if resolved.kind == "external" or not policies:
        raise ExportError(
            f"POLICY: {target} is not a navbench policy (an outside agent exports with its "
            "own tools)"
        )
    seeds = [a.seed for a in policies]
    chosen = policies[0] if seed is None else next((a for a in policies if a.seed == seed), None)
    if chosen is None:
        raise ExportError(f"--seed: {target} has seeds {seeds}, not {seed}")
    source = resolved.parent_run_id or str(Path(target).resolve())
    return chosen.controller, f"{source} (seed {chosen.seed})"
