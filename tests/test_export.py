"""Export: LAMMPS data files read by a real LAMMPS, VTK read back by meshio, plain text and
extended XYZ read back; the command line and the scene's [export] table."""
import dataclasses
import json
import math

import numpy as np
import pytest

import granpack
from granpack import cli, export, frame, loads
from helpers import lammps_instance as _lammps


@pytest.fixture(scope="module")
def packings():
    return {"M": granpack.pack(200, "M", theta=0.4, seed=0, gs=2.65),
            "G": granpack.pack(300, "G", r_max=0.03, seed=1),
            "heap": granpack.pack(400, "S", r_max=0.01, theta=0.4, walls=False,
                                  drop_window=(0.45, 0.55), seed=2)}


@pytest.mark.parametrize("name", ["M", "G", "heap"])
def test_lammps_reads_the_data_file(packings, name, tmp_path):
    p = packings[name]
    path = export.lammps(p, tmp_path / "p.data", types=4 if name == "G" else "size")
    L = _lammps()
    try:
        L.commands_string(f"dimension 2\natom_style sphere\nboundary f f p\nread_data {path}")
        assert L.get_natoms() == p.n
        lo, hi = L.extract_box()[:2]
        assert (lo[0], hi[0], lo[1], hi[1]) == export.box(p, p.height)
        if p.walls:
            assert (lo[0], hi[0]) == (0.0, p.width)
        assert lo[1] == 0.0 and hi[1] == 2 * p.height  # headroom: the packed height again
        ids = L.numpy.extract_atom("id")
        order = np.argsort(ids)
        x = L.numpy.extract_atom("x")[order]
        np.testing.assert_array_equal(x[:, :2], p.centers)
        np.testing.assert_array_equal(x[:, 2], 0.0)
        np.testing.assert_array_equal(L.numpy.extract_atom("radius")[order], p.radii)
        # mass per unit thickness, as granpack weighs a disk: Gs pi r^2
        np.testing.assert_allclose(L.numpy.extract_atom("rmass")[order], p.gs * math.pi * p.radii**2,
                                   rtol=1e-14)
        types = L.numpy.extract_atom("type")[order]
        if name == "M":  # three sizes, one type each, by increasing diameter
            assert L.extract_global("ntypes") == 3
            np.testing.assert_array_equal(types, np.searchsorted(np.unique(p.radii), p.radii) + 1)
        if name == "G":
            assert L.extract_global("ntypes") == 4 and set(types) <= {1, 2, 3, 4}
    finally:
        L.close()


def test_lammps_round_trip_and_types(packings, tmp_path):
    p = packings["G"]
    d = export.read_lammps(export.lammps(p, tmp_path / "a.data", types=[0.0, 0.02, 0.04, 0.06]))
    np.testing.assert_array_equal(d["positions"][:, :2], p.centers)
    np.testing.assert_array_equal(d["diameter"], 2 * p.radii)
    np.testing.assert_array_equal(d["ids"], np.arange(1, p.n + 1))
    assert d["n_types"] == 3
    np.testing.assert_array_equal(d["types"], np.digitize(2 * p.radii, [0.02, 0.04]) + 1)
    assert d["box"] == {"xlo": 0.0, "xhi": 1.0, "ylo": 0.0, "yhi": 2 * p.height,
                        "zlo": -p.radii.max(), "zhi": p.radii.max()}
    tight = export.read_lammps(export.lammps(p, tmp_path / "t.data", headroom=0.0))
    assert tight["box"]["yhi"] == p.height
    assert export.read_lammps(export.lammps(p, tmp_path / "h.data", headroom=0.25))["box"]["yhi"] == p.height + 0.25
    # types="auto": one per diameter for a discrete gradation, AUTO_TYPES classes otherwise
    assert d["n_types"] == 3 and tight["n_types"] == export.AUTO_TYPES
    m = packings["M"]
    auto = export.read_lammps(export.lammps(m, tmp_path / "m.data"))
    np.testing.assert_array_equal(auto["types"], np.searchsorted(np.unique(m.radii), m.radii) + 1)
    np.testing.assert_array_equal(tight["types"], np.clip(np.floor(
        (2 * p.radii - 2 * p.radii.min()) / (2 * p.radii.max() - 2 * p.radii.min()) * 10), 0, 9) + 1)
    s = export.read_lammps(export.lammps(p, tmp_path / "s.data", types="stop", mass="sphere"))
    np.testing.assert_array_equal(s["types"], p.stop_code + 1)
    np.testing.assert_array_equal(s["density"], p.gs)


