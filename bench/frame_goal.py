"""The dense-frame goal of issue 11: the whole `frame.analyze` of 10^5 one-size frictionless disks
(200 k contacts) in <= 2 s with backward error <= 1e-15. Repeats the analysis and the bare
factorisation and prints best and median times, the factor's flops (from the column counts of L)
and the flop rate of the best run (best: the run least disturbed on a shared machine).

    python bench/frame_goal.py [--repeats 5] [--ordering auto]
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import numpy as np

import granpack
from granpack import _core, frame


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--ordering", default="auto")
    ap.add_argument("--n", type=int, default=100_000)
    args = ap.parse_args()
    n = args.n
    print(f"load average {os.getloadavg()} on {os.cpu_count()} cores", flush=True)
    p = granpack.pack(n, "S", r_max=0.4 / math.sqrt(n), theta=0.0, seed=1)
    kw = dict(G=1e6, nu=0.3, P=0.01)
    whole, cpu, bwd = [], [], []
    for _ in range(args.repeats):
        t, c = time.perf_counter(), time.thread_time()
        res = frame.analyze(p, ordering=args.ordering, **kw)
        whole.append(time.perf_counter() - t)
        cpu.append(time.thread_time() - c)
        bwd.append(res.backward_error)
    m = frame.members(p, **kw)
    c = m["contacts"]
    stages = {k: [] for k in ("order", "analyse", "assemble", "factorise")}
    flops, build_cpu = 0.0, []
    for _ in range(args.repeats):
        t = time.thread_time()
        fr = _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0], c.normal[:, 1],
                         m["length"], m["K"], m["L_t"], np.zeros(len(c), np.uint8), False,
                         args.ordering, False, 1)
        build_cpu.append(time.thread_time() - t)  # order + assemble + analyse + factorise
        stages["order"].append(fr.order_time)
        for k, v in fr.timings.items():
            stages[k].append(v)
        flops = fr.factor_flops
        del fr
    print(f"N = {n:,} (S, theta 0), {len(c):,} contacts, ordering {args.ordering!r}, {args.repeats} runs")
    print(f"whole frame.analyze: best {min(whole):.2f} s, median {statistics.median(whole):.2f} s "
          f"(thread CPU: best {min(cpu):.2f} s, median {statistics.median(cpu):.2f} s); "
          f"backward error <= {max(bwd):.1e}")
    for k, v in stages.items():
        print(f"  {k:10s} best {min(v) * 1e3:7.0f} ms, median {statistics.median(v) * 1e3:7.0f} ms")
    best = min(stages["factorise"])
    print(f"factorisation: {flops / 1e9:.2f} GFlop, {flops / best / 1e9:.2f} GFlop/s in the best run "
          f"(wall); at least {flops / min(build_cpu) / 1e9:.2f} GFlop/s of thread CPU (the whole "
          f"build, {min(build_cpu):.2f} s CPU at best, counted as factorisation)")


if __name__ == "__main__":
    main()
