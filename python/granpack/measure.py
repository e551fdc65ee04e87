"""Measurements on a packing (SPEC section 4): NumPy, and C++ where a loop runs over disks or contacts.

The default measuring window, used everywhere (void ratio, reproduce, sweeps): the full box
width (with walls off, the horizontal extent of the disks) and heights from the floor up to
``median surface height - 4 r_max`` -- two of the largest diameters below the median of the top
surface profile, so that the rough top (valleys, perched towers) stays out of the window.
"""
from __future__ import annotations

import math

import numpy as np

from . import _core, _validate
from ._rays import first_hits

WINDOW_RULE = "full width x [0, median surface height - 4 r_max]"
MAX_RAYS = 5e7  # surface rays (a few hundred MB of work arrays)
# Histogram bins (fabric, random_check): a counts and an edges array of this size are 16 MB.
# A million bins resolve orientations to 3e-6 rad and already leave a chi-square of 10^6 draws
# with expected counts of 1; more only exhaust memory (bins=10**12 would need 8 TB).
MAX_BINS = 10**6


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
    """Exact area of each disk inside the rectangle [x0, x1] x [y0, y1].

    Parameters
    ----------
    centers : (N, 2) array of float
        Disk centres.
    radii : (N,) array of float
        Disk radii.
    x0, x1, y0, y1 : float
        The rectangle.

    Returns
    -------
    (N,) ndarray of float
        The area of each disk inside the rectangle (analytic, no pixels).

    Examples
    --------
    >>> import numpy as np
    >>> from granpack import measure
    >>> a = measure.disk_rectangle_area(np.array([[0.0, 0.0]]), np.array([1.0]), 0, 2, 0, 2)
    >>> bool(np.isclose(a[0], np.pi / 4))
    True
    """
    cx, cy, r = centers[:, 0], centers[:, 1], radii
    # a disk inside the rectangle has its whole area, one outside none; only those across an
    # edge need the closed form
    inside = (cx - r >= x0) & (cx + r <= x1) & (cy - r >= y0) & (cy + r <= y1)
    cut = ~inside & (cx + r > x0) & (cx - r < x1) & (cy + r > y0) & (cy - r < y1)
    out = np.where(inside, math.pi * r * r, 0.0)
    cx, cy, r = cx[cut], cy[cut], r[cut]
    g = lambda x, y: _below_left(x - cx, y - cy, r)  # noqa: E731
    out[cut] = np.maximum(g(x1, y1) - g(x0, y1) - g(x1, y0) + g(x0, y0), 0.0)
    return out


# -- surface, window, void ratio ------------------------------------------------------------
def _x_extent(packing):
    if packing.n == 0:
        raise ValueError("the packing is empty: nothing to measure")
    if packing.walls or packing.periodic:
        return 0.0, packing.width
    return (float((packing.centers[:, 0] - packing.radii).min()),
            float((packing.centers[:, 0] + packing.radii).max()))


def surface_profile(packing, spacing: float | None = None):
    """Height of the top surface along x, from vertical rays.

    Parameters
    ----------
    packing : Packing
    spacing : float, optional
        Distance between rays (length); default: half the smallest radius.

    Returns
    -------
    x, height : ndarray of float
        The rays' abscissae and the height of the first disk each meets (0 where a ray meets
        only the floor).

    Raises
    ------
    ValueError
        An empty packing, or a spacing that needs more than ``MAX_RAYS`` rays.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> x, h = measure.surface_profile(p)
    >>> bool(h.max() <= p.height)
    True
    """
    if packing.n == 0:
        raise ValueError("the packing is empty: no surface to measure")
    lo, hi = _x_extent(packing)
    spacing = float(packing.radii.min()) / 2 if spacing is None else _validate.real("spacing", spacing, lo=0, lo_open=True)
    if (hi - lo) / spacing > MAX_RAYS:
        raise ValueError(f"spacing = {spacing!r} needs {(hi - lo) / spacing:.3g} rays across "
                         f"[{lo!r}, {hi!r}]; at most {MAX_RAYS:.0e}: give a larger spacing")
    c, r = _images(packing, -1.0, packing.width + 1.0) if packing.periodic else (packing.centers, packing.radii)
    x, _, y = first_hits(c, r, "top", lo, hi, spacing)
    return x, np.nan_to_num(y, nan=0.0)


