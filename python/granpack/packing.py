"""Packing: the arrays of a deposited packing, and the two ways to make one.

``deposit`` replays explicit radii and drop abscissae through the C++ engine; ``pack`` draws them
from a gradation with one seeded generator. Both validate first, so bad input is a ValueError
naming the parameter and its value.
"""
from __future__ import annotations

import json
import math
import os
import re
import zlib
from pathlib import Path

import numpy as np

from . import _core, _files, _validate
from .gradation import resolve

# "external": made elsewhere (Packing.from_arrays, granpack.io); its supports are unknown (-4)
STOP_REASONS = ("floor", "wall", "perched", "cradled", "external")
EXTERNAL = STOP_REASONS.index("external")
FLOOR, LEFT_WALL, RIGHT_WALL, NO_SUPPORT = _core.FLOOR, _core.LEFT_WALL, _core.RIGHT_WALL, _core.NO_SUPPORT
SUPPORT_NAMES = {FLOOR: "floor", LEFT_WALL: "left wall", RIGHT_WALL: "right wall", NO_SUPPORT: ""}


class Packing:
    """A packing of N disks in a box of the given width (floor at y = 0).

    Made by ``pack`` and ``deposit``, read by ``Packing.load`` and ``granpack.io``, or built
    from coordinates by ``Packing.from_arrays``. Every array is checked whoever builds it, and
    is read-only.

    Attributes
    ----------
    centers : (N, 2) ndarray of float64
    radii : (N,) ndarray of float64
    stop : (N,) ndarray of str
        How each disk stopped: "floor", "wall", "perched" or "cradled"; "external" for a packing
        made elsewhere (``from_arrays``, ``granpack.io``), whose supports are unknown.
    stop_code : (N,) ndarray of int8
        The same as codes: 0 floor, 1 wall, 2 perched, 3 cradled, 4 external.
    supports : (N, 2) ndarray of int64
        What holds each disk: disk indices, or FLOOR (-1), LEFT_WALL (-2), RIGHT_WALL (-3);
        NO_SUPPORT (-4) fills the unused slot. floor: (FLOOR, -4) after a straight fall,
        (disk, FLOOR) after a slide; wall: (disk, wall); perched: (disk, -4); cradled:
        (disk, disk).
    width, walls, theta, cohesion, gs
        The scene; ``params`` holds these and how the packing was made (gradation, r_max, seed,
        drop_window, n) where known.
    params : dict
    draws : (N, 2) ndarray of float64 or None
        For ``pack``, the uniform draws (size, drop) of each disk.

    Examples
    --------
    >>> import granpack
    >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
    >>> p.centers.shape, p.radii.shape, p.supports.shape
    ((200, 2), (200,), (200, 2))
    """

    def __init__(self, centers, radii, stop_code, supports, params: dict, draws=None):
        # Every array is checked here, whoever builds the Packing (the engine, a file, a user):
        # a NaN centre or a support pointing nowhere would otherwise reach the C++ code.
        self.params = _check_params(params)
        self.radii = _array("radii", radii, np.float64, 1)
        n = self.radii.size
        self.centers = _array("centers", centers, np.float64, 2, n)
        self.stop_code = _array("stop_code", stop_code, np.int8, 1, n)
        self.supports = _array("supports", supports, np.int64, 2, n)
        self.draws = None if draws is None else _array("draws", draws, np.float64, 2, n)
        _check_rows(self)
        for a in (self.centers, self.radii, self.stop_code, self.supports):
            a.setflags(write=False)

    @classmethod
    def _from_engine(cls, centers, radii, stop_code, supports, params: dict) -> "Packing":
        """Arrays the C++ engine has just made from validated input (C-contiguous, the right
        dtypes, every row checked there): adopted as they are, without the row checks that
        guard input from users and files (8 ms at 10^5 disks)."""
        self = cls.__new__(cls)
        self.params, self.draws = params, None
        self.radii, self.centers, self.stop_code, self.supports = radii, centers, stop_code, supports
        for a in (self.centers, self.radii, self.stop_code, self.supports):
            a.setflags(write=False)
        return self

    @classmethod
    def from_arrays(cls, centers, radii, *, width, walls=None, periodic=False, theta=0.0,
                    cohesion=0.0, gs=1.0, contact_tol=1e-9, source=None) -> "Packing":
        """A packing from coordinates alone: a DEM run, an image, a lattice.

        Every disk's stop reason is "external" and its supports are unknown (NO_SUPPORT):
        measurements, contacts, the frame and ``stability.check`` need only the geometry;
        ``settle`` reads supports off the forces of its first check.

        Parameters
        ----------
        centers : (N, 2) array_like of float
            With the floor at y = 0 and, with ``walls``, the walls at x = 0 and x = width.
        radii : (N,) array_like of float
        width : float
        walls : bool, optional
            Default True, unless periodic.
        periodic : bool, default False
            x has period ``width``: centres must lie in [0, width), radii below width / 4, and
            disks touch across the seam under the minimum image.
        theta, cohesion, gs : float
            The scene, as for ``deposit``.
        contact_tol : float, default 1e-9
            The contact tolerance, as a fraction of r_i + r_j (of r_i against the floor or a
            wall): a pair whose gap lies within +-contact_tol (r_i + r_j) touches, and deeper
            overlaps are refused. A soft-contact DEM packing overlaps by about its contacts'
            deformation (LAMMPS settles leave up to ~1e-2 r): raise ``contact_tol`` to read it.
            The packing keeps it (``Packing.contact_tol``) and its contacts, measurements, the
            frame and ``stability.check`` use it by default; ``settle`` needs 1e-9 or less.
        source : str, optional
            Kept in ``params["source"]``.

        Returns
        -------
        Packing

        Raises
        ------
        ValueError
            NaN or infinite centres, radii that are not positive, and a disk that overlaps
            another disk, the floor or a wall by more than ``contact_tol`` of the radii (which
            also catches disks outside the box and disks with the same centre).

        Examples
        --------
        >>> import numpy as np
        >>> import granpack
        >>> c = np.array([[0.1, 0.1], [0.3, 0.1], [0.2, 0.1 + 0.2 * np.sqrt(0.75)]])
        >>> q = granpack.Packing.from_arrays(c, np.full(3, 0.1), width=0.4)
        >>> q.stop_counts()["external"]
        3
        """
        walls = side_walls(walls, periodic)
        contact_tol = _validate.real("contact_tol", contact_tol, lo=0, hi=1)
        if source is not None and not isinstance(source, str):
            raise ValueError(f"source must be a string or None, got {type(source).__name__}")
        r = _array("radii", radii, np.float64, 1)
        c = _array("centers", centers, np.float64, 2, r.size)
        params = {"width": width, "walls": walls, "theta": theta, "cohesion": cohesion, "gs": gs,
                  "n": int(r.size), "source": source or "external", "contact_tol": contact_tol}
        scene = check_scene(width, theta, cohesion, gs, walls, periodic)
        if periodic:
            k = _validate.first_bad(~((c[:, 0] >= 0) & (c[:, 0] < scene["width"])))
            if k is not None:
                raise ValueError(f"Packing.from_arrays: centers[{k}, 0] = {float(c[k, 0])!r} is "
                                 f"outside the period [0, width) = [0, {scene['width']!r}): wrap "
                                 "the abscissae first (x % width)")
            k = _validate.first_bad(~(4 * r < scene["width"]))
            if k is not None:
                raise ValueError(f"Packing.from_arrays: radii[{k}] = {float(r[k])!r} is not below "
                                 f"a quarter of the period width = {scene['width']!r}")
        p = cls(c, r, np.full(r.size, EXTERNAL, np.int8), np.full((r.size, 2), NO_SUPPORT, np.int64),
                dict(params, **scene))
        from .contacts import find, refuse_overlaps

        refuse_overlaps(p, find(p, max(contact_tol, _core.CONTACT_TOLERANCE)), contact_tol,
                        "Packing.from_arrays")
        return p

    # -- scene -------------------------------------------------------------------------------
    width = property(lambda self: float(self.params["width"]))
    walls = property(lambda self: bool(self.params["walls"]))
    periodic = property(lambda self: bool(self.params.get("periodic", False)))
    theta = property(lambda self: float(self.params["theta"]))
    cohesion = property(lambda self: float(self.params["cohesion"]))
    gs = property(lambda self: float(self.params["gs"]))

    @property
    def contact_tol(self) -> float:
        """The contact tolerance its contacts use by default (``from_arrays``): the engine's
        1e-9 unless the packing was read with a larger one.
        """
        return float(self.params.get("contact_tol", _core.CONTACT_TOLERANCE))

    @property
    def stop(self) -> np.ndarray:
        """How each disk stopped, in words ((N,) str; see ``stop_code``).
        """
        return np.asarray(STOP_REASONS)[self.stop_code]

    def __len__(self) -> int:
        return self.radii.size

    @property
    def n(self) -> int:
        """The number of disks.
        """
        return self.radii.size

    @property
    def height(self) -> float:
        """Packed height: the highest disk top (0 for an empty packing).
        """
        return float((self.centers[:, 1] + self.radii).max()) if self.n else 0.0

    def first(self, k: int) -> "Packing":
        """The packing as it was after its first k disks.

        Parameters
        ----------
        k : int
            0 <= k <= n.

        Returns
        -------
        Packing

        Raises
        ------
        ValueError
            A bad k; or a settled packing in which one of the first k disks rests on a later
            one (of a deposit, supports only point backwards).

        Examples
        --------
        >>> import granpack
        >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
        >>> p.first(50).n
        50
        """
        k = _validate.integer("k", k, lo=0)
        if k > self.n:
            raise ValueError(f"k must be <= n = {self.n}, got {k}")
        draws = None if self.draws is None else self.draws[:k]
        return Packing(self.centers[:k], self.radii[:k], self.stop_code[:k], self.supports[:k],
                       dict(self.params, n=k), draws)

    def contacts(self, rel_tol: float | None = None):
        """All contacts of the finished packing.

        Parameters
        ----------
        rel_tol : float, optional
            The gap tolerance, as a fraction of r_i + r_j (see ``granpack.contacts.find``);
            default ``self.contact_tol``.

        Returns
        -------
        granpack.contacts.Contacts

        Raises
        ------
        ValueError
            Two disks with identical centres (named).

        Examples
        --------
        >>> import granpack
        >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
        >>> c = p.contacts()
        >>> bool((c.gap <= 1e-9 * 2 * p.radii.max()).all())
        True
        """
        from . import contacts

        return contacts.find(self, rel_tol)

    def stop_counts(self) -> dict:
        """The number of disks that stopped each way.

        Returns
        -------
        dict
            Stop reason ("floor", "wall", "perched", "cradled", "external") -> count.

        Examples
        --------
        >>> import granpack
        >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
        >>> sum(p.stop_counts().values())
        200
        """
        counts = np.bincount(self.stop_code, minlength=len(STOP_REASONS))
        return {name: int(c) for name, c in zip(STOP_REASONS, counts)}

    def summary(self) -> dict:
        """The packing's scalars, for results files.

        Returns
        -------
        dict
            ``n``, ``params`` (JSON-ready), ``stop_counts`` and ``height``.
        """
        return {"n": self.n, "params": _jsonable(self.params), "stop_counts": self.stop_counts(),
                "height": self.height}

    def __repr__(self) -> str:
        return (f"Packing(n={self.n}, width={self.width:g}, theta={self.theta:g}, "
                f"cohesion={self.cohesion:g}, height={self.height:.4g}, stops={self.stop_counts()})")

    def _repr_png_(self):
        """The packing drawn (Jupyter shows it); None without matplotlib, and the one-line repr
        is shown instead."""
        try:
            from . import plot
            fig = plot.packing_figure(self)
        except ImportError:
            return None
        import io

        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=80, bbox_inches="tight", pad_inches=0.05)
        return buf.getvalue()

    def __eq__(self, other) -> bool:
        return (isinstance(other, Packing) and np.array_equal(self.centers, other.centers)
                and np.array_equal(self.radii, other.radii)
                and np.array_equal(self.stop_code, other.stop_code)
                and np.array_equal(self.supports, other.supports))

    __hash__ = None

    # -- files -------------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write to ``.npz`` (exact, reloadable) or ``.csv`` (for people; also reloadable).

        The file appears complete or not at all (written to a temporary name, then renamed).

        Parameters
        ----------
        path : str or os.PathLike
            Its suffix, ``.npz`` or ``.csv``, picks the format.

        Returns
        -------
        pathlib.Path
            The file written.

        Raises
        ------
        ValueError
            Another suffix.

        Examples
        --------
        >>> import granpack
        >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
        >>> import tempfile, pathlib
        >>> with tempfile.TemporaryDirectory() as d:
        ...     _ = p.save(pathlib.Path(d) / "p.npz")
        ...     granpack.Packing.load(pathlib.Path(d) / "p.npz") == p
        True
        """
        path = Path(path)
        if path.suffix not in (".npz", ".csv"):
            raise ValueError(f"path must end in .npz or .csv, got {str(path)!r}")
        params = json.dumps(_jsonable(dict(self.params, n=self.n)))  # n: the row count, checked on load
        with _files.atomic(path) as tmp:
            if path.suffix == ".npz":
                extra = {} if self.draws is None else {"draws": self.draws}
                with open(tmp, "wb") as fh:
                    np.savez_compressed(fh, centers=self.centers, radii=self.radii,
                                        stop_code=self.stop_code, supports=self.supports,
                                        params=params, **extra)
            else:
                # repr of Python floats round-trips exactly
                cols = zip(self.centers[:, 0].tolist(), self.centers[:, 1].tolist(),
                           self.radii.tolist(), self.stop.tolist(),
                           self.supports[:, 0].tolist(), self.supports[:, 1].tolist())
                body = ",".join(CSV_COLUMNS) + "\n" + "".join(
                    f"{x!r},{y!r},{r!r},{s},{a},{b}\n" for x, y, r, s, a, b in cols)
                with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
                    fh.write(f"# granpack packing; params = {params}\n")
                    fh.write("# supports: disk index, or -1 floor, -2 left wall, -3 right wall, -4 none\n")
                    fh.write(body)
                    fh.write(_end_line(self.n, body))
        return path

    @classmethod
    def load(cls, path) -> "Packing":
        """Read a file written by ``save``.

        Parameters
        ----------
        path : str or os.PathLike
            A ``.npz`` or ``.csv`` file.

        Returns
        -------
        Packing

        Raises
        ------
        ValueError
            A damaged or foreign file, naming the file (and, for a CSV, the line): bad zips,
            missing arrays, bad JSON, wrong shapes, a checksum that does not match.
        """
        path = Path(path)
        if path.suffix not in (".npz", ".csv"):
            raise ValueError(f"path must end in .npz or .csv, got {str(path)!r}")
        if not path.is_file():
            raise ValueError(f"path {str(path)!r} is not a file")
        try:
            return _load_npz(cls, path) if path.suffix == ".npz" else _load_csv(cls, path)
        except _FileError as e:
            raise ValueError(f"Packing file {str(path)!r}: {e}") from None
        except MemoryError:  # e.g. a damaged header that claims a huge array
            raise ValueError(f"Packing file {str(path)!r}: its arrays need more memory than is "
                             "available (a damaged header?)") from None
        except Exception as e:  # anything a damaged file can make NumPy, zipfile or json raise
            raise ValueError(f"Packing file {str(path)!r} is damaged or not a granpack file: "
                             f"{type(e).__name__}: {e}") from None


CSV_COLUMNS = ("x", "y", "r", "stop", "support_0", "support_1")
_END = "# end of granpack packing: "


def _end_line(n: int, body: str) -> str:
    """The last line of a CSV: the disk count and a CRC-32 of the header and rows, so that a
    truncated, reordered or damaged file is refused. After editing a file by hand, replace the
    checksum by the word 'unchecked'."""
    return f"{_END}{n} disks, crc32 {zlib.crc32(body.encode('utf-8')):08x}\n"
_NPZ_KEYS = ("centers", "radii", "stop_code", "supports", "params")


class _FileError(Exception):
    """A problem found in a file's content (the loader adds the file name)."""


