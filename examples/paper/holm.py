"""The replay-noise comparisons of the powered answer with Holm's correction for their number.

    python examples/paper/holm.py [--out examples/paper/power/holm.md]

The family: every scope-level comparison (clean, sensor noise, runaway, delay) of a learner
with replay noise (``dl-...``) against the same learner without it, in the room's committed
comparisons (``examples/paper/power/`` and its ``ray-noise/``; the paper's preset left out),
with both of its seed-level permutation tests (the success difference and, under sensor
noise and faults, the drop difference). Each p-value is Holm-adjusted over the whole family
(navbench.reporting.seed_tests.holm_adjusted), so a difference still told from zero at 0.05
is one whose family error rate is held at 5 %. The p-values are read as the CSV files round
them (4 decimals), which can move an adjusted p by a few thousandths.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from navbench.reporting.seed_tests import ALPHA, holm_adjusted

POWER = Path(__file__).parent / "power"
SOURCES = (POWER / "comparisons.csv", POWER / "ray-noise" / "comparisons.csv")
TESTS = (("difference", "p_permutation"), ("drop difference", "drop_p_permutation"))


def family(sources: tuple[Path, ...] = SOURCES) -> pd.DataFrame:
    """One row per test of the family (a, b, scope, test, difference_pp, p), in the order of
    the sources' rows."""
    frame = pd.concat([pd.read_csv(path) for path in sources], ignore_index=True)
    noise_vs_none = (
        frame.a.str.startswith("dl-")
        & ~frame.b.str.startswith("dl-")
        & ~frame.a.str.contains("preset")
        & ~frame.b.str.contains("preset")
        & (frame.level == "scope")
    )
    chosen = frame[noise_vs_none].drop_duplicates(["a", "b", "scope"])
    rows = []
    for test, column in TESTS:
        value = "difference_pp_value" if test == "difference" else "drop_difference_pp_value"
        part = chosen[["a", "b", "scope", value, column]].dropna(subset=[column])
        rows.append(part.set_axis(["a", "b", "scope", "difference_pp", "p"], axis=1))
        rows[-1].insert(3, "test", test)
    return pd.concat(rows).sort_index(kind="stable").reset_index(drop=True)


def holm_table(tests: pd.DataFrame) -> str:
    """The family as a Markdown table with each test's Holm-adjusted p, and a summary line."""
    adjusted = holm_adjusted(tests.p.to_numpy())
    lines = [
        f"{len(tests)} permutation tests (seed level), their p as the comparisons.csv files give "
        "them (4 decimals), each Holm-adjusted over all of them.",
        "",
        "| A | B | scope | test | difference (pp) | p | p (Holm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row, p_holm in zip(tests.itertuples(), adjusted, strict=True):
        mark = " *" if p_holm < ALPHA else ""
        lines.append(
            f"| {row.a} | {row.b} | {row.scope} | {row.test} | {row.difference_pp:+.1f} | "
            f"{row.p:.4f} | {p_holm:.4f}{mark} |"
        )
    held = adjusted < ALPHA
    gains = held & (tests.difference_pp > 0) & (tests.test == "difference")
    kept = held & (tests.difference_pp < 0) & (tests.test == "drop difference")
    lines += [
        "",
        f"*: below {ALPHA} after the correction. Below {ALPHA}: "
        f"{int((tests.p < ALPHA).sum())} tests raw, {int(held.sum())} after Holm. Held in A's "
        f"favour: {int(gains.sum())} success differences (A above B), {int(kept.sum())} drop "
        "differences (A keeps more of its own clean success).",
    ]
    return "\n".join(lines) + "\n"


def holm_markdown(sources: tuple[Path, ...] = SOURCES) -> str:
    """The file ``--out`` receives: a title and :func:`holm_table` of the family."""
    return "# Replay noise against none, Holm-corrected\n\n" + holm_table(family(sources))


def main() -> None:
    """Print the table and write it to ``--out``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=POWER / "holm.md")
    args = parser.parse_args()
    text = holm_markdown()
    args.out.write_text(text)
    print(text, end="")


if __name__ == "__main__":
    main()