def test_lammps_box_holds_a_heap(packings):
    p = packings["heap"]
    xlo, xhi, ylo, yhi = export.box(p)
    assert xlo <= (p.centers[:, 0] - p.radii).min() and xhi >= (p.centers[:, 0] + p.radii).max()
    assert xlo <= 0.45 and xhi >= 0.55 and ylo == 0 and yhi == p.height


@pytest.mark.parametrize("kw,match", [
    ({"types": 0}, "types must be between 1 and"),
    ({"types": "colour"}, "types must be 'auto', 'size'"),
    ({"headroom": -1.0}, "headroom must be >= 0"),
    ({"headroom": float("nan")}, "headroom"),
    ({"types": [0.05, 0.01]}, "increasing"),
    ({"types": [0.0, 0.01]}, "do not hold every disk"),
    ({"mass": "lead"}, "mass must be"),
])
def test_lammps_bad_options(packings, tmp_path, kw, match):
    with pytest.raises(ValueError, match=match):
        export.lammps(packings["G"], tmp_path / "x.data", **kw)
    assert not list(tmp_path.iterdir())


def test_vtk_read_back_with_meshio(packings, tmp_path):
    import meshio
    p = packings["M"]
    res = frame.analyze(p, G=1e6, nu=0.3, P=0.01, loads=loads.fig12())
    m = meshio.read(export.vtk(p, tmp_path / "p.vtu", frame=res))
    sup = res.j < 0
    assert m.points.shape == (p.n + sup.sum(), 3)
    np.testing.assert_array_equal(m.points[:p.n, :2], p.centers)
    np.testing.assert_array_equal(m.point_data["radius"][:p.n], p.radii)
    np.testing.assert_array_equal(m.point_data["stop"][:p.n], p.stop_code)
    np.testing.assert_array_equal(m.point_data["support_0"][:p.n], p.supports[:, 0])
    np.testing.assert_array_equal(m.point_data["is_disk"], np.r_[np.ones(p.n), np.zeros(sup.sum())])
    lines = m.cells_dict["line"]
    np.testing.assert_array_equal(lines[:, 0], res.i)
    np.testing.assert_array_equal(lines[~sup, 1], res.j[~sup])
    # a support line ends at the contact point: one radius from the centre, on the floor or a wall
    tip = m.points[lines[sup, 1], :2]
    np.testing.assert_allclose(np.linalg.norm(tip - p.centers[res.i[sup]], axis=1), p.radii[res.i[sup]],
                               rtol=1e-12)
    floor = res.j[sup] == -1
    np.testing.assert_allclose(tip[floor, 1], 0.0, atol=1e-12)
    block = [k for k, c in enumerate(m.cells) if c.type == "line"][0]
    for q in ("N", "V", "M_i", "M_j"):
        np.testing.assert_array_equal(m.cell_data[q][block], getattr(res, q))


def test_vtk_generic_contact_arrays(packings, tmp_path):
    """A stability-like result: any per-contact arrays plus the pairs."""
    import meshio
    p = packings["G"]
    c = p.contacts()
    rng = np.random.default_rng(0)
    forces = {"normal_force": rng.random(len(c)), "tangential_force": rng.random(len(c)),
              "label": "not an array", "total": 3.0}
    m = meshio.read(export.vtk(p, tmp_path / "s.vtu", forces=forces, pairs=(c.i, c.j)))
    block = [k for k, cb in enumerate(m.cells) if cb.type == "line"][0]
    np.testing.assert_array_equal(m.cell_data["normal_force"][block], forces["normal_force"])
    assert "label" not in m.cell_data and "total" not in m.cell_data

    class Result:  # arrays as attributes, pairs included
        def __init__(self):
            self.i, self.j, self.T = c.i, c.j, np.arange(len(c), dtype=float)

    m = meshio.read(export.vtk(p, tmp_path / "o.vtu", forces=Result()))
    np.testing.assert_array_equal(m.cell_data["T"][block], np.arange(len(c)))

    @dataclasses.dataclass(frozen=True)
    class Stability:  # shaped like granpack.stability.StabilityResult
        stable: bool
        i: np.ndarray
        j: np.ndarray
        normal: np.ndarray
        N: np.ndarray
        T: np.ndarray
        status: str

    s = Stability(True, c.i, c.j, c.normal, rng.random(len(c)), rng.random(len(c)), "optimal")
    m = meshio.read(export.vtk(p, tmp_path / "st.vtu", forces=s))
    np.testing.assert_array_equal(m.cell_data["N"][block], s.N)
    # neither a mapping nor an object with attributes, or a frame that is not a FrameResult
    with pytest.raises(ValueError, match="forces must be a mapping .* got ndarray"):
        export.vtk(p, tmp_path / "x.vtu", forces=np.zeros(3))
    with pytest.raises(ValueError, match="frame must be a FrameResult .* got int"):
        export.vtk(p, tmp_path / "x.vtu", frame=3)
    assert not (tmp_path / "x.vtu").exists()
    np.testing.assert_array_equal(m.cell_data["normal"][block], s.normal)
    assert "status" not in m.cell_data and "stable" not in m.cell_data
    with pytest.raises(ValueError, match="contact pairs"):
        export.vtk(p, tmp_path / "bad.vtu", forces={"N": np.zeros(len(c))})
    m = meshio.read(export.vtk(p, tmp_path / "plain.vtu"))  # contacts only
    assert len(m.cells_dict["line"]) == len(c)


