"""Settling's descent with regional steps (``_descent.LOCAL_ABOVE``) and with global steps only,
in the same run, on packings whose rounds end with a few stuck disks. Writes
bench/results/regional-descent.md.

    python bench/regional_descent.py [--limit S] [--rotations free locked]

Scene: the README's box 40 disks wide, ``pack(10000, "S", theta=0.4, seed=1,
r_max=0.04 * sqrt(0.1))``, settled with each rotation within S seconds (default 300): the
rounds are the same in both runs; the descent then takes regional or global steps.
"""
from __future__ import annotations

import argparse
import datetime
import os
import platform
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import _descent, stability


def run(p, rotation, limit, local_above):
    saved = _descent.LOCAL_ABOVE
    _descent.LOCAL_ABOVE = local_above
    rows = []
    t = time.perf_counter()
    try:
        _, rec = granpack.settle(p, rotation=rotation, time_limit=limit,
                                 progress=lambda k, row: rows.append(row))
        out = dict(converged=rec.converged, reason=rec.stop_reason, unbalanced=rec.unbalanced[-1],
                   steps=int(rec.steps.sum()), checks=rec.rounds)
    except stability.StabilityError as e:
        rec = e.record
        out = dict(converged=False, reason="time_limit" if rec is not None else "error",
                   unbalanced=rec.unbalanced[-1] if rec is not None else float("nan"),
                   steps=int(rec.steps.sum()) if rec is not None else 0,
                   checks=rec.rounds if rec is not None else 0)
    finally:
        _descent.LOCAL_ABOVE = saved
    out["time"] = time.perf_counter() - t
    first = next((k for k, r in enumerate(rows) if r["steps"] > 0), None)
    out["rounds_time"] = rows[first - 1]["time"] if first else float("nan")
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=300.0)
    ap.add_argument("--rotations", nargs="+", default=["free", "locked"])
    args = ap.parse_args()
    n = 10000
    p = granpack.pack(n, "S", theta=0.4, seed=1, r_max=0.04 * np.sqrt(0.1))
    lines = ["# Regional descent steps against global ones", "",
             f"`python bench/regional_descent.py --limit {args.limit:g} --rotations "
             f"{' '.join(args.rotations)}`, {datetime.date.today()}, {platform.machine()}, "
             f"{os.cpu_count()} cores (shared), one run of each, both in the same run.", "",
             f"Scene: `pack({n}, \"S\", theta=0.4, seed=1, r_max=0.04 * sqrt(0.1))` (a box "
             f"{1 / (0.08 * np.sqrt(0.1)):.1f} disks wide), `settle(rotation=R, "
             f"time_limit={args.limit:g})`.", "",
             "| rotation | descent | converged | stop | checks | descent steps | time to the descent (s) | total (s) | unbalanced at the end |",
             "|---|---|---|---|---|---|---|---|---|"]
    for rotation in args.rotations:
        for name, above in (("regional", _descent.LOCAL_ABOVE), ("global", 10**12)):
            o = run(p, rotation, args.limit, above)
            print(rotation, name, o, flush=True)
            lines.append(f"| {rotation} | {name} | {o['converged']} | {o['reason']} | {o['checks']} "
                         f"| {o['steps']} | {o['rounds_time']:.1f} | {o['time']:.1f} | ".replace("nan", "-") + 
                         f"{o['unbalanced']:.2g} |")
    out = Path(__file__).parent / "results" / "regional-descent.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main()
