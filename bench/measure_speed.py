"""Measurements against deposition at 10^5 disks (issue 17: each measurement no slower than
pack() of the same scene). Scene: pack(N, "G", r_max=0.002, theta=0.4, seed=1). Medians of REPS
calls each, and each over pack's median.

    python bench/measure_speed.py [N] [REPS]   # default 100000 7; prints a markdown table
                                               # (appended to bench/results/measure-speed.md)
"""
from __future__ import annotations

import platform
import statistics
import subprocess
import sys
import time
from datetime import date
from pathlib import Path

import granpack
from granpack import measure


def median_time(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main(argv):
    n = int(float(argv[0])) if argv else 100_000
    reps = int(argv[1]) if len(argv) > 1 else 7
    make = lambda: granpack.pack(n, "G", r_max=0.002 * (1e5 / n) ** 0.5, theta=0.4, seed=1)  # noqa: E731
    p = make()
    c = p.contacts()
    t_pack = median_time(make, reps)
    rows = [("pack", t_pack)]
    for name, f in [("surface_profile", lambda: measure.surface_profile(p)),
                    ("void_ratio", lambda: measure.void_ratio(p)),
                    ("summary", lambda: measure.summary(p)),
                    ("contacts", p.contacts),
                    ("coordination (contacts given)", lambda: measure.coordination(p, c)),
                    ("fabric (contacts given)", lambda: measure.fabric(p, c))]:
        rows.append((name, median_time(f, reps)))
    rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                         cwd=Path(__file__).parent).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--", ":/python", ":/cpp"], capture_output=True,
                           text=True, cwd=Path(__file__).parent).stdout.strip()
    lines = [f"## {date.today()}, {platform.node()}, commit {rev}{' + working tree' if dirty else ''}",
             "", f"`python bench/measure_speed.py {' '.join(argv)}`; pack({n}, \"G\", r_max="
             f"{0.002 * (1e5 / n) ** 0.5:.3g}, theta=0.4, seed=1); medians of {reps}", "",
             "| call | median s | / pack |", "|---|---|---|"]
    lines += [f"| {k} | {v:.4f} | {v / t_pack:.2f} |" for k, v in rows]
    text = "\n".join(lines) + "\n\n"
    out = Path(__file__).parent / "results" / "measure-speed.md"
    if not out.exists():
        out.write_text("# Measurements against deposition\n\n")
    with open(out, "a") as fh:
        fh.write(text)
    print(text)


if __name__ == "__main__":
    main(sys.argv[1:])