def _images(packing, x0, x1):
    """Periodic: the disks and those of their images one period over that reach into
    [x0, x1] (a window at most one period wide, starting in [0, width))."""
    c, r, w = packing.centers, packing.radii, packing.width
    parts_c, parts_r = [c], [r]
    for k in (-1, 1, 2):
        xs = c[:, 0] + k * w
        m = (xs + r > x0) & (xs - r < x1)
        if m.any():
            parts_c.append(np.column_stack([xs[m], c[m, 1]]))
            parts_r.append(r[m])
    return np.concatenate(parts_c), np.concatenate(parts_r)


def default_window(packing):
    """The default measuring window, by the rule of this module (``WINDOW_RULE``).

    Parameters
    ----------
    packing : Packing

    Returns
    -------
    (x0, x1, y0, y1) : tuple of float
        The full box width (with walls off, the disks' horizontal extent) by
        [0, median surface height - 4 r_max].

    Raises
    ------
    ValueError
        An empty packing.
    """
    x0, x1 = _x_extent(packing)
    _, h = surface_profile(packing)
    top = float(np.median(h)) - 4.0 * float(packing.radii.max())
    if top <= 0:
        raise ValueError(f"the packing is too thin for the default window ({WINDOW_RULE}): "
                         f"give window=(x0, x1, y0, y1)")
    return x0, x1, 0.0, top


def check_window(window) -> tuple:
    """A measuring window as four floats, checked.

    Parameters
    ----------
    window : sequence of 4 numbers
        (x0, x1, y0, y1).

    Returns
    -------
    (x0, x1, y0, y1) : tuple of float

    Raises
    ------
    ValueError
        Not four numbers, not finite, x1 <= x0 or y1 <= y0, or an area beyond double precision.
    """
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
    """Void ratio e = void / solid and porosity n = e / (1 + e) in a window, exactly.

    Parameters
    ----------
    packing : Packing
    window : (x0, x1, y0, y1), optional
        Default: ``default_window(packing)`` (``WINDOW_RULE``). In a periodic box it may span
        the seam (x0 < 0 or x1 > width, or anywhere: x is taken modulo the period), at most one
        period wide.

    Returns
    -------
    dict
        ``e``, ``porosity``, ``solid`` (the disks' area inside the window, from exact disk ∩
        rectangle areas), ``area`` (the window's) and ``window``.

    Raises
    ------
    ValueError
        A bad window, or one that holds no solid.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> v = measure.void_ratio(p)
    >>> sorted(v)
    ['area', 'e', 'porosity', 'solid', 'window']
    >>> bool(abs(v["porosity"] - v["e"] / (1 + v["e"])) < 1e-15)
    True
    """
    if window is None:
        window = default_window(packing)
    x0, x1, y0, y1 = check_window(window)
    if packing.periodic:  # the window may span the seam: measured on the images it covers
        if x1 - x0 > packing.width:
            raise ValueError(f"window {window!r} is wider than the period {packing.width!r}: it "
                             "would count disks twice")
        shift = math.floor(x0 / packing.width) * packing.width
        c, r = _images(packing, x0 - shift, x1 - shift)
        solid = float(disk_rectangle_area(c, r, x0 - shift, x1 - shift, y0, y1).sum())
    else:
        solid = float(disk_rectangle_area(packing.centers, packing.radii, x0, x1, y0, y1).sum())
    area = (x1 - x0) * (y1 - y0)
    if solid <= 0:
        raise ValueError(f"window {window!r} holds no solid")
    e = (area - solid) / solid
    return {"e": e, "porosity": e / (1 + e), "solid": solid, "area": area,
            "window": (x0, x1, y0, y1)}


# -- contacts: coordination and fabric ------------------------------------------------------
def _contacts(packing, contacts):
    """``packing.contacts()``, or the given contacts checked to be this packing's."""
    if contacts is None:
        return packing.contacts()
    from .contacts import validate_for

    return validate_for(packing, contacts)


def _bins(bins, lo: int) -> int:
    bins = _validate.integer("bins", bins, lo=lo)
    if bins > MAX_BINS:
        raise ValueError(f"bins must be <= {MAX_BINS} (MAX_BINS), got {bins!r}")
    return bins