def _params_from_json(text: str) -> dict:
    try:
        params = json.loads(text)
    except json.JSONDecodeError as e:
        raise _FileError(f"params are not valid JSON ({e})") from None
    if not isinstance(params, dict):
        raise _FileError(f"params must be a JSON object, got {type(params).__name__}")
    return params


def _count(params: dict, rows: int, what: str) -> None:
    n = params.get("n")
    if n is not None and n != rows:
        raise _FileError(f"the header says n = {n!r} disks but the file holds {rows} {what} "
                         "(truncated or edited?)")


def _load_npz(cls, path: Path) -> "Packing":
    # our own file object: np.load leaks its own when a cut zip makes NpzFile fail
    with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
        missing = [k for k in _NPZ_KEYS if k not in z.files]
        if missing:
            raise _FileError(f"missing array(s) {', '.join(missing)} (has {', '.join(z.files)})")
        arrays = {k: z[k] for k in z.files if k in _NPZ_KEYS + ("draws",)}
    if arrays["params"].shape != () or arrays["params"].dtype.kind != "U":
        raise _FileError(f"'params' must be a JSON string, got an array of {arrays['params'].dtype} "
                         f"with shape {arrays['params'].shape}")
    params = _params_from_json(str(arrays["params"]))
    if arrays["radii"].ndim == 1:
        _count(params, int(arrays["radii"].size), "radii")
    try:
        return cls(arrays["centers"], arrays["radii"], arrays["stop_code"], arrays["supports"],
                   params, arrays.get("draws"))
    except ValueError as e:
        raise _FileError(str(e)) from None