def test_text_and_xyz_round_trip(packings, tmp_path):
    p = packings["heap"]
    a = export.read_text(export.text(p, tmp_path / "p.txt"))
    np.testing.assert_array_equal(a, np.column_stack([p.centers, np.zeros(p.n), p.radii]))
    lines = (tmp_path / "p.txt").read_text().splitlines()
    assert lines[1] == "# x y z r" and len(lines) == p.n + 2
    d = export.read_xyz(export.xyz(p, tmp_path / "p.xyz"))
    np.testing.assert_array_equal(d["pos"][:, :2], p.centers)
    np.testing.assert_array_equal(d["radius"], p.radii)
    np.testing.assert_array_equal(d["stop"], p.stop)
    np.testing.assert_array_equal(d["id"], np.arange(1, p.n + 1))
    xlo, xhi, ylo, yhi = export.box(p)
    assert d["lattice"][0, 0] == xhi - xlo and d["lattice"][1, 1] == yhi - ylo


def test_empty_packing_exports(tmp_path):
    """As their docstrings say: LAMMPS and VTK refuse an empty packing, text and XYZ write a
    file of no disks that reads back as such."""
    p = granpack.deposit([], [])
    with pytest.raises(ValueError, match="packing has no disks"):
        export.lammps(p, tmp_path / "e.data")
    assert not list(tmp_path.iterdir())
    assert export.read_text(export.text(p, tmp_path / "e.txt")).shape == (0, 4)
    assert export.read_xyz(export.xyz(p, tmp_path / "e.xyz"))["pos"].shape == (0, 3)


def test_export_command(packings, tmp_path, capsys):
    p = packings["M"]
    p.save(tmp_path / "p.npz")
    for fmt, suffix in export.FORMATS.items():
        out = tmp_path / f"out{suffix}"
        assert cli.main(["export", str(tmp_path / "p.npz"), "--to", fmt, str(out)]) == 0, capsys.readouterr()
        assert out.stat().st_size > 0
    assert export.read_lammps(tmp_path / "out.data")["ids"].size == p.n
    assert cli.main(["export", str(tmp_path / "nope.npz"), "--to", "lammps", str(tmp_path / "x")]) == 2
    assert "nope.npz" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["export", str(tmp_path / "p.npz"), "--to", "gromacs", str(tmp_path / "x")])
    script = tmp_path / "relax.in"
    assert cli.main(["export", str(tmp_path / "p.npz"), "--to", "lammps-input", str(script),
                     "--G", "1e6", "--nu", "0.3", "--quiet"]) == 0
    assert "pair_style granular" in script.read_text() and (tmp_path / "relax.data").exists()
    assert cli.main(["export", str(tmp_path / "p.npz"), "--to", "lammps-input", str(tmp_path / "y.in")]) == 2
    assert "needs the contact model's --G and --nu" in capsys.readouterr().err
    assert not (tmp_path / "y.in").exists() and not (tmp_path / "y.data").exists()


def test_scene_export_table(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[pack]\nn = 60\nseed = 1\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\n'
                     '[export]\nto = ["lammps", "vtk", "xyz", "yade"]\ntypes = "stop"\n[figures]\ndraw = []\n')
    out = tmp_path / "o"
    assert cli.main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    for name in ("packing.data", "packing.vtu", "packing.xyz", "packing.txt"):
        assert (out / name).stat().st_size > 0
    d = export.read_lammps(out / "packing.data")
    assert d["n_types"] == len(granpack.STOP_REASONS)  # one per stop reason
    import meshio
    m = meshio.read(out / "packing.vtu")
    assert "N" in m.cell_data  # the frame ran, so the lines carry its forces
    manifest = json.loads((out / "manifest.json").read_text())
    assert "packing.data" in manifest["files"]


