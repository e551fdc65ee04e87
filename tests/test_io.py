"""Packings made elsewhere: Packing.from_arrays and the granpack.io readers (LAMMPS data and dump,
extended XYZ, plain text), on files written by granpack, by a real LAMMPS and by hand; damaged
files refused naming the file and the line; every stage runs on the result."""
import math

import numpy as np
import pytest

import granpack
from granpack import export, frame, io, measure, stability
from granpack.settle import settle
from helpers import lammps_instance


def hexagonal(rows=4, cols=5, r=0.05):
    """A triangular lattice of equal disks resting on the floor between walls that touch the
    first row: every contact exact to rounding, built from the geometry alone."""
    c = []
    for k in range(rows):
        for m in range(cols - (k % 2)):
            c.append(((2 * m + 1 + (k % 2)) * r, r + k * r * math.sqrt(3)))
    return np.array(c), np.full(len(c), r), 2 * cols * r


@pytest.fixture(scope="module")
def made():
    return granpack.pack(150, "G", r_max=0.05, theta=0.4, seed=3)


def test_from_arrays_builds_an_external_packing_that_every_stage_accepts():
    c, r, w = hexagonal()
    p = granpack.Packing.from_arrays(c, r, width=w, theta=0.3, source="lattice")
    assert p.n == len(r) and set(p.stop) == {"external"}
    assert (p.supports == granpack.NO_SUPPORT).all()
    assert p.params["source"] == "lattice" and p.stop_counts()["external"] == p.n
    # the contacts of a triangular lattice between walls: 6 neighbours inside, counted once
    cs = p.contacts()
    pairs = {(int(a), int(b)) for a, b in zip(cs.i, cs.j) if b >= 0}
    d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
    want = {(a, b) for a in range(p.n) for b in range(a + 1, p.n) if abs(d[a, b] - 2 * r[0]) < 1e-12}
    assert pairs == want
    assert measure.void_ratio(p, (0.0, w, 0.0, 0.2))["e"] > 0
    res = stability.check(p, rotation="free")
    assert res.stable
    q, rec = settle(p)
    assert rec.converged and rec.rounds == 0 and "external" not in set(q.stop)
    assert set(q.stop[c[:, 1] < r[0] + 1e-12]) == {"floor"}
    fr = frame.analyze(p, G=1e6, nu=0.3, P=0.01)
    assert np.isfinite(fr.N).all()


def test_from_arrays_copies_a_deposit_exactly(made):
    p = granpack.Packing.from_arrays(made.centers, made.radii, width=made.width, theta=made.theta)
    np.testing.assert_array_equal(p.centers, made.centers)
    np.testing.assert_array_equal(p.radii, made.radii)
    a, b = stability.check(p), stability.check(made)
    assert a.stable == b.stable and a.unbalanced == pytest.approx(b.unbalanced, abs=1e-9)


@pytest.mark.parametrize("change, match", [
    (lambda c, r: c.__setitem__((2, 0), np.nan), r"centers\[2\] must be finite"),
    (lambda c, r: r.__setitem__(1, -0.01), r"radii\[1\] must be positive"),
    (lambda c, r: r.__setitem__(1, 0.0), r"radii\[1\] must be positive"),
    (lambda c, r: c.__setitem__((0, 0), 0.02), r"disk 0 overlaps the left wall by 0.03"),
    (lambda c, r: c.__setitem__((4, 0), 0.99), r"disk 4 overlaps the right wall"),
    (lambda c, r: c.__setitem__((3, 1), -1.0), r"disk 3 overlaps the floor"),
    (lambda c, r: c.__setitem__(1, c[0]), r"disks 0 and 1 have identical centres"),
    (lambda c, r: c.__setitem__((1, 0), c[1, 0] - 1e-6), r"disk 0 overlaps disk 1 by 1e-06"),
])
def test_from_arrays_refuses_bad_geometry(change, match):
    c, r, w = hexagonal()
    change(c, r)
    with pytest.raises(ValueError, match=match):
        granpack.Packing.from_arrays(c, r, width=w)


