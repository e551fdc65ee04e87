"""stability.check(exact=False), what settling uses, against the exact check (exact=True) on
unstable packings, in the same run, as a ratio: the deposit pack(N, "S", theta=0.4, seed=1)
and packings given with --packing (e.g. a nearly stable one that a settling round left).
exact=False solves the slack LP by the interior point without crossover where the dual simplex
does not apply (rotation locked here). Each time is the median of --reps runs (one above
3*10^4 disks); columns: time, unbalanced (the exact optimum and the bound) and the number of
unstable disks of each.

    python bench/check_bound.py [N ...] [--rotation free|locked] [--reps 3] [--packing F.npz ...]
        # writes bench/results/check-bound.md
"""
from __future__ import annotations

import argparse
import platform
import statistics
import time
from datetime import date
from pathlib import Path

import granpack
from granpack import stability


def timed(p, rotation, exact, reps):
    times, res = [], None
    for _ in range(reps):
        t = time.perf_counter()
        res = stability.check(p, rotation=rotation, exact=exact)
        times.append(time.perf_counter() - t)
    return statistics.median(times), res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sizes", nargs="*", type=float, default=[1e4, 3e4])
    ap.add_argument("--rotation", default="locked", choices=stability.ROTATIONS)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--packing", nargs="*", default=[])
    a = ap.parse_args()
    cases = [(f"deposit {int(n)}", granpack.pack(int(n), "S", theta=0.4, seed=1)) for n in a.sizes]
    cases += [(f, granpack.Packing.load(f)) for f in a.packing]
    rows = []
    for name, p in cases:
        reps = a.reps if p.n <= 30000 else 1
        t_exact, exact = timed(p, a.rotation, True, reps)
        t_bound, bound = timed(p, a.rotation, False, reps)
        how = "interior" if "slack_interior" in bound.timings else "exact route"
        rows.append((name, p.n, reps, f"{t_exact:.2f}", f"{t_bound:.2f}", f"{t_exact / t_bound:.2f}",
                     f"{exact.unbalanced:.6g}", f"{bound.unbalanced:.6g}", exact.unstable.size,
                     bound.unstable.size, how))
        print(rows[-1], flush=True)
    lines = ["# check(exact=False) against the exact check", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"rotation {a.rotation}; `python bench/check_bound.py "
             f"{' '.join(str(int(n)) for n in a.sizes)} --rotation {a.rotation} --reps {a.reps}"
             f"{' --packing ' + ' '.join(a.packing) if a.packing else ''}`", "",
             "| packing | N | reps | exact s | bound s | ratio | unbalanced | bound | "
             "unstable | unstable (bound) | route |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    lines += ["| " + " | ".join(str(v) for v in r) + " |" for r in rows]
    out = Path(__file__).parent / "results" / "check-bound.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
