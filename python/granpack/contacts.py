"""Contacts of a finished packing (SPEC section 4): every touching disk pair and every disk-floor
and disk-wall contact, found in C++ with the spatial index."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core, _validate

KINDS = ("disk", "floor", "left wall", "right wall")
_KIND_OF_ID = {_core.FLOOR: 1, _core.LEFT_WALL: 2, _core.RIGHT_WALL: 3}


@dataclass(frozen=True)
class Contacts:
    """M contacts of a packing (``Packing.contacts()``).

    Attributes
    ----------
    i : (M,) ndarray of int
        A disk.
    j : (M,) ndarray of int
        A later disk (j > i) or FLOOR (-1), LEFT_WALL (-2), RIGHT_WALL (-3).
    kind : (M,) ndarray of str
        Which, in words ("disk", "floor", "left wall", "right wall").
    normal : (M, 2) ndarray of float
        The unit vector from disk i towards j (or into the floor or wall).
    gap : (M,) ndarray of float
        The surface gap (negative: overlap).
    """

    i: np.ndarray
    j: np.ndarray
    normal: np.ndarray
    gap: np.ndarray

    @property
    def kind(self) -> np.ndarray:
        """What each contact's j is, in words.
        """
        code = np.zeros(self.j.size, dtype=np.int8)
        for ident, k in _KIND_OF_ID.items():
            code[self.j == ident] = k
        return np.asarray(KINDS)[code]

    def __len__(self) -> int:
        return int(self.i.size)

    def __repr__(self) -> str:
        kinds, counts = np.unique(self.kind, return_counts=True)
        return f"Contacts({len(self)}: {', '.join(f'{c} {k}' for k, c in zip(kinds, counts))})"

    def per_disk(self, n: int) -> np.ndarray:
        """Number of contacts of each of n disks (boundaries included).

        Parameters
        ----------
        n : int
            The number of disks.

        Returns
        -------
        (n,) ndarray of int
        """
        return np.bincount(self.i, minlength=n) + np.bincount(self.j[self.j >= 0], minlength=n)


# The rule deposition keeps its supports within (cpp limits.hpp): touching means a gap of at most
# rel_tol (r_i + r_j) + CONTACT_ULPS * 2^-52 * scale, the scale being the packing's largest
# |x| + r, y + r (and its width, with walls): what its stored coordinates can resolve.
REL_TOL = _core.CONTACT_TOLERANCE


def find(packing, rel_tol: float | None = None) -> Contacts:
    """The contacts of a packing.

    Contacts have a gap of at most ``rel_tol * (r_i + r_j)`` between disks (``rel_tol * r_i``
    to floor and walls), plus the rounding allowance of the scene (see the docs, "Numerical
    limits"). The default ``rel_tol`` is the packing's ``contact_tol``: the engine's own (so
    every support a disk recorded at deposition is among the contacts), or the one a packing
    from elsewhere was read with. Overlaps of any depth are contacts here; the frame and the
    stability check refuse those deeper than their ``contact_tol``.

    Parameters
    ----------
    packing : Packing
    rel_tol : float, optional
        Default ``packing.contact_tol`` (``REL_TOL`` for a packing from the engine).

    Returns
    -------
    Contacts

    Raises
    ------
    ValueError
        A bad ``rel_tol``, or two disks with identical centres (named).

    Examples
    --------
    >>> import granpack
    >>> from granpack import contacts
    >>> p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5)
    >>> contacts.find(p)
    Contacts(5: 3 disk, 2 floor)
    """
    if rel_tol is None:
        rel_tol = getattr(packing, "contact_tol", REL_TOL)
    else:
        rel_tol = _validate.real("rel_tol", rel_tol, lo=0, hi=1)
    i, j, nx, ny, gap = _core.find_contacts(packing.centers, packing.radii, packing.width,
                                            packing.walls, rel_tol,
                                            getattr(packing, "periodic", False))
    return Contacts(i, j, np.column_stack([nx, ny]), gap)


_PARTNER = {_core.FLOOR: "the floor", _core.LEFT_WALL: "the left wall", _core.RIGHT_WALL: "the right wall"}


def tolerance(packing, value) -> float:
    """A stage's ``contact_tol`` argument: None gives the packing's own; else checked."""
    if value is None:
        return float(getattr(packing, "contact_tol", REL_TOL))
    return _validate.real("contact_tol", value, lo=0, hi=1)


def refuse_overlaps(packing, contacts: Contacts, tol: float, who: str) -> None:
    """Refuse a packing whose disks overlap by more than ``tol``.

    Parameters
    ----------
    packing : Packing
    contacts : Contacts
    tol : float
        The largest overlap allowed, as a fraction of r_i + r_j (of r_i against the floor or a
        wall).
    who : str
        Which call refuses, for the message.

    Raises
    ------
    ValueError
        Naming the largest overlap, when it exceeds ``tol``.
    """
    if not len(contacts):
        return
    r = packing.radii
    scale = np.where(contacts.j >= 0, r[contacts.i] + r[np.maximum(contacts.j, 0)], r[contacts.i])
    over = -contacts.gap / scale
    k = int(np.argmax(over))
    if over[k] > tol:
        j = int(contacts.j[k])
        what = f"disk {j}" if j >= 0 else _PARTNER[j]
        raise ValueError(f"{who}: disk {int(contacts.i[k])} overlaps {what} by "
                         f"{float(-contacts.gap[k]):.3g} ({float(over[k]):.3g} of the radii), the "
                         f"largest overlap; allowed: {tol:.3g} of the radii")


_BOUNDARY_NORMAL = {_core.FLOOR: (0.0, -1.0), _core.LEFT_WALL: (-1.0, 0.0), _core.RIGHT_WALL: (1.0, 0.0)}


def _field(name: str, contacts, field: str, kinds: str) -> np.ndarray:
    try:
        a = np.asarray(getattr(contacts, field))
    except (TypeError, ValueError):
        a = None
    if a is None or a.dtype.kind not in kinds:
        what = "integers" if kinds == "iu" else "numbers"
        raise ValueError(f"{name}.{field} must be an array of {what}, got "
                         f"{getattr(contacts, field)!r:.80}")
    return a


def validate_for(packing, contacts, name: str = "contacts") -> Contacts:
    """``contacts`` checked to be contacts of this very packing (as ``find`` gives them).

    Parameters
    ----------
    packing : Packing
    contacts : Contacts
    name : str, default "contacts"
        The parameter's name, for the messages.

    Returns
    -------
    Contacts
        The same contacts with contiguous int64 / float64 arrays.

    Raises
    ------
    ValueError
        Naming ``name`` (and the first offending contact): not a Contacts; arrays of
        different lengths; i not a disk of the packing; j neither another disk nor FLOOR (nor,
        with walls, LEFT_WALL or RIGHT_WALL); normals not finite unit vectors; or a
        gap or normal that this packing's centres and radii do not give (contacts of another
        packing, or of this one before it moved).

    Examples
    --------
    >>> import granpack
    >>> from granpack import contacts
    >>> p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5)
    >>> contacts.validate_for(p, p.contacts())
    Contacts(5: 3 disk, 2 floor)
    """
    if not isinstance(contacts, Contacts):
        raise ValueError(f"{name} must be a granpack.contacts.Contacts of this packing (from "
                         f"packing.contacts()), got {type(contacts).__name__}: {contacts!r:.80}")
    i, j = _field(name, contacts, "i", "iu"), _field(name, contacts, "j", "iu")
    normal, gap = _field(name, contacts, "normal", "iuf"), _field(name, contacts, "gap", "iuf")
    if normal.size == 0:
        normal = normal.reshape(0, 2)
    m = i.shape[0] if i.ndim == 1 else -1
    if not (i.ndim == 1 and j.shape == (m,) and normal.shape == (m, 2) and gap.shape == (m,)):
        raise ValueError(f"{name}: i, j, normal and gap must have shapes (M,), (M,), (M, 2) and "
                         f"(M,), got {i.shape}, {j.shape}, {normal.shape} and {gap.shape}")
    n, walls = packing.n, packing.walls
    periodic = bool(getattr(packing, "periodic", False))
    i, j = i.astype(np.int64), j.astype(np.int64)
    normal, gap = np.ascontiguousarray(normal, np.float64), np.ascontiguousarray(gap, np.float64)

    k = _validate.first_bad(~((i >= 0) & (i < n)))
    if k is not None:
        raise ValueError(f"{name}[{k}]: i = {int(i[k])} is not a disk of this packing of {n} "
                         f"disks (0..{n - 1})")
    disk = (j >= 0) & (j < n) & (j != i)
    ok = disk | (j == _core.FLOOR)
    if walls:  # wall contacts exist only in a box with walls
        ok |= (j == _core.LEFT_WALL) | (j == _core.RIGHT_WALL)
    k = _validate.first_bad(~ok)
    if k is not None:
        allowed = f"another disk of 0..{n - 1}, -1 floor" + (", -2 left wall, -3 right wall"
                                                             if walls else " (walls are off)")
        raise ValueError(f"{name}[{k}]: j = {int(j[k])} for disk i = {int(i[k])} is not a "
                         f"contact partner in this packing (allowed: {allowed})")
    length = np.hypot(normal[:, 0], normal[:, 1])
    k = _validate.first_bad(~(np.abs(length - 1.0) <= 1e-6))  # also catches NaN
    if k is not None:
        raise ValueError(f"{name}[{k}]: normal = {normal[k].tolist()!r} of disk {int(i[k])} is "
                         "not a finite unit vector")
    k = _validate.first_bad(~np.isfinite(gap))
    if k is not None:
        raise ValueError(f"{name}[{k}]: gap = {float(gap[k])!r} of disk {int(i[k])} is not finite")

    # Recompute each gap and normal as find does: a pair from any other packing (or from this one
    # before its disks moved) disagrees by far more than the rounding allowed here, the
    # touching rule's CONTACT_ULPS units of the scene scale.
    c, r = packing.centers, packing.radii
    scale = 3.0 * packing.width if periodic else packing.width if walls else 0.0
    if n:
        scale = max(scale, float((np.abs(c) + r[:, None]).max()))
    tol = _core.CONTACT_ULPS * 2.0**-52 * scale
    jd = np.where(disk, j, i)
    dx, dy = c[jd, 0] - c[i, 0], c[jd, 1] - c[i, 1]
    if periodic:  # the nearest image (radii are below a quarter of the period)
        dx = dx - packing.width * np.round(dx / packing.width)
    d = np.hypot(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        want_n = np.column_stack([dx / d, dy / d])
    want_g = d - r[i] - r[jd]
    for code, (bx, by) in _BOUNDARY_NORMAL.items():
        at = j == code
        want_n[at] = (bx, by)
    x, y, ri = c[i, 0], c[i, 1], r[i]
    want_g = np.where(j == _core.FLOOR, y - ri, want_g)
    want_g = np.where(j == _core.LEFT_WALL, x - ri, want_g)
    want_g = np.where(j == _core.RIGHT_WALL, packing.width - x - ri, want_g)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_tol = 1e-6 + np.where(disk, tol / d, 0.0)
    bad = ~(np.abs(gap - want_g) <= tol) | ~(np.abs(normal - want_n).max(axis=1) <= n_tol)
    k = _validate.first_bad(bad)
    if k is not None:
        jk = int(j[k])
        what = f"disk {jk}" if jk >= 0 else _PARTNER[jk]
        raise ValueError(f"{name}[{k}] (disk {int(i[k])} with {what}) records gap "
                         f"{float(gap[k])!r} and normal {normal[k].tolist()!r}, but this packing's "
                         f"centres and radii give gap {float(want_g[k])!r} and normal "
                         f"{want_n[k].tolist()!r}: contacts of another packing?")
    return Contacts(np.ascontiguousarray(i), np.ascontiguousarray(j), normal, gap)
