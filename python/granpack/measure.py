"""Measurements on a packing (SPEC section 4), vectorised with NumPy.

The default measuring window, used everywhere (void ratio, reproduce, sweeps): the full box
width (with walls off, the horizontal extent of the disks) and heights from the floor up to
``median surface height - 4 r_max`` -- two of the largest diameters below the median of the top
surface profile, so that the rough top (valleys, perched towers) stays out of the window.
"""
from __future__ import annotations

import math

import numpy as np

from . import _validate
from ._rays import first_hits

WINDOW_RULE = "full width x [0, median surface height - 4 r_max]"
MAX_RAYS = 5e7  # surface rays (a few hundred MB of work arrays)


# -- exact disk / rectangle areas ------------------------------------------------------------
def _below_left(a, b, r):
    """Area of the disk of radius r at the origin with X <= a and Y <= b (exact)."""
    a, b = np.clip(a, -r, r), np.clip(b, -r, r)
    c = np.sqrt(np.maximum((r - b) * (r + b), 0.0))

    def S(t):  # integral of sqrt(r^2 - x^2) from -r to t: half the disk area left of x = t
        t = np.clip(t, -r, r)
        # r^2 phi - t s is the cap right of x = t; atan2 and the factored root stay accurate
        # near tangency, where arcsin(t / r) would lose half the digits.
        s = np.sqrt(np.maximum((r - t) * (r + t), 0.0))
        return 0.5 * (math.pi * r * r - (r * r * np.arctan2(s, t) - t * s))

    def part(lo, hi):  # [lo, hi] intersected with [-r, a]
        hi = np.minimum(hi, a)
        return np.maximum(hi - lo, 0.0), S(np.maximum(hi, lo)) - S(lo)

    full = b >= 0
    len_l, s_l = part(-r, -c)
    len_m, s_m = part(-c, c)
    len_r, s_r = part(c, r)
    return np.where(full, 2 * (s_l + s_r), 0.0) + b * len_m + s_m


def disk_rectangle_area(centers, radii, x0, x1, y0, y1) -> np.ndarray:
    """Exact area of each disk inside the rectangle [x0, x1] x [y0, y1]."""
    cx, cy, r = centers[:, 0], centers[:, 1], radii
    g = lambda x, y: _below_left(x - cx, y - cy, r)  # noqa: E731
    return np.maximum(g(x1, y1) - g(x0, y1) - g(x1, y0) + g(x0, y0), 0.0)


# -- surface, window, void ratio ------------------------------------------------------------
def _x_extent(packing):
    if packing.n == 0:
        raise ValueError("the packing is empty: nothing to measure")
    if packing.walls:
        return 0.0, packing.width
    return (float((packing.centers[:, 0] - packing.radii).min()),
            float((packing.centers[:, 0] + packing.radii).max()))


def surface_profile(packing, spacing: float | None = None):
    """Height of the top surface along x: (x, height), from vertical rays (0 where a ray meets
    only the floor)."""
    if packing.n == 0:
        raise ValueError("the packing is empty: no surface to measure")
    lo, hi = _x_extent(packing)
    spacing = float(packing.radii.min()) / 2 if spacing is None else _validate.real("spacing", spacing, lo=0, lo_open=True)
    if (hi - lo) / spacing > MAX_RAYS:
        raise ValueError(f"spacing = {spacing!r} needs {(hi - lo) / spacing:.3g} rays across "
                         f"[{lo!r}, {hi!r}]; at most {MAX_RAYS:.0e}: give a larger spacing")
    x, _, y = first_hits(packing.centers, packing.radii, "top", lo, hi, spacing)
    return x, np.nan_to_num(y, nan=0.0)


def default_window(packing):
    """(x0, x1, y0, y1) by the rule of this module (WINDOW_RULE)."""
    x0, x1 = _x_extent(packing)
    _, h = surface_profile(packing)
    top = float(np.median(h)) - 4.0 * float(packing.radii.max())
    if top <= 0:
        raise ValueError(f"the packing is too thin for the default window ({WINDOW_RULE}): "
                         f"give window=(x0, x1, y0, y1)")
    return x0, x1, 0.0, top


