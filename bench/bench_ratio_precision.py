"""Contact precision against the radius ratio: small disks poured onto big ones.

    python bench/bench_ratio_precision.py [--n 1500] [--ratios 1e2,1e3,...]

Four big disks (R = 0.1) lie on the floor of a unit box; n small disks (r = R / ratio) are
dropped over the cusps between them, frictionless (they slide on the big disks and pile up in
the cusps) and with theta = 0.4 (they also perch). Reported, relative to r_i + r_j:
the largest overlap of any pair, the largest gap between a disk and a support it records, the
number of recorded disk supports farther than the contact rule (Packing.contacts) allows, and
the share of cradled disks whose second support is off by more than 1e-9.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial import cKDTree

import granpack


def scene(ratio: float, n: int, theta: float, seed: int = 0):
    big_r = 0.1
    big = granpack.deposit([big_r] * 4, [0.1, 0.3, 0.5, 0.7])
    r = big_r / ratio
    rng = np.random.default_rng(seed)
    cusp = rng.choice([0.2, 0.4, 0.6], n)
    x = cusp + rng.uniform(-0.02, 0.02, n)
    return granpack.deposit(np.full(n, r), x, theta=theta, onto=big)


def measure(p: granpack.Packing):
    c, r = p.centers, p.radii
    big = np.flatnonzero(r == r.max())
    small = np.flatnonzero(r < r.max())
    worst_overlap = 0.0
    # small-small pairs
    if small.size:
        tree = cKDTree(c[small])
        pairs = tree.query_pairs(2.5 * r[small].max(), output_type="ndarray")
        if len(pairs):
            i, j = small[pairs[:, 0]], small[pairs[:, 1]]
            g = (np.hypot(*(c[i] - c[j]).T) - (r[i] + r[j])) / (r[i] + r[j])
            worst_overlap = max(worst_overlap, -g.min())
    for b in big:
        others = np.arange(p.n) != b
        g = (np.hypot(*(c[others] - c[b]).T) - (r[others] + r[b])) / (r[others] + r[b])
        worst_overlap = max(worst_overlap, -g.min())
    sup_gap, off, cradled_off, n_cradled = 0.0, 0, 0, 0
    for k in range(p.n):
        for slot, s in enumerate(p.supports[k]):
            if s < 0:
                continue
            g = abs(np.hypot(*(c[k] - c[s])) - (r[k] + r[s])) / (r[k] + r[s])
            sup_gap = max(sup_gap, g)
            if p.stop[k] == "cradled" and slot == 1:
                n_cradled += 1
                cradled_off += g > 1e-9
    con = p.contacts()
    have = set(zip(con.i.tolist(), con.j.tolist()))
    for k in range(p.n):
        for s in p.supports[k]:
            if s >= 0 and (int(s), k) not in have:
                off += 1
    return worst_overlap, sup_gap, off, cradled_off, n_cradled


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1500)
    ap.add_argument("--ratios", default="1e2,1e3,1e4,1e5,1e6,1e7")
    args = ap.parse_args()
    print(f"granpack {granpack.__file__}")
    print("| ratio | theta | max overlap / (ri+rj) | max support gap / (ri+rj) | supports not in contacts() "
          "| cradled off > 1e-9 | time s |")
    print("|---|---|---|---|---|---|---|")
    for ratio in [float(v) for v in args.ratios.split(",")]:
        for theta in (0.0, 0.4):
            t = time.perf_counter()
            try:
                p = scene(ratio, args.n, theta)
            except ValueError as e:
                print(f"| {ratio:.0e} | {theta} | refused: {e} |")
                continue
            dt = time.perf_counter() - t
            ov, sg, off, co, nc = measure(p)
            print(f"| {ratio:.0e} | {theta} | {ov:.2e} | {sg:.2e} | {off} | {co}/{nc} | {dt:.2f} |")


if __name__ == "__main__":
    main()
