"""Parallel rays from one side of a packing: which disk each ray hits first, and where. Used for
the top surface (surcharge loads, surface profile, heaps) and for the sides (side loads)."""
from __future__ import annotations

import numpy as np


def first_hits(centers, radii, side: str, lo: float, hi: float, spacing: float):
    """Rays spread evenly over [lo, hi] across their direction, coming from +y ("top"), +x
    ("right") or -x ("left"). Returns (ray positions, hit disk or -1, hit coordinate along the
    ray direction, NaN where nothing is hit)."""
    if side not in ("top", "left", "right"):
        raise ValueError(f"side must be 'top', 'left' or 'right', got {side!r}")
    n_rays = max(1, int(np.ceil((hi - lo) / spacing)))
    h = (hi - lo) / n_rays
    pos = lo + (np.arange(n_rays) + 0.5) * h
    hit = np.full(n_rays, -1, np.int64)
    where = np.full(n_rays, np.nan)
    if len(radii) == 0 or hi <= lo:
        return pos, hit, where
    across, along = (centers[:, 0], centers[:, 1]) if side == "top" else (centers[:, 1], centers[:, 0])
    sign = -1.0 if side == "left" else 1.0  # rays come from +infinity along sign * `along`
    k_lo = np.clip(np.ceil((across - radii - lo) / h - 0.5), 0, n_rays).astype(np.int64)
    k_hi = np.clip(np.floor((across + radii - lo) / h - 0.5), -1, n_rays - 1).astype(np.int64)
    count = np.maximum(k_hi - k_lo + 1, 0)
    count[~_may_be_first(along * sign, across, radii, k_lo, k_hi, count, pos, lo, h)] = 0
    disk = np.repeat(np.arange(len(radii)), count)
    ray = np.repeat(k_lo, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
    off = pos[ray] - across[disk]
    reach = sign * along[disk] + np.sqrt(np.maximum(radii[disk] ** 2 - off**2, 0.0))
    # per ray the largest reach, then the highest disk index among those that reach it (the
    # same as the last of a stable sort by (ray, reach)): two scatters, no sort
    best = np.full(n_rays, -np.inf)
    np.maximum.at(best, ray, reach)
    top = reach == best[ray]
    np.maximum.at(hit, ray[top], disk[top])
    rays = np.flatnonzero(hit >= 0)
    where[rays] = sign * best[rays]
    return pos, hit, where


def _may_be_first(height, across, radii, k_lo, k_hi, count, pos, lo, h):
    """Disks that can be hit first by some ray of their span, a superset (exact: no first hit is
    lost). Each disk's reach at the few rays nearest its centre is a lower bound on the first
    hit there; a disk whose top (height + r) lies below the smallest such bound over its whole
    span (a range minimum, from a sparse table) is hidden from every ray of its span."""
    n_rays = pos.size
    kc = np.clip(np.rint((across - lo) / h - 0.5), 0, n_rays - 1).astype(np.int64)
    bound = np.full(n_rays, -np.inf)
    for d in (-2, -1, 0, 1, 2):
        k = np.clip(kc + d, 0, n_rays - 1)
        off = pos[k] - across
        inside = (np.abs(off) <= radii) & (k >= k_lo) & (k <= k_hi)
        np.maximum.at(bound, k[inside], height[inside]
                      + np.sqrt(np.maximum(radii[inside] ** 2 - off[inside] ** 2, 0.0)))
    table = [bound]  # table[j][i] = min(bound[i : i + 2^j])
    while 2 ** len(table) <= n_rays:
        prev, half = table[-1], 2 ** (len(table) - 1)
        table.append(np.minimum(prev[:-half], prev[half:]))
    a = np.clip(k_lo, 0, n_rays - 1)
    b = np.clip(k_hi, a, n_rays - 1)
    j = np.floor(np.log2(b - a + 1)).astype(np.int64)
    lower = np.full(a.size, -np.inf)
    for level in np.unique(j):
        m = j == level
        t = table[level]
        lower[m] = np.minimum(t[a[m]], t[b[m] - 2 ** level + 1])
    return (count > 0) & (height + radii >= lower)
