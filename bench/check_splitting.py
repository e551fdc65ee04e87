"""stability.check's fast route (Douglas-Rachford splitting, polished and verified; method
"auto") against the LP alone (method "lp") on stable packings, in the same run, as a ratio:

- settled: pack(N, "S", r_max=0.5/sqrt(N)*1.6, theta=0.4, seed=1) settled with rotation free
  (made here for N <= 3000; larger ones from files given with --settled, e.g.
  ``granpack.settle(granpack.pack(10000, "S", theta=0.4, seed=1))[0].save("s10k.npz")``);
- lattice: a triangular lattice of equal disks resting on the floor between walls (K x K);
- deposit: pack(N, "S", r_max=..., theta=1.2, seed=1), stable as deposited with rotation locked
  (at 10^4; at 10^5 it is not stable, and both routes end in the LP); and the same at theta 0.4
  with rotation free, unstable: what the splitting costs when it cannot prove anything.

Each time is the median of --reps runs (one run at 10^5). Columns: the verdict, time, splitting
iterations, and the share of it spent factorising A A^T.

    python bench/check_splitting.py [--reps 3] [--settled FILE.npz ...] [--big]
        # writes bench/results/check-splitting.md; --big adds the 10^5 lattice (rotation locked)
"""
from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from datetime import date
from pathlib import Path

import numpy as np

import granpack
from granpack import stability
from granpack.settle import settle


def lattice(k):
    r = 0.5 / k
    c = [((2 * m + 1 + (row % 2)) * r, r + row * r * math.sqrt(3))
         for row in range(k) for m in range(k - (row % 2))]
    return granpack.Packing.from_arrays(np.array(c), np.full(len(c), r), width=1.0, theta=0.4)


def timed(p, rot, method, reps):
    ts, res = [], None
    for _ in range(reps):
        t = time.perf_counter()
        res = stability.check(p, rotation=rot, method=method)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--settled", nargs="*", default=[])
    ap.add_argument("--big", action="store_true")
    a = ap.parse_args()
    cases = []
    for n in (1000, 3000):
        p = granpack.pack(n, "S", r_max=0.5 / math.sqrt(n) * 1.6, theta=0.4, seed=1)
        cases.append((f"settled {n}, free", settle(p, rotation="free")[0], "free"))
    for f in a.settled:
        q = granpack.Packing.load(f)
        cases.append((f"settled {q.n} ({Path(f).name}), free", q, "free"))
    cases.append(("lattice 100 x 100", lattice(100), "free"))
    cases.append(("deposit 10^4, theta 1.2, locked",
                  granpack.pack(10000, "S", r_max=0.008, theta=1.2, seed=1), "locked"))
    cases.append(("deposit 10^4, theta 0.4, free (unstable)",
                  granpack.pack(10000, "S", r_max=0.008, theta=0.4, seed=1), "free"))
    if a.big:
        cases.append(("lattice 316 x 316, locked", lattice(316), "locked"))
    rows = []
    for name, p, rot in cases:
        reps = 1 if p.n > 50000 else a.reps
        t_auto, r_auto = timed(p, rot, "auto", reps)
        t_lp, r_lp = timed(p, rot, "lp", reps)
        tm = r_auto.timings
        proved = "feasibility" not in tm
        rows.append((name, p.n, r_auto.stable, r_lp.stable, proved,
                     tm.get("splitting_iterations", 0), t_auto, t_lp, t_lp / t_auto))
        print(rows[-1], flush=True)
    lines = ["# stability.check: the splitting route against the LP alone", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/check_splitting.py --reps {a.reps}"
             f"{' --settled ' + ' '.join(a.settled) if a.settled else ''}{' --big' if a.big else ''}`", "",
             "| packing | N | stable (auto) | stable (lp) | proved without LP | iterations | auto s | lp s | lp / auto |",
             "|---|---:|---|---|---|---:|---:|---:|---:|"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {r[4]} | {r[5]} | {r[6]:.3g} | {r[7]:.3g} | {r[8]:.2f} |"
              for r in rows]
    out = Path(__file__).parent / "results" / "check-splitting.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
