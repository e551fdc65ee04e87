"""One-off comparison: METIS nested dissection (through pymetis, not a granpack dependency)
against granpack's default ordering, on the dense 10^5-disk frame (one size, theta 0).

    pip install pymetis && python bench/try_metis.py

METIS orders the disk graph; the packing's disks are renumbered in that order and analysed with
ordering="natural", so SimplicialLDLT factors in METIS's order.
"""
import math
import time

import numpy as np

import granpack
from granpack import frame
from granpack.packing import Packing

try:
    import pymetis
except ImportError:  # pragma: no cover
    raise SystemExit("this comparison needs pymetis: pip install pymetis")

n = 100_000
p = granpack.pack(n, "S", r_max=0.4 / math.sqrt(n), theta=0.0, seed=1)
c = p.contacts()
disk = c.j >= 0
t = time.perf_counter()
adjacency = [[] for _ in range(n)]
for a, b in zip(c.i[disk].tolist(), c.j[disk].tolist()):
    adjacency[a].append(b)
    adjacency[b].append(a)
perm, _ = pymetis.nested_dissection(adjacency=adjacency)
t_metis = time.perf_counter() - t
perm = np.asarray(perm)
renumbered = Packing(p.centers[perm], p.radii[perm], p.stop_code[perm], p.supports[perm], p.params)
for name, packing, ordering in (("METIS (pymetis)", renumbered, "natural"), ("granpack auto", p, "auto")):
    t = time.perf_counter()
    res = frame.analyze(packing, G=1e6, nu=0.3, P=0.01, ordering=ordering)
    total = time.perf_counter() - t + (t_metis if ordering == "natural" else 0.0)
    print(f"{name}: nnz(L) {res.factor_nonzeros:,}, factorise {res.timings['factorise']:.2f} s, "
          f"whole analysis {total:.2f} s" + (f" (METIS ordering {t_metis:.2f} s)" if ordering == "natural" else ""))
