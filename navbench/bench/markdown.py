"""The speed tables of docs/background/speed.md, rendered from benchmark results
(``navbench bench readme``).

The tables live in docs/background/speed.md between :data:`START` and :data:`END`;
``navbench bench readme --write docs/background/speed.md`` re-measures both benchmarks and
replaces what is between the markers, so the published numbers always come from the command
printed beside them.
"""

from __future__ import annotations

import time
from typing import Any

from navbench.bench.machine import machine_info, machine_line

START = "<!-- navbench bench readme: start -->"
END = "<!-- navbench bench readme: end -->"


def env_table(result: dict[str, Any]) -> str:
    """Markdown rows of :func:`~navbench.bench.bench_env`'s result (robot-steps/s)."""
    lines = ["| env | robots N | robot-steps/s |", "| --- | --- | --- |"]
    for n, sps in result["vector"].items():
        lines.append(f"| native vector env | {n} | {sps:,.0f} |")
    lines.append(f"| single env (`gymnasium.make`) | 1 | {result['single']:,.0f} |")
    for n, sps in result.get("map", {}).items():
        lines.append(f"| map world, Willow office (native vector env) | {n} | {sps:,.0f} |")
    return "\n".join(lines)


def train_rows(result: dict[str, Any], sb3_label: str) -> list[list[str]]:
    """The rows of :func:`~navbench.bench.bench_train`'s result, as text: trainer, agents K,
    threads, agent-steps/s, the floor, the fraction of it reached, the ratio to
    Stable-Baselines3's TD3 (its own row last, labelled ``sb3_label``, when it was timed)."""
    sb3 = result.get("sb3_td3")
    rows = []
    for algo, floors in result["floor"].items():
        measured = result["navbench" if algo == "td3" else algo]
        for k, floor in floors.items():
            sps = measured[k]
            ratio = f"{sps / sb3:.2f}x" if sb3 else "-"
            threads = str(result["threads"][algo][k])
            row = [f"navbench {algo}", k, threads, f"{sps:,.0f}", f"{floor:,.0f}"]
            rows.append([*row, f"{sps / floor:.0%}", ratio])
    if sb3:
        rows.append([sb3_label, "1", "1", f"{sb3:,.0f}", "", "", "1.00x"])
    return rows


def train_table(result: dict[str, Any]) -> str:
    """Markdown table of :func:`train_rows`."""
    lines = [
        "| trainer | agents K | threads | agent-steps/s | floor | of floor | vs SB3 TD3 |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in train_rows(result, "Stable-Baselines3 TD3"):
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def readme_block(
    env: dict[str, Any], train: dict[str, Any], commit: str, long_steps: int | None = None
) -> str:
    """The whole block between the markers: both tables and how they were made (training
    timed over ``long_steps`` steps in one repeat, as ``bench readme --long`` does, or at
    ``bench train``'s defaults when None)."""
    when = time.strftime("%Y-%m-%d", time.gmtime())
    flag = " --long" if long_steps else ""
    medians = "the env's figures are medians" if long_steps else "medians"
    timed = (
        f", each row {long_steps:,} timed steps in one run (deep into training)"
        if long_steps
        else ""
    )
    return "\n".join(
        [
            START,
            f"Measured by `navbench bench readme{flag} --write docs/background/speed.md` on "
            f"{when} at commit "
            f"{commit[:7]}, on {machine_line(train.get('machine') or machine_info())} "
            f"({medians}; "
            "`navbench bench env --json` and "
            f"`navbench bench train{flag} --json` give the same figures alone).",
            "",
            "Robot-steps per second at 200 obstacles, uniform random actions:",
            "",
            env_table(env),
            "",
            "Training throughput, one update per env step, 150 obstacles, one robot per "
            f"agent{timed}:",
            "",
            train_table(train),
            END,
        ]
    )


def replace_block(text: str, block: str) -> str:
    """``text`` with what lies between the markers (markers included) replaced by ``block``;
    ``ValueError`` if the markers are not there once each, in order."""
    start, end = text.find(START), text.find(END)
    if start < 0 or end < start or text.count(START) != 1 or text.count(END) != 1:
        raise ValueError(f"the file needs one {START} line and one {END} line after it")
    return text[:start] + block + text[end + len(END) :]