def rattlers(packing, contacts=None) -> np.ndarray:
    """Disks without a load path.

    Disks are removed recursively while they have fewer than two contacts with what remains
    (floor and walls count).

    Parameters
    ----------
    packing : Packing
    contacts : Contacts, optional
        ``packing.contacts()`` when not given; else contacts of this packing.

    Returns
    -------
    (N,) ndarray of bool
        True for a rattler.

    Raises
    ------
    ValueError
        ``contacts`` that are not this packing's (``granpack.contacts.validate_for``).

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> mask = measure.rattlers(p)
    >>> mask.shape == (p.n,)
    True
    """
    return _rattlers(packing, _contacts(packing, contacts))


def _rattlers(packing, c):
    return _core.rattlers(packing.n, c.i, c.j)


def coordination(packing, contacts=None) -> dict:
    """Coordination number z (disk-disk contacts per disk), its distribution, and the same
    without rattlers.

    Parameters
    ----------
    packing : Packing
    contacts : Contacts, optional
        ``packing.contacts()`` when not given; else contacts of this packing.

    Returns
    -------
    dict
        ``z``; ``z_with_boundaries`` (floor and wall contacts counted too);
        ``z_without_rattlers`` (contacts among the disks that are not rattlers, per such
        disk); ``rattler_fraction``; ``distribution`` (a list: the number of disks with 0, 1,
        2, ... disk contacts) and ``per_disk`` ((N,) int array).

    Raises
    ------
    ValueError
        ``contacts`` that are not this packing's (``granpack.contacts.validate_for``).

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> z = measure.coordination(p)
    >>> sum(z["distribution"]) == p.n
    True
    """
    return _coordination(packing, _contacts(packing, contacts))


def _coordination(packing, c) -> dict:
    disk = c.j >= 0
    z = np.bincount(c.i[disk], minlength=packing.n) + np.bincount(c.j[disk], minlength=packing.n)
    rat = _rattlers(packing, c)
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
    """Contact-orientation histogram and fabric tensor of the disk-disk contacts.

    The fabric tensor is F = <n n>; the anisotropy a = 2 (F1 - F2) of its eigenvalues
    F1 >= F2 (trace 1), as in Rothenburg & Bathurst's
    E(theta) = [1 + a cos 2(theta - theta_a)] / (2 pi): 0 when isotropic, 2 when every
    contact points one way; theta_a is the angle of the major axis from the horizontal.

    Parameters
    ----------
    packing : Packing
    contacts : Contacts, optional
        ``packing.contacts()`` when not given; else contacts of this packing.
    bins : int, default 18
        Histogram bins over [0, pi), in [1, MAX_BINS] (10^6).

    Returns
    -------
    dict
        ``tensor`` (2, 2), ``eigenvalues`` (F1, F2), ``anisotropy`` a, ``direction`` theta_a
        (radians, in [0, pi)), ``histogram`` (counts) and ``edges`` (radians). Without disk
        contacts the tensor and the scalars are NaN.

    Raises
    ------
    ValueError
        ``bins`` not an integer in [1, MAX_BINS]; ``contacts`` that are not this packing's.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> f = measure.fabric(p, bins=12)
    >>> len(f["histogram"]), bool(0 <= f["anisotropy"] <= 2)
    (12, True)
    """
    bins = _bins(bins, lo=1)
    return _fabric(packing, _contacts(packing, contacts), bins)


def _fabric(packing, c, bins: int = 18) -> dict:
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
    """Fraction of the disks that stopped each way.

    Parameters
    ----------
    packing : Packing

    Returns
    -------
    dict
        Stop reason ("floor", "wall", "perched", "cradled", "external") -> fraction of the disks
        (0 for every reason when the packing is empty).

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> round(sum(measure.stop_fractions(p).values()), 12)
    1.0
    """
    n = max(packing.n, 1)
    return {k: v / n for k, v in packing.stop_counts().items()}