def _load_csv(cls, path: Path) -> "Packing":
    try:
        with open(path, encoding="utf-8", newline="") as fh:
            lines = fh.read().split("\n")
    except UnicodeDecodeError as e:
        raise _FileError(f"not a UTF-8 text file ({e})") from None
    first = lines[0] if lines else ""
    if not first.startswith("# granpack packing; params = "):
        raise _FileError("line 1 must be '# granpack packing; params = {...}'")
    params = _params_from_json(first.split("params = ", 1)[1])
    last = len(lines) - 1
    while last > 0 and not lines[last].strip():
        last -= 1
    if not lines[last].startswith(_END):
        raise _FileError(f"the last line must be '{_END}N disks, crc32 ...': the file is "
                         "truncated (or its end line was removed)")
    end, lines = lines[last].rstrip("\r"), lines[:last]
    # the header: the first line that is not a comment; columns are read by name
    k = 1
    while k < len(lines) and (lines[k].startswith("#") or not lines[k].strip()):
        k += 1
    if k == len(lines):
        raise _FileError("no header line (x,y,r,stop,support_0,support_1)")
    header = [h.strip() for h in lines[k].rstrip("\r").split(",")]
    missing = [c for c in CSV_COLUMNS if c not in header]
    dup = sorted({h for h in header if header.count(h) > 1})
    if missing or dup:
        raise _FileError(f"line {k + 1}: header {lines[k]!r} " +
                         (f"repeats column(s) {', '.join(dup)}" if dup else
                          f"lacks column(s) {', '.join(missing)}"))
    col = [header.index(c) for c in CSV_COLUMNS]
    xs, ys, rs, codes, s0, s1, line_of = [], [], [], [], [], [], []
    cx, cy, cr, cs, ca, cb = col
    code_of = {name: k for k, name in enumerate(STOP_REASONS)}
    width = len(header)
    for m in range(k + 1, len(lines)):
        text = lines[m]
        if text.endswith("\r"):
            text = text[:-1]
        if not text or text[0] == "#" or not text.strip():
            continue
        f = text.split(",")
        if len(f) != width:
            raise _FileError(f"line {m + 1}: {len(f)} fields, the header has {width}: {text!r}")
        try:
            xs.append(float(f[cx])), ys.append(float(f[cy])), rs.append(float(f[cr]))
        except ValueError:
            raise _FileError(f"line {m + 1}: x, y, r must be numbers, got {text!r}") from None
        code = code_of.get(f[cs].strip())
        if code is None:
            raise _FileError(f"line {m + 1}: stop must be one of {', '.join(STOP_REASONS)}, "
                             f"got {f[cs]!r}")
        try:
            s0.append(int(f[ca])), s1.append(int(f[cb]))
        except ValueError:
            raise _FileError(f"line {m + 1}: support_0 and support_1 must be integers, "
                             f"got {text!r}") from None
        codes.append(code), line_of.append(m + 1)
    _count(params, len(rs), "rows")
    try:
        packing = cls(np.column_stack([xs, ys]).reshape(-1, 2), np.array(rs, np.float64),
                      np.array(codes, np.int8),
                      np.column_stack([s0, s1]).reshape(-1, 2).astype(np.int64), params)
    except ValueError as e:
        row = getattr(e, "row", None)
        where = f"line {line_of[row]} (disk {row}): " if row is not None else ""
        raise _FileError(where + str(e)) from None
    m = re.fullmatch(r"(\d+) disks, (crc32 [0-9a-f]{8}|unchecked)", end[len(_END):])
    if m is None:
        raise _FileError(f"line {last + 1}: the end line {end!r} is incomplete: the file is truncated")
    count, check = m.groups()
    if count != str(len(rs)):
        raise _FileError(f"line {last + 1}: the end line says {count} disks, the file holds "
                         f"{len(rs)} rows")
    if check != "unchecked":
        body = "".join(ln.rstrip("\r") + "\n" for ln in lines[k:])  # from the header on
        if _end_line(len(rs), body).rstrip("\n") != end:
            raise _FileError(f"line {last + 1}: checksum mismatch: the rows were damaged or edited "
                             "after saving (after editing by hand, write 'unchecked' in place of "
                             "the checksum)")
    return packing


