"""Periodic deposition against walled deposition of the same disks (issue 16: within 1.1x).

N disks, radii uniform in [R/4, R] (R = 0.002 at 10^5, scaled as 1/sqrt(N)), theta 0.4, box
width 1; walled drops uniform in [r, 1 - r], periodic drops uniform in [0, 1) from the same
uniforms. The two calls alternate, REPS times each; medians and their ratio.

    python bench/periodic_deposition.py [N] [REPS]   # default 100000 9;
                                                     # writes bench/results/periodic-deposition.md
"""
from __future__ import annotations

import platform
import statistics
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

import granpack


def main(argv):
    n = int(float(argv[0])) if argv else 100_000
    reps = int(argv[1]) if len(argv) > 1 else 9
    rng = np.random.default_rng(0)
    big = 0.002 * (1e5 / n) ** 0.5
    r = rng.uniform(big / 4, big, n)
    a = rng.random(n)
    runs = {"walls": (r + a * (1 - 2 * r), {}), "periodic": (a, {"periodic": True})}
    times = {k: [] for k in runs}
    heights = {}
    for _ in range(reps):
        for name, (x, kw) in runs.items():
            t = time.perf_counter()
            p = granpack.deposit(r, x, theta=0.4, **kw)
            times[name].append(time.perf_counter() - t)
            heights[name] = p.height
    med = {k: statistics.median(v) for k, v in times.items()}
    lines = ["# Periodic deposition against walled", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/periodic_deposition.py {' '.join(argv)}`; {n} disks, radii U[{big / 4:.3g}, "
             f"{big:.3g}], theta 0.4, width 1, {reps} alternating runs each", "",
             "| box | median s | range s | packed height |", "|---|---|---|---|"]
    for k in runs:
        lines.append(f"| {k} | {med[k]:.4f} | {min(times[k]):.4f}-{max(times[k]):.4f} | {heights[k]:.4f} |")
    lines += ["", f"Ratio periodic / walls (medians): **{med['periodic'] / med['walls']:.3f}**"]
    out = Path(__file__).parent / "results" / "periodic-deposition.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main(sys.argv[1:])
