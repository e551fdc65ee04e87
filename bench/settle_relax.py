"""Settling's rounds with the vertex (the exact slack LP, whose basis warm-starts the next round)
against the interior point without crossover (a bound, no basis), in the same run: the same
packings settled with stability._RELAX_ABOVE[rotation] set to each value. Scenes: pack(N, G,
theta=0.4, seed=1), a tall column (default r_max) and a wide box (r_max = 0.04 sqrt(0.1), 80
disks wide). Columns: rounds, converged, seconds, descent steps; one run each (each settle is
deterministic; the times are single runs on a shared machine, compare them as ratios).

    python bench/settle_relax.py [--rotation locked|free] [--sizes 1000 3000] [--limit 300]
        # appends to bench/results/settle-relax.md
"""
from __future__ import annotations

import argparse
import platform
import subprocess
import time
from datetime import date
from pathlib import Path

import granpack
from granpack import stability

WIDE = 0.04 * 0.1 ** 0.5


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rotation", default="locked", choices=stability.ROTATIONS)
    ap.add_argument("--sizes", nargs="*", type=int, default=[1000, 2000, 3000])
    ap.add_argument("--limit", type=float, default=300.0)
    a = ap.parse_args()
    keep = dict(stability._RELAX_ABOVE)
    thresholds = [("vertex", 10**12), ("interior point", 0)]
    rows = []
    for n in a.sizes:
        for shape, kw in (("tall", {}), ("wide", {"r_max": WIDE})):
            for g in ("S", "G"):
                out = []
                for _, above in thresholds:
                    stability._RELAX_ABOVE = {**keep, a.rotation: above}
                    p = granpack.pack(n, g, theta=0.4, seed=1, **kw)
                    t = time.perf_counter()
                    try:
                        _, rec = granpack.settle(p, rotation=a.rotation, time_limit=a.limit)
                        out.append(f"{rec.rounds} | {rec.converged} | {time.perf_counter() - t:.2f} | "
                                   f"{int(rec.steps.sum())}")
                    except stability.StabilityError:
                        out.append(f"- | False | > {a.limit:g} | -")
                    print(n, shape, g, out[-1], flush=True)
                rows.append(f"| {n} | {shape} | {g} | " + " | ".join(out) + " |")
    stability._RELAX_ABOVE = keep
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                         cwd=Path(__file__).parent).stdout.strip()
    head = [f"## {date.today()}, {platform.node()}, commit {rev}, rotation {a.rotation}", "",
            f"`python bench/settle_relax.py --rotation {a.rotation} --sizes "
            f"{' '.join(map(str, a.sizes))} --limit {a.limit:g}`; one run each", "",
            "| N | box | gradation | " + " | ".join(f"{k}: rounds | converged | s | steps"
                                               for k, _ in thresholds) + " |",
            "|---:|---|---|" + "---:|---|---:|---:|" * len(thresholds)]
    out = Path(__file__).parent / "results" / "settle-relax.md"
    if not out.exists():
        out.write_text("# Settling's rounds: the vertex against the interior point's bound\n\n")
    with open(out, "a") as fh:
        fh.write("\n".join(head + rows) + "\n\n")
    print("\n".join(head + rows))


if __name__ == "__main__":
    main()
