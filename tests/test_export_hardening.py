"""Export hardening (found by fuzzing): every output path checked before anything is written and
the script/data pair complete or not at all; an empty packing refused as documented; no
non-finite box or script number written; VTK array names safe in XML; forces= pairs that are
contacts of this packing."""
import dataclasses
import os

import numpy as np
import pytest

import granpack
from granpack import _files, export


@pytest.fixture(scope="module")
def p():
    return granpack.pack(50, "M", r_max=0.05, theta=0.4, seed=0)


def test_lammps_input_checks_every_path_before_writing_anything(p, tmp_path):
    (tmp_path / "d4").mkdir()
    (tmp_path / "dd").mkdir()
    for kw, match in [(dict(path="d4"), "path '.*d4' is a directory"),
                      (dict(data="dd"), "data '.*dd' is a directory"),
                      (dict(dump="dd"), "dump '.*dd' is a directory"),
                      (dict(data="same", dump="same"), "dump must differ from data"),
                      (dict(dump="r.in"), "dump must differ from path")]:
        kw = {k: tmp_path / v for k, v in kw.items()}
        with pytest.raises(ValueError, match=match):
            export.lammps_input(p, kw.pop("path", tmp_path / "r.in"), G=1e6, nu=0.3, **kw)
        # the data file was written before the script's path was checked (d4.data stayed)
        assert sorted(f.name for f in tmp_path.iterdir()) == ["d4", "dd"], kw


def test_lammps_input_leaves_neither_file_when_the_second_fails(p, tmp_path, monkeypatch):
    replace = os.replace

    def fail_on_script(src, dst):  # the script's rename, after the data file has landed
        if str(dst).endswith(".in"):
            raise OSError(28, "No space left on device", dst)
        replace(src, dst)

    monkeypatch.setattr(_files.os, "replace", fail_on_script)
    with pytest.raises(OSError, match="No space left"):
        export.lammps_input(p, tmp_path / "r.in", G=1e6, nu=0.3)
    assert not list(tmp_path.iterdir())
    monkeypatch.undo()
    export.lammps_input(p, tmp_path / "r.in", G=1e6, nu=0.3)  # and the pair when nothing fails
    assert sorted(f.name for f in tmp_path.iterdir()) == ["r.data", "r.in"]


def test_lammps_refuses_an_empty_packing_as_documented(tmp_path):
    empty = granpack.pack(0, "S")
    for call in (lambda: export.lammps(empty, tmp_path / "x.data"),
                 lambda: export.write(empty, tmp_path / "x.data", "lammps")):
        with pytest.raises(ValueError, match="packing has no disks"):
            call()
    assert not list(tmp_path.iterdir())


def _open_floor(drop_window):
    q = granpack.Packing(np.array([[0.3, 0.1], [0.5, 0.1]]), np.full(2, 0.1), np.full(2, 4, np.int8),
                         np.full((2, 2), -4), dict(width=1.0, walls=False, theta=0.3, cohesion=0.0,
                                                   gs=1.0))
    # Packing itself now refuses such params; set them afterwards to test the writers' own guard
    q.params["drop_window"] = drop_window
    return q


@pytest.mark.parametrize("dw,match", [
    ([float("nan"), 1.0], r"drop_window must be finite, got \[nan, 1.0\]"),
    ([0.0, float("inf")], r"drop_window must be finite, got \[0.0, inf\]"),
    ([-1e308, 1e308], r"box: x in \[-1e\+308, 1e\+308\], y in \[0, inf\]"),  # the extent overflows
    ("ab", "drop_window must be a pair"),
])
def test_writers_refuse_a_box_that_is_not_finite(tmp_path, dw, match):
    q = _open_floor(dw)
    for write, name in ((export.lammps, "n.data"), (export.xyz, "n.xyz")):
        with pytest.raises(ValueError, match=match):
            write(q, tmp_path / name)
    assert not list(tmp_path.iterdir())
    xlo, xhi, _, _ = export.box(_open_floor([0.25, 0.75]))  # a finite window: as before
    assert (xlo, xhi) == (0.3 - 0.1, 0.75)


def test_vtk_refuses_array_names_unsafe_in_xml(p, tmp_path):
    import meshio
    c = p.contacts()
    for bad in ['a b<>&"', "x'y", "", 3, "contact_j"]:
        with pytest.raises(ValueError, match=f"forces: the array name {bad!r}"):
            export.vtk(p, tmp_path / "k.vtu", forces={"i": c.i, "j": c.j, bad: np.ones(len(c))})
    assert not list(tmp_path.iterdir())
    m = meshio.read(export.vtk(p, tmp_path / "k.vtu", forces={"i": c.i, "j": c.j,
                                                              "N_1.x+y-z": np.arange(len(c))}))
    block = [k for k, cb in enumerate(m.cells) if cb.type == "line"][0]
    np.testing.assert_array_equal(m.cell_data["N_1.x+y-z"][block], np.arange(len(c)))