def check_window(window) -> tuple:
    """(x0, x1, y0, y1) as floats: finite, with x1 > x0 and y1 > y0 (else a ValueError)."""
    try:
        x0, x1, y0, y1 = (float(v) for v in window)
    except (TypeError, ValueError):
        raise ValueError(f"window must be (x0, x1, y0, y1), got {window!r}") from None
    if not all(map(math.isfinite, (x0, x1, y0, y1))):
        raise ValueError(f"window must be finite, got {window!r}")
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"window must have x1 > x0 and y1 > y0, got {window!r}")
    if not math.isfinite((x1 - x0) * (y1 - y0)):
        raise ValueError(f"window {window!r} has an area beyond double precision")
    return x0, x1, y0, y1


def void_ratio(packing, window=None) -> dict:
    """Void ratio e = void / solid and porosity n = e / (1 + e) in a window, exactly."""
    if window is None:
        window = default_window(packing)
    x0, x1, y0, y1 = check_window(window)
    solid = float(disk_rectangle_area(packing.centers, packing.radii, x0, x1, y0, y1).sum())
    area = (x1 - x0) * (y1 - y0)
    if solid <= 0:
        raise ValueError(f"window {window!r} holds no solid")
    e = (area - solid) / solid
    return {"e": e, "porosity": e / (1 + e), "solid": solid, "area": area,
            "window": (x0, x1, y0, y1)}


# -- contacts: coordination and fabric ------------------------------------------------------
def rattlers(packing, contacts=None) -> np.ndarray:
    """Disks without a load path: removed recursively while they have fewer than two contacts
    with what remains (floor and walls count). Returns a boolean mask."""
    c = packing.contacts() if contacts is None else contacts
    disk = c.j >= 0
    ii, jj = c.i[disk], c.j[disk]
    boundary = np.bincount(c.i[~disk], minlength=packing.n)
    alive = np.ones(packing.n, bool)
    while True:
        both = alive[ii] & alive[jj]
        count = boundary + np.bincount(ii[both], minlength=packing.n) + np.bincount(jj[both], minlength=packing.n)
        drop = alive & (count < 2)
        if not drop.any():
            return ~alive
        alive &= ~drop


def coordination(packing, contacts=None) -> dict:
    """Coordination number z (disk-disk contacts per disk), its distribution, and the same
    without rattlers; z_with_boundaries also counts floor and wall contacts."""
    c = packing.contacts() if contacts is None else contacts
    disk = c.j >= 0
    z = np.bincount(c.i[disk], minlength=packing.n) + np.bincount(c.j[disk], minlength=packing.n)
    rat = rattlers(packing, c)
    keep = ~rat
    both = disk.copy()
    both[disk] = keep[c.i[disk]] & keep[c.j[disk]]
    z_kept = (np.bincount(c.i[both], minlength=packing.n) + np.bincount(c.j[both], minlength=packing.n))[keep]
    return {"z": float(z.mean()) if packing.n else 0.0,
            "z_with_boundaries": float(c.per_disk(packing.n).mean()) if packing.n else 0.0,
            "z_without_rattlers": float(z_kept.mean()) if z_kept.size else 0.0,
            "rattler_fraction": float(rat.mean()) if packing.n else 0.0,
            "distribution": np.bincount(z).tolist(), "per_disk": z}


def fabric(packing, contacts=None, bins: int = 18) -> dict:
    """Contact-orientation histogram (disk-disk contacts, angles in [0, pi)) and the fabric
    tensor F = <n n>; the anisotropy a = 2 (F1 - F2) of its eigenvalues F1 >= F2 (trace 1), as
    in Rothenburg & Bathurst's E(theta) = [1 + a cos 2(theta - theta_a)] / (2 pi): 0 when
    isotropic, 2 when every contact points one way; and theta_a, the angle of the major axis
    from the horizontal (radians)."""
    bins = _validate.integer("bins", bins, lo=1)
    c = packing.contacts() if contacts is None else contacts
    n = c.normal[c.j >= 0]
    if n.shape[0] == 0:
        return {"tensor": np.full((2, 2), np.nan), "eigenvalues": (math.nan, math.nan),
                "anisotropy": math.nan, "direction": math.nan,
                "histogram": np.zeros(bins, np.int64), "edges": np.linspace(0, math.pi, bins + 1)}
    F = n.T @ n / n.shape[0]
    w, v = np.linalg.eigh(F)
    angle = np.mod(np.arctan2(n[:, 1], n[:, 0]), math.pi)
    hist, edges = np.histogram(angle, bins=bins, range=(0, math.pi))
    major = v[:, 1]
    return {"tensor": F, "eigenvalues": (float(w[1]), float(w[0])), "anisotropy": float(2 * (w[1] - w[0])),
            "direction": float(np.mod(math.atan2(major[1], major[0]), math.pi)),
            "histogram": hist, "edges": edges}