def atomic_path(path) -> _files.atomic:
    """A temporary path renamed onto ``path`` on success (see granpack._files.atomic)."""
    return _files.atomic(path)


# -- checks of a Packing's arrays ----------------------------------------------------------
def _bad(message: str, row=None) -> ValueError:
    e = ValueError(message)
    e.row = row
    return e


def _array(name, value, dtype, ndim, n=None, lo=None, hi=None) -> np.ndarray:
    """``value`` as a C-contiguous array of ``dtype`` with ``ndim`` dimensions ((n, 2) when 2)
    and n rows; integers are range-checked before the cast, so that nothing wraps."""
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        raise _bad(f"Packing: {name} must be an array of numbers, got {value!r}") from None
    to_int = np.dtype(dtype).kind == "i"
    if a.size and (a.dtype.kind not in "iuf" or (to_int and a.dtype.kind == "f" and not np.all(
            np.isfinite(a) & (a == np.round(a))))):
        raise _bad(f"Packing: {name} must hold {'integers' if to_int else 'numbers'}, "
                   f"got dtype {a.dtype}")
    if ndim == 2 and a.size == 0:
        a = a.reshape(0, 2)
    if a.ndim != ndim or (ndim == 2 and a.shape[1] != 2):
        want = "(N,)" if ndim == 1 else "(N, 2)"
        raise _bad(f"Packing: {name} must have shape {want}, got {a.shape}")
    if n is not None and a.shape[0] != n:
        raise _bad(f"Packing: {name} has {a.shape[0]} rows but radii has {n}")
    if to_int and a.size:
        lo = np.iinfo(dtype).min if lo is None else lo
        hi = np.iinfo(dtype).max if hi is None else hi
        bad = np.flatnonzero((a < lo) | (a > hi)) if ndim == 1 else np.flatnonzero(((a < lo) | (a > hi)).any(axis=1))
        if bad.size:
            k = int(bad[0])
            raise _bad(f"Packing: {name}[{k}] = {a[k].tolist()!r} is outside [{lo}, {hi}]", k)
    return np.ascontiguousarray(a.astype(dtype, copy=False))


