"""Write held-out scenarios of navbench's lattice room as JSON, for examples/deploy/drive.py
(this one needs navbench; drive.py does not).

    python examples/deploy/scenario.py --seed 1000000000 --out scenario.json
    python examples/deploy/scenario.py --seed 1000000000 --obstacles 150 --out scenario.json

Scenario seed 1 000 000 000 + i is the i-th held-out scenario of ``navbench evaluate``.
"""

from __future__ import annotations

import argparse
import json

from navbench.atomic import atomic_write_text
from navbench.deploy.scenario import scenario_of


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1_000_000_000, help="scenario seed")
    parser.add_argument("--obstacles", type=int, default=150, help="cylinders in the room")
    parser.add_argument("--out", default="scenario.json", help="the JSON file to write")
    args = parser.parse_args(argv)
    scenario = scenario_of(args.seed, {"n_obstacles": args.obstacles})
    atomic_write_text(args.out, json.dumps(scenario, indent=1))
    print(f"scenario {args.seed}: {args.out}")


if __name__ == "__main__":
    main()
