"""The certificate of a "stable" verdict (SPEC sections 7.1, 7.2): a force network checked from
the geometry alone.

``verify`` takes contact forces (N, T per pair i, j) and decides, in O(contacts) NumPy, whether
they prove the packing stable: every pair that carries a force touches (its gap, recomputed
from the centres and radii, within the contact tolerance), no two disks overlap beyond it, no
force is a tension, every force lies in its Coulomb cone, and every disk is in equilibrium
under its applied load. It shares nothing with the LP of ``stability.check`` or with the C++
solvers that produce the forces: normals, moments and loads are recomputed here, so that a bug
in what made the forces cannot pass both.

Tolerances are relative to the loads actually applied: each disk's equations and its contacts'
cone and sign conditions to ``tol`` (default 1e-9) of the disk's scale, the norm of its own
applied load (Fx, Fy, M / r), or the mean of those norms for a disk that carries no load of
its own (so that scaling every load by 1e-12 scales every tolerance with it).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TOLERANCE = 1e-9  # relative: of each disk's load scale (forces) and of r_i + r_j (gaps)


@dataclass(frozen=True)
class Verification:
    """What ``verify`` found.

    ``ok`` is the verdict; the rest are the worst values over the packing, each relative
    (forces over the disk's load scale, gaps over r_i + r_j or r_i), and ``reason`` names the
    first failed condition ("" when ok).

    Attributes
    ----------
    ok : bool
    equilibrium : float
        Largest ``|sum of contact forces + applied load|`` over the scale.
    tension : float
        Largest -N over the scale (0 if none).
    cone : float
        Largest ``|T| - N tan(theta) - C`` over the scale (<= 0 inside).
    gap : float
        Largest gap of a pair that carries a force.
    overlap : float
        Largest overlap of any two disks, or of a disk and a boundary.
    reason : str
    """

    ok: bool
    equilibrium: float   # largest |sum of contact forces + applied load| over the scale
    tension: float       # largest -N over the scale (0 if none)
    cone: float          # largest |T| - N tan(theta) - C over the scale (<= 0 inside)
    gap: float           # largest gap of a pair that carries a force
    overlap: float       # largest overlap of any two disks, or of a disk and a boundary
    reason: str

    def summary(self) -> dict:
        return {"ok": self.ok, "equilibrium": self.equilibrium, "tension": self.tension,
                "cone": self.cone, "gap": self.gap, "overlap": self.overlap,
                "reason": self.reason}


def _scale(f: np.ndarray, radii: np.ndarray, rotation: str) -> np.ndarray:
    g = f[:, :2] if rotation == "locked" else np.column_stack([f[:, :2], f[:, 2] / radii])
    s = np.sqrt((g * g).sum(axis=1))
    floor = s.mean() if s.size and s.mean() > 0 else 1.0
    return np.where(s > 0, s, floor)


def _largest_overlap(centers: np.ndarray, radii: np.ndarray, width: float, walls: bool,
                     periodic: bool = False) -> float:
    """Largest overlap, relative, over every disk pair and the floor (and walls): a kd-tree of
    the centres (periodic in x with a period), pairs closer than the two largest radii, then
    exact distances under the minimum image."""
    from scipy.spatial import cKDTree

    worst = float(np.max((radii - centers[:, 1]) / radii, initial=-np.inf))
    if walls:
        worst = max(worst, float(np.max((radii - centers[:, 0]) / radii)),
                    float(np.max((centers[:, 0] + radii - width) / radii)))
    if radii.size > 1:
        reach = 2.0 * float(radii.max())
        # periodic: a box in y taller than twice the packing, so that only x wraps
        box = [width, 2.0 * float(centers[:, 1].max()) + 4.0 * reach] if periodic else None
        pairs = cKDTree(centers, boxsize=box).query_pairs(reach, output_type="ndarray")
        if pairs.size:
            a, b = pairs[:, 0], pairs[:, 1]
            dv = centers[b] - centers[a]
            if periodic:
                dv[:, 0] -= width * np.round(dv[:, 0] / width)
            d = np.hypot(dv[:, 0], dv[:, 1])
            s = radii[a] + radii[b]
            worst = max(worst, float(np.max((s - d) / s)))
    return max(worst, 0.0)


def verify(packing, i, j, N, T, *, rotation: str, loads=None, tol: float = TOLERANCE,
           contact_tol=None) -> Verification:
    """Do the forces N, T on the pairs (i, j) prove the packing stable under ``loads``?

    Checked from the centres and radii alone: every pair carrying a force touches, no two
    disks overlap, N >= 0 and ``|T| <= N tan(theta) + C``, and every disk's equations hold, each to
    ``tol`` of the disk's load scale. Pairs with N = T = 0 need not touch.

    Parameters
    ----------
    packing : Packing
    i, j : (M,) array_like of int
        The pairs: j >= 0 a disk; -1 the floor, -2 the left wall, -3 the right wall.
    N, T : (M,) array_like of float
        N along the normal from i to j, T along t = (-n_y, n_x).
    rotation : {"locked", "free"}
        "free" checks the moment equations too.
    loads : (n, 3) array_like, optional
        Fx, Fy, M per disk; None: self-weight.
    tol : float, default TOLERANCE
    contact_tol : float, optional
        Gaps of loaded pairs and overlaps are checked to ``max(tol, contact_tol)`` of the radii;
        default the packing's own (``Packing.contact_tol``: 1e-9 unless read with a larger one).

    Returns
    -------
    Verification
        Never raises on forces that fail: ``ok`` is False and ``reason`` says why.

    Raises
    ------
    ValueError
        A bad ``rotation`` or arrays that do not match.

    Examples
    --------
    >>> import granpack
    >>> from granpack import certificate, stability
    >>> p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5, theta=0.4)
    >>> res = stability.check(p, rotation="locked")
    >>> certificate.verify(p, res.i, res.j, res.N, res.T, rotation="locked").ok
    True
    """
    if rotation not in ("locked", "free"):
        raise ValueError(f"rotation must be 'locked' or 'free', got {rotation!r}")
    c = np.asarray(packing.centers, dtype=float)
    r = np.asarray(packing.radii, dtype=float)
    n = r.size
    i = np.asarray(i, dtype=np.int64)
    j = np.asarray(j, dtype=np.int64)
    N = np.asarray(N, dtype=float)
    T = np.asarray(T, dtype=float)
    if not (i.shape == j.shape == N.shape == T.shape) or i.ndim != 1:
        raise ValueError(f"i, j, N and T must be 1-d of one length, got shapes {i.shape}, "
                         f"{j.shape}, {N.shape}, {T.shape}")
    if i.size and (i.min() < 0 or i.max() >= n or j.max() >= n or j.min() < -3 or np.any(i == j)):
        raise ValueError("i, j: a pair names no disk, floor or wall of this packing")
    if loads is None:
        f = np.zeros((n, 3))
        f[:, 1] = -packing.gs * np.pi * r**2
    else:
        f = np.asarray(loads, dtype=float)
        if f.shape != (n, 3):
            raise ValueError(f"loads must be an ({n}, 3) array, got shape {f.shape}")
    scale = _scale(f, r, rotation)
    if contact_tol is None:
        contact_tol = getattr(packing, "contact_tol", TOLERANCE)
    gtol = max(tol, float(contact_tol))
    if not (np.all(np.isfinite(N)) and np.all(np.isfinite(T))):
        return Verification(False, np.inf, np.inf, np.inf, np.inf, np.inf, "a force is not finite")

    # Normals and gaps from the centres: towards a disk, or out through a boundary.
    disk = j >= 0
    jj = np.where(disk, j, 0)
    d = c[jj] - c[i]
    if getattr(packing, "periodic", False):  # towards the nearest image of j
        d[:, 0] -= np.where(disk, packing.width * np.round(d[:, 0] / packing.width), 0.0)
    dist = np.hypot(d[:, 0], d[:, 1])
    nx = np.where(disk, d[:, 0] / np.where(dist > 0, dist, 1.0), np.select(
        [j == -2, j == -3], [-1.0, 1.0], 0.0))
    ny = np.where(disk, d[:, 1] / np.where(dist > 0, dist, 1.0), np.where(j == -1, -1.0, 0.0))
    gap = np.select([disk, j == -1, j == -2], [dist - r[i] - r[jj], c[i, 1] - r[i],
                                               c[i, 0] - r[i]], packing.width - c[i, 0] - r[i])
    reach = np.where(disk, r[i] + r[jj], r[i])
    loaded = (N != 0) | (T != 0)
    gap_worst = float(np.max(np.abs(gap[loaded]) / reach[loaded], initial=0.0))
    if np.any(loaded & disk & (dist == 0)):
        gap_worst = np.inf

    # Sum the forces on each disk: f = -N n + T t on i, the opposite on j.
    fx = -N * nx - T * ny
    fy = -N * ny + T * nx
    res = f[:, :2].copy()
    np.add.at(res[:, 0], i, fx)
    np.add.at(res[:, 1], i, fy)
    np.add.at(res[:, 0], j[disk], -fx[disk])
    np.add.at(res[:, 1], j[disk], -fy[disk])
    err = np.hypot(res[:, 0], res[:, 1])
    if rotation == "free":
        mom = f[:, 2] / r
        np.add.at(mom, i, T)        # T at r_i n on i turns it by +r_i T; over r_i: T
        np.add.at(mom, j[disk], T[disk])  # on j: -T t at -r_j n, the same sense
        err = np.sqrt(err**2 + mom**2)
    eq_worst = float(np.max(err / scale, initial=0.0))
    si = scale[i]
    tension = float(np.max(-N / si, initial=0.0))
    mu = float(np.tan(packing.theta))
    cone = float(np.max((np.abs(T) - mu * np.maximum(N, 0.0) - packing.cohesion) / si,
                        initial=-np.inf))
    overlap = _largest_overlap(c, r, packing.width, packing.walls,
                               getattr(packing, "periodic", False))

    reason = ""
    if overlap > gtol:
        reason = f"disks overlap by {overlap:.3g} of their radii"
    elif gap_worst > gtol:
        reason = f"a pair that carries a force does not touch (gap {gap_worst:.3g} of the radii)"
    elif tension > tol:
        reason = f"a contact is in tension ({tension:.3g} of its disk's load)"
    elif cone > tol:
        reason = f"a force lies outside its Coulomb cone by {cone:.3g} of its disk's load"
    elif eq_worst > tol:
        k = int(np.argmax(err / scale))
        reason = f"disk {k} is out of equilibrium by {eq_worst:.3g} of its load"
    return Verification(ok=not reason, equilibrium=eq_worst, tension=tension,
                        cone=max(cone, 0.0) if np.isfinite(cone) else 0.0, gap=gap_worst,
                        overlap=overlap, reason=reason)