def test_from_arrays_options():
    c, r, w = hexagonal()
    c[1, 0] -= 1e-6  # a soft-contact overlap of 1e-5 of the radii
    with pytest.raises(ValueError, match="allowed: 1e-09"):
        granpack.Packing.from_arrays(c, r, width=w)
    p = granpack.Packing.from_arrays(c, r, width=w, contact_tol=1e-4)
    assert p.contact_tol == 1e-4 and stability.check(p).stable  # checked at the packing's tolerance
    with pytest.raises(ValueError, match=r"check: packing: disk 0 overlaps disk 1 .*allowed: 1e-09"):
        stability.check(p, contact_tol=1e-9)
    with pytest.raises(ValueError, match="settle needs disks that do not overlap"):
        granpack.settle(p)
    for kw, m in [(dict(periodic=True, walls=True), "walls=True with periodic=True"),
                  (dict(periodic=1), "periodic must be True or False"), (dict(contact_tol=-1), "contact_tol"),
                  (dict(contact_tol=math.nan), "contact_tol"), (dict(width=-1.0), "width"),
                  (dict(theta=2.0), "theta"), (dict(source=3), "source"), (dict(walls="yes"), "walls")]:
        with pytest.raises(ValueError, match=m):
            granpack.Packing.from_arrays(c, r, **{"width": w, "contact_tol": 1e-4, **kw})
    with pytest.raises(ValueError, match=r"centers has 2 rows but radii has 3"):
        granpack.Packing.from_arrays(c[:2], r[:3], width=w)
    q = granpack.Packing.from_arrays(c + [5.0, 0.0], r, width=w, walls=False, contact_tol=1e-4)
    assert not q.walls and q.n == len(r)  # an open floor: any abscissa


# -- round trips through our own writers ---------------------------------------------------------
@pytest.mark.parametrize("fmt", ["lammps", "xyz", "text"])
def test_granpack_files_read_back_exactly(made, fmt, tmp_path):
    path = tmp_path / f"p.{fmt}"
    if fmt == "lammps":
        q = io.read_lammps_data(export.lammps(made, path), theta=made.theta)
    elif fmt == "xyz":
        q = io.read_xyz(export.xyz(made, path), theta=made.theta)
    else:
        q = io.read_text(export.text(made, path), width=made.width, theta=made.theta)
    np.testing.assert_array_equal(q.centers, made.centers)
    np.testing.assert_array_equal(q.radii, made.radii)
    assert q.width == made.width and q.theta == made.theta and q.walls
    assert q.params["source"].endswith(str(path))


