"""Stability benchmark: stability.check's LP formulations against N (time and the LP's own
accuracy, the equilibrium residual of the returned forces over the total weight), and settle's
rounds (released disks, unbalanced against run time).

    python bench/bench_stability.py                 # check at N = 1e3, 3e3, 1e4; settle 1e3, 3e3
    python bench/bench_stability.py --n 1000 3000   # other sizes
    python bench/bench_stability.py --settle 10000  # also settle these sizes
    python bench/bench_stability.py --stable 100    # feasibility LP on stable packings: a
                                                    # 100 x 100 hexagonal lattice (and --settled N)
    python bench/bench_stability.py --highs-log 10000 locked   # HiGHS's own log of check
    python bench/bench_stability.py --settle-warm 1000 3000 --seeds 1 2 --reps 2
        # settle with each round's check cold (as before warm starts), warm with the feasibility
        # LP, and as settle runs it (warm=previous round, no feasibility LP), alternating

Packings: pack(N, "S", theta=0.4, seed=1). Writes bench/results/stability-run.md (--out):
bench/results/stability.md holds dated tables from its runs beside hand-written measurements,
so a new run does not overwrite it.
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
    "default (feasibility LP, then slack LP by interior point + crossover)": dict(),
    "feasibility, then slack LP (dual simplex, HiGHS's basis)":
        dict(feasibility_first=True, method="simplex", warm_start=False),
    "feasibility, then slack LP (primal simplex, deposition basis)":
        dict(feasibility_first=True, method="simplex", warm_start=True),
    "slack LP only (interior point + crossover)": dict(feasibility_first=False, method="ipm"),
}


FEASIBILITY = {  # on stable packings: how the feasibility LP is solved
    "interior point, no crossover, residual-checked (default)": dict(),
    "dual simplex (HiGHS's choice: the previous default)": dict(method="simplex"),
}


def hexagonal(k, theta=0.4):
    """A k-row hexagonal lattice of equal disks in a box of its width: stable at any theta."""
    r = 0.5
    c = [(r + 2 * r * i if row % 2 == 0 else 2 * r * (i + 1), r + row * np.sqrt(3) * r)
         for row in range(k) for i in range(k if row % 2 == 0 else k - 1)]
    n = len(c)
    return granpack.Packing(np.array(c), np.full(n, r), np.zeros(n, np.int8),
                            np.full((n, 2), granpack.NO_SUPPORT),
                            dict(width=2 * r * k, theta=theta, cohesion=0.0, gs=1.0, walls=True, n=n))


def highs_log(n, rot):
    """check with HiGHS's log on (where the time goes: presolve, IPM iterations, crossover)."""
    real = stability._new_highs

    def loud():
        h = real()
        set_ = h.setOptionValue
        h.setOptionValue = lambda k, v: set_(k, True if k == "output_flag" else v)
        return h

    stability._new_highs = loud
    p = granpack.pack(n, "S", theta=0.4, seed=1)
    r = stability.check(p, rotation=rot)
    print(r, r.timings)


def stable_rows(packings):
    lines = ["", "## check of stable packings: the feasibility LP", "",
             "| packing | N | contacts | rotation | feasibility LP | stable | residual / weight | "
             "time (s) | ratio to default |", "|---|---|---|---|---|---|---|---|---|"]
    for name, p in packings:
        m = len(p.contacts())
        for rot in ("locked", "free"):
            base = None
            for fname, kw in FEASIBILITY.items():
                t = time.perf_counter()
                r = stability.check(p, rotation=rot, **kw)
                t = time.perf_counter() - t
                base = base or t
                lines.append(f"| {name} | {p.n} | {m} | {rot} | {fname} | {r.stable} | "
                             f"{r.residual:.1e} | {t:.2f} | {t / base:.2f} |")
                print(lines[-1], flush=True)
    return lines


SETTLE_CHECKS = {  # how settle's per-round check is run: a change of the keywords settle passes
    "cold (as before: feasibility LP, then interior point)":
        lambda kw: {k: v for k, v in kw.items() if k not in ("warm", "feasibility_first")},
    "warm, with the feasibility LP": lambda kw: {k: v for k, v in kw.items() if k != "feasibility_first"},
    "warm, no feasibility LP (settle's default)": lambda kw: kw,
}


