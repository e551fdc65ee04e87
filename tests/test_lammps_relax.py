"""export.lammps_input: a LAMMPS run that starts without edits (issue 16, part 3).

Run as a user would: the script and its data file written by granpack, then the LAMMPS of the
`lammps` wheel runs the script as it is, in its directory; no disk may be lost and the packing
must end at rest. The result is read back with granpack.io and checked: its void ratio against
an independent quadrature, and rigid-disk stability with the soft overlaps as contacts."""
import math

import numpy as np
import pytest
from scipy import integrate

import granpack
from granpack import export, io, measure, stability
from helpers import lammps_instance


def disk_area_in_window(c, r, x0, x1, y0, y1):
    """The area of a disk inside a rectangle by adaptive quadrature of its chord (shares nothing
    with granpack.measure's closed form)."""
    lo, hi = max(y0, c[1] - r), min(y1, c[1] + r)
    if hi <= lo:
        return 0.0

    def chord(y):
        h = math.sqrt(max(r * r - (y - c[1]) ** 2, 0.0))
        return max(0.0, min(x1, c[0] + h) - max(x0, c[0] - h))

    kinks = [c[1]]  # the top of the chord's arc, and where the window's sides cut the circle
    for x in (x0, x1):
        if abs(x - c[0]) < r:
            h = math.sqrt(r * r - (x - c[0]) ** 2)
            kinks += [c[1] - h, c[1] + h]
    pts = sorted(y for y in kinks if lo < y < hi)
    return integrate.quad(chord, lo, hi, points=pts or None, epsabs=1e-16, epsrel=1e-12, limit=200)[0]


def run(script, monkeypatch):
    """Run a script in the LAMMPS wheel from its own directory, as `lmp -in NAME` would there."""
    monkeypatch.chdir(script.parent)
    L = lammps_instance()
    try:
        L.command("log log.lammps")
        L.file(script.name)
        out = {"atoms": L.get_natoms(), "step": L.get_thermo("step"), "vmax": L.extract_variable("vmax")}
    finally:
        L.close()
    out["log"] = (script.parent / "log.lammps").read_text()
    return out


@pytest.fixture(scope="module")
def settled():
    p, record = granpack.settle(granpack.pack(60, "M", r_max=0.06, theta=0.4, seed=4))
    assert record.converged
    return p


@pytest.fixture(scope="module")
def heap():
    p, record = granpack.settle(granpack.pack(60, "M", r_max=0.06, theta=0.4, walls=False,
                                              drop_window=(0.45, 0.55), seed=4))
    assert record.converged
    return p