def test_vtk_forces_ids_must_be_integers_in_range(p, tmp_path):
    for forces, match in [
        ({"i": [0.7], "j": [1.9]}, r"forces: contact ids i must be integers, got i\[0\] = 0.7"),
        ({"i": [0], "j": [np.nan]}, r"forces: contact ids j must be integers, got j\[0\] = nan"),
        ({"i": ["a"], "j": [1]}, r"forces: contact ids i must be integers, got i\[0\] = 'a'"),
        ({"i": [p.n], "j": [1]}, rf"forces: i\[0\] = {p.n} is outside \[0, {p.n - 1}\]"),
        ({"i": [1e300], "j": [1]}, r"forces: i\[0\] = 1e\+300 is outside"),
        ({"i": [0], "j": [-4]}, r"forces: j\[0\] = -4 is outside \[-3,"),
    ]:
        with pytest.raises(ValueError, match=match):
            export.vtk(p, tmp_path / "f.vtu", forces={**forces, "N": [1.0]})
    assert not list(tmp_path.iterdir())


def test_vtk_forces_must_be_contacts_of_this_packing(p, tmp_path):
    import meshio
    c = p.contacts()
    sup = np.flatnonzero(c.j < 0)
    with pytest.raises(ValueError, match="forces: contact 0 joins disk 0 and disk 0, which do not touch"):
        export.vtk(p, tmp_path / "f.vtu", forces={"i": [0], "j": [0], "N": [1.0]})
    with pytest.raises(ValueError, match="joins disk .* and the floor, which do not touch"):
        export.vtk(p, tmp_path / "f.vtu", forces={"i": c.i[sup][::-1], "j": c.j[sup], "N": np.ones(sup.size)})
    # a result of another packing of as many disks: ids in range, but the pairs do not touch here
    o = granpack.pack(p.n, "M", r_max=0.05, theta=0.4, seed=3).contacts()

    @dataclasses.dataclass(frozen=True)
    class Stability:  # shaped like granpack.stability.StabilityResult
        i: np.ndarray
        j: np.ndarray
        N: np.ndarray

    with pytest.raises(ValueError, match="forces: contact .* do not touch in this packing"):
        export.vtk(p, tmp_path / "f.vtu", forces=Stability(o.i, o.j, np.ones(len(o))))
    with pytest.raises(ValueError, match="pairs: contact .* do not touch in this packing"):
        export.vtk(p, tmp_path / "f.vtu", forces={"N": np.ones(len(o))}, pairs=(o.i, o.j))
    # a wall contact in a packing without walls
    heap = granpack.pack(60, "S", r_max=0.02, theta=0.4, walls=False, drop_window=(0.4, 0.6), seed=2)
    with pytest.raises(ValueError, match="joins disk 0 and the left wall, which this packing does not have"):
        export.vtk(heap, tmp_path / "f.vtu", forces={"i": [0], "j": [-2], "N": [1.0]})
    assert not list(tmp_path.iterdir())
    # the packing's own contacts pass, with ids as integral floats too, and in either order
    m = meshio.read(export.vtk(p, tmp_path / "ok.vtu", forces={
        "i": c.i.astype(float), "j": c.j.astype(float), "N": np.ones(len(c))}))
    np.testing.assert_array_equal(m.cells_dict["line"][:, 0], c.i)
    d = c.j >= 0
    assert export.vtk(p, tmp_path / "swap.vtu", forces={"i": c.j[d], "j": c.i[d], "N": np.ones(d.sum())}).exists()


def test_lammps_input_refuses_a_script_number_that_overflows(p, tmp_path):
    with pytest.raises(ValueError, match=r"G = 1e\+308 with nu = 0.5 gives Young's modulus "
                                         r"E = 2 G \(1 \+ nu\) = inf"):
        export.lammps_input(p, tmp_path / "r.in", G=1e308, nu=0.5)
    assert not list(tmp_path.iterdir())
    text = export.lammps_input(p, tmp_path / "r.in", G=1e306, nu=0.5).read_text()
    assert "hertz/material 3e+306 " in text and "inf" not in text and "nan" not in text


def test_write_refuses_a_format_or_option_it_does_not_know():
    p = granpack.pack(20, "S", theta=0.4, seed=1)
    with pytest.raises(ValueError, match=r"to must be one of .* got \[\]"):  # was unhashable
        export.write(p, "x.txt", [])
    with pytest.raises(ValueError, match=r"write\(to='yade'\): .*types"):  # was a TypeError
        export.write(p, "x.txt", "yade", types=3)
