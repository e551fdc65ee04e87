"""Deposition benchmark: run time, disks/s and peak memory of the C++ engine against N, radius
ratio and friction, and beside them the error against the pure-Python oracle.

    python bench/bench_deposition.py            # full table (N = 1e3 .. 1e6), ~2 minutes
    python bench/bench_deposition.py --quick    # N <= 1e4

Each configuration runs in a fresh subprocess (so peak memory is its own), repeats the deposit
and quotes the median. The error column is the maximum centre deviation from the oracle: a whole
replay where the oracle is feasible (N <= 1000), else disk by disk (the oracle places disk k onto
the engine's first k disks, SPEC 3.8) on a sample of disks. Writes bench/results/deposition.md.
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
import numpy as np
import granpack
n, ratio, theta, repeats, samples = json.loads(sys.argv[1])
rng = np.random.default_rng(12345)
r_max = 0.5 / np.sqrt(n)
r = r_max * (np.ones(n) if ratio == 1 else rng.uniform(1.0 / ratio, 1.0, n))
x = r + rng.random(n) * (1.0 - 2.0 * r)
def rss_mb():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize() / 2**20
base = rss_mb()
times = []
p = None
for _ in range(repeats):
    p = None
    t = time.perf_counter(); p = granpack.deposit(r, x, theta=theta); times.append(time.perf_counter() - t)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
out = {"times": times, "peak_mb": peak, "height": p.height}
if n <= 1000:
    t = time.perf_counter(); q = granpack.oracle.deposit(r, x, theta=theta); out["oracle_s"] = time.perf_counter() - t
    out["err"] = float(np.abs(q.centers - p.centers).max()); out["err_kind"] = "replay"
    out["same_stops"] = bool((q.stop_code == p.stop_code).all())
else:
    ks = sorted(set(rng.integers(n // 2, n, samples).tolist()))
    err, same, t = 0.0, True, time.perf_counter()
    for k in ks:
        q = granpack.oracle.deposit(r[k:k+1], x[k:k+1], theta=theta, onto=p.first(k))
        err = max(err, float(np.abs(q.centers[k] - p.centers[k]).max())); same &= bool(q.stop_code[k] == p.stop_code[k])
    out["oracle_s"] = (time.perf_counter() - t) / len(ks); out["err"] = err; out["err_kind"] = f"{len(ks)} disks"
    out["same_stops"] = same
print(json.dumps(out))
"""


def run(n, ratio, theta, repeats, samples):
    res = subprocess.run([sys.executable, "-c", CHILD, json.dumps([n, ratio, theta, repeats, samples])],
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "deposition.md"))
    args = ap.parse_args()
    sizes = [1_000, 10_000] if args.quick else [1_000, 10_000, 100_000, 1_000_000]
    rows = []
    for n in sizes:
        for ratio in ([1, 4, 20] + ([100] if n >= 100_000 else [])):
            for theta in (0.0, 0.4):
                repeats = 7 if n <= 10_000 else (5 if n <= 100_000 else 3)
                samples = 20 if n <= 100_000 else 5
                o = run(n, ratio, theta, repeats, samples)
                t = statistics.median(o["times"])
                rows.append((n, ratio, theta, t, n / t, o["peak_mb"], o["err"], o["err_kind"],
                             o["same_stops"], o["oracle_s"]))
                print(f"N={n:>9,} ratio 1:{ratio:<3} theta {theta:.1f}: {t * 1e3:9.2f} ms "
                      f"({n / t / 1e6:.2f} M disks/s), peak {o['peak_mb']:6.1f} MB, "
                      f"oracle err {o['err']:.1e} ({o['err_kind']})", flush=True)
    head = ("| N | radius ratio | theta | median time | disks/s | peak memory | max deviation from "
            "oracle | stop reasons equal | oracle time |\n|---:|---:|---:|---:|---:|---:|---:|:---:|---:|\n")
    lines = [f"| {n:,} | 1:{ratio} | {theta:.1f} | {t * 1e3:.1f} ms | {rate / 1e6:.2f} M | "
             f"{mb:.1f} MB | {err:.1e} ({kind}) | {'yes' if same else 'NO'} | "
             f"{os_ * 1e3:.0f} ms{'' if kind == 'replay' else ' per disk'} |"
             for n, ratio, theta, t, rate, mb, err, kind, same, os_ in rows]
    meta = (f"Measured {time.strftime('%Y-%m-%d')} on {platform.processor() or platform.machine()}, "
            f"Python {platform.python_version()}, command `python bench/bench_deposition.py"
            f"{' --quick' if args.quick else ''}`. Radii uniform in [r_max/ratio, r_max] "
            f"(ratio 1: one size), r_max = 0.5/sqrt(N), box width 1, C = 0.\n\n")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(meta + head + "\n".join(lines) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
