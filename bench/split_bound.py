"""Settling with rotation locked, the first check's bound taken from the splitting's last point
(``stability._SPLIT_FAR``: a packing the feasibility LP proved unstable and the splitting left
far from any equilibrium) or from the slack LP's interior point, in the same run. Writes
bench/results/split-bound.md.

    python bench/split_bound.py [--reps K] [--limit S] [--only SCENE ...]

Scenes: the box scenes of bench/settle_descent.py; ``pack(N, G, theta=0.4, seed=1)`` tall and
wide (``r_max = 0.04 sqrt(0.1)``) for N = 1000, 3000 and G = S, G (bench/settle_relax.py); the
README's 10^4-disk column and square box (``r_max = 0.8 / sqrt(N)``), and the 10^4-disk box 40
disks wide (``r_max = 0.04 sqrt(0.1)``). Times are medians of K runs of the column and the square
box (one run of the others); e is the void ratio after settling.
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import measure, stability

sys.path.insert(0, str(Path(__file__).parent))
from settle_descent import SCENES  # noqa: E402

WIDE = 0.04 * 0.1 ** 0.5


def scenes():
    for name, kw in SCENES:
        yield name, kw, 1
    for n in (1000, 3000):
        for shape, extra in (("tall", {}), ("wide", {"r_max": WIDE})):
            for g in ("S", "G"):
                yield f"{n} {g} {shape}", dict(n=n, gradation=g, theta=0.4, seed=1, **extra), 1
    yield "10^4 S column", dict(n=10000, gradation="S", theta=0.4, seed=1), 0
    yield "10^4 S square box", dict(n=10000, gradation="S", theta=0.4, seed=1,
                                    r_max=0.8 / np.sqrt(10000)), 0
    yield "10^4 S box 40 disks wide", dict(n=10000, gradation="S", theta=0.4, seed=1,
                                           r_max=0.04 * np.sqrt(0.1)), 1


def run(p, far, limit):
    saved = stability._SPLIT_FAR
    stability._SPLIT_FAR = far
    t = time.perf_counter()
    try:
        q, rec = granpack.settle(p, rotation="locked", time_limit=limit)
        return dict(ok=rec.converged, rounds=rec.rounds, steps=int(rec.steps.sum()),
                    s=time.perf_counter() - t, e=measure.void_ratio(q)["e"])
    except stability.StabilityError:
        return dict(ok=False, rounds=0, steps=0, s=time.perf_counter() - t, e=float("nan"))
    finally:
        stability._SPLIT_FAR = saved


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--limit", type=float, default=300.0)
    ap.add_argument("--only", nargs="*", help="these scenes only, their rows appended to the file")
    args = ap.parse_args()
    routes = (("splitting's point", stability._SPLIT_FAR), ("interior point", float("inf")))
    lines = ["# The first check's bound: the splitting's point against the interior point", "",
             f"`python bench/split_bound.py --reps {args.reps} --limit {args.limit:g}`, "
             f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores (shared); "
             "settle(rotation=\"locked\"), both routes in the same run.", "",
             "| scene | " + " | ".join(f"{k}: converged, rounds, steps, s, e" for k, _ in routes)
             + " | time ratio |", "|---|" + "---|" * (len(routes) + 1)]
    out = Path(__file__).parent / "results" / "split-bound.md"
    if args.only:
        lines = [out.read_text().rstrip("\n")] if out.exists() else lines
        lines.append(f"| (appended: `--only {' '.join(repr(x) for x in args.only)}`, "
                     f"{datetime.date.today()}) |" + " |" * (len(routes) + 1))
    for name, kw, single in scenes():
        if args.only and name not in args.only:
            continue
        p = granpack.pack(**kw)
        reps = 1 if single else args.reps
        got = []
        for _, far in routes:
            outs = [run(p, far, args.limit) for _ in range(reps)]
            o = dict(outs[0], s=statistics.median(x["s"] for x in outs))
            got.append(o)
        cells = [f"{o['ok']}, {o['rounds']}, {o['steps']}, {o['s']:.2f}, {o['e']:.3f}" for o in got]
        row = f"| {name} | " + " | ".join(cells) + f" | {got[0]['s'] / got[1]['s']:.2f} |"
        print(row, flush=True)
        lines.append(row)
    out.write_text("\n".join(lines) + "\n")
    print("wrote", out)


if __name__ == "__main__":
    main()
