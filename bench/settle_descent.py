"""Settling with the descent: does every box scene end stable, how long does it take, and how
much of it is the descent? Writes bench/results/settle-descent.md.

    python bench/settle_descent.py [--repeat K]

Each scene is settled with both rotations; the table gives the rounds' stop (where the rounds
alone would have ended), descent steps, run time (median of K runs), e by the default window of
SPEC 4 before and after, and whether the independent oracle agrees that the result stands."""
import argparse
import datetime
import os
import platform
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import measure
from granpack.oracle import stability as oracle

SCENES = [
    ("S, theta 0", dict(n=300, gradation="S", theta=0.0, seed=1)),
    ("S, theta 0.2", dict(n=300, gradation="S", theta=0.2, seed=2)),
    ("S, theta 0.4", dict(n=300, gradation="S", theta=0.4, seed=3)),
    ("S, r_max 0.03, theta 0.4", dict(n=300, gradation="S", r_max=0.03, theta=0.4, seed=1)),
    ("G, theta 0", dict(n=300, gradation="G", theta=0.0, seed=4)),
    ("G, theta 0.4", dict(n=300, gradation="G", theta=0.4, seed=5)),
    ("S, theta 0, C 0.05", dict(n=200, gradation="S", theta=0.0, cohesion=0.05, seed=3)),
    ("S, theta 0, 150 disks, drop window", dict(n=150, gradation="S", r_max=0.05, theta=0.0,
                                                  drop_window=(0.45, 0.55), seed=9)),
]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    args = ap.parse_args()
    lines = ["| scene | rotation | converged | rows (rounds + descent checks) | descent steps | "
             "time (s) | e before | e after | oracle stable |", "|---|---|---|---|---|---|---|---|---|"]
    for name, kw in SCENES:
        p = granpack.pack(**kw)
        for rot in ("free", "locked"):
            times = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                q, rec = granpack.settle(p, rotation=rot)
                times.append(time.perf_counter() - t)
            ok = oracle.check(q, rot)[0]
            desc = int(np.count_nonzero(rec.steps))
            row = (f"| {name} | {rot} | {rec.converged} ({rec.stop_reason}) | "
                   f"{rec.rounds - desc} + {desc} | {int(rec.steps.sum())} | "
                   f"{np.median(times):.2f} | {measure.void_ratio(p)['e']:.3f} | "
                   f"{measure.void_ratio(q)['e']:.3f} | {ok} |")
            print(row, flush=True)
            lines.append(row)
    stamp = (f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores (shared), "
             f"`python bench/settle_descent.py --repeat {args.repeat}`")
    out = Path(__file__).parent / "results" / "settle-descent.md"
    out.write_text("# Settling: rounds, then the descent\n\n" + stamp + "\n\n" + "\n".join(lines) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
