"""Sweep benchmark: throughput of 1,000 packings of 10^3 disks (with measurements) on a Dask
LocalCluster of 1 and 2 worker processes, against the same tasks in a plain loop.

    python bench/bench_sweep.py             # 1,000 tasks, 3 repeats (~1 minute)
    python bench/bench_sweep.py --tasks 200

Reports medians; cluster start-up is timed apart from the sweep. Writes bench/results/sweep.md.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

from granpack import sweep


def spec(n_tasks: int) -> dict:
    return {"name": "bench", "base": {"pack": {"n": 1000, "gradation": "G", "r_max": 0.02},
                                      "measure": {}},
            "axes": {"pack.theta": [0.0, 0.4]}, "seeds": n_tasks // 2}


def main():
    from dask.distributed import Client, LocalCluster

    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "sweep.md"))
    args = ap.parse_args()
    s = sweep.from_dict(spec(args.tasks))
    n = len(s.tasks)
    loop = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        rows = [sweep.run_task(s.base, task) for task in s.tasks]
        loop.append(time.perf_counter() - t)
    assert all(not r["error"] for r in rows)
    results = {"loop": statistics.median(loop)}
    startup = {}
    for workers in (1, 2):
        t = time.perf_counter()
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            startup[workers] = time.perf_counter() - t
            sweep.run(spec(20), client, progress=False)  # warm the workers (imports)
            times = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                df = sweep.run(s, client, progress=False)
                times.append(time.perf_counter() - t)
            assert (df["error"] == "").all() and len(df) == n
        results[workers] = statistics.median(times)
        print(f"{workers} worker(s): {results[workers]:.2f} s", flush=True)
    over = (results[1] - results["loop"]) / n
    lines = [
        f"Measured {time.strftime('%Y-%m-%d')} on {platform.machine()} ({os.cpu_count()} cores), "
        f"command `python bench/bench_sweep.py --tasks {args.tasks}`: {n} tasks, each "
        "`pack(1000, 'G', r_max=0.02, theta in {0, 0.4})` plus `measure.summary`; medians of "
        f"{args.repeats}.", "",
        "| engine | time | tasks/s | per task |", "|---|---:|---:|---:|",
        f"| plain loop (one process) | {results['loop']:.2f} s | {n / results['loop']:.0f} | {1e3 * results['loop'] / n:.2f} ms |",
        f"| LocalCluster, 1 worker | {results[1]:.2f} s | {n / results[1]:.0f} | {1e3 * results[1] / n:.2f} ms |",
        f"| LocalCluster, 2 workers | {results[2]:.2f} s | {n / results[2]:.0f} | {1e3 * results[2] / n:.2f} ms |",
        "",
        f"Scaling 1 → 2 workers: {results[1] / results[2]:.2f}x. Dask's overhead per task against "
        f"the plain loop: {1e3 * over:.2f} ms. Cluster start-up (not in the times above): "
        f"{startup[1]:.1f} s for 1 worker, {startup[2]:.1f} s for 2.",
    ]
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