def settle_warm(sizes, seeds, reps, rotations=("locked",)):
    """settle with each variant of its per-round check, alternating; median total times."""
    real = stability.check
    lines = ["", "## settle: warm starts of the per-round check", "",
             "| N | seed | rotation | per-round check | rounds | stop | released | check time (s) | "
             "total (s), median | ratio to cold |", "|---|---|---|---|---|---|---|---|---|---|"]
    for n in sizes:
        for seed in seeds:
            p = granpack.pack(n, "S", theta=0.4, seed=seed)
            for rot in rotations:
                got = {name: [] for name in SETTLE_CHECKS}
                for _ in range(reps):
                    for name, change in SETTLE_CHECKS.items():
                        spent = []

                        def timed(q, change=change, spent=spent, **kw):
                            t = time.perf_counter()
                            r = real(q, **change(kw))
                            spent.append(time.perf_counter() - t)
                            return r

                        stability.check = timed
                        try:
                            t = time.perf_counter()
                            _, rec = settle(p, rotation=rot)
                            t = time.perf_counter() - t
                        finally:
                            stability.check = real
                        got[name].append((t, sum(spent), rec))
                base = float(np.median([g[0] for g in got[next(iter(got))]]))
                for name, g in got.items():
                    t, tc, rec = g[-1]
                    med = float(np.median([x[0] for x in g]))
                    lines.append(f"| {n} | {seed} | {rot} | {name} | {rec.rounds} | {rec.stop_reason} | "
                                 f"{int(rec.released.sum())} | {tc:.2f} | {med:.2f} | {med / base:.2f} |")
                    print(lines[-1], flush=True)
    return lines


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--stable", type=int, nargs="*", default=[],
                    help="k: a k x k hexagonal lattice")
    ap.add_argument("--settled", type=int, nargs="*", default=[],
                    help="N: pack(N) settled with rotation free")
    ap.add_argument("--highs-log", nargs=2, metavar=("N", "ROTATION"))
    ap.add_argument("--settle-warm", type=int, nargs="*", default=[],
                    help="N: settle with the per-round check cold and warm (only this table)")
    ap.add_argument("--seeds", type=int, nargs="*", default=[1])
    ap.add_argument("--reps", type=int, default=1)
    ap.add_argument("--rotations", nargs="*", default=["locked"])
    ap.add_argument("--n", type=int, nargs="*", default=[1000, 3000, 10000])
    ap.add_argument("--settle", type=int, nargs="*", default=[1000, 3000])
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "stability-run.md"))
    args = ap.parse_args(argv)
    if args.highs_log:
        return highs_log(int(args.highs_log[0]), args.highs_log[1])
    stability.check(hexagonal(3))  # HiGHS's first start (library load) is not timed
    if args.settle_warm:
        lines = settle_warm(args.settle_warm, args.seeds, args.reps, args.rotations)
        print("\n".join(lines))
        return
    lines = ["# Stability benchmark", "",
             f"`python bench/bench_stability.py --n {' '.join(map(str, args.n))} --settle "
             f"{' '.join(map(str, args.settle))}"
             + "".join(f" --{k} {' '.join(map(str, v))}" for k, v in
                       (("stable", args.stable), ("settled", args.settled)) if v)
             + f"` on {platform.processor() or platform.machine()}, "
             f"{time.strftime('%Y-%m-%d')}; packings `pack(N, \"S\", theta=0.4, seed=1)`. The "
             "machine's 2 cores were shared with other jobs: times are indicative, ratios are "
             "within one run.", "",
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
    packings = [(f"hexagonal {k} x {k}", hexagonal(k)) for k in args.stable]
    packings += [(f"pack({n}) settled (free)",
                  settle(granpack.pack(n, "S", theta=0.4, seed=1), rotation="free")[0])
                 for n in args.settled]
    if packings:
        lines += stable_rows(packings)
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