@pytest.mark.parametrize("box", ["walls", "open floor", "periodic"])
def test_the_script_runs_as_written_and_the_packing_ends_at_rest(settled, heap, box, tmp_path,
                                                                 monkeypatch):
    walls = box == "walls"
    p = {"walls": settled, "open floor": heap,
         "periodic": granpack.pack(60, "M", r_max=0.06, theta=0.4, seed=4, periodic=True)}[box]
    (tmp_path / "run").mkdir()
    script = export.lammps_input(p, tmp_path / "run" / "relax.in", G=1e5, nu=0.3)
    text = script.read_text()
    assert f"pair_coeff * * hertz/material {2 * 1e5 * 1.3!r} 0.5 0.3 tangential mindlin NULL 1.0 " \
           f"{math.tan(0.4)!r} damping tsuji" in text
    assert ("xplane 0.0 1.0" in text) == walls and ("boundary f fm p" in text) == walls
    assert ("boundary p fm p" in text) == (box == "periodic")
    out = run(script, monkeypatch)
    assert out["atoms"] == p.n  # thermo_modify lost error would have stopped it otherwise
    speed = 1e-4 * math.sqrt(p.radii.min())
    assert out["vmax"] < speed and out["step"] < 2_000_000
    assert "granpack: at rest after" in out["log"]
    q = io.read_lammps_dump(tmp_path / "run" / "relax.dump", theta=p.theta, contact_tol=0.02,
                            walls=None if box == "periodic" else walls)  # periodic: from the file
    assert q.n == p.n and q.contact_tol == 0.02 and q.walls == walls
    assert q.periodic == (box == "periodic")  # from the dump's "pp" bounds
    np.testing.assert_array_equal(q.radii, p.radii)
    x0 = export.box(p)[0]  # x from the left wall, the box's xlo, or the period's start
    dx = q.centers[:, 0] + x0 - p.centers[:, 0]
    if p.periodic:
        dx -= p.width * np.round(dx / p.width)
    moved = np.hypot(dx, q.centers[:, 1] - p.centers[:, 1])
    assert np.median(moved / (2 * p.radii)) < (0.5 if box != "periodic" else 3.0)
    # a DEM packing at rest holds itself up as rigid disks, its overlaps counted as contacts
    res = stability.check(q, rotation="free")
    assert res.stable and res.certificate.ok
    # its void ratio is the exact one of an independent quadrature
    x0, x1 = {"walls": (0.1, 0.9), "periodic": (-0.3, 0.5)}.get(
        box, (float(q.centers[:, 0].min()), float(q.centers[:, 0].max())))
    w = (x0, x1, 0.02, 0.08 if box == "open floor" else 0.1)
    shifts = (-1.0, 0.0, 1.0) if box == "periodic" else (0.0,)  # the window spans the seam
    solid = sum(disk_area_in_window(c + [k * q.width, 0.0], r, *w)
                for c, r in zip(q.centers, q.radii) for k in shifts)
    e = (x1 - x0) * (w[3] - w[2]) / solid - 1
    assert measure.void_ratio(q, w)["e"] == pytest.approx(e, rel=1e-9, abs=0)


def test_options_are_checked_and_nothing_is_left_half_written(settled, tmp_path):
    p = settled
    kw = dict(G=1e5, nu=0.3)
    for bad, match in [({"G": 0.0}, "G must be > 0"), ({"G": math.nan}, "G"), ({"nu": 0.6}, "nu must be <= 0.5"),
                       ({"nu": -1.0}, "nu must be > -1"), ({"restitution": 0.0}, "restitution must be > 0"),
                       ({"restitution": 1.5}, "restitution must be <= 1"), ({"viscous": -0.1}, "viscous must be >= 0"),
                       ({"rest_speed": 0.0}, "rest_speed must be > 0"), ({"max_steps": 0}, "max_steps"),
                       ({"step_fraction": 2.0}, "step_fraction must be <= 1"), ({"mass": "lead"}, "mass must be"),
                       ({"types": "colour"}, "types must be"), ({"headroom": -1.0}, "headroom"),
                       ({"data": tmp_path / "r.in"}, "data must differ"),
                       ({"dump": tmp_path / "my dir" / "r.dump"}, "cannot hold spaces")]:
        with pytest.raises(ValueError, match=match):
            export.lammps_input(p, tmp_path / "r.in", **{**kw, **bad})
        assert not list(tmp_path.iterdir()), bad
    with pytest.raises(ValueError, match="G must be"):
        export.lammps_input(p, tmp_path / "r.in", nu=0.3, G="stiff")
    sticky = granpack.pack(30, "S", r_max=0.05, theta=0.3, cohesion=0.01, seed=0)
    with pytest.warns(UserWarning, match="cohesion 0.01 is not modelled"):
        s = export.lammps_input(sticky, tmp_path / "c.in", **kw)
    assert "cohesion 0.01 not modelled" in s.read_text()
    # the data file beside it is export.lammps's, with the same options
    d = export.read_lammps(tmp_path / "c.data")
    assert d["ids"].size == sticky.n and d["box"]["yhi"] == 2 * sticky.height
    (tmp_path / "sub").mkdir()
    s = export.lammps_input(p, tmp_path / "v.in", viscous=0.0, data=tmp_path / "sub" / "v.data", **kw)
    text = s.read_text()
    assert "viscous" not in text.split("\n", 3)[3] and "read_data sub/v.data" in text
