"""Settling of two deposited packings in both rotation modes: rounds, run time, stop reason,
unbalanced before -> after (the cases issue 9 names: a frictionless box that stalled, and the
theta 0.4 packing of 10^3 disks).

    python bench/settle_packs.py      # ~1 minute
"""
import time

import granpack as g
from granpack.settle import settle

for n, theta in ((400, 0.0), (1000, 0.4)):
    p = g.pack(n, "S", theta=theta, seed=1)
    for rot in ("locked", "free"):
        t0 = time.perf_counter()
        q, rec = settle(p, rotation=rot)
        print(f"pack({n}, 'S', theta={theta}, seed=1) {rot}: rounds {rec.rounds}, "
              f"{time.perf_counter() - t0:.1f} s, {rec.stop_reason}, "
              f"unbalanced {rec.unbalanced[0]:.3g} -> {rec.unbalanced[-1]:.3g}", flush=True)
