"""How stability.check's time grows with N, beside the LP's own accuracy (the equilibrium
residual of the returned forces over the total weight), with its default method.

    python bench/check_growth.py                          # N = 1e3, 3e3, 1e4, 3e4; both rotations
    python bench/check_growth.py --n 100000 --repeat 1    # one size, once

Packings: pack(N, "S", theta=0.4, seed=1) (deposited, so unstable: the slack LP decides).
Times are medians over --repeat runs (default 3, 1 above 10^4 disks). Prints a markdown table.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import granpack
from granpack import stability


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[1000, 3000, 10_000, 30_000])
    ap.add_argument("--rotation", nargs="+", default=list(stability.ROTATIONS))
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"`python bench/check_growth.py --n {' '.join(map(str, args.n))}` "
          f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.machine()}, "
          f"load average {os.getloadavg()[0]:.1f} at the start)\n")
    print("| N | contacts | rotation | slack LP route | unbalanced | residual / weight | "
          "time (s), median | runs |")
    print("|---|---|---|---|---|---|---|---|")
    for n in args.n:
        p = granpack.pack(n, "S", theta=0.4, seed=1)
        for rot in args.rotation:
            times, res = [], None
            for _ in range(args.repeat if n <= 10_000 else 1):
                t = time.perf_counter()
                res = stability.check(p, rotation=rot)
                times.append(time.perf_counter() - t)
            route = ("dual simplex on the dual LP" if "slack_dual" in res.timings else
                     "interior point + crossover" if "slack" in res.timings else "feasibility LP")
            print(f"| {n} | {res.N.size} | {rot} | {route} | {res.unbalanced:.6f} | "
                  f"{res.residual:.1e} | {statistics.median(times):.2f} | {len(times)} |",
                  flush=True)


if __name__ == "__main__":
    main()
