"""Parallel rays from one side of a packing: which disk each ray hits first, and where. Used for
the top surface (surcharge loads, surface profile, heaps) and for the sides (side loads)."""
from __future__ import annotations

import numpy as np

from . import _core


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
    # per ray the largest reach, then the highest disk index among those that reach it
    hit, reach = _core.first_hits(across, along, radii, sign, float(lo), float(h), n_rays)
    rays = np.flatnonzero(hit >= 0)
    where[rays] = sign * reach[rays]
    return pos, hit, where
