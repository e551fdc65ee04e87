# `_core.deposit` on the issue-11 scene (1e5 disks, radii U[0.02, 0.08], theta 0.4, square box),
# best of 3 wall and thread-CPU seconds as JSON:  python bench/profile/core_scene.py [N]
import sys, time, json, numpy as np
from granpack import _core
n = int(sys.argv[1]) if len(sys.argv) > 1 else 100000
rng = np.random.default_rng(12345)
mean_r2 = (0.08**3 - 0.02**3) / (3 * 0.06)
width = float(np.sqrt(n * np.pi * mean_r2 / 0.64))
r = rng.uniform(0.02, 0.08, n); x = r + rng.random(n) * (width - 2 * r)
e0, e1 = np.zeros(0), np.zeros((0, 2))
ts, cs = [], []
for _ in range(3):
    t, c = time.perf_counter(), time.thread_time()
    out = _core.deposit(r, x, width, 0.4, 0.0, 1.0, True, e0, e1, np.zeros(0, np.int8), np.zeros((0, 2), np.int64), None)
    ts.append(time.perf_counter() - t); cs.append(time.thread_time() - c)
print(json.dumps([min(ts), min(cs)]))
