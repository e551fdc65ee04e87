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
    disk = np.repeat(np.arange(len(radii)), count)
    ray = np.repeat(k_lo, count) + (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count))
    off = pos[ray] - across[disk]
    reach = sign * along[disk] + np.sqrt(np.maximum(radii[disk] ** 2 - off**2, 0.0))
    order = np.lexsort((reach, ray))
    last = np.flatnonzero(np.r_[ray[order][1:] != ray[order][:-1], True])
    rays = ray[order][last]
    hit[rays] = disk[order][last]
    where[rays] = sign * reach[order][last]
    return pos, hit, where
