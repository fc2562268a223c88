"""Write held-out scenarios of navbench's lattice room as JSON, for examples/deploy/drive.py
(this one needs navbench; drive.py does not).

    python examples/deploy/scenario.py --seed 1000000000 --out scenario.json
    python examples/deploy/scenario.py --seed 1000000000 --obstacles 150 --out scenario.json
    python examples/deploy/scenario.py --policy runs/checkpoints/RUN/policies/td3_seed0.pt

Scenario seed 1 000 000 000 + i is the i-th held-out scenario of ``navbench evaluate``.
``--policy`` takes the room the policy was trained in (its size, time limit, robot; the
obstacle count its training drew, or its low end for a range, unless ``--obstacles`` says).
"""

from __future__ import annotations

import argparse
import json
import sys

from navbench.atomic import atomic_write_text, check_writable_file
from navbench.deploy.scenario import scenario_of


def world_of(policy_file: str | None, obstacles: int | None) -> tuple[str, dict]:
    """The world and its parameters: the policy's (``policy_file``: a navbench policy; its
    training's faults and noise left out) or the default room, with ``obstacles`` cylinders
    where given."""
    env, params = "navbench/IndoorNav-v0", {}
    if policy_file is not None:
        from pathlib import Path

        from navbench import load_policy

        if not Path(policy_file).is_file():
            raise ValueError(f"--policy: no file {policy_file}")
        from navbench.deploy.export import policy_world

        env, params = policy_world(load_policy(policy_file))
        params = {k: v for k, v in params.items() if k not in ("action_fault", "sensor_noise_std")}
        count = params.get("n_obstacles", 150)
        params["n_obstacles"] = count if isinstance(count, int) else int(count[0])
    if obstacles is not None or policy_file is None:
        params["n_obstacles"] = 150 if obstacles is None else obstacles
    return env, params


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1_000_000_000, help="scenario seed")
    parser.add_argument(
        "--obstacles", type=int,
        help="cylinders in the room (default 150; with --policy its training's count, the low "
        "end of a range)",
    )  # fmt: skip
    parser.add_argument("--policy", help="a navbench policy file: the room it was trained in")
    parser.add_argument("--out", default="scenario.json", help="the JSON file to write")
    args = parser.parse_args(argv)
    try:
        check_writable_file(args.out, "--out")
        env, params = world_of(args.policy, args.obstacles)
        scenario = scenario_of(args.seed, params, env)
    except (OSError, ValueError) as error:  # a field of the room, a policy file, --out
        print(f"error: {error}", file=sys.stderr)
        return 2
    atomic_write_text(args.out, json.dumps(scenario, indent=1))
    print(f"scenario {args.seed}: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