@pytest.mark.parametrize("text,match", [
    ('[export]\nto = ["gromacs"]\n', "export.to' has 'gromacs'"),
    ('[export]\nto = "lammps"\ntypes = "colour"\n', "export.types"),
    ('[export]\nformat = "lammps"\n', "unknown key 'export.format'"),
])
def test_scene_bad_export(tmp_path, capsys, text, match):
    scene = tmp_path / "bad.toml"
    scene.write_text("[pack]\nn = 10\n" + text)
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert match in err and "bad.toml" in err


def test_vtk_of_an_empty_packing_or_one_without_contacts(tmp_path):
    """An empty packing was an IndexError from inside meshio; a packing without contacts (a disk
    in the air) could not be written either (meshio refuses an empty cell block)."""
    import meshio  # in granpack[all], which the test extra installs
    with pytest.raises(ValueError, match="no disks"):
        export.vtk(granpack.pack(0, "S", seed=1), tmp_path / "empty.vtu")
    assert not list(tmp_path.iterdir())
    p = granpack.Packing(np.array([[0.5, 2.0]]), np.array([0.1]), np.zeros(1, np.int8),
                         np.full((1, 2), granpack.NO_SUPPORT),
                         dict(width=1.0, walls=True, theta=0.0, cohesion=0.0, gs=1.0))
    m = meshio.read(export.vtk(p, tmp_path / "one.vtu"))
    assert m.points.shape == (1, 3) and [c.type for c in m.cells] == ["vertex"]
    assert m.point_data["radius"].tolist() == [0.1]


def test_export_refuses_what_it_cannot_write_faithfully(packings, tmp_path):
    """Issue 20: overlapping or coincident disks, an overflowing density, a frame result of
    another packing, per-contact data of the wrong length, absurd type counts."""
    p = packings["M"]
    c = p.centers.copy()
    c[1] = c[0]
    twin = granpack.Packing(c, p.radii, p.stop_code, p.supports, p.params)
    for write in (export.lammps, export.text, export.xyz):
        with pytest.raises(ValueError, match="identical centres"):
            write(twin, tmp_path / "twin")
    c = p.centers.copy()
    c[1, 0] += 1e-3  # pushed into a neighbour or a wall
    with pytest.raises(ValueError, match=r"export: packing: disk \d+ overlaps"):
        export.text(granpack.Packing(c, p.radii, p.stop_code, p.supports, p.params), tmp_path / "o.txt")
    assert not list(tmp_path.iterdir())  # nothing half-written
    soft = granpack.Packing.from_arrays(c, p.radii, width=p.width, contact_tol=0.5)
    assert export.text(soft, tmp_path / "soft.txt").exists()  # it was read allowing overlaps
    tiny = granpack.Packing.from_arrays(p.centers * 1e-10, p.radii * 1e-10, width=1e-10, gs=1e300)
    with pytest.raises(ValueError, match="overflows a double"):
        export.lammps(tiny, tmp_path / "tiny.data")
    assert export.lammps(tiny, tmp_path / "tiny.data", mass="sphere").exists()
    other = frame.analyze(packings["G"], G=1e6, nu=0.3, P=0.01)
    with pytest.raises(ValueError, match="FrameResult of this packing"):
        export.vtk(p, tmp_path / "f.vtu", frame=other)
    same_n = frame.analyze(granpack.pack(p.n, "M", theta=0.4, seed=5, gs=2.65), G=1e6, nu=0.3, P=0.01)
    with pytest.raises(ValueError, match="do not touch in this packing"):
        export.vtk(p, tmp_path / "f.vtu", frame=same_n)
    cs = p.contacts()
    with pytest.raises(ValueError, match=r"forces\['N'\] must be a numeric array with one row per contact"):
        export.vtk(p, tmp_path / "f.vtu", forces={"N": np.ones(3)}, pairs=(cs.i, cs.j))
    for types, match in [(10**9, "between 1 and"), ([0.0, "a"], "must be numbers")]:
        with pytest.raises(ValueError, match=match):
            export.lammps(p, tmp_path / "t.data", types=types)
    p.save(tmp_path / "p.npz")
    assert cli.main(["export", str(tmp_path / "p.npz"), "--to", "lammps", str(tmp_path / "x"),
                     "--types", ","]) == 2