def _check_rows(p: "Packing") -> None:
    k = _validate.first_bad(~np.isfinite(p.centers).all(axis=1))
    if k is not None:
        raise _bad(f"Packing: centers[{k}] must be finite, got {p.centers[k].tolist()!r}", k)
    k = _validate.first_bad(~(p.radii > 0) | ~np.isfinite(p.radii))
    if k is not None:
        raise _bad(f"Packing: radii[{k}] must be positive and finite, got {float(p.radii[k])!r}", k)
    k = _validate.first_bad((p.stop_code < 0) | (p.stop_code >= len(STOP_REASONS)))
    if k is not None:
        raise _bad(f"Packing: stop_code[{k}] = {int(p.stop_code[k])} is not a stop code "
                   f"(0..{len(STOP_REASONS) - 1}: {', '.join(STOP_REASONS)})", k)
    s = p.supports
    rows = np.arange(p.n)[:, None]
    # any other disk: deposition makes supports point backwards, settling (SPEC 7.2) need not
    ok = ((s >= 0) & (s < p.n) & (s != rows)) | (s == FLOOR) | (s == NO_SUPPORT)
    if p.walls:
        ok |= (s == LEFT_WALL) | (s == RIGHT_WALL)
    k = _validate.first_bad(~ok.all(axis=1))
    if k is not None:
        c = int(np.flatnonzero(~ok[k])[0])
        walls = ", -2 left wall, -3 right wall" if p.walls else " (walls are off)"
        raise _bad(f"Packing: supports[{k}, {c}] = {int(s[k, c])} points at nothing that exists "
                   f"(allowed: another disk of 0..{p.n - 1}, -1 floor{walls}, -4 none)", k)
    if p.draws is not None:
        k = _validate.first_bad(~((p.draws >= 0) & (p.draws < 1)).all(axis=1))
        if k is not None:
            raise _bad(f"Packing: draws[{k}] must be uniforms in [0, 1), got {p.draws[k].tolist()!r}", k)


def _check_params(params) -> dict:
    if not isinstance(params, dict):
        raise ValueError(f"Packing: params must be a dict, got {type(params).__name__}")
    missing = [k for k in ("width", "walls", "theta", "cohesion", "gs") if k not in params]
    if missing:
        raise ValueError(f"Packing: params lacks {', '.join(repr(k) for k in missing)}")
    try:
        if params["walls"] is None:  # a stored scene names its walls
            raise ValueError("walls must be True or False, got None")
        scene = check_scene(params["width"], params["theta"], params["cohesion"], params["gs"],
                            params["walls"], params.get("periodic", False))
    except ValueError as e:
        raise ValueError(f"Packing: params: {e}") from None
    out = dict(params, **scene)
    # Read later by contacts, stability and the exporters, far from where a file or a caller
    # set them: checked here so that the error names them, not rel_tol or a float() call.
    if "contact_tol" in params:  # the range contacts.find and the stages accept
        out["contact_tol"] = _validate.real("Packing: params['contact_tol']", params["contact_tol"],
                                            lo=0, hi=1)
    if params.get("drop_window") is not None:  # None: the whole box (pack's default)
        out["drop_window"] = _check_drop_window(params["drop_window"])
    return out