# -- heaps -----------------------------------------------------------------------------------
def angle_of_repose(packing, band=(0.2, 0.8)) -> dict:
    """Angle of repose of a heap, in degrees, fitted to each flank of its surface.

    Straight lines are fitted to the surface profile on each side of its highest point,
    between ``band[0]`` and ``band[1]`` of the heap's height. A flank with fewer than 3 surface
    points in the band cannot be fitted: its angle and stderr are NaN ("not measurable"),
    ``{flank}_note`` says why, and ``mean`` is the other flank's. When neither flank can be
    fitted (a heap too small, or a tower) ``mean`` is NaN too, with ``mean_note``. In results
    files (``granpack run``) NaN is written as null.

    Parameters
    ----------
    packing : Packing
        A heap, usually on an open floor (``walls=False``) from a narrow drop window.
    band : (float, float), default (0.2, 0.8)
        The fitted part of each flank, as fractions of the height: finite, with
        0 <= band[0] < band[1] <= 1.

    Returns
    -------
    dict
        ``left``, ``right`` (degrees) with ``left_stderr``, ``right_stderr`` and the fitted
        lines ``left_line``, ``right_line`` (a, b of height = a x + b); ``mean`` of the fitted
        flanks; ``spread`` (half their difference, NaN unless both were fitted); ``height``; and
        the notes above where a flank is not measurable.

    Raises
    ------
    ValueError
        An empty packing, or a bad ``band``.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> heap = granpack.pack(1500, "S", r_max=0.005, theta=0.4, walls=False,
    ...                      drop_window=(0.49, 0.51), seed=3)
    >>> rep = measure.angle_of_repose(heap)
    >>> bool(0 < rep["mean"] < 90)
    True
    """
    band = _check_band(band)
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


def _check_band(band) -> tuple:
    # a reversed or NaN band would select no point and be reported as "not measurable"
    # instead of as the caller's mistake
    bad = ValueError(f"band must be two fractions of the height (lo, hi) with "
                     f"0 <= lo < hi <= 1, got {band!r}")
    if isinstance(band, (str, bytes, dict, set, frozenset)):  # iterable, but not a pair
        raise bad
    try:
        items = list(band)
    except TypeError:
        raise bad from None
    if len(items) != 2:
        raise bad
    try:
        lo, hi = (_validate.real("band", v, lo=0, hi=1) for v in items)
    except ValueError:
        raise bad from None
    if not lo < hi:
        raise bad
    return lo, hi


# -- random numbers (the paper's Fig. 7) -------------------------------------------------------
def random_check(draws, bins: int = 10) -> dict:
    """Histogram of uniform draws on [0, 1) and Pearson's chi-square against uniformity (the
    paper's Fig. 7).

    Parameters
    ----------
    draws : array_like of float
        Uniform draws in [0, 1), e.g. ``Packing.draws`` of a packing made by ``pack``.
    bins : int, default 10
        In [2, MAX_BINS] (10^6).

    Returns
    -------
    dict
        ``counts``, ``edges``, ``chi2``, ``dof`` (bins - 1), ``p_value`` (from the
        Wilson-Hilferty approximation of the chi-square distribution) and ``n``.

    Raises
    ------
    ValueError
        Not numbers, empty, a draw outside [0, 1), or a bad ``bins``.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> check = measure.random_check(p.draws)
    >>> check["n"], check["dof"]
    (1000, 9)
    """
    try:
        u = np.asarray(draws, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"draws must be an array of numbers, got {draws!r}") from None
    bins = _bins(bins, lo=2)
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
    """Scalar measurements of a packing, for scenes, reports and sweeps.

    Parameters
    ----------
    packing : Packing
    window : (x0, x1, y0, y1), optional
        For the void ratio; default ``default_window(packing)``.
    contacts : Contacts, optional
        ``packing.contacts()`` when not given; else contacts of this packing.

    Returns
    -------
    dict
        ``n``, ``height``, ``e``, ``porosity``, ``window``, ``z``, ``z_without_rattlers``,
        ``rattler_fraction``, ``anisotropy``, ``fabric_direction`` and ``stop_<reason>`` (the
        fractions of ``stop_fractions``).

    Raises
    ------
    ValueError
        A bad window, or a packing too thin for the default one (no fallback to NaN);
        ``contacts`` that are not this packing's.

    Examples
    --------
    >>> import granpack
    >>> from granpack import measure
    >>> p = granpack.pack(500, "S", r_max=0.02, theta=0.4, seed=1)
    >>> s = measure.summary(p)
    >>> s["n"], "e" in s and "z" in s
    (500, True)
    """
    c = _contacts(packing, contacts)  # checked once for both measurements
    out = {"n": packing.n, "height": packing.height}
    # no fallback to NaN: a bad window, or a packing too thin for the default one, is an error
    v = void_ratio(packing, window)
    out.update(e=v["e"], porosity=v["porosity"], window=list(v["window"]))
    z = _coordination(packing, c)
    f = _fabric(packing, c)
    out.update(z=z["z"], z_without_rattlers=z["z_without_rattlers"],
               rattler_fraction=z["rattler_fraction"], anisotropy=f["anisotropy"],
               fabric_direction=f["direction"])
    out.update({f"stop_{k}": v for k, v in stop_fractions(packing).items()})
    return out
