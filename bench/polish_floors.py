"""stability.check's splitting route with its polish started "far" (the default: larger floors
while a disk is off by more than 1e-2 of its weight, _core.project_forces(far=True)) against
the "near" polish it used before (the floors of a polish near a network), in the same run:

- settled: pack(N, "S", theta=0.4, seed=1) settled with rotation free (N = 3000, 10^4; the
  README's column) and locked (3000); pack(3000, "G", r_max=0.5/sqrt(3000)*1.6, theta=0.4,
  seed=2) settled free; the square box pack(10^4, "S", theta=0.4, seed=1, r_max=0.8/sqrt(N))
  settled free; with --big the 10^5 column settled free;
- lattice: a 100 x 100 triangular lattice between walls, both rotations;
- deposit: pack(10^4, "S", r_max=0.008, theta=1.2, seed=1), stable as deposited, locked.

Columns: Newton steps of the splitting's polish, whether it proved the packing (else the LP
decided), and check's time (median of --reps).

    python bench/polish_floors.py [--reps 3] [--big]   # writes bench/results/polish-floors.md
"""
from __future__ import annotations

import argparse
import math
import platform
import statistics
import time
from datetime import date
from pathlib import Path

import granpack
from granpack import _core, stability
from granpack.settle import settle

from check_splitting import lattice  # (bench/ is the script's folder: on sys.path)


def cases(big):
    out = []
    for n, rot in ((3000, "free"), (3000, "locked"), (10000, "free")):
        q = settle(granpack.pack(n, "S", theta=0.4, seed=1), rotation=rot)[0]
        out.append((f"column {n}, settled {rot}", q, rot))
    q = settle(granpack.pack(3000, "G", r_max=0.5 / math.sqrt(3000) * 1.6, theta=0.4, seed=2),
               rotation="free")[0]
    out.append(("G 3000, settled free", q, "free"))
    q = settle(granpack.pack(10000, "S", theta=0.4, seed=1, r_max=0.8 / 100), rotation="free")[0]
    out.append(("square 10^4, settled free", q, "free"))
    out.append(("lattice 100 x 100", lattice(100), "free"))
    out.append(("lattice 100 x 100", lattice(100), "locked"))
    out.append(("deposit 10^4, theta 1.2", granpack.pack(10000, "S", r_max=0.008, theta=1.2,
                                                          seed=1), "locked"))
    if big:
        q = settle(granpack.pack(100000, "S", theta=0.4, seed=1), rotation="free")[0]
        out.append(("column 10^5, settled free", q, "free"))
    return out


def timed(p, rot, far, reps):
    real_polished, real_project = stability._polished, _core.project_forces
    steps, active = [], [False]

    def polished(*args, **kw):
        active[0] = kw.get("far", False)  # the splitting's polish asks for far
        kw["far"] = far and active[0]
        try:
            return real_polished(*args, **kw)
        finally:
            active[0] = False

    def project(*args):
        out = real_project(*args)
        if active[0]:
            steps.append(out[3])
        return out

    stability._polished, _core.project_forces = polished, project
    try:
        times, proved, split_steps = [], None, None
        for _ in range(reps):
            steps.clear()
            t = time.perf_counter()
            r = stability.check(p, rotation=rot, exact=False)
            times.append(time.perf_counter() - t)
            proved = r.stable and "splitting_unverified" not in r.timings
            split_steps = sum(steps)
        return statistics.median(times), proved, split_steps
    finally:
        stability._polished, _core.project_forces = real_polished, real_project


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--big", action="store_true")
    a = ap.parse_args()
    rows = []
    for name, p, rot in cases(a.big):
        res = {}
        for far in (False, True):
            res[far] = timed(p, rot, far, a.reps)
        rows.append((name, p.n, rot, res))
        print(name, rot, res, flush=True)
    lines = ["# The splitting's polish: far floors against near ones", "",
             f"{platform.node() or 'machine'}, {platform.machine()}, {date.today()}; "
             f"`python bench/polish_floors.py --reps {a.reps}{' --big' if a.big else ''}`", "",
             f"medians of {a.reps}; steps: Newton steps of the splitting's polish (30 at most); "
             "proved: without the LP", "",
             "| packing | N | rotation | near: steps | proved | s | far: steps | proved | s | "
             "near / far |",
             "|---|---:|---|---:|---|---:|---:|---|---:|---:|"]
    for name, n, rot, res in rows:
        (tn, pn, sn), (tf, pf, sf) = res[False], res[True]
        lines.append(f"| {name} | {n} | {rot} | {sn} | {pn} | {tn:.3g} | {sf} | {pf} | "
                     f"{tf:.3g} | {tn / tf:.2f} |")
    out = Path(__file__).parent / "results" / "polish-floors.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main()
