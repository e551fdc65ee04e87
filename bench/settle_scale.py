"""settle against N: pack(N, "S", theta=0.4, seed=1) (the README's scene) settled with each
rotation, one run each (the machine is shared: indicative), at most LIMIT = 600 s each. Columns: rounds, time, stop reason,
how the final check proved the result (the splitting route, or the LP), and its time.

    python bench/settle_scale.py [N ...] [--free-above K]  # default 1000 10000; writes
                                              # bench/results/settle-scale.md
    (--free-above K: above K disks, rotation "free" only)
"""
from __future__ import annotations

import platform
import sys
import time
from datetime import date
from pathlib import Path

import granpack
from granpack.settle import settle
from granpack.stability import StabilityError

LIMIT = 600  # s per settle


def main(argv):
    cmd = " ".join(argv)
    free_above = float("inf")
    if "--free-above" in argv:
        k = argv.index("--free-above")
        free_above = int(float(argv[k + 1]))
        argv = argv[:k] + argv[k + 2:]
    sizes = [int(float(a)) for a in argv] or [1000, 10000]
    rows = []
    for n in sizes:
        p = granpack.pack(n, "S", theta=0.4, seed=1)
        for rot in ("free",) if n > free_above else ("free", "locked"):
            t = time.perf_counter()
            try:
                q, rec = settle(p, rotation=rot, time_limit=LIMIT)
            except StabilityError as e:
                rows.append((n, rot, e.record.rounds if e.record else "-",
                             f"{time.perf_counter() - t:.0f}", f"not stable in {LIMIT} s", "-", "-"))
                print(rows[-1], flush=True)
                continue
            dt = time.perf_counter() - t
            tm = rec.final.timings
            how = "splitting" if "splitting" in tm and "feasibility" not in tm and "slack" not in tm \
                else "LP"
            rows.append((n, rot, rec.rounds, f"{dt:.1f}", rec.stop_reason, how,
                         f"{tm.get('total', float('nan')):.2f}"))
            print(rows[-1], flush=True)
    lines = ["# settle against N", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/settle_scale.py {cmd}`", "",
             "| N | rotation | rounds | s | stop reason | final check by | final check s |",
             "|---:|---|---:|---:|---|---|---:|"]
    lines += ["| " + " | ".join(str(v) for v in r) + " |" for r in rows]
    out = Path(__file__).parent / "results" / "settle-scale.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