def stop_fractions(packing) -> dict:
    n = max(packing.n, 1)
    return {k: v / n for k, v in packing.stop_counts().items()}


# -- heaps -----------------------------------------------------------------------------------
def angle_of_repose(packing, band=(0.2, 0.8)) -> dict:
    """Angle of repose of a heap (degrees): straight lines fitted to the surface profile on each
    flank, between band[0] and band[1] of the heap's height; with each fit's standard error.

    A flank with fewer than 3 surface points in the band cannot be fitted: its angle and
    stderr are NaN ("not measurable"), ``{flank}_note`` says why, and ``mean`` is the other
    flank's. When neither flank can be fitted (a heap too small, or a tower) ``mean`` is NaN
    too, with ``mean_note``. In results files (``granpack run``) NaN is written as null."""
    x, h = surface_profile(packing)
    top = h.max()
    k = int(np.argmax(h))
    out = {}
    for name, sel in (("left", np.arange(x.size) < k), ("right", np.arange(x.size) > k)):
        m = sel & (h >= band[0] * top) & (h <= band[1] * top)
        if m.sum() < 3:
            out[name], out[f"{name}_stderr"] = math.nan, math.nan
            out[f"{name}_note"] = (f"not measurable: {int(m.sum())} surface points between "
                                   f"{band[0]:g} and {band[1]:g} of the height (3 needed)")
            continue
        coef, cov = np.polyfit(x[m], h[m], 1, cov=True)
        slope, err = abs(coef[0]), math.sqrt(cov[0, 0])
        out[name] = math.degrees(math.atan(slope))
        out[f"{name}_stderr"] = math.degrees(err / (1 + slope * slope))
        out[f"{name}_line"] = (float(coef[0]), float(coef[1]))  # height = a x + b, for figures
    sides = [v for v in (out["left"], out["right"]) if math.isfinite(v)]
    out["mean"] = float(np.mean(sides)) if sides else math.nan
    if not sides:
        out["mean_note"] = (f"not measurable: neither flank has 3 surface points between "
                            f"{band[0]:g} and {band[1]:g} of the height (a heap too small, or a "
                            "tower)")
    out["spread"] = abs(out["left"] - out["right"]) / 2  # NaN unless both flanks were fitted
    out["height"] = float(top)
    return out


# -- random numbers (the paper's Fig. 7) -------------------------------------------------------
def random_check(draws, bins: int = 10) -> dict:
    """Histogram of uniform draws on [0, 1) and Pearson's chi-square against uniformity, with a
    p-value from the Wilson-Hilferty approximation of the chi-square distribution."""
    try:
        u = np.asarray(draws, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"draws must be an array of numbers, got {draws!r}") from None
    bins = _validate.integer("bins", bins, lo=2)
    if u.size == 0:
        raise ValueError("draws is empty")
    k = _validate.first_bad(~((u >= 0) & (u < 1)))
    if k is not None:
        raise ValueError(f"draws[{k}] = {float(u[k])!r} is not a uniform draw in [0, 1)")
    counts, edges = np.histogram(u, bins=bins, range=(0.0, 1.0))
    expected = u.size / bins
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    k = bins - 1
    z = ((chi2 / k) ** (1 / 3) - (1 - 2 / (9 * k))) / math.sqrt(2 / (9 * k))
    return {"counts": counts, "edges": edges, "chi2": chi2, "dof": k,
            "p_value": 0.5 * math.erfc(z / math.sqrt(2)), "n": int(u.size)}


def summary(packing, window=None, contacts=None) -> dict:
    """Scalar measurements of a packing (for scenes, reports and sweeps)."""
    c = packing.contacts() if contacts is None else contacts
    out = {"n": packing.n, "height": packing.height}
    # no fallback to NaN: a bad window, or a packing too thin for the default one, is an error
    v = void_ratio(packing, window)
    out.update(e=v["e"], porosity=v["porosity"], window=list(v["window"]))
    z = coordination(packing, c)
    f = fabric(packing, c)
    out.update(z=z["z"], z_without_rattlers=z["z_without_rattlers"],
               rattler_fraction=z["rattler_fraction"], anisotropy=f["anisotropy"],
               fabric_direction=f["direction"])
    out.update({f"stop_{k}": v for k, v in stop_fractions(packing).items()})
    return out
