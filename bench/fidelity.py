"""Fidelity of settling against DEM pours (issue 15's table): granpack's free settle of equal
disks beside the LAMMPS pours of the same scenes (Hertz-Mindlin, mu = tan theta, figures from
the issue). Equal disks of diameter d, dropped at uniform abscissae (seeded), box width 1.

1. 100 disks, box 12.5 d, theta 0.4: e in the default window (SPEC 4), seeds 0-9, mean +- sd;
2. 2000 disks, box 40 d, theta 0.4: e in the bulk window x in [2 d, W - 2 d],
   y in [2 d, surface - 4 d] (surface: the packing's height), seed 0;
3. the same, theta 0;
4. 2000 disks from a 2 d source (drop window [0.5 - d, 0.5 + d]) on an open floor, theta 0.4:
   the mean flank of measure.angle_of_repose.

Each settle has time_limit = LIMIT s; one that does not end stable in time is reported as such
(StabilityError), with e of the state it had reached.

    python bench/fidelity.py [LIMIT]      # default 900; writes bench/results/fidelity.md
"""
from __future__ import annotations

import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

import granpack
from granpack import measure
from granpack.settle import settle
from granpack.stability import StabilityError


def settled(n, theta, diameters, seed, limit, walls=True, source=None):
    d = 1.0 / diameters
    rng = np.random.default_rng(seed)
    lo, hi = (d / 2, 1 - d / 2) if source is None else (0.5 - source * d / 2, 0.5 + source * d / 2)
    p = granpack.deposit(np.full(n, d / 2), rng.uniform(lo, hi, n), width=1.0, theta=theta,
                         walls=walls)
    t = time.perf_counter()
    try:
        q, rec = settle(p, rotation="free", time_limit=limit)
        end = f"{rec.stop_reason}, {rec.rounds} rounds and checks, {int(rec.steps.sum())} steps"
    except StabilityError as err:
        q, rec = err.packing, err.record
        end = f"not stable in {limit:g} s ({rec.rounds} rounds and checks, {int(rec.steps.sum())} steps)"
    return p, q, end, time.perf_counter() - t


def bulk(q, d):
    return measure.void_ratio(q, (2 * d, 1 - 2 * d, 2 * d, q.height - 4 * d))["e"]


def main(argv):
    limit = float(argv[0]) if argv else 900.0
    rows = []
    es, e0s, ts, ends = [], [], [], []
    for seed in range(10):
        p, q, end, t = settled(100, 0.4, 12.5, seed, limit)
        es.append(measure.void_ratio(q)["e"]), e0s.append(measure.void_ratio(p)["e"])
        ts.append(t), ends.append(end.split(",")[0])
        print("100", seed, es[-1], end, flush=True)
    rows.append(("100 equal disks, box 12.5 d, theta 0.4 (default window), seeds 0-9",
                 "0.217 +- 0.023", f"{np.mean(es):.3f} +- {np.std(es, ddof=1):.3f}",
                 f"{np.mean(e0s):.3f}", f"{sorted(set(ends))}", f"median {np.median(ts):.1f}"))
    d = 1 / 40
    for theta, lammps in ((0.4, "0.194"), (0.0, "0.102 (crystal)")):
        p, q, end, t = settled(2000, theta, 40, 0, limit)
        rows.append((f"2000 equal disks, box 40 d, theta {theta} (bulk window), seed 0", lammps,
                     f"{bulk(q, d):.3f}", f"{bulk(p, d):.3f}", end, f"{t:.0f}"))
        print(rows[-1], flush=True)
    p, q, end, t = settled(2000, 0.4, 40, 0, limit, walls=False, source=2)
    rows.append(("2000 equal disks, 2 d source, open floor, theta 0.4, seed 0", "flanks 17-27 deg",
                 f"mean flank {measure.angle_of_repose(q)['mean']:.1f} deg",
                 f"{measure.angle_of_repose(p)['mean']:.1f} deg", end, f"{t:.0f}"))
    print(rows[-1], flush=True)
    lines = ["# Fidelity: granpack's free settle beside LAMMPS pours", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/fidelity.py {' '.join(argv)}`", "",
             "| scene | LAMMPS pour | granpack settle (free) | deposit, unsettled | how it ended | s |",
             "|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    out = Path(__file__).parent / "results" / "fidelity.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