def test_heap_on_an_open_floor_reads_back(tmp_path):
    h = granpack.pack(120, "S", r_max=0.02, walls=False, drop_window=(0.4, 0.6), seed=1)
    q = io.read_lammps_data(export.lammps(h, tmp_path / "h.data"), walls=False)
    # the box starts at the leftmost disk's edge: x is measured from there
    np.testing.assert_allclose(q.centers[:, 0] + export.box(h)[0], h.centers[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(q.centers[:, 1], h.centers[:, 1])


def _write_dump(path, frames):
    with open(path, "w") as fh:
        for step, cols, data in frames:
            fh.write(f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{len(data)}\n"
                     "ITEM: BOX BOUNDS ff ff pp\n-0.5 0.5\n0.0 2.0\n-0.1 0.1\n"
                     f"ITEM: ATOMS {' '.join(cols)}\n")
            fh.writelines(" ".join(repr(v) if isinstance(v, float) else str(v) for v in row) + "\n"
                          for row in data)


def test_lammps_dump_frames_columns_and_ids(tmp_path):
    c, r, w = hexagonal(3, 4, 0.125)  # width 1: the dump's box [-0.5, 0.5]
    n = len(r)
    perm = np.random.default_rng(0).permutation(n)
    first = [(int(k) + 1, float(c[k, 0] - 0.5), float(c[k, 1]), 0.0, float(r[k])) for k in range(n)]
    last = [(int(k) + 1, float((c[k, 0]) / 1.0), float(c[k, 1] / 2.0), float(2 * r[k]), 7) for k in perm]
    path = tmp_path / "d.dump"
    _write_dump(path, [(0, ["id", "x", "y", "z", "radius"], first),
                       (1000, ["id", "xs", "ys", "diameter", "type"], last)])
    a = io.read_lammps_dump(path, step=0)
    np.testing.assert_allclose(a.centers, c, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(a.radii, r)
    b = io.read_lammps_dump(path)  # the last frame: scaled coordinates, out of order, diameters
    np.testing.assert_allclose(b.centers, c, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(b.radii, r)
    assert io.read_lammps_dump(path, timestep=1000) == b
    assert [f["timestep"] for f in io.lammps_dump_frames(path)] == [0, 1000]
    for kw, m in [(dict(step=2), "has 2 frames"), (dict(step=1.0), "step must be an integer"),
                  (dict(timestep=5), "timestep=5")]:
        with pytest.raises(ValueError, match=m):
            io.read_lammps_dump(path, **kw)


def test_a_real_lammps_writes_what_granpack_reads(made, tmp_path):
    """LAMMPS reads our data file and writes its own data file (image flags, a Velocities
    section, its number format) and a dump at full precision: both read back to our disks."""
    L = lammps_instance()
    try:
        L.commands_string(f"dimension 2\natom_style sphere\nboundary f f p\n"
                          f"read_data {export.lammps(made, tmp_path / 'in.data')}\n"
                          f"write_data {tmp_path / 'out.data'}\n"
                          f"write_dump all custom {tmp_path / 'out.dump'} id x y z radius "
                          "modify format float %.17g")
    finally:
        L.close()
    text = (tmp_path / "out.data").read_text()
    assert "Velocities" in text
    d = io.read_lammps_data(tmp_path / "out.data", theta=made.theta)
    np.testing.assert_allclose(d.centers, made.centers, rtol=0, atol=1e-15)
    np.testing.assert_allclose(d.radii, made.radii, rtol=1e-15)
    u = io.read_lammps_dump(tmp_path / "out.dump", theta=made.theta)
    np.testing.assert_array_equal(u.centers, made.centers)
    np.testing.assert_array_equal(u.radii, made.radii)


# -- damaged files ---------------------------------------------------------------------------------
GOOD_DATA = """LAMMPS data file by hand

3 atoms
1 atom types
0.0 1.0 xlo xhi
0.0 1.0 ylo yhi
-0.1 0.1 zlo zhi

Atoms # sphere

1 1 0.2 1.0 0.1 0.1 0.0
2 1 0.2 1.0 0.3 0.1 0.0
3 1 0.2 1.0 0.2 0.2732050807568877 0.0
"""


def _edit(text, old, new):
    assert old in text
    return text.replace(old, new)


@pytest.mark.parametrize("edit, match", [
    (lambda t: _edit(t, "3 atoms", "2 atoms"), r"line 12: the header says 2 atoms, the Atoms section has 3"),
    (lambda t: _edit(t, "3 atoms", "4 atoms"), r"line 13: the header says 4 atoms, the Atoms section has 3"),
    (lambda t: t.rsplit("\n", 2)[0] + "\n", r"the header says 3 atoms, the Atoms section has 2"),
    (lambda t: _edit(t, "\n2 1 0.2", "\n2.5 1 0.2"), r"line 12: an atom id must be an integer, got '2.5'"),
    (lambda t: _edit(t, "\n2 1 0.2", "\n1 1 0.2"), r"line 12: atom id 1 appears twice"),
    (lambda t: _edit(t, "0.3 0.1 0.0", "nan 0.1 0.0"), r"line 12: Atoms: not a finite number"),
    (lambda t: _edit(t, "0.3 0.1 0.0", "0.3 0.1"), r"line 12: Atoms row has 6 values, expected 7 or 10"),
    (lambda t: _edit(t, "0.3 0.1 0.0", "0.3 x 0.0"), r"line 12: Atoms: 'x' is not a number"),
    (lambda t: _edit(t, "0.3 0.1 0.0", "0.3 0.1 0.05"), r"line 12: z = 0.05: a 2-D packing needs z = 0"),
    (lambda t: _edit(t, "\n2 1 0.2 1.0", "\n2 1 -0.2 1.0"), r"line 12: the diameter must be > 0"),
    (lambda t: _edit(t, "\n2 1 0.2", "\n2 3 0.2"), r"line 12: atom type 3 is not in 1..1"),
    (lambda t: _edit(t, "3 atoms", "three atoms"), r"line 3: the atom count must be a whole number >= 0, got 'three'"),
    (lambda t: _edit(t, "3 atoms\n", ""), r"no 'atoms' count"),
    (lambda t: _edit(t, "0.0 1.0 xlo xhi", "1.0 0.0 xlo xhi"), r"line 5: box bounds must be finite with hi > lo"),
    (lambda t: _edit(t, "0.0 1.0 xlo xhi\n", ""), r"no 'xlo xhi' box bounds"),
    (lambda t: _edit(t, "Atoms # sphere", "Atoms # atomic"), r"atom_style 'atomic'; granpack reads 'sphere'"),
    (lambda t: _edit(t, "Atoms # sphere", "Velocities"), r"no Atoms section"),
    (lambda t: _edit(t, "0.3 0.1 0.0", "0.25 0.1 0.0"), r"disk 0 overlaps disk 1 by 0.05"),
])
def test_damaged_lammps_data_is_refused_naming_file_and_line(edit, match, tmp_path):
    path = tmp_path / "bad.data"
    path.write_text(edit(GOOD_DATA))
    with pytest.raises(ValueError, match=match) as e:
        io.read_lammps_data(path)
    assert str(path) in str(e.value)


def test_lammps_data_image_flags_comments_and_other_sections(tmp_path):
    text = _edit(GOOD_DATA, "Atoms # sphere", "Masses\n\n1 1.0\n\nAtoms # sphere")
    text = text.replace(" 0.0\n", " 0.0 0 0 0\n").replace("0.1 0.0 0 0 0\n2", "0.1 0.0 0 0 0 # first\n2")
    text += "\nVelocities\n\n1 0 0 0 0 0 0\n2 0 0 0 0 0 0\n3 0 0 0 0 0 0\n"
    path = tmp_path / "ok.data"
    path.write_text(text)
    p = io.read_lammps_data(path)
    assert p.n == 3 and p.centers[2, 1] == 0.2732050807568877
    assert (io.lammps_data_arrays(path)["image"] == 0).all()


@pytest.mark.parametrize("content, match", [
    (b"\x89PNG\r\n\x1a\n\x00\x00", r"line 1: not UTF-8 text|NUL byte"),
    ("caf\u00e9 atoms\n".encode("latin-1"), r"line 1: not UTF-8 text \(byte 0xe9\)"),
    (b"", r"no 'atoms' count"),
])
def test_binary_latin1_and_empty_data_files(content, match, tmp_path):
    path = tmp_path / "x.data"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=match):
        io.read_lammps_data(path)
    with pytest.raises(ValueError, match="is not a file"):
        io.read_lammps_data(tmp_path / "missing.data")


@pytest.mark.parametrize("edit, match", [
    (lambda t: _edit(t, "ITEM: NUMBER OF ATOMS\n3", "ITEM: NUMBER OF ATOMS\n4"), r"line 13: the frame of timestep 0 says 4 atoms, it has 3"),
    (lambda t: _edit(t, "ITEM: TIMESTEP\n0", "ITEM: TIMESTEP\nzero"), r"line 2: the timestep must be a whole number"),
    (lambda t: _edit(t, "id x y radius", "id x radius"), r"line 10: ATOMS row has 4 values, expected 3"),
    (lambda t: _edit(t, "id x y radius", "id x q radius"), r"no y column"),
    (lambda t: _edit(t, "id x y radius", "id x y q"), r"no radius or diameter column"),
    (lambda t: _edit(t, "\n2 0.3", "\n2.0 0.3"), r"line 11: column id must be an integer, got '2.0'"),
    (lambda t: _edit(t, "ITEM: BOX BOUNDS ff ff pp", "ITEM: BOX BOUND"), r"line 5: expected 'ITEM: BOX BOUNDS'"),
    (lambda t: "", r"no frames"),
])
def test_damaged_lammps_dumps_are_refused(edit, match, tmp_path):
    good = ("ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff pp\n0 1\n0 1\n-0.1 0.1\n"
            "ITEM: ATOMS id x y radius\n1 0.1 0.1 0.1\n2 0.3 0.1 0.1\n3 0.2 0.2732050807568877 0.1\n")
    path = tmp_path / "bad.dump"
    path.write_text(good)
    assert io.read_lammps_dump(path).n == 3
    path.write_text(edit(good))
    with pytest.raises(ValueError, match=match) as e:
        io.read_lammps_dump(path)
    assert str(path) in str(e.value)


@pytest.mark.parametrize("edit, match", [
    (lambda t: _edit(t, "3\nLattice", "4\nLattice"), r"the frame says 4 atoms"),
    (lambda t: _edit(t, ":radius:R:1", ":size:R:1"), r"no radius:R:1 column"),
    (lambda t: _edit(t, " 0.3 0.1 0.0 0.1", " 0.3 0.1 0.0"), r"line 4: 4 values, Properties give 5"),
    (lambda t: _edit(t, " 0.3 0.1 0.0 0.1", " 0.3 inf 0.0 0.1"), r"line 4: pos: not a finite number"),
    (lambda t: _edit(t, 'Lattice="1.0 0 0 0 1.0 0 0 0 1.0" ', ""), r"width: .* has no Lattice"),
    (lambda t: _edit(t, "3\nLattice", "three\nLattice"), r"line 1: expected the atom count"),
])
def test_damaged_xyz_files_are_refused(edit, match, tmp_path):
    good = ('3\nLattice="1.0 0 0 0 1.0 0 0 0 1.0" Properties=species:S:1:pos:R:3:radius:R:1\n'
            "A 0.1 0.1 0.0 0.1\nA 0.3 0.1 0.0 0.1\nA 0.2 0.2732050807568877 0.0 0.1\n")
    path = tmp_path / "bad.xyz"
    path.write_text(good)
    assert io.read_xyz(path).n == 3
    path.write_text(edit(good))
    with pytest.raises(ValueError, match=match):
        io.read_xyz(path)


def test_text_files(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("# x y r\n0.1 0.1 0.1\n\n0.3 0.1 0.1  # a comment\n0.2 0.2732050807568877 0.1\n")
    p = io.read_text(path, width=1.0)
    assert p.n == 3 and p.width == 1.0
    q = io.read_text(path, width=1.0, floor=-0.5, contact_tol=0.5)
    np.testing.assert_array_equal(q.centers[:, 1], p.centers[:, 1] + 0.5)
    for text, match in [("0.1 0.1\n", "line 1: a disk row has 2 values"),
                        ("0.1 0.1 0.1\n0.3 0.1 0.0 0.1 9\n", "line 2: a disk row has 5 values"),
                        ("0.1 0.1 0.1\n0.3 0.1 0.1 0.1\n", "line 2: a disk row has 4 values, the rows before 3"),
                        ("0.1 0.1 0.5 0.1\n", "line 1: z = 0.5"),
                        ("0.1 0.1 -0.1\n", "line 1: the radius must be > 0"),
                        ("0.1 0.1 nan\n", "line 1: a disk: not a finite number")]:
        path.write_text(text)
        with pytest.raises(ValueError, match=match):
            io.read_text(path, width=1.0)
    with pytest.raises(TypeError):
        io.read_text(path)  # the file has no box: width is required