def _check_drop_window(dw) -> list:
    """A stored drop window: two finite numbers lo <= hi, as ``draw`` accepts them."""
    bad = ValueError(f"Packing: params['drop_window'] must be [lo, hi], two finite numbers "
                     f"with lo <= hi, got {dw!r}")
    if isinstance(dw, np.ndarray):
        dw = dw.tolist()  # a 0-d array has no len()
    if not isinstance(dw, (list, tuple)) or len(dw) != 2:
        raise bad
    try:
        lo, hi = (_validate.real("drop_window", v) for v in dw)
    except ValueError:
        raise bad from None
    if not lo <= hi:
        raise bad
    return [lo, hi]


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# -- validation shared by deposit, pack and the oracle --------------------------------------
def side_walls(walls, periodic) -> bool:
    """``walls`` as given, or (None) walls unless the box is periodic."""
    if not isinstance(periodic, (bool, np.bool_)):
        raise ValueError(f"periodic must be True or False, got {periodic!r}")
    if walls is None:
        return not periodic
    if not isinstance(walls, (bool, np.bool_)):
        raise ValueError(f"walls must be True or False, got {walls!r}")
    if walls and periodic:
        raise ValueError("walls=True with periodic=True: a periodic box has no side walls (leave "
                         "walls out)")
    return bool(walls)


def check_scene(width, theta, cohesion, gs, walls, periodic=False) -> dict:
    walls = side_walls(walls, periodic)
    scene = {
        "width": _validate.real("width", width, lo=0, lo_open=True),
        "theta": _validate.real("theta", theta, lo=0, hi=math.pi / 2, hi_open=True),
        "cohesion": _validate.real("cohesion", cohesion, lo=0),
        "gs": _validate.real("gs", gs, lo=0, lo_open=True),
        "walls": walls,
    }
    if periodic:  # kept only when true: every other packing's params stay as they were
        scene["periodic"] = True
    return scene


def check_drops(radii, x_drop, scene: dict, onto) -> tuple[np.ndarray, np.ndarray]:
    r = _validate.vector("radii", radii)
    x = _validate.vector("x_drop", x_drop)
    if r.size != x.size:
        raise ValueError(f"radii and x_drop must have the same length, got {r.size} and {x.size}")
    k = _validate.first_bad(~(r > 0) | ~np.isfinite(r))
    if k is not None:
        raise ValueError(f"radii[{k}] must be positive and finite, got {float(r[k])!r}")
    k = _validate.first_bad(~np.isfinite(x))
    if k is not None:
        raise ValueError(f"x_drop[{k}] must be finite, got {float(x[k])!r}")
    w = scene["width"]
    if scene.get("periodic"):
        k = _validate.first_bad(~(4 * r < w))
        if k is not None:
            raise ValueError(f"radii[{k}] = {float(r[k])!r} is not below a quarter of the period "
                             f"width = {w!r} (a pair would touch through two images)")
        k = _validate.first_bad(~((x >= 0) & (x < w)))
        if k is not None:
            raise ValueError(f"x_drop[{k}] = {float(x[k])!r} is outside the period [0, width) = "
                             f"[0, {w!r})")
    if scene["walls"]:
        k = _validate.first_bad(2 * r > w)
        if k is not None:
            raise ValueError(f"radii[{k}] = {float(r[k])!r} is more than half the width {w!r}")
        k = _validate.first_bad((x < r) | (x > w - r))
        if k is not None:
            raise ValueError(f"x_drop[{k}] = {float(x[k])!r} is outside [r, width - r] = "
                             f"[{float(r[k])!r}, {float(w - r[k])!r}]")
    if onto is not None:
        if not isinstance(onto, Packing):
            raise ValueError(f"onto must be a Packing or None, got {type(onto).__name__}")
        if onto.width != w or onto.walls != scene["walls"] or onto.periodic != bool(scene.get("periodic")):
            raise ValueError(f"onto has width={onto.width!r}, walls={onto.walls!r}, periodic="
                             f"{onto.periodic!r}; the new deposit has width={w!r}, walls="
                             f"{scene['walls']!r}, periodic={bool(scene.get('periodic'))!r}: they "
                             "must match")
    return r, x


# Upper bounds on the peak memory per disk (measured with ru_maxrss at 2e6 disks: deposit 54
# B, pack 105 B, including the resulting Packing), with a margin.
ENGINE_BYTES_PER_DISK = 100
PACK_BYTES_PER_DISK = ENGINE_BYTES_PER_DISK + 80
MAX_DISKS = 2**31 - 2  # the engine's spatial index holds disk ids as int32


