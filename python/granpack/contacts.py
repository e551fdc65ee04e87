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
