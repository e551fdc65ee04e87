"""Packings made by other codes, read into a ``Packing`` (see ``Packing.from_arrays``).

- ``read_lammps_data(path)``: a LAMMPS data file, ``atom_style sphere`` (``id type diameter
  density x y z``, optional image flags), 2-D or z = 0;
- ``read_lammps_dump(path, step=-1)``: one frame of a LAMMPS text dump with columns id, x (or xs,
  xu), y (or ys, yu) and radius or diameter;
- ``read_xyz(path, frame=-1)``: extended XYZ (OVITO, ASE) with ``pos`` and a ``radius`` column;
- ``read_text(path, width=...)``: ``x y r`` or ``x y z r`` per line, ``#`` comments (YADE).

The box comes from the file where it has one (LAMMPS box bounds, the XYZ ``Lattice`` and
``Origin``): x is measured from xlo (the left wall), y from ylo (the floor) unless ``floor=``
gives the floor's height; ``width=`` overrides the box's. Each reader passes ``walls``,
``theta``, ``cohesion``, ``gs`` and ``contact_tol`` on to ``Packing.from_arrays``; the disks
come in the file's order (LAMMPS: sorted by atom id). A damaged file is a ValueError naming the
file and the line: a wrong count, a missing or non-numeric value, a non-integer id, NaN, a disk
off the plane z = 0.

The raw parsers (``lammps_data_arrays``, ``lammps_dump_frames``, ``xyz_frames``,
``text_rows``) return the columns as NumPy arrays, for what a Packing does not hold.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .packing import Packing

__all__ = ["read_lammps_data", "read_lammps_dump", "read_xyz", "read_text",
           "lammps_data_arrays", "lammps_dump_frames", "xyz_frames", "text_rows"]

_INT = re.compile(r"[+-]?\d+\Z")
_SECTION = re.compile(r"[A-Z][A-Za-z]*( [A-Z][A-Za-z]*)*\Z")  # Atoms, Velocities, Pair Coeffs, ...


class FileError(ValueError):
    """A problem in a file's content: the message names the file and the line (a ValueError).
    """


def _lines(path) -> tuple[Path, list[str]]:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"path {str(path)!r} is not a file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as e:
        line = path.read_bytes()[:e.start].count(b"\n") + 1
        raise FileError(f"{path}, line {line}: not UTF-8 text (byte {e.object[e.start]:#04x}); "
                        "a binary file or another encoding?") from None
    if "\0" in text:
        raise FileError(f"{path}, line {text[:text.index(chr(0))].count(chr(10)) + 1}: a NUL "
                        "byte: a binary file?")
    return path, text.splitlines()


def _fail(path, line: int, msg: str):
    return FileError(f"{path}, line {line}: {msg}")


def _table(path, rows: list, widths: tuple, what: str) -> np.ndarray:
    """rows: (line number, tokens); every row must have one of ``widths`` tokens, all numbers."""
    for ln, tok in rows:
        if len(tok) not in widths:
            want = " or ".join(str(w) for w in widths)
            raise _fail(path, ln, f"{what} row has {len(tok)} values, expected {want}")
    if not rows:
        return np.zeros((0, widths[0]))
    w = len(rows[0][1])
    for ln, tok in rows:
        if len(tok) != w:
            raise _fail(path, ln, f"{what} row has {len(tok)} values, the rows before {w}")
    try:
        a = np.array([tok for _, tok in rows], dtype=np.float64)
    except ValueError:
        for ln, tok in rows:
            for t in tok:
                try:
                    float(t)
                except ValueError:
                    raise _fail(path, ln, f"{what}: {t!r} is not a number") from None
        raise
    bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
    if bad.size:
        raise _fail(path, rows[bad[0]][0], f"{what}: not a finite number in {' '.join(rows[bad[0]][1])!r}")
    return a


def _ints(path, rows: list, col: int, what: str) -> np.ndarray:
    for ln, tok in rows:
        if not _INT.match(tok[col]):
            raise _fail(path, ln, f"{what} must be an integer, got {tok[col]!r}")
    return np.array([int(tok[col]) for _, tok in rows], dtype=np.int64)


def _unique_ids(path, rows, ids):
    order = np.argsort(ids, kind="stable")
    dup = np.flatnonzero(ids[order][1:] == ids[order][:-1])
    if dup.size:
        raise _fail(path, rows[order[dup[0] + 1]][0], f"atom id {int(ids[order[dup[0]]])} appears twice")
    return order


def _planar(path, rows, z, order, scale):
    off = np.flatnonzero(np.abs(z) > 1e-9 * scale)
    if off.size:
        k = order[off[0]] if order is not None else off[0]
        raise _fail(path, rows[k][0], f"z = {float(z[off[0]])!r}: a 2-D packing needs z = 0")


# -- LAMMPS data ---------------------------------------------------------------------------------
def lammps_data_arrays(path) -> dict:
    """The Atoms section of an ``atom_style sphere`` data file, sorted by atom id.

    Other sections are skipped.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict
        ``ids``, ``types``, ``diameter``, ``density``, ``positions`` (N, 3), ``image`` (N, 3;
        zeros when the file has no image flags), ``box`` {xlo, xhi, ylo, yhi, zlo, zhi},
        ``n_types``.

    Raises
    ------
    ValueError
        A damaged file, naming the file and the line.
    """
    path, lines = _lines(path)
    clean = [ln.split("#", 1)[0].strip() for ln in lines]
    out, box, n = {}, {}, None
    k = 1  # the first line is a title
    while k < len(clean) and not _SECTION.match(clean[k] or "-"):
        ln, tok = clean[k], clean[k].split()
        k += 1
        if not ln:
            continue
        if ln.endswith(" atoms") and len(tok) == 2:
            if not _INT.match(tok[0]) or int(tok[0]) < 0:
                raise _fail(path, k, f"the atom count must be a whole number >= 0, got {tok[0]!r}")
            n = int(tok[0])
        elif ln.endswith(" atom types") and len(tok) == 3:
            if not _INT.match(tok[0]) or int(tok[0]) < 0:
                raise _fail(path, k, f"the atom type count must be a whole number >= 0, got {tok[0]!r}")
            out["n_types"] = int(tok[0])
        elif len(tok) == 4 and re.fullmatch(r"([xyz])lo \1hi", " ".join(tok[2:])):
            try:
                lo, hi = float(tok[0]), float(tok[1])
            except ValueError:
                raise _fail(path, k, f"box bounds must be numbers, got {' '.join(tok[:2])!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
                raise _fail(path, k, f"box bounds must be finite with hi > lo, got {lo!r} {hi!r}")
            box[tok[2]], box[tok[3]] = lo, hi
        elif len(tok) == 6 and tok[3:] == ["xy", "xz", "yz"]:
            raise _fail(path, k, "a triclinic box (xy xz yz tilts) is not a granpack box")
    if n is None:
        raise FileError(f"{path}: no 'atoms' count in the header")
    for axis in "xy":
        if f"{axis}lo" not in box:
            raise FileError(f"{path}: no '{axis}lo {axis}hi' box bounds in the header")
    rows, found = [], False
    while k < len(clean):
        name = clean[k]
        k += 1
        if not name:
            continue
        if not _SECTION.match(name):
            raise _fail(path, k, f"expected a section name (Atoms, Velocities, ...), got {name!r}")
        style = lines[k - 1].split("#", 1)[1].strip() if "#" in lines[k - 1] else ""
        body = []
        while k < len(clean) and (not clean[k] or not _SECTION.match(clean[k])):
            if clean[k]:
                body.append((k + 1, clean[k].split()))
            k += 1
        if name == "Atoms":
            if style and style != "sphere":
                raise _fail(path, body[0][0] - 1 if body else k,
                            f"Atoms are atom_style {style!r}; granpack reads 'sphere'")
            rows, found = body, True
    if not found:
        raise FileError(f"{path}: no Atoms section")
    if len(rows) != n:
        where = rows[min(n, len(rows)) - 1][0] if rows else len(lines)
        raise _fail(path, where, f"the header says {n} atoms, the Atoms section has {len(rows)}")
    a = _table(path, rows, (7, 10), "Atoms")
    ids = _ints(path, rows, 0, "an atom id")
    types = _ints(path, rows, 1, "an atom type")
    if a.shape[1] == 10:
        for c in (7, 8, 9):
            _ints(path, rows, c, "an image flag")
    for col, what in ((2, "diameter"), (3, "density")):
        bad = np.flatnonzero(a[:, col] <= 0)
        if bad.size:
            raise _fail(path, rows[bad[0]][0], f"the {what} must be > 0, got {a[bad[0], col]!r}")
    nt = out.get("n_types")
    bad = np.flatnonzero((types < 1) | ((types > nt) if nt else False))
    if bad.size:
        raise _fail(path, rows[bad[0]][0], f"atom type {int(types[bad[0]])} is not in 1..{nt}")
    order = _unique_ids(path, rows, ids)
    image = a[order, 7:10].astype(np.int64) if a.shape[1] == 10 else np.zeros((n, 3), np.int64)
    out.update(ids=ids[order], types=types[order], diameter=a[order, 2], density=a[order, 3],
               positions=a[order, 4:7], image=image, box=box, rows=[rows[q][0] for q in order])
    return out


def read_lammps_data(path, *, width=None, floor=None, walls=None, theta=0.0, cohesion=0.0,
                     gs=1.0, contact_tol=1e-9, periodic=None) -> Packing:
    """A Packing from a LAMMPS data file (``atom_style sphere``).

    x is measured from xlo, y from ylo (or ``floor``), the width is xhi - xlo (or ``width``);
    disks in atom-id order. Positions are taken as stored (image flags are read and ignored).

    Parameters
    ----------
    path : str or os.PathLike
    width : float, optional
        The box width; default the file's box (xhi - xlo, or the first Lattice vector).
    floor : float, optional
        The floor's height in the file's coordinates; default the box's ylo (0 for text).
    walls : bool, default True
    theta, cohesion, gs : float
        The scene, as for ``granpack.deposit``.
    contact_tol : float, default 1e-9
        Passed to ``Packing.from_arrays``: a soft-contact DEM packing needs a larger one.

    Returns
    -------
    Packing
        Every disk's stop reason "external", supports unknown.

    Raises
    ------
    ValueError
        A damaged file (naming the file and the line), or a packing ``Packing.from_arrays``
        refuses (overlaps, disks outside the box).

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export, io
    >>> p = granpack.pack(200, "G", r_max=0.04, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = export.lammps(p, os.path.join(tmp.name, "p.data"))
    >>> q = io.read_lammps_data(path, theta=0.4)
    >>> bool((q.centers == p.centers).all())
    True
    >>> tmp.cleanup()
    """
    d = lammps_data_arrays(path)
    pos, box = d["positions"], d["box"]
    _planar(path, [(ln, None) for ln in d["rows"]], pos[:, 2], None,
            max(1.0, float(np.abs(pos[:, :2]).max(initial=0.0))))
    if periodic is None:  # a data file holds no boundary: granpack's own says in its header
        with open(path, encoding="utf-8", errors="replace") as fh:
            periodic = '"periodic": true' in fh.readline()
    return _packing(path, pos[:, 0], pos[:, 1], d["diameter"] / 2, box["xlo"], box["xhi"],
                    box["ylo"], width, floor, walls, theta, cohesion, gs, contact_tol,
                    "lammps data", bool(periodic))


# -- LAMMPS dump -----------------------------------------------------------------------------------
def lammps_dump_frames(path) -> list[dict]:
    """Every frame of a LAMMPS text dump, in the file's order.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    list of dict
        Each with ``timestep``, ``box`` {xlo, xhi, ylo, yhi, ...}, ``columns`` {name: array}
        and the line of each row (``rows``).

    Raises
    ------
    ValueError
        A damaged file, naming the file and the line.
    """
    path, lines = _lines(path)
    frames, k = [], 0

    def item(name):
        nonlocal k
        while k < len(lines) and not lines[k].strip():
            k += 1
        if k >= len(lines) or not lines[k].startswith(f"ITEM: {name}"):
            got = lines[k].strip()[:40] if k < len(lines) else "the end of the file"
            raise _fail(path, k + 1, f"expected 'ITEM: {name}', got {got!r}")
        k += 1
        return lines[k - 1][len(f"ITEM: {name}"):].split()

    def value(what):
        nonlocal k
        if k >= len(lines) or not _INT.match(lines[k].strip()):
            got = lines[k].strip()[:40] if k < len(lines) else "the end of the file"
            raise _fail(path, k + 1, f"{what} must be a whole number, got {got!r}")
        k += 1
        return int(lines[k - 1])

    while k < len(lines):
        if not lines[k].strip():
            k += 1
            continue
        item("TIMESTEP")
        step = value("the timestep")
        item("NUMBER OF ATOMS")
        n = value("the number of atoms")
        flags = item("BOX BOUNDS")
        if flags[:3] == ["xy", "xz", "yz"]:
            raise _fail(path, k, "a triclinic box is not a granpack box")
        box = {}
        for axis in "xyz":
            tok = lines[k].split() if k < len(lines) else []
            try:
                lo, hi = float(tok[0]), float(tok[1])
            except (IndexError, ValueError):
                raise _fail(path, k + 1, f"expected the {axis} bounds 'lo hi'") from None
            box[f"{axis}lo"], box[f"{axis}hi"] = lo, hi
            k += 1
        names = item("ATOMS")
        if not names:
            raise _fail(path, k, "ITEM: ATOMS names no columns")
        rows = []
        for _ in range(n):
            if k >= len(lines) or lines[k].startswith("ITEM:"):
                raise _fail(path, k + 1, f"the frame of timestep {step} says {n} atoms, it has {len(rows)}")
            rows.append((k + 1, lines[k].split()))
            k += 1
        cols = {}
        ints = {"id", "type", "mol", "ix", "iy", "iz"}
        a = _table(path, rows, (len(names),), "ATOMS") if rows else np.zeros((0, len(names)))
        for c, name in enumerate(names):
            cols[name] = _ints(path, rows, c, f"column {name}") if name in ints else a[:, c]
        frames.append({"timestep": step, "box": box, "columns": cols, "rows": rows,
                       "periodic": bool(flags) and flags[0] == "pp"})
    if not frames:
        raise FileError(f"{path}: no frames (an empty dump?)")
    return frames


def read_lammps_dump(path, step=-1, *, timestep=None, width=None, floor=None, walls=None,
                     theta=0.0, cohesion=0.0, gs=1.0, contact_tol=1e-9, periodic=None) -> Packing:
    """A Packing from one frame of a LAMMPS text dump.

    The dump is ``dump custom ... id x y radius``; ``diameter`` for radius, scaled ``xs ys``
    or unwrapped ``xu yu`` for x y also work. Disks in atom-id order (file order without an id
    column).

    Parameters
    ----------
    path : str or os.PathLike
    step : int, default -1
        The frame's index in the file (-1: the last).
    timestep : int, optional
        The frame with that TIMESTEP instead.
    width : float, optional
        The box width; default the file's box (xhi - xlo, or the first Lattice vector).
    floor : float, optional
        The floor's height in the file's coordinates; default the box's ylo (0 for text).
    walls : bool, default True
    theta, cohesion, gs : float
        The scene, as for ``granpack.deposit``.
    contact_tol : float, default 1e-9
        Passed to ``Packing.from_arrays``: a soft-contact DEM packing needs a larger one.

    Returns
    -------
    Packing
        Every disk's stop reason "external", supports unknown.

    Raises
    ------
    ValueError
        A damaged file (naming the file and the line), or a packing ``Packing.from_arrays``
        refuses (overlaps, disks outside the box).
    """
    frames = lammps_dump_frames(path)
    if timestep is not None:
        pick = [f for f in frames if f["timestep"] == timestep]
        if not pick:
            raise ValueError(f"timestep={timestep!r}: {path} has timesteps "
                             f"{[f['timestep'] for f in frames][:10]}")
        f = pick[-1]
    else:
        if isinstance(step, bool) or not isinstance(step, (int, np.integer)):
            raise ValueError(f"step must be an integer frame index, got {step!r}")
        if not -len(frames) <= step < len(frames):
            raise ValueError(f"step={step!r}: {path} has {len(frames)} frames")
        f = frames[step]
    cols, box, rows = f["columns"], f["box"], f["rows"]
    xy = []
    for axis in "xy":
        if axis in cols or f"{axis}u" in cols:
            xy.append(cols[axis] if axis in cols else cols[f"{axis}u"])
        elif f"{axis}s" in cols:
            xy.append(box[f"{axis}lo"] + cols[f"{axis}s"] * (box[f"{axis}hi"] - box[f"{axis}lo"]))
        else:
            raise FileError(f"{path}: the frame of timestep {f['timestep']} has no {axis} column "
                            f"({axis}, {axis}u or {axis}s); it has {', '.join(cols)}")
    if "radius" in cols:
        r = cols["radius"]
    elif "diameter" in cols:
        r = cols["diameter"] / 2
    else:
        raise FileError(f"{path}: the frame of timestep {f['timestep']} has no radius or diameter "
                        f"column; it has {', '.join(cols)}")
    bad = np.flatnonzero(~(r > 0))
    if bad.size:
        raise _fail(path, rows[bad[0]][0], f"the radius must be > 0, got {float(r[bad[0]])!r}")
    order = _unique_ids(path, rows, cols["id"]) if "id" in cols else np.arange(r.size)
    if "z" in cols:
        _planar(path, rows, cols["z"][order], order, max(1.0, float(np.abs(xy[0]).max(initial=0))))
    return _packing(path, xy[0][order], xy[1][order], r[order], box["xlo"], box["xhi"],
                    box["ylo"], width, floor, walls, theta, cohesion, gs, contact_tol,
                    "lammps dump", f["periodic"] if periodic is None else periodic)


# -- extended XYZ -----------------------------------------------------------------------------------
def xyz_frames(path) -> list[dict]:
    """Every frame of an extended XYZ file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    list of dict
        Each with its columns by Properties name, the lattice (3, 3) or None, the origin (3,)
        or zeros, and the line of each row.

    Raises
    ------
    ValueError
        A damaged file, naming the file and the line.
    """
    path, lines = _lines(path)
    frames, k = [], 0
    while k < len(lines):
        if not lines[k].strip():
            k += 1
            continue
        if not _INT.match(lines[k].strip()) or int(lines[k]) < 0:
            raise _fail(path, k + 1, f"expected the atom count of a frame, got {lines[k].strip()[:40]!r}")
        n = int(lines[k])
        if k + 1 >= len(lines):
            raise _fail(path, k + 2, "the comment line of the frame is missing")
        info = lines[k + 1]
        m = re.search(r"Properties=(\S+)", info)
        spec = (m.group(1) if m else "species:S:1:pos:R:3").split(":")
        if len(spec) % 3 or not all(_INT.match(w) for w in spec[2::3]) or \
                any(t not in ("I", "R", "S", "L") for t in spec[1::3]):
            raise _fail(path, k + 2, f"Properties={m.group(1) if m else ''!r} is not name:type:count triples")
        lattice = origin = None
        m = re.search(r'Lattice="([^"]+)"', info)
        if m:
            try:
                lattice = np.array(m.group(1).split(), float).reshape(3, 3)
            except ValueError:
                raise _fail(path, k + 2, f"Lattice={m.group(1)!r} is not nine numbers") from None
        m = re.search(r'pbc="([^"]+)"', info)
        periodic = bool(m) and m.group(1).split()[:1] == ["T"]
        m = re.search(r'Origin="([^"]+)"', info)
        try:
            origin = np.array(m.group(1).split(), float).reshape(3) if m else np.zeros(3)
        except ValueError:
            raise _fail(path, k + 2, f"Origin={m.group(1)!r} is not three numbers") from None
        k += 2
        if k + n > len(lines):
            raise _fail(path, len(lines), f"the frame says {n} atoms, the file ends after {len(lines) - k}")
        rows = [(k + q + 1, lines[k + q].split()) for q in range(n)]
        k += n
        width = sum(int(w) for w in spec[2::3])
        for ln, tok in rows:
            if len(tok) != width:
                raise _fail(path, ln, f"{len(tok)} values, Properties give {width}")
        cols, c = {}, 0
        for name, kind, w in zip(spec[::3], spec[1::3], spec[2::3]):
            w = int(w)
            sub = [(ln, tok[c:c + w]) for ln, tok in rows]
            if kind == "R":
                a = _table(path, sub, (w,), name)
            elif kind == "I":
                a = np.column_stack([_ints(path, sub, q, f"{name}") for q in range(w)]) if n else np.zeros((0, w), np.int64)
            else:
                a = np.array([t for _, t in sub], dtype=str).reshape(n, w)
            cols[name] = a[:, 0] if w == 1 else a
            c += w
        frames.append({"columns": cols, "lattice": lattice, "origin": origin, "rows": rows,
                       "periodic": periodic})
    if not frames:
        raise FileError(f"{path}: no frames (an empty file?)")
    return frames


def read_xyz(path, frame=-1, *, width=None, floor=None, walls=None, theta=0.0, cohesion=0.0,
             gs=1.0, contact_tol=1e-9, periodic=None) -> Packing:
    """A Packing from one frame of an extended XYZ file with ``pos`` and a ``radius`` column.

    x, y are measured from the ``Origin``; the width is the first ``Lattice`` vector's length
    (or ``width``, needed when the file has no Lattice).

    Parameters
    ----------
    path : str or os.PathLike
    frame : int, default -1
        The frame's index (-1: the last).
    width : float, optional
        The box width; default the file's box (xhi - xlo, or the first Lattice vector).
    floor : float, optional
        The floor's height in the file's coordinates; default the box's ylo (0 for text).
    walls : bool, default True
    theta, cohesion, gs : float
        The scene, as for ``granpack.deposit``.
    contact_tol : float, default 1e-9
        Passed to ``Packing.from_arrays``: a soft-contact DEM packing needs a larger one.

    Returns
    -------
    Packing
        Every disk's stop reason "external", supports unknown.

    Raises
    ------
    ValueError
        A damaged file (naming the file and the line), or a packing ``Packing.from_arrays``
        refuses (overlaps, disks outside the box).

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export, io
    >>> p = granpack.pack(200, "G", r_max=0.04, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = export.xyz(p, os.path.join(tmp.name, "p.xyz"))
    >>> io.read_xyz(path).n
    200
    >>> tmp.cleanup()
    """
    frames = xyz_frames(path)
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or \
            not -len(frames) <= frame < len(frames):
        raise ValueError(f"frame must be an index into the {len(frames)} frames of {path}, got {frame!r}")
    f = frames[frame]
    cols, rows = f["columns"], f["rows"]
    if "pos" not in cols or np.ndim(cols["pos"]) != 2 or cols["pos"].shape[1] not in (2, 3):
        raise FileError(f"{path}: no pos:R:3 (or pos:R:2) column in Properties")
    radius = cols.get("radius", cols.get("radii"))
    if radius is None or np.ndim(radius) != 1:
        raise FileError(f"{path}: no radius:R:1 column in Properties (granpack needs each disk's radius)")
    pos = cols["pos"]
    if pos.shape[1] == 3:
        _planar(path, rows, pos[:, 2], None,
                max(1.0, float(np.abs(pos[:, :2]).max(initial=0))))
    if f["lattice"] is None and width is None:
        raise ValueError(f"width: {path} has no Lattice, so the box width must be given")
    xlo, ylo = float(f["origin"][0]), float(f["origin"][1])
    xhi = xlo + (float(np.linalg.norm(f["lattice"][0])) if f["lattice"] is not None else 0.0)
    return _packing(path, pos[:, 0], pos[:, 1], radius, xlo, xhi, ylo, width, floor, walls,
                    theta, cohesion, gs, contact_tol, "xyz",
                    f["periodic"] if periodic is None else periodic)


# -- plain text -----------------------------------------------------------------------------------
def text_rows(path) -> np.ndarray:
    """The numbers of an ``x y r`` or ``x y z r`` file, ``#`` comments and blank lines skipped.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    (N, 3) or (N, 4) ndarray of float

    Raises
    ------
    ValueError
        A damaged file, naming the file and the line.
    """
    return _text(path)[1]


def _text(path):
    path, lines = _lines(path)
    rows = [(k + 1, ln.split("#", 1)[0].split()) for k, ln in enumerate(lines)]
    rows = [(k, tok) for k, tok in rows if tok]
    return path, _table(path, rows, (4, 3), "a disk"), rows


def read_text(path, *, width, floor=0.0, walls=None, theta=0.0, cohesion=0.0, gs=1.0,
              contact_tol=1e-9, periodic=None) -> Packing:
    """A Packing from ``x y r`` or ``x y z r`` lines (YADE's ``ymport.text``, LIGGGHTS,
    MercuryDPM).

    The file has no box: ``width`` is needed, the left wall is at x = 0 and the floor at
    y = ``floor``.

    Parameters
    ----------
    path : str or os.PathLike
    width : float
    floor : float, default 0.0
    walls : bool, default True
    theta, cohesion, gs : float
        The scene, as for ``granpack.deposit``.
    contact_tol : float, default 1e-9
        Passed to ``Packing.from_arrays``.

    Returns
    -------
    Packing
        Every disk's stop reason "external", supports unknown.

    Raises
    ------
    ValueError
        A damaged file (naming the file and the line), or a packing ``Packing.from_arrays``
        refuses (overlaps, disks outside the box).

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export, io
    >>> p = granpack.pack(200, "G", r_max=0.04, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> path = export.text(p, os.path.join(tmp.name, "p.txt"))
    >>> io.read_text(path, width=1.0).n
    200
    >>> tmp.cleanup()
    """
    path, a, rows = _text(path)
    if a.shape[1] == 4:
        _planar(path, rows, a[:, 2], None, max(1.0, float(np.abs(a[:, :2]).max(initial=0))))
    bad = np.flatnonzero(~(a[:, -1] > 0))
    if bad.size:
        raise _fail(path, rows[bad[0]][0], f"the radius must be > 0, got {float(a[bad[0], -1])!r}")
    return _packing(path, a[:, 0], a[:, 1], a[:, -1], 0.0, None, 0.0, width, floor, walls,
                    theta, cohesion, gs, contact_tol, "text", bool(periodic))


def _packing(path, x, y, r, xlo, xhi, ylo, width, floor, walls, theta, cohesion, gs,
             contact_tol, fmt, periodic=False) -> Packing:
    if width is None:
        width = xhi - xlo
    y0 = ylo if floor is None else floor
    try:
        y0 = float(y0)
    except (TypeError, ValueError):
        raise ValueError(f"floor must be a number, got {floor!r}") from None
    centers = np.column_stack([np.asarray(x, float) - xlo, np.asarray(y, float) - y0])
    if periodic and centers.size:  # a periodic code keeps atoms near the box, not in it
        try:
            w = float(width)
        except (TypeError, ValueError):
            w = math.nan
        if w > 0 and math.isfinite(w):
            centers[:, 0] = np.mod(centers[:, 0], w)
            centers[centers[:, 0] >= w, 0] = 0.0
    try:
        return Packing.from_arrays(centers, np.asarray(r, float), width=width, walls=walls,
                                   theta=theta, cohesion=cohesion, gs=gs, contact_tol=contact_tol,
                                   source=f"{fmt}: {path}", periodic=bool(periodic))
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
