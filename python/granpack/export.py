"""Packings out to the codes people run next: a LAMMPS data file, VTK for ParaView, plain text for
YADE / LIGGGHTS / MercuryDPM, extended XYZ for OVITO. Every writer takes a Packing and a path and
writes the file complete or not at all; where the format allows, a reader gives the arrays back.

- ``lammps(p, path, types="size")``: a 2-D ``atom_style sphere`` data file (``id type diameter
  density x y z``, z = 0). Box: [0, width] with walls, else the drop range widened to hold every
  disk; y from the floor (0) to the packed height. ``types``: "size" (one atom type per distinct
  diameter), "stop" (one per stop reason), an int k (k size classes of equal width in diameter)
  or a list of diameter edges. The density column makes each atom's mass granpack's
  Gs pi r^2 per unit thickness (``mass="disk"``; LAMMPS computes 4/3 pi r^3 density even in
  2-D) or a sphere's (``mass="sphere"``: density = Gs). Read it with ``dimension 2``, ``atom_style sphere``,
  ``boundary f f p``, ``read_data FILE``.
- ``vtk(p, path, frame=None, forces=None, pairs=None)``: a VTK XML UnstructuredGrid (.vtu, via
  meshio, which writes no PolyData; ParaView shows both alike) with the disks as vertices
  (point data: radius, stop code, supports, disk id) and the contacts as lines; each floor/wall
  contact ends on an extra point at the contact point (``is_disk`` = 0), and in a periodic box
  each contact across the seam on an extra point at the image of its far disk. Line data: N, V, M_i,
  M_j of a FrameResult (``frame=``), or any per-contact arrays (``forces=``: a mapping or an
  object whose attributes are arrays, with the contact pairs in ``i``/``j`` or given as
  ``pairs=(i, j)``); without either, the packing's contacts and their kind.
- ``text(p, path)``: ``x y z r``, one disk per line, ``#`` comments first -- YADE's
  ``ymport.text``, LIGGGHTS and MercuryDPM read this (z = 0).
- ``xyz(p, path)``: extended XYZ (OVITO, ASE): id, species (the atom type), pos, radius, stop.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np

from . import _validate
from ._extras import need
from .packing import STOP_REASONS, Packing, _jsonable, atomic_path

FORMATS = {"lammps": ".data", "vtk": ".vtu", "xyz": ".xyz", "yade": ".txt"}


def _check_packing(p) -> Packing:
    """A Packing whose disks do not overlap beyond what it allows (1e-9 of the radii, or the
    ``contact_tol`` it was read with): two disks at one point are never written."""
    if not isinstance(p, Packing):
        raise ValueError(f"packing must be a granpack.Packing, got {type(p).__name__}")
    if p.n:
        from .contacts import find, refuse_overlaps

        refuse_overlaps(p, find(p), p.contact_tol, "export: packing")
    return p


MAX_TYPES = 10**6  # size classes at most (more than any packing has disks to fill)
AUTO_TYPES = 10  # types="auto": one per diameter up to this many diameters, else this many classes


def box(p: Packing, headroom: float = 0.0) -> tuple:
    """The box written to files.

    Parameters
    ----------
    p : Packing
    headroom : float, default 0
        Room above the packed height.

    Returns
    -------
    (xlo, xhi, ylo, yhi) : tuple of float
        The walls, or the drop range widened to hold every disk; the floor to the packed height.

    Raises
    ------
    ValueError
        A drop window that is not a finite pair, or a box that overflows a double (the writers
        would write nan or inf bounds, which LAMMPS and OVITO do not read as a box).
    """
    if p.walls or p.periodic:  # periodic: the period exactly, for boundary p f p
        xlo, xhi = 0.0, p.width
    else:
        dw = p.params.get("drop_window")
        try:
            xlo, xhi = (0.0, p.width) if dw is None else (float(v) for v in dw)
        except (TypeError, ValueError):
            raise ValueError(f"box: the packing's drop_window must be a pair (lo, hi), got "
                             f"{dw!r}") from None
        if not (math.isfinite(xlo) and math.isfinite(xhi)):
            raise ValueError(f"box: the packing's drop_window must be finite, got {dw!r}")
        if p.n:
            xlo = min(xlo, float((p.centers[:, 0] - p.radii).min()))
            xhi = max(xhi, float((p.centers[:, 0] + p.radii).max()))
    yhi = max(p.height + headroom, 1e-12 * (xhi - xlo))
    # the extents too: XYZ writes xhi - xlo, which overflows where the bounds do not
    if not all(math.isfinite(v) for v in (xlo, xhi, yhi, xhi - xlo)):
        raise ValueError(f"box: x in [{xlo!r}, {xhi!r}], y in [0, {yhi!r}] (packed height "
                         f"{p.height!r} + headroom {headroom!r}) is not finite in doubles: "
                         "rescale the lengths")
    return xlo, xhi, 0.0, yhi


def atom_types(p: Packing, types="auto"):
    """Atom types by a rule (see the module docstring).

    Parameters
    ----------
    p : Packing
    types : "auto", "size", "stop", int or sequence of float, default "auto"
        "auto": one type per distinct diameter when there are at most AUTO_TYPES (a discrete
        gradation), else AUTO_TYPES size classes (a continuous one, which would otherwise give
        one type per disk); "size": one type per distinct diameter; "stop": one per stop
        reason; k size classes of equal width in diameter; or a list of diameter edges.

    Returns
    -------
    types : (N,) ndarray of int
        The type of each disk, 1-based.
    labels : list of str
        One label per type.

    Raises
    ------
    ValueError
        A bad rule.
    """
    d = 2 * p.radii
    if isinstance(types, str) and types == "auto":
        types = "size" if np.unique(d).size <= AUTO_TYPES else AUTO_TYPES
    if isinstance(types, str) and types == "size":
        values, t = np.unique(d, return_inverse=True)
        return t.astype(np.int64) + 1, [f"d={float(v)!r}" for v in values]
    if isinstance(types, str) and types == "stop":
        return p.stop_code.astype(np.int64) + 1, list(STOP_REASONS)
    if isinstance(types, (int, np.integer)) and not isinstance(types, bool):
        if not 1 <= types <= MAX_TYPES:
            raise ValueError(f"types must be between 1 and {MAX_TYPES} size classes, got {types!r}")
        lo, hi = (float(d.min()), float(d.max())) if p.n else (0.0, 1.0)
        edges = np.linspace(lo, hi, int(types) + 1)
    elif isinstance(types, (list, tuple, np.ndarray)) and not isinstance(types, str):
        try:
            edges = np.asarray(types, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"types as diameter edges must be numbers, got {types!r}") from None
        if edges.size > MAX_TYPES + 1:
            raise ValueError(f"types: at most {MAX_TYPES} size classes, got {edges.size - 1}")
        if edges.ndim != 1 or edges.size < 2 or not np.all(np.diff(edges) > 0) or not np.all(np.isfinite(edges)):
            raise ValueError(f"types as diameter edges must be an increasing list of >= 2 finite "
                             f"numbers, got {types!r}")
        if p.n and (d.min() < edges[0] or d.max() > edges[-1]):
            raise ValueError(f"types: diameter edges [{edges[0]!r}, {edges[-1]!r}] do not hold "
                             f"every disk (diameters {float(d.min())!r} to {float(d.max())!r})")
    else:
        raise ValueError(f"types must be 'auto', 'size', 'stop', a number of size classes or a "
                         f"list of diameter edges, got {types!r}")
    t = np.clip(np.searchsorted(edges, d, side="right"), 1, edges.size - 1)
    return t.astype(np.int64), [f"d in [{a:.6g}, {b:.6g}]" for a, b in zip(edges[:-1], edges[1:])]


def _header(p: Packing) -> str:
    from . import __version__

    return f"granpack {__version__} packing of {p.n} disks; params = {json.dumps(_jsonable(p.params))}"


# -- LAMMPS ------------------------------------------------------------------------------------
def lammps(p: Packing, path, *, types="auto", mass="disk", headroom=None) -> Path:
    """Write a 2-D LAMMPS data file, ``atom_style sphere`` (see the module docstring).

    LAMMPS sets each atom's mass to 4/3 pi r^3 density, in 2-D too.

    Parameters
    ----------
    p : Packing
    path : str or os.PathLike
    types : "auto", "size", "stop", int or sequence of float, default "auto"
        The atom types (``atom_types``).
    mass : {"disk", "sphere"}, default "disk"
        "disk" writes density = 3 Gs / (4 r), so that the mass is granpack's Gs pi r^2 per
        unit thickness; "sphere" writes density = Gs (the mass of a sphere of that radius).
    headroom : float, optional
        Room above the packing in the box (length units, >= 0); default the packed height (a
        box twice as tall as the packing): under fixed boundaries LAMMPS deletes an atom that
        leaves the box, and disks rise a little as a packing relaxes.

    Returns
    -------
    pathlib.Path
        The file written (complete or not at all).

    Raises
    ------
    ValueError
        An empty packing, overlapping disks, bad options, or a box that is not finite (``box``).

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export
    >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> d = tmp.name
    >>> path = export.lammps(p, os.path.join(d, "p.data"))
    >>> export.read_lammps(path)["positions"].shape
    (200, 3)
    >>> tmp.cleanup()
    """
    p = _check_packing(p)
    if p.n == 0:  # as documented: a box of no atoms is nothing LAMMPS can run
        raise ValueError("packing has no disks: there is nothing to write to LAMMPS")
    t, labels = atom_types(p, types)
    if mass == "disk":
        with np.errstate(over="ignore"):
            rho = 0.75 * p.gs / p.radii
        k = int(np.argmax(~np.isfinite(rho)))
        if not np.isfinite(rho[k]):
            raise ValueError(f"mass='disk': the density 3 Gs / (4 r) of disk {k} (r = "
                             f"{float(p.radii[k])!r}, Gs = {p.gs!r}) overflows a double; "
                             "rescale the lengths or use mass='sphere'")
        rho = rho.tolist()
    elif mass == "sphere":
        rho = [p.gs] * p.n
    else:
        raise ValueError(f"mass must be 'disk' or 'sphere', got {mass!r}")
    headroom = p.height if headroom is None else _validate.real("headroom", headroom, lo=0)
    xlo, xhi, ylo, yhi = box(p, headroom)
    half = float(p.radii.max())
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        fh.write(f"# {_header(p)}\n\n{p.n} atoms\n{len(labels)} atom types\n\n"
                 f"{xlo!r} {xhi!r} xlo xhi\n{ylo!r} {yhi!r} ylo yhi\n{-half!r} {half!r} zlo zhi\n\n")
        fh.write("# atom types: " + "; ".join(f"{k + 1} {s}" for k, s in enumerate(labels)) + "\n\n")
        fh.write("Atoms # sphere\n\n")
        rows = zip(range(1, p.n + 1), t.tolist(), (2 * p.radii).tolist(), rho,
                   p.centers[:, 0].tolist(), p.centers[:, 1].tolist())
        fh.writelines(f"{k} {ty} {dd!r} {rh!r} {x!r} {y!r} 0.0\n" for k, ty, dd, rh, x, y in rows)
    return path


def lammps_input(p: Packing, path, *, G, nu, restitution=0.5, data=None, dump=None,
                 types="auto", mass="disk", headroom=None, viscous=0.1, rest_speed=1e-4,
                 max_steps=2_000_000, step_fraction=0.05) -> Path:
    """Write a LAMMPS input script that relaxes the packing to rest, and its data file beside it.

    ``lmp -in PATH``, run in the script's directory, then needs no edits: 2-D ``atom_style
    sphere``, ``pair_style granular`` with Hertz contacts from G and nu (E = 2 G (1 + nu)),
    Mindlin tangential stiffness and friction mu = tan(theta), Tsuji damping with the given
    restitution; the floor (and the walls) as ``fix wall/gran`` with the same model; gravity
    g = 1 along -y (with ``mass="disk"`` each disk weighs Gs pi r^2, as in granpack);
    ``fix nve/sphere disc``, ``fix enforce2d``; a periodic packing runs with ``boundary p fm
    p`` (x periodic with the packing's width); a light global damping (``fix viscous``), which
    acts only on moving disks and so leaves the state at rest as it is, but without which a
    disk rolling along the floor (rolling meets no resistance) would never stop. The box grows upward (``boundary f fm p``; on
    an open floor x grows too, ``mm``) and a lost atom is an error. The run stops when every
    disk's speed |v| + r |omega| stays below ``rest_speed`` sqrt(g r_min) (``fix halt``, checked
    every 1000 steps), or after ``max_steps``, then writes the disks (``id x y radius``, sorted
    by id) to ``dump``, which ``granpack.io.read_lammps_dump`` reads back, and prints whether
    they came to rest.

    Cohesion has no counterpart in this contact model: a packing with cohesion > 0 is written
    without it, with a warning. Soft contacts overlap, the more the softer G is (measured on a
    settled 100-disk packing 0.6 high, Gs = 1: 0.4 % of r at G = 1e6): read the result with a
    ``contact_tol`` above the largest overlap (``granpack.io.read_lammps_dump(path,
    width=p.width, contact_tol=0.02)``; a refusal names the largest).

    Parameters
    ----------
    p : Packing
        With walls or on an open floor.
    path : str or os.PathLike
        The input script (e.g. "relax.in").
    G, nu : float
        Shear modulus (> 0, force per area in the packing's units, Gs = weight per volume) and
        Poisson's ratio (in (-1, 0.5]).
    restitution : float, default 0.5
        Coefficient of restitution of the Tsuji damping, in (0, 1].
    data, dump : str or os.PathLike, optional
        The data file written (default ``path`` with suffix .data) and the dump the run writes
        (default suffix .dump). Names relative to the script's directory are written as such.
    types, mass, headroom
        As for ``lammps``.
    viscous : float, default 0.1
        The damping rate of ``fix viscous`` (gamma = viscous m sqrt(g / r) for the disk of mean
        mass m and mean radius r); 0 leaves it out.
    rest_speed : float, default 1e-4
        At rest: every disk slower than this times sqrt(g r_min).
    max_steps : int, default 2000000
    step_fraction : float, default 0.05
        The time step over the Rayleigh time pi r sqrt(rho / G) / (0.1631 nu + 0.8766) of the
        lightest-per-size disk (the smallest, with ``mass="disk"``).

    Returns
    -------
    pathlib.Path
        The script (the data file is written first; the pair complete or not at all: a failure
        leaves neither).

    Raises
    ------
    ValueError
        Bad options; ``path``, ``data`` or ``dump`` a directory, or two of them the same file;
        a number of the script that is not a finite double (E = 2 G (1 + nu) overflowing for a
        huge G, say); or a packing ``lammps`` refuses.

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export
    >>> p = granpack.pack(50, "M", r_max=0.05, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> script = export.lammps_input(p, os.path.join(tmp.name, "relax.in"), G=1e6, nu=0.3)
    >>> sorted(f.name for f in script.parent.iterdir())
    ['relax.data', 'relax.in']
    >>> tmp.cleanup()
    """
    import warnings

    p = _check_packing(p)
    G = _validate.real("G", G, lo=0, lo_open=True)
    nu = _validate.real("nu", nu, lo=-1, hi=0.5, lo_open=True)
    restitution = _validate.real("restitution", restitution, lo=0, hi=1, lo_open=True)
    rest_speed = _validate.real("rest_speed", rest_speed, lo=0, lo_open=True)
    viscous = _validate.real("viscous", viscous, lo=0)
    step_fraction = _validate.real("step_fraction", step_fraction, lo=0, hi=1, lo_open=True)
    max_steps = _validate.integer("max_steps", max_steps, lo=1)
    if mass not in ("disk", "sphere"):
        raise ValueError(f"mass must be 'disk' or 'sphere', got {mass!r}")
    if not p.n:
        raise ValueError("packing has no disks: there is nothing to relax")
    path = Path(path)
    data = path.with_suffix(".data") if data is None else Path(data)
    dump = path.with_suffix(".dump") if dump is None else Path(dump)
    # every output path checked before anything is written: a refusal leaves no file behind
    outs = (("path", path), ("data", data), ("dump", dump))
    for k, (name, f) in enumerate(outs):
        if f.is_dir():
            raise ValueError(f"{name} {str(f)!r} is a directory, not a file name")
        for other, g in outs[:k]:  # the dump written over the data it was read from, say
            if f.resolve() == g.resolve():
                raise ValueError(f"{name} must differ from {other}, got {str(f)!r} for both")
    if p.cohesion > 0:
        warnings.warn(f"lammps_input: cohesion {p.cohesion!r} is not modelled (Hertz-Mindlin "
                      "with Coulomb friction has no cohesive tangential limit): written without "
                      "it", UserWarning, stacklevel=2)
    r_min, r_max = float(p.radii.min()), float(p.radii.max())
    rho = 0.75 * p.gs / r_min if mass == "disk" else p.gs
    dt = step_fraction * math.pi * r_min * math.sqrt(rho / G) / (0.1631 * nu + 0.8766)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"the time step {dt!r} from G = {G!r}, Gs = {p.gs!r} and r_min = "
                         f"{r_min!r} is not a positive double: rescale the units")
    E = 2 * G * (1 + nu)  # finite G can still overflow here (G = 1e308)
    if not math.isfinite(E):
        raise ValueError(f"G = {G!r} with nu = {nu!r} gives Young's modulus E = 2 G (1 + nu) = "
                         f"{E!r}, which overflows a double: rescale the units")
    mu = math.tan(p.theta)
    model = (f"hertz/material {E!r} {restitution!r} {nu!r} tangential mindlin "
             f"NULL 1.0 {mu!r} damping tsuji")
    speed = rest_speed * math.sqrt(r_min)
    with np.errstate(over="ignore"):
        m = p.gs * math.pi * p.radii**2 if mass == "disk" else p.gs * 4 / 3 * math.pi * p.radii**3
        gamma = viscous * float(m.mean()) / math.sqrt(float(p.radii.mean()))
    # every number of the script finite: LAMMPS would stop on an inf or nan, or run with it
    written = {f"the friction tan(theta) (theta = {p.theta!r})": mu,
               f"the neighbour skin r_max / 2 (r_max = {r_max!r})": 0.5 * r_max,
               f"the rest speed (rest_speed = {rest_speed!r})": speed}
    if viscous > 0:  # else no fix viscous is written
        written[f"the damping rate gamma (viscous = {viscous!r}, Gs = {p.gs!r})"] = gamma
    for what, v in written.items():
        if not math.isfinite(v):
            raise ValueError(f"{what} is {v!r}, not a finite double: rescale the units")

    def rel(f: Path) -> str:  # relative to the script's directory where it lies below it
        try:
            return str(f.resolve().relative_to(path.resolve().parent))
        except ValueError:
            return str(f.resolve())

    for f in (rel(data), rel(dump)):
        if any(ch.isspace() for ch in f) or '"' in f:
            raise ValueError(f"file names in a LAMMPS script cannot hold spaces or quotes, got {f!r}")
    x = "p" if p.periodic else "f" if p.walls else "mm"
    walls = (f"fix walls all wall/gran granular {model} xplane 0.0 {p.width!r}\n"
             if p.walls else "")
    script = (
        f"# {_header(p)}\n"
        f"# written by granpack.export.lammps_input: relax the packing to rest under gravity\n"
        f"# G = {G!r}, nu = {nu!r}, e = {restitution!r}, mu = tan(theta = {p.theta!r}), "
        f"viscous damping {viscous!r}"
        + (f"; cohesion {p.cohesion!r} not modelled" if p.cohesion > 0 else "") + "\n"
        "units lj\ndimension 2\natom_style sphere\n"
        f"boundary {x} fm p\n"
        "comm_modify vel yes\n"
        f"read_data {rel(data)}\n"
        "pair_style granular\n"
        f"pair_coeff * * {model}\n"
        f"neighbor {0.5 * r_max!r} bin\nneigh_modify delay 0\n"
        "fix move all nve/sphere disc\n"
        "fix gravity all gravity 1.0 vector 0 -1 0\n"
        f"fix floor all wall/gran granular {model} yplane 0.0 NULL\n"
        f"{walls}"
        + (f"fix damping all viscous {gamma!r}\n" if gamma > 0 else "") +
        "fix plane all enforce2d\n"
        f"timestep {dt!r}\n"
        "compute spin all property/atom radius omegaz\n"
        "variable speed atom sqrt(vx*vx+vy*vy)+c_spin[1]*abs(c_spin[2])\n"
        "compute vmax all reduce max v_speed\n"
        "variable vmax equal c_vmax\n"
        "thermo_style custom step atoms ke c_vmax\n"
        "thermo_modify lost error\n"
        "thermo 10000\n"
        f"fix rest all halt 1000 v_vmax < {speed!r} error continue\n"
        f"run {max_steps}\n"
        f"write_dump all custom {rel(dump)} id x y radius modify sort id format float %.17g\n"
        f'if "${{vmax}} < {speed!r}" then "print \'granpack: at rest after $(step) steps\'" '
        f'else "print \'granpack: NOT at rest after $(step) steps (largest speed ${{vmax}})\'"\n')
    # the pair complete or not at all: the script waits in its temporary until the data file
    # is written, and a script that then fails to land takes the data file with it
    wrote_data = False
    try:
        with atomic_path(path) as tmp:
            with open(tmp, "w") as fh:
                fh.write(script)
            lammps(p, data, types=types, mass=mass, headroom=headroom)
            wrote_data = True
    except BaseException:
        if wrote_data:
            data.unlink(missing_ok=True)
        raise
    return path


def read_lammps(path) -> dict:
    """Read a data file written by ``lammps`` (or any ``atom_style sphere`` file).

    ``granpack.io.read_lammps_data`` gives a Packing instead.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict
        ``ids``, ``types``, ``diameter``, ``density``, ``positions`` (N, 3), ``image``, ``box``
        {xlo .. zhi}, ``n_types`` (granpack.io's ``lammps_data_arrays``).

    Raises
    ------
    ValueError
        A damaged file, naming the file and the line.
    """
    from .io import lammps_data_arrays

    return lammps_data_arrays(path)


# -- plain text (YADE / LIGGGHTS / MercuryDPM) and extended XYZ (OVITO) -------------------------
def text(p: Packing, path) -> Path:
    """Write ``x y z r`` per disk (z = 0), after ``#`` comment lines (YADE's ``ymport.text``,
    LIGGGHTS, MercuryDPM).

    Parameters
    ----------
    p : Packing
    path : str or os.PathLike

    Returns
    -------
    pathlib.Path
        The file written (complete or not at all); an empty packing gives the comment lines
        alone, which ``read_text`` reads back as no disks.

    Raises
    ------
    ValueError
        Overlapping disks.

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export
    >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> d = tmp.name
    >>> path = export.text(p, os.path.join(d, "p.txt"))
    >>> export.read_text(path).shape
    (200, 4)
    >>> tmp.cleanup()
    """
    p = _check_packing(p)
    path = Path(path)
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        fh.write(f"# {_header(p)}\n# x y z r\n")
        fh.writelines(f"{x!r} {y!r} 0.0 {r!r}\n" for x, y, r in
                      zip(p.centers[:, 0].tolist(), p.centers[:, 1].tolist(), p.radii.tolist()))
    return path


def read_text(path) -> np.ndarray:
    """Read a file written by ``text``.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    (N, 4) ndarray of float
        x, y, z, r (granpack.io's ``text_rows``).
    """
    from .io import text_rows

    return text_rows(path)


def xyz(p: Packing, path, *, types="auto") -> Path:
    """Write extended XYZ (OVITO, ASE).

    A count line, a comment line with ``Lattice`` (the box) and ``Properties``, then
    ``id species x y z radius stop`` per disk; species ``T1, T2, ...`` are the LAMMPS types.

    Parameters
    ----------
    p : Packing
    path : str or os.PathLike
    types : "auto", "size", "stop", int or sequence of float, default "auto"
        As for ``lammps``.

    Returns
    -------
    pathlib.Path
        The file written (complete or not at all); an empty packing gives a frame of no atoms.

    Raises
    ------
    ValueError
        Overlapping disks, bad types, or a box that is not finite (``box``).
    """
    p = _check_packing(p)
    t, _ = atom_types(p, types)
    xlo, xhi, ylo, yhi = box(p)
    path = Path(path)
    props = "Properties=id:I:1:species:S:1:pos:R:3:radius:R:1:stop:S:1"
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        fh.write(f'{p.n}\nLattice="{xhi - xlo!r} 0.0 0.0 0.0 {yhi - ylo!r} 0.0 0.0 0.0 1.0" '
                 f'Origin="{xlo!r} {ylo!r} -0.5" {props} pbc="{"T" if p.periodic else "F"} F F" '
                 f'comment="{_header(p).replace(chr(34), chr(39))}"\n')
        rows = zip(range(1, p.n + 1), t.tolist(), p.centers[:, 0].tolist(),
                   p.centers[:, 1].tolist(), p.radii.tolist(), p.stop.tolist())
        fh.writelines(f"{k} T{ty} {x!r} {y!r} 0.0 {r!r} {s}\n" for k, ty, x, y, r, s in rows)
    return path


def read_xyz(path) -> dict:
    """Read the first frame of an extended XYZ file.

    ``granpack.io.read_xyz`` gives a Packing instead.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict
        The columns by their Properties names, and the Lattice (granpack.io's ``xyz_frames``).
    """
    from .io import xyz_frames

    f = xyz_frames(path)[0]
    return dict(f["columns"], lattice=f["lattice"])


# -- VTK (ParaView) ------------------------------------------------------------------------------
def _contact_arrays(forces, pairs, n: int):
    """(who, i, j, {name: per-contact array}) from a FrameResult-like object or a mapping of
    a packing of n disks; who names the argument that gave the pairs."""
    import dataclasses
    from collections.abc import Mapping

    if isinstance(forces, Mapping):
        items = dict(forces)
    elif dataclasses.is_dataclass(forces):
        items = {f.name: getattr(forces, f.name) for f in dataclasses.fields(forces)}
    elif hasattr(forces, "__dict__"):
        items = {k: v for k, v in vars(forces).items() if not k.startswith("_")}
    else:
        raise ValueError(f"forces must be a mapping of per-contact arrays or an object with "
                         f"array attributes (a StabilityResult), got {type(forces).__name__}")
    if pairs is not None:
        who = "pairs"
        try:
            i, j = (pairs if not hasattr(pairs, "i") else (pairs.i, pairs.j))
        except (TypeError, ValueError, AttributeError):
            raise ValueError(f"pairs must be (i, j), got {type(pairs).__name__}") from None
    elif "i" in items and "j" in items:
        who = "forces"
        i, j = items["i"], items["j"]
    else:
        raise ValueError("forces: give the contact pairs, as arrays 'i' and 'j' in it or as pairs=(i, j)")
    i, j = _ids(who, "i", i, 0, n - 1), _ids(who, "j", j, -3, n - 1)
    if i.shape != j.shape:
        raise ValueError(f"{who}: contact pairs i and j differ in length: {i.size} and {j.size}")
    data = {}
    for name, v in items.items():
        if name in ("i", "j") or isinstance(v, (str, bytes)):
            continue
        a = np.asarray(v) if isinstance(v, (np.ndarray, list, tuple)) else None
        if a is not None and a.ndim in (1, 2) and a.shape[0] == i.size and a.dtype.kind in "fiub":
            # meshio writes the name into an XML attribute unescaped: only names safe there
            if not isinstance(name, str) or not _ARRAY_NAME.match(name) or name in _LINE_NAMES:
                raise ValueError(f"forces: the array name {name!r} must be letters, digits and "
                                 f"_ . + - only, and not {' or '.join(map(repr, _LINE_NAMES))} "
                                 "(line data vtk writes itself)")
            data[name] = a.astype(np.float64)
        elif isinstance(forces, Mapping) and a is not None:  # an array the user named: must fit
            raise ValueError(f"forces[{name!r}] must be a numeric array with one row per contact "
                             f"pair ({i.size}), got shape {a.shape}, dtype {a.dtype}")
        # (scalars and strings, and an object's other attributes, e.g. a StabilityResult's
        # per-disk slack, are not per-contact data: left out)
    return who, i, j, data


_ARRAY_NAME = re.compile(r"[A-Za-z0-9_.+-]+\Z")  # nothing XML would need escaped
_LINE_NAMES = ("contact_j",)  # line data vtk writes itself


def _ids(who: str, name: str, value, lo: int, hi: int) -> np.ndarray:
    """Contact ids as int64 in [lo, hi], refusing what a cast would change (fractions, NaN,
    text) and checking the range before the cast, so that nothing wraps."""
    try:
        a = np.asarray(value).ravel()
    except (TypeError, ValueError):
        raise ValueError(f"{who}: contact ids {name} must be integers, got {value!r}") from None
    if not a.size:
        return a.astype(np.int64)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"{who}: contact ids {name} must be integers, got {name}[0] = "
                         f"{a[0].tolist()!r} (dtype {a.dtype})")
    if a.dtype.kind == "f":
        k = _validate.first_bad(~np.isfinite(a) | (a != np.round(a)))
        if k is not None:
            raise ValueError(f"{who}: contact ids {name} must be integers, got {name}[{k}] = "
                             f"{a[k].tolist()!r}")
    k = _validate.first_bad((a < lo) | (a > hi))
    if k is not None:
        raise ValueError(f"{who}: {name}[{k}] = {a[k].tolist()!r} is outside [{lo}, {hi}]"
                         + (" (a disk, or -1 floor, -2 left wall, -3 right wall)" if lo < 0 else
                            " (a disk of this packing)"))
    return a.astype(np.int64)


def _check_touching(p: Packing, who: str, noun: str, i, j, image) -> None:
    """Every pair a contact of ``p``: disks that touch (across the seam at ``image``), a disk
    on the floor, a disk at a wall of a walled box. A result of another packing of as many
    disks passes the id checks but fails this."""
    if not i.size:
        return
    jj = np.maximum(j, 0)
    x, y, r = p.centers[i, 0], p.centers[i, 1], p.radii[i]
    gap = np.select([j >= 0, j == -1, j == -2, j == -3],
                    [np.hypot(*(p.centers[jj] + image - p.centers[i]).T) - r - p.radii[jj],
                     y - r, x - r, p.width - x - r])
    scale = np.where(j >= 0, r + p.radii[jj], r)
    # the packing's own contact_tol where it allows overlaps (one read from a soft settle)
    far = (np.abs(gap) > max(1e-6, p.contact_tol) * scale) | ((j <= -2) & (not p.walls))
    k = _validate.first_bad(far)
    if k is not None:
        from .contacts import _PARTNER

        other = f"disk {int(j[k])}" if j[k] >= 0 else _PARTNER[int(j[k])]
        why = ("which this packing does not have" if j[k] <= -2 and not p.walls else
               f"which do not touch in this packing (gap {float(gap[k]):.3g})")
        raise ValueError(f"{who}: {noun} {k} joins disk {int(i[k])} and {other}, {why}: a "
                         "result of another packing?")


def vtk(p: Packing, path, *, frame=None, forces=None, pairs=None) -> Path:
    """Write a .vtu (VTK XML UnstructuredGrid) for ParaView, through meshio.

    The disks are vertices (point data: radius, stop code, supports, disk id) and the contacts
    are lines; each floor/wall contact ends on an extra point at the contact point (``is_disk``
    = 0), and a periodic contact across the seam on one at the far disk's image. See the
    module docstring.

    Parameters
    ----------
    p : Packing
    path : str or os.PathLike
    frame : FrameResult, optional
        Line data N, V, M_i, M_j, K, L_t of its members.
    forces : mapping or object with array attributes, optional
        Any per-contact arrays, with the pairs in ``i``/``j`` or in ``pairs``. The array names
        become XML attributes, which meshio does not escape: names other than letters, digits
        and ``_ . + -`` are refused rather than escaped (a ValueError naming the key).
    pairs : (i, j), optional
        The contact pairs of ``forces``: integer ids (i a disk; j a disk, or -1 floor, -2 left
        wall, -3 right wall), each pair a contact of this packing (as for ``frame``).

    Returns
    -------
    pathlib.Path
        The file written (complete or not at all).

    Raises
    ------
    ValueError
        An empty packing, both ``frame`` and ``forces``, arrays that do not match, an unsafe
        array name, or pairs that are not contacts of this packing (ids not integers or out of
        range, or disks that do not touch here: a result of another packing).
    ImportError
        Without meshio (``pip install 'granpack[export]'``).

    Examples
    --------
    >>> import os, tempfile
    >>> import granpack
    >>> from granpack import export
    >>> p = granpack.pack(200, "M", r_max=0.05, theta=0.4, seed=0)
    >>> tmp = tempfile.TemporaryDirectory()
    >>> d = tmp.name
    >>> res = granpack.frame.analyze(p, G=1e6, nu=0.3, P=0.01)
    >>> path = export.vtk(p, os.path.join(d, "p.vtu"), frame=res)
    >>> path.suffix
    '.vtu'
    >>> tmp.cleanup()
    """
    meshio = need("meshio")
    p = _check_packing(p)
    if p.n == 0:  # a .vtu of no points is not one meshio (or ParaView's reader) can read back
        raise ValueError("packing has no disks: there is nothing to write to VTK")
    if frame is not None and forces is not None:
        raise ValueError("give frame= or forces=, not both")
    if frame is not None:
        if not hasattr(frame, "i") or not hasattr(frame, "u"):
            raise ValueError(f"frame must be a FrameResult of this packing ({p.n} disks), got "
                             f"{type(frame).__name__}")
        u = np.asarray(frame.u)
        if u.shape[0] != p.n:
            raise ValueError(f"frame must be a FrameResult of this packing ({p.n} disks), got one "
                             f"of {u.shape[0]} disks")
        who = "frame"
        i, j = _ids(who, "i", frame.i, 0, p.n - 1), _ids(who, "j", frame.j, -3, p.n - 1)
        data = {k: np.asarray(getattr(frame, k), np.float64) for k in ("N", "V", "M_i", "M_j", "K", "L_t")}
    elif forces is not None:
        who, i, j, data = _contact_arrays(forces, pairs, p.n)
    else:
        c = p.contacts()
        who, i, j = None, c.i, c.j
        data = {"gap": c.gap}
    # periodic: a line to a disk across the seam ends on an extra point at the image of that
    # disk nearest the other end (is_disk = 0, disk_id = the disk), not across the whole box
    jj = np.maximum(j, 0)
    image = np.zeros((i.size, 2))
    if p.periodic and i.size:
        dx = p.centers[jj, 0] - p.centers[i, 0]
        image[:, 0] = np.where(j >= 0, -p.width * np.round(dx / p.width), 0.0)
    if who is not None:  # given pairs: each must be a contact of this packing
        _check_touching(p, who, "member" if who == "frame" else "contact", i, j, image)
    sup = np.flatnonzero(j < 0)
    normal = np.zeros((sup.size, 2))
    normal[j[sup] == -1] = (0.0, -1.0)
    normal[j[sup] == -2] = (-1.0, 0.0)
    normal[j[sup] == -3] = (1.0, 0.0)
    seam = np.flatnonzero((j >= 0) & (image[:, 0] != 0))
    extra = np.vstack([p.centers[i[sup]] + p.radii[i[sup], None] * normal,
                       p.centers[j[seam]] + image[seam]])
    pts2 = np.vstack([p.centers, extra])
    points = np.column_stack([pts2, np.zeros(len(pts2))])
    end = j.copy()
    end[sup] = p.n + np.arange(sup.size)
    end[seam] = p.n + sup.size + np.arange(seam.size)
    k_extra = sup.size + seam.size
    m = p.n + k_extra
    pad = lambda a, fill: np.concatenate([a, np.full(k_extra, fill, a.dtype)])  # noqa: E731
    point_data = {"radius": pad(p.radii, 0.0), "stop": pad(p.stop_code.astype(np.int64), -1),
                  "support_0": pad(p.supports[:, 0], -4), "support_1": pad(p.supports[:, 1], -4),
                  "disk_id": np.concatenate([np.arange(p.n), i[sup], j[seam]]).astype(np.int64),
                  "is_disk": np.r_[np.ones(p.n, np.int64), np.zeros(k_extra, np.int64)]}
    cells = [("vertex", np.arange(m, dtype=np.int64).reshape(-1, 1)),
             ("line", np.column_stack([i, end]).astype(np.int64))]
    cell_data = {"contact_j": [np.full(m, -5, np.int64), j]}
    for name, a in data.items():
        cell_data[name] = [np.full((m,) + a.shape[1:], np.nan), a]
    if i.size == 0:  # no contacts: meshio cannot write an empty block of lines
        cells = cells[:1]
        cell_data = {name: v[:1] for name, v in cell_data.items()}
    path = Path(path)
    if path.suffix != ".vtu":
        raise ValueError(f"path must end in .vtu (VTK XML UnstructuredGrid), got {str(path)!r}")
    mesh = meshio.Mesh(points, cells, point_data=point_data, cell_data=cell_data)
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return path


def write(p: Packing, path, to: str, **options) -> Path:
    """Write in a named format.

    Parameters
    ----------
    p : Packing
    path : str or os.PathLike
    to : {"lammps", "vtk", "xyz", "yade"}
        "yade" is the plain text of ``text``.
    **options
        Passed to the writer.

    Returns
    -------
    pathlib.Path
        The file written (complete or not at all).

    Raises
    ------
    ValueError
        An unknown format, or an option its writer does not take.
    """
    import inspect

    writers = {"lammps": lammps, "vtk": vtk, "xyz": xyz, "yade": text}
    if not isinstance(to, str) or to not in writers:
        raise ValueError(f"to must be one of {', '.join(writers)}, got {to!r}")
    try:  # an option the writer does not take is bad input, not a TypeError from the call
        inspect.signature(writers[to]).bind(p, path, **options)
    except TypeError as e:
        raise ValueError(f"write(to={to!r}): {e} (its options: "
                         f"{', '.join(list(inspect.signature(writers[to]).parameters)[2:])})") from None
    return writers[to](p, path, **options)


__all__ = ["lammps", "lammps_input", "read_lammps", "vtk", "text", "read_text", "xyz", "read_xyz",
           "write", "box", "atom_types", "FORMATS", "AUTO_TYPES"]
