"""Loads on a packing, as nodal vectors (N, 3) of (Fx, Fy, M) per disk. Sign conventions: x to
the right, y up, moments counter-clockwise positive; gravity is -y.

- ``SelfWeight(factor=1)``: W = Gs * pi * r^2 (SPEC section 1), downwards.
- ``Surcharge(q)``: a vertical pressure q (force per unit width, positive downwards) on the top
  surface: each disk hit first by vertical rays from above carries q times the width of rays it
  receives (its tributary width).
- ``SideLoad(total, side="right", upper=1/3)``: a horizontal force of the given total on the upper
  part (the top ``upper`` fraction of the packed height) of one side, pushing into the packing;
  shared by the disks that horizontal rays from that side hit first, by tributary height.
- ``PointLoad(disks, fx=0, fy=0, m=0)``: forces and moments on chosen disks.
- ``fig12(vertical=1.0, horizontal=0.5)``: the paper's Fig. 12 load case, a surcharge of total
  ``vertical`` on the top and a horizontal push of ``horizontal`` on the upper third of the right
  side (the paper shows the loads but gives no magnitudes: these are ours).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate
from ._rays import first_hits


def exposed(packing, side: str, lo: float, hi: float, spacing: float | None = None):
    """Disks hit first by parallel rays from one side, and the width each one takes.

    Parameters
    ----------
    packing : Packing
    side : {"top", "left", "right"}
        Where the rays come from.
    lo, hi : float
        The rays are spread evenly over [lo, hi] across their direction.
    spacing : float, optional
        Ray spacing; default from the smallest radius (at most r_min/4).

    Returns
    -------
    ids : ndarray of int
        The disks hit.
    lengths : ndarray of float
        Each one's tributary length (the share of [lo, hi] its rays cover).
    """
    if packing.n == 0 or hi <= lo:
        return np.zeros(0, np.int64), np.zeros(0)
    spacing = float(packing.radii.min()) / 4 if spacing is None else spacing
    c, r = packing.centers, packing.radii
    if getattr(packing, "periodic", False):
        if side != "top":
            raise ValueError(f"side = {side!r}: a periodic packing has no sides to load")
        # the images one period over shade the rays near the seams as the disks do
        w = packing.width
        c = np.concatenate([c, c + [w, 0.0], c - [w, 0.0]])
        r = np.concatenate([r, r, r])
    pos, hit, _ = first_hits(c, r, side, lo, hi, spacing)
    h = (hi - lo) / pos.size
    ids, hits = np.unique(hit[hit >= 0] % packing.n, return_counts=True)
    return ids, hits * h


class Load:
    """A load on a packing: its ``nodal`` method gives the (N, 3) nodal loads (Fx, Fy, M).
    """
    def nodal(self, packing) -> np.ndarray:  # pragma: no cover - interface
        """The (N, 3) nodal loads (Fx, Fy, M) of this load on ``packing``.
        """
        raise NotImplementedError


@dataclass(frozen=True)
class SelfWeight(Load):
    """The disks' weight, Gs pi r^2 each, downwards (times ``factor``).

    Parameters
    ----------
    factor : float, default 1.0

    Examples
    --------
    >>> import granpack
    >>> from granpack import loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> f = loads.SelfWeight().nodal(m)
    >>> bool(abs(f[:, 1].sum() + m.gs * 3.141592653589793 * (m.radii ** 2).sum()) < 1e-12)
    True
    """
    factor: float = 1.0

    def nodal(self, packing):
        f = np.zeros((packing.n, 3))
        f[:, 1] = -_validate.real("factor", self.factor) * packing.gs * np.pi * packing.radii**2
        return f


@dataclass(frozen=True)
class Surcharge(Load):
    """A vertical pressure ``q`` on the top surface, shared by the disks first hit from above in
    proportion to their tributary width.

    Parameters
    ----------
    q : float
        Force per length (downwards for q > 0).
    """
    q: float

    def nodal(self, packing):
        q = _validate.real("q", self.q)
        lo, hi = ((0.0, packing.width) if packing.walls or packing.periodic else
                  (float((packing.centers[:, 0] - packing.radii).min()),
                   float((packing.centers[:, 0] + packing.radii).max())))
        ids, width = exposed(packing, "top", lo, hi)
        f = np.zeros((packing.n, 3))
        f[ids, 1] = -q * width
        return f


@dataclass(frozen=True)
class SideLoad(Load):
    """A horizontal push of ``total`` on the upper part of one side, shared by the disks first hit
    from that side in proportion to their tributary height.

    Parameters
    ----------
    total : float
        The total force (towards the packing for total > 0).
    side : {"right", "left"}, default "right"
    upper : float, default 1/3
        The loaded fraction of the packed height, from the top, in (0, 1].

    Raises
    ------
    ValueError
        A bad side or ``upper`` (raised by ``nodal``).
    """
    total: float
    side: str = "right"
    upper: float = 1.0 / 3.0

    def nodal(self, packing):
        total = _validate.real("total", self.total)
        upper = _validate.real("upper", self.upper, lo=0, hi=1, lo_open=True)
        if self.side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {self.side!r}")
        top = packing.height
        ids, height = exposed(packing, self.side, (1 - upper) * top, top)
        f = np.zeros((packing.n, 3))
        if ids.size:
            f[ids, 0] = (-1.0 if self.side == "right" else 1.0) * total * height / height.sum()
        return f


@dataclass(frozen=True)
class PointLoad(Load):
    """Forces and moments on chosen disks.

    Parameters
    ----------
    disks : int or sequence of int
        Disk ids.
    fx, fy, m : float or sequence of float, default 0.0
        One value for all, or one per disk in ``disks``.

    Raises
    ------
    ValueError
        Unknown disk ids, or values that are not finite numbers of the right count (raised by
        ``nodal``).

    Examples
    --------
    >>> import granpack
    >>> from granpack import loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> f = loads.nodal(m, [loads.SelfWeight(), loads.PointLoad([0, 1], fx=0.5)])
    >>> float(f[0, 0]), float(f[1, 0])
    (0.5, 0.5)
    """
    disks: object
    fx: object = 0.0
    fy: object = 0.0
    m: object = 0.0

    def nodal(self, packing):
        ids = np.atleast_1d(np.asarray(self.disks))
        if ids.dtype.kind not in "iu" or ids.ndim != 1:
            raise ValueError(f"disks must be integer disk ids, got {self.disks!r}")
        bad = (ids < 0) | (ids >= packing.n)
        if bad.any():
            raise ValueError(f"disks: unknown disk id {int(ids[bad][0])} (the packing has "
                             f"{packing.n} disks)")
        f = np.zeros((packing.n, 3))
        for col, name in enumerate(("fx", "fy", "m")):
            value = getattr(self, name)
            try:
                v = np.asarray(value, dtype=np.float64)
            except (TypeError, ValueError):
                raise ValueError(f"{name} must be a number or an array of numbers, got "
                                 f"{value!r:.80}") from None
            if v.ndim > 1 or v.size not in (1, ids.size):
                raise ValueError(f"{name} must be a number or one value per disk in disks "
                                 f"({ids.size}), got shape {v.shape}")
            v = np.broadcast_to(v.reshape(-1), ids.shape)
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
            np.add.at(f[:, col], ids, v)
        return f


def fig12(vertical: float = 1.0, horizontal: float = 0.5):
    """The paper's Fig. 12 load case (magnitudes ours: the paper gives none).

    A top surcharge of total ``vertical`` over the box width and a horizontal push of
    ``horizontal`` on the upper third of the right side.

    Parameters
    ----------
    vertical : float, default 1.0
    horizontal : float, default 0.5

    Returns
    -------
    Load

    Examples
    --------
    >>> import granpack
    >>> from granpack import loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> f = loads.fig12().nodal(m)
    >>> round(float(f[:, 0].sum()), 12), round(float(f[:, 1].sum()), 12)
    (-0.5, -1.0)
    """
    return _Fig12(vertical, horizontal)


@dataclass(frozen=True)
class _Fig12(Load):
    vertical: float
    horizontal: float

    def nodal(self, packing):
        return (Surcharge(self.vertical / packing.width).nodal(packing)
                + SideLoad(self.horizontal, "right", 1.0 / 3.0).nodal(packing))


def nodal(packing, loads) -> np.ndarray:
    """The (N, 3) nodal loads (Fx, Fy, M) of a load description.

    Parameters
    ----------
    packing : Packing
    loads : Load, list of Load, (N, 3) array_like or None
        None is self-weight.

    Returns
    -------
    (N, 3) ndarray of float

    Raises
    ------
    ValueError
        Anything else, a wrong shape, or values that are not finite (or overflow when added up).
    """
    if loads is None:
        loads = [SelfWeight()]
    if isinstance(loads, Load):
        loads = [loads]
    if isinstance(loads, (list, tuple)) and loads and all(isinstance(x, Load) for x in loads):
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below
            f = sum(load.nodal(packing) for load in loads)
    else:
        if np.iscomplexobj(loads):  # np.array(..., float64) would drop the imaginary part
            raise ValueError("loads must be real numbers, got a complex array")
        try:
            f = np.array(loads, dtype=np.float64)
        except (TypeError, ValueError):
            f = None
        if f is None or f.shape != (packing.n, 3):
            # an array is named by its shape (its values printed cut off mid-row say nothing)
            got = f"an array of shape {f.shape}" if f is not None else str(loads)[:80]
            raise ValueError("loads must be a Load, a list of Loads, None (self-weight) or an "
                             f"(N, 3) array with N = {packing.n}, got {got}")
    if not np.all(np.isfinite(f)):
        raise ValueError("loads contain NaN or infinite values (or overflow double precision "
                         "when added up)")
    return f
