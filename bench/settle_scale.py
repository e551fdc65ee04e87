"""settle against N: pack(N, "S", theta=0.4, seed=1) (the README's scene) settled with each
rotation, at most LIMIT = 600 s each. Columns: rounds, time (the median over the repeats),
stop reason, how the final check proved the result (the splitting route, the LP, or the
regional check of granpack._regional), and its time (median).

    python bench/settle_scale.py [N ...] [--free-above K] [--reps R] [--square] [--global]
                                 [--limit S] [--seeds S1,S2,...]
        # default 1000 10000, 1 rep; writes bench/results/settle-scale.md
        # (settle-scale-square.md with --square; -global added with --global)
    (--free-above K: above K disks, rotation "free" only; --square: r_max = 0.8 / sqrt(N), a
    box about as wide as the packing is tall instead of the README's 12.5-disk column;
    --global: every round checked globally, granpack.settle's regional rounds off; --seeds:
    the scene with each of these seeds instead of seed 1, a row each, written to
    settle-scale-seeds.md)
"""
from __future__ import annotations

import platform
import statistics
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
    reps = 1
    if "--reps" in argv:
        k = argv.index("--reps")
        reps = int(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    global LIMIT
    if "--limit" in argv:
        k = argv.index("--limit")
        LIMIT = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    seeds = [1]
    if "--seeds" in argv:
        k = argv.index("--seeds")
        seeds = [int(v) for v in argv[k + 1].split(",")]
        argv = argv[:k] + argv[k + 2:]
    square = "--square" in argv
    glob = "--global" in argv
    argv = [a for a in argv if a not in ("--square", "--global")]
    if glob:
        import importlib
        importlib.import_module("granpack.settle")._REGIONAL_ABOVE = float("inf")
    sizes = [int(float(a)) for a in argv] or [1000, 10000]
    rows = []
    for n, seed in ((n, seed) for n in sizes for seed in seeds):
        p = granpack.pack(n, "S", theta=0.4, seed=seed, r_max=0.8 / n**0.5 if square else None)
        for rot in ("free",) if n > free_above else ("free", "locked"):
            times, finals = [], []
            for _ in range(reps):
                t = time.perf_counter()
                try:
                    q, rec = settle(p, rotation=rot, time_limit=LIMIT)
                except StabilityError as e:
                    rec = None
                    rows.append((n, seed, rot, e.record.rounds if e.record else "-",
                                 f"{time.perf_counter() - t:.0f}", f"not stable in {LIMIT} s", "-", "-"))
                    print(rows[-1], flush=True)
                    break
                times.append(time.perf_counter() - t)
                finals.append(rec.final.timings.get("total", float("nan")))
                print(n, rot, f"{times[-1]:.1f} s", flush=True)
            if rec is None:
                continue
            tm = rec.final.timings
            lp = any(k.startswith(("feasibility", "slack")) for k in tm)
            how = "regional" if "regional" in tm else "splitting" if "splitting" in tm and \
                not lp else "LP"
            rows.append((n, seed, rot, rec.rounds, f"{statistics.median(times):.1f}" + (f" ({min(times):.1f}-{max(times):.1f})" if reps > 1 else ""),
                         rec.stop_reason, how,
                         f"{statistics.median(finals):.2f}"))
            print(rows[-1], flush=True)
    lines = ["# settle against N", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/settle_scale.py {cmd}`", "",
             f"medians of {reps}" if reps > 1 else "one run each", "",
             "| N | seed | rotation | rounds | s | stop reason | final check by | final check s |",
             "|---:|---:|---|---:|---:|---|---|---:|"]
    lines += ["| " + " | ".join(str(v) for v in r) + " |" for r in rows]
    name = "settle-scale" + ("-square" if square else "") + ("-global" if glob else "") + \
        ("-seeds" if seeds != [1] else "")
    out = Path(__file__).parent / "results" / f"{name}.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
