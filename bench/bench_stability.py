"""Stability benchmark: stability.check's LP formulations against N (time and the LP's own
accuracy, the equilibrium residual of the returned forces over the total weight), and settle's
rounds (released disks, unbalanced against run time).

    python bench/bench_stability.py                 # check at N = 1e3, 3e3, 1e4; settle 1e3, 3e3
    python bench/bench_stability.py --n 1000 3000   # other sizes
    python bench/bench_stability.py --settle 10000  # also settle these sizes

Packings: pack(N, "S", theta=0.4, seed=1). Writes bench/results/stability.md.
"""
from __future__ import annotations

import argparse
import platform
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import stability
from granpack.settle import settle

VARIANTS = {  # name: keywords of stability.check
    "feasibility, then slack LP (dual simplex, HiGHS's basis)":
        dict(feasibility_first=True, method="simplex", warm_start=False),
    "feasibility, then slack LP (primal simplex, deposition basis)":
        dict(feasibility_first=True, method="simplex", warm_start=True),
    "slack LP only (interior point + crossover)": dict(feasibility_first=False, method="ipm"),
}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, nargs="*", default=[1000, 3000, 10000])
    ap.add_argument("--settle", type=int, nargs="*", default=[1000, 3000])
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "stability.md"))
    args = ap.parse_args(argv)
    lines = ["# Stability benchmark", "",
             f"`python bench/bench_stability.py --n {' '.join(map(str, args.n))} --settle "
             f"{' '.join(map(str, args.settle))}` on {platform.processor() or platform.machine()}, "
             f"{time.strftime('%Y-%m-%d')}; packings `pack(N, \"S\", theta=0.4, seed=1)`. The "
             "machine's 2 cores were shared with other jobs: times are indicative.", "",
             "## check", "",
             "| N | contacts | rotation | formulation | stable | unbalanced | unstable disks | "
             "residual / weight | time (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for n in args.n:
        p = granpack.pack(n, "S", theta=0.4, seed=1)
        m = len(p.contacts())
        for rot in ("locked", "free"):
            for name, kw in VARIANTS.items():
                t = time.perf_counter()
                r = stability.check(p, rotation=rot, **kw)
                t = time.perf_counter() - t
                lines.append(f"| {n} | {m} | {rot} | {name} | {r.stable} | {r.unbalanced:.6f} | "
                             f"{r.unstable.size} | {r.residual:.1e} | {t:.2f} |")
                print(lines[-1], flush=True)
    lines += ["", "## settle (rotation locked and free)", ""]
    for n in args.settle:
        p = granpack.pack(n, "S", theta=0.4, seed=1)
        for rot in ("locked", "free"):
            q, rec = settle(p, rotation=rot)
            lines += [f"### N = {n}, rotation {rot}: {rec.rounds} rounds, {rec.stop_reason}, "
                      f"{rec.time[-1]:.1f} s; height {p.height:.3f} -> {q.height:.3f}", "",
                      "| round | released | unbalanced | stable | time (s) |", "|---|---|---|---|---|"]
            lines += [f"| {k} | {a} | {u:.3g} | {s} | {t:.2f} |" for k, a, u, s, t in
                      zip(rec.round, rec.released, rec.unbalanced, rec.stable, rec.time)]
            lines.append("")
            print("\n".join(lines[-rec.rounds - 5:]), flush=True)
            Path(args.out).write_text("\n".join(lines) + "\n")
    Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
