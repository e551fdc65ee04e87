"""Deposition speed of two builds, interleaved (the scenes of bench_deposition.py at N = 1e5).

    python bench/ab_deposition.py PYTHON_BEFORE PYTHON_AFTER [REPEATS]

Each repeat starts one child per interpreter (alternating), which deposits 3 times and reports
its fastest; the medians over repeats are compared (and the minima, beside them).
"""
import subprocess, sys, json, statistics
CHILD = r'''
import sys, time, json, numpy as np, granpack
n, ratio, theta, k = json.loads(sys.argv[1])
rng = np.random.default_rng(12345)
r_max = 0.5 / np.sqrt(n)
r = r_max * (np.ones(n) if ratio == 1 else rng.uniform(1.0 / ratio, 1.0, n))
x = r + rng.random(n) * (1.0 - 2.0 * r)
ts = []
for _ in range(k):
    t = time.perf_counter(); p = granpack.deposit(r, x, theta=theta); ts.append(time.perf_counter() - t)
print(json.dumps(min(ts)))
'''
pys = {"before": sys.argv[1], "after": sys.argv[2]}
reps = int(sys.argv[3]) if len(sys.argv) > 3 else 5
cfgs = [[100000, 1, 0.0], [100000, 4, 0.4], [100000, 20, 0.0], [100000, 20, 0.4], [100000, 100, 0.4]]
for cfg in cfgs:
    times = {k: [] for k in pys}
    for _ in range(reps):
        for k, py in pys.items():
            out = subprocess.run([py, "-c", CHILD, json.dumps(cfg + [3])], capture_output=True, text=True, check=True)
            times[k].append(json.loads(out.stdout))
    b, a = statistics.median(times["before"]), statistics.median(times["after"])
    mb, ma = min(times["before"]), min(times["after"])
    print(f"n={cfg[0]} ratio={cfg[1]} theta={cfg[2]}: median before {b:.3f} s, after {a:.3f} s, after/before {a/b:.3f}; min {mb:.3f} / {ma:.3f} = {ma/mb:.3f}", flush=True)