def _available_memory() -> int:
    """Bytes of memory available now (MemAvailable + free swap on Linux; else physical)."""
    try:
        with open("/proc/meminfo") as fh:
            info = {ln.split(":")[0]: int(ln.split()[1]) * 1024 for ln in fh if ln.split()[1:]}
        return info["MemAvailable"] + info.get("SwapFree", 0)
    except (OSError, KeyError, ValueError, IndexError):
        try:
            return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
        except (ValueError, OSError, AttributeError):  # pragma: no cover
            return 1 << 62


def check_disk_count(name: str, n: int, per_disk: int) -> None:
    """Refuse a disk count the engine cannot index or this machine cannot hold."""
    if n > MAX_DISKS:
        raise ValueError(f"{name}: {n} disks is more than the engine can index ({MAX_DISKS})")
    need, have = n * per_disk, _available_memory()
    if need > have:
        raise ValueError(f"{name} = {n} disks needs about {need / 2**30:.1f} GiB of memory; "
                         f"{have / 2**30:.1f} GiB is available")


def check_seed(seed):
    """None, a non-negative integer, or a numpy Generator (used as is: it advances)."""
    if seed is None or isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, None or a numpy.random.Generator, "
                         f"got {seed!r}")
    return int(seed)


def deposit(radii, x_drop, *, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=None, onto=None,
            progress=None, periodic=False) -> Packing:
    """Deposit disks of the given radii, dropped in order at abscissae ``x_drop`` (SPEC section 3).

    The result is a pure function of the inputs (bit for bit).

    Parameters
    ----------
    radii : (n,) array_like of float
        Positive, at most half the width.
    x_drop : (n,) array_like of float
        Drop abscissae, in [r, width - r] with walls; with ``walls=False`` the floor is
        unbounded and ``x_drop`` may be any finite number; periodic: in [0, width).
    width : float, default 1.0
        Box width (length), > 0; walls at x = 0 and x = width.
    theta : float, default 0.0
        Inter-particle friction angle (radians), in [0, pi/2).
    cohesion : float, default 0.0
        Cohesion C per contact (force, in units of disk weight Gs pi r^2), >= 0.
    gs : float, default 1.0
        Specific gravity Gs, > 0.
    walls : bool, optional
        True (the default, unless periodic): walls at x = 0 and x = width; False: an open
        floor without walls (for heaps), unbounded.
    onto : Packing, optional
        Continue on an existing Packing of the same width, walls and period (layered
        deposits): its disks come first in the result and keep their indices.
    progress : callable, optional
        Called with the number of disks placed so far every few thousand disks.
    periodic : bool, default False
        x has period ``width`` (no side walls): a disk near x = 0 touches disks near x = width,
        falls and slides across the seam, and every centre is kept in [0, width). Radii must
        be below width / 4.

    Returns
    -------
    Packing

    Raises
    ------
    ValueError
        Bad input, naming the parameter and its value (see the docs, "Numerical limits").
    KeyboardInterrupt
        Ctrl-C interrupts a long run.

    Examples
    --------
    >>> import granpack
    >>> p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5)
    >>> p.stop.tolist()
    ['floor', 'floor', 'cradled']
    """
    scene = check_scene(width, theta, cohesion, gs, walls, periodic)
    r, x = check_drops(radii, x_drop, scene, onto)
    if progress is not None and not callable(progress):
        raise ValueError(f"progress must be a callable (called with the disks placed) or None, "
                         f"got {progress!r}")
    base = onto if onto is not None else _empty(scene)
    check_disk_count("radii", r.size + base.n, per_disk=ENGINE_BYTES_PER_DISK)
    centers, radii_all, code, supports, _ = _core.deposit(
        r, x, scene["width"], scene["theta"], scene["cohesion"], scene["gs"], scene["walls"],
        base.radii, base.centers, base.stop_code, base.supports, progress,
        bool(scene.get("periodic")))
    return Packing._from_engine(centers, radii_all, code, supports, dict(scene, n=int(radii_all.size)))


def _empty(scene) -> Packing:
    return Packing(np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int8), np.zeros((0, 2), np.int64),
                   scene)


