"""Angle of repose after settling: 300-disk heaps (r = 0.015, drop window [0.45, 0.55], open floor),
theta in {0, 0.2, 0.4, 0.6}, seeds 0-2, outline slope atan(height / half base), settle with
max_rounds = 20 in both rotation modes. Prints mean +- sd and how settling stopped.

    python bench/repose_settled.py      # ~3 minutes
"""
import granpack as g, math, numpy as np, time
from granpack.settle import settle
from granpack import measure
def outline(q):
    floor = q.centers[:, 1] - q.radii <= 1e-9
    base = float((q.centers[floor, 0] + q.radii[floor]).max() - (q.centers[floor, 0] - q.radii[floor]).min())
    return math.degrees(math.atan(q.height / (base / 2)))
t0=time.time()
for th in (0.0, 0.2, 0.4, 0.6):
    res={"unsettled":[], "locked":[], "free":[]}; ends={"locked":[], "free":[]}
    for s in range(3):
        h=g.pack(300,'S',r_max=0.015,theta=th,walls=False,drop_window=(0.45,0.55),seed=s)
        res["unsettled"].append(outline(h))
        for rot in ("locked","free"):
            q,rec=settle(h,rotation=rot,max_rounds=20); res[rot].append(outline(q)); ends[rot].append(rec.stop_reason)
    print(th, {k: f"{np.mean(v):.1f} ± {np.std(v, ddof=1):.1f}" for k,v in res.items()}, ends, flush=True)
print("total", round(time.time()-t0), "s")