def draw(n, gradation, *, r_max=None, width=1.0, seed=None, drop_window=None, walls=True,
         periodic=False):
    """The random inputs of ``pack``: (radii, x_drop, draws, gradation, r_max, window).

    One generator, ``numpy.random.default_rng(seed)``: first n uniforms for the sizes, then n for
    the drops. Disk k drops uniformly in ``[max(lo, r_k), min(hi, width - r_k)]`` where
    ``(lo, hi)`` is ``drop_window`` (default the whole box); with walls off, in ``[lo, hi]``;
    periodic: at ``width * A`` (uniform in [0, width)).
    """
    n = _validate.integer("n", n, lo=0)
    check_disk_count("n", n, per_disk=PACK_BYTES_PER_DISK)
    seed = check_seed(seed)
    g = resolve(gradation)
    if r_max is None:
        if g.r_max is None:
            raise ValueError(f"r_max must be given for gradation {g.name!r}, got None")
        r_max = g.r_max
    r_max = _validate.real("r_max", r_max, lo=0, lo_open=True)
    if not _core.LENGTH_MIN <= r_max <= _core.LENGTH_MAX:  # the engine's limits (README)
        raise ValueError(f"r_max = {r_max!r} is outside [1e-100, 1e100], the lengths granpack accepts")
    width = _validate.real("width", width, lo=0, lo_open=True)
    if drop_window is None:
        lo, hi = 0.0, width
    else:
        try:
            lo, hi = (float(v) for v in drop_window)
        except (TypeError, ValueError):
            raise ValueError(f"drop_window must be a pair (lo, hi), got {drop_window!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"drop_window must be finite with lo <= hi, got {drop_window!r}")
    if periodic and drop_window is not None:
        raise ValueError(f"drop_window={drop_window!r} with periodic=True: a periodic box is "
                         "dropped into over its whole period (leave drop_window out)")
    if periodic and not 4 * r_max * g.quantile(1.0) < width:
        raise ValueError(f"r_max = {r_max!r} is not below a quarter of the period width = "
                         f"{width!r} (a pair would touch through two images)")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    radii, a_size = g.sample(n, rng, r_max)
    a_drop = rng.random(n)
    if periodic:
        x = width * a_drop
        return radii, np.where(x < width, x, 0.0), np.column_stack([a_size, a_drop]), g, r_max, (0.0, width)
    if walls:
        if 2 * r_max * g.quantile(1.0) > width:
            raise ValueError(f"r_max = {r_max!r} is more than half the width {width!r}")
        x_lo, x_hi = np.maximum(lo, radii), np.minimum(hi, width - radii)
        k = _validate.first_bad(x_lo > x_hi)
        if k is not None:
            raise ValueError(f"drop_window {drop_window!r} leaves no room inside the box for a "
                             f"disk of radius {float(radii[k])!r}")
    else:
        if drop_window is None:
            x_lo, x_hi = radii, width - radii
        else:
            x_lo, x_hi = np.full(n, lo), np.full(n, hi)
    x = x_lo + a_drop * (x_hi - x_lo)
    return radii, x, np.column_stack([a_size, a_drop]), g, r_max, (lo, hi)


def pack(n, gradation, *, r_max=None, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, seed=None,
         drop_window=None, walls=None, progress=None, settle=None, periodic=False) -> Packing:
    """Pack n disks drawn from a gradation curve, then deposit them.

    One generator, ``numpy.random.default_rng(seed)``, draws the first n uniforms for the sizes
    and then n for the drops. Radii are ``r_max * F^-1(A)``. The same seed gives the same
    packing, bit for bit.

    Parameters
    ----------
    n : int
        Number of disks, >= 0.
    gradation : Gradation or {"S", "M", "G"}
        A curve, or a preset's name.
    r_max : float, optional
        The largest radius; None takes the gradation's own (the presets carry the paper's 0.04,
        0.15, 0.08).
    width : float, default 1.0
        Box width (length), > 0; walls at x = 0 and x = width.
    theta : float, default 0.0
        Inter-particle friction angle (radians), in [0, pi/2).
    cohesion : float, default 0.0
        Cohesion C per contact (force, in units of disk weight Gs pi r^2), >= 0.
    gs : float, default 1.0
        Specific gravity Gs, > 0.
    walls : bool, optional
        True (the default, unless periodic): walls at x = 0 and x = width; False: an open
        floor without walls (for heaps), unbounded.
    seed : int or numpy.random.Generator, optional
        A generator is used as is (it advances) and its state kept in ``params["rng_state"]``.
    drop_window : (lo, hi), optional
        Drop abscissae range; default the whole box. Disk k drops uniformly in
        ``[max(lo, r_k), min(hi, width - r_k)]``; with walls off, in ``[lo, hi]``.
    progress : callable, optional
        As for ``deposit``.
    periodic : bool, default False
        x has period ``width`` (as ``deposit``); drops uniform in [0, width). No walls and no
        ``drop_window`` with it.
    settle : {None, "locked", "free"}, default None
        Settle the deposit (``granpack.settle``, SPEC 7.2); None: the paper's packing. The
        record is ``packing.settle_record`` and its summary ``packing.params["settle"]``.

    Returns
    -------
    Packing

    Raises
    ------
    ValueError
        Bad input, naming the parameter and its value; an r_max that does not fit the box.

    Examples
    --------
    >>> import granpack
    >>> p = granpack.pack(1000, "G", r_max=0.02, theta=0.4, seed=1)
    >>> p.n, p == granpack.pack(1000, "G", r_max=0.02, theta=0.4, seed=1)
    (1000, True)
    """
    if settle is not None and (not isinstance(settle, str) or settle not in ("locked", "free")):
        raise ValueError(f"settle must be None, 'locked' or 'free', got {settle!r}")
    seed = check_seed(seed)
    # a Generator: record its state before the draws, so the packing can be made again
    # (``numpy.random.Generator(PCG64()).bit_generator.state = params["rng_state"]``)
    rng_state = seed.bit_generator.state if isinstance(seed, np.random.Generator) else None
    walls = side_walls(walls, periodic)
    radii, x, draws, g, r_max, window = draw(n, gradation, r_max=r_max, width=width, seed=seed,
                                             drop_window=drop_window, walls=walls, periodic=periodic)
    p = deposit(radii, x, width=width, theta=theta, cohesion=cohesion, gs=gs, walls=walls,
                progress=progress, periodic=periodic)
    p.params.update(gradation=g.name, r_max=r_max, seed=None if rng_state else seed,
                    drop_window=None if drop_window is None else list(window))
    if rng_state is not None:
        p.params["rng_state"] = rng_state
    p.draws = draws
    if settle is not None:
        from .settle import settle as settle_packing

        p, record = settle_packing(p, rotation=settle)
        p.params["settle"] = {k: v for k, v in record.summary().items()
                              if k not in ("unbalanced", "time_s", "released")}
        p.settle_record = record
    return p
