"""Periodic boxes (issue 16, part 1): x has period W, no side walls.

The engine against the oracle's periodic rule on random replays (centres to 1e-9 W, stop codes
and supports exactly, as for walled replays); invariants under the minimum image, written here
by brute force over every pair; contacts against the same brute force; bad input."""
import math

import numpy as np
import pytest

import granpack

ULP = 2.0 ** -52


def periodic_scene(rng):
    """A random periodic replay: mono or polydisperse, any theta and cohesion, drops anywhere in
    [0, W), some exactly at the seam or on a lattice (exact multi-contacts across it)."""
    n = int(rng.integers(1, 200))
    w = float(rng.choice([0.3, 1.0, 3.0]))
    ratio = float(rng.choice([1, 1, 2, 4, 20]))
    r_max = w * float(rng.choice([0.02, 0.05, 0.1, 0.2]))
    r = r_max * (np.ones(n) if ratio == 1 else rng.uniform(1 / ratio, 1, n))
    x = rng.random(n) * w
    if rng.random() < 0.2:  # lattice drops: the seam is a lattice line too
        x = np.round(x / r_max) * r_max % w
    if rng.random() < 0.2:
        x[: n // 4] = rng.choice([0.0, np.nextafter(w, 0.0)], n // 4)
    kw = dict(width=w, theta=float(rng.choice([0.0, 0.2, 0.4, 1.0])),
              cohesion=float(rng.choice([0.0, 0.003, 0.05])), periodic=True)
    return r, x, kw


def min_image_dx(p, i, j):
    d = p.centers[j, 0] - p.centers[i, 0]
    return d - p.width * np.round(d / p.width)


def touch(r_sum, p):
    return 1e-9 * r_sum + 64 * ULP * 3 * p.width


def check_periodic_invariants(p):
    c, r, w = p.centers, p.radii, p.width
    assert p.periodic and not p.walls
    assert np.all((c[:, 0] >= 0) & (c[:, 0] < w)), "a centre outside [0, W)"
    assert np.all(c[:, 1] - r >= -touch(r, p)), "a disk below the floor"
    i, j = np.triu_indices(p.n, 1)
    gap = np.hypot(min_image_dx(p, i, j), c[j, 1] - c[i, 1]) - r[i] - r[j]
    assert np.all(gap >= -touch(r[i] + r[j], p)), f"overlap {gap.min():.3g} under the minimum image"
    for k in range(p.n):
        for s in p.supports[k]:
            if s == granpack.FLOOR:
                assert abs(c[k, 1] - r[k]) <= touch(r[k], p)
            elif s >= 0:
                g = math.hypot(float(min_image_dx(p, k, s)), c[s, 1] - c[k, 1]) - r[k] - r[s]
                assert abs(g) <= touch(r[k] + r[s], p), f"disk {k} does not touch support {s}"
            else:
                assert s == granpack.NO_SUPPORT, f"disk {k} rests on {s}: no walls here"
    return gap


@pytest.mark.parametrize("seed", range(80))
def test_replay_matches_the_oracle(seed):
    r, x, kw = periodic_scene(np.random.default_rng(1000 + seed))
    p = granpack.deposit(r, x, **kw)
    q = granpack.oracle.deposit(r, x, **kw)
    np.testing.assert_allclose(p.centers, q.centers, rtol=0, atol=1e-9 * kw["width"])
    np.testing.assert_array_equal(p.stop, q.stop)
    np.testing.assert_array_equal(p.supports, q.supports)
    assert p.params == q.params and p.params["periodic"] is True
    check_periodic_invariants(p)


@pytest.mark.parametrize("seed", range(6))
def test_contacts_are_the_touching_pairs_under_the_minimum_image(seed):
    r, x, kw = periodic_scene(np.random.default_rng(2000 + seed))
    p = granpack.deposit(r, x, **kw)
    gap = check_periodic_invariants(p)
    i, j = np.triu_indices(p.n, 1)
    want = {(int(a), int(b)) for a, b in zip(i[gap <= touch(p.radii[i] + p.radii[j], p)],
                                               j[gap <= touch(p.radii[i] + p.radii[j], p)])}
    want |= {(k, granpack.FLOOR) for k in range(p.n) if p.centers[k, 1] - p.radii[k] <= touch(p.radii[k], p)}
    c = p.contacts()
    assert {(int(a), int(b)) for a, b in zip(c.i, c.j)} == want
    # normals point to the nearest image: across the seam they point out of the box
    d = c.j >= 0
    dx = min_image_dx(p, c.i[d], c.j[d])
    dy = p.centers[c.j[d], 1] - p.centers[c.i[d], 1]
    np.testing.assert_allclose(c.normal[d], np.column_stack([dx, dy]) / np.hypot(dx, dy)[:, None],
                               rtol=0, atol=1e-12)


def test_disks_rest_across_the_seam():
    p = granpack.pack(3000, "G", r_max=0.02, theta=0.3, seed=1, periodic=True)
    check_periodic_invariants(p.first(400))
    c = p.contacts()
    d = c.j >= 0
    across = np.abs(p.centers[c.i[d], 0] - p.centers[c.j[d], 0]) > 0.5
    assert across.sum() > 10  # contacts through the seam
    sup = p.supports[:, 0]
    held = sup >= 0
    assert (np.abs(p.centers[held, 0] - p.centers[sup[held], 0]) > 0.5).any()  # supports too
    assert p == granpack.pack(3000, "G", r_max=0.02, theta=0.3, seed=1, periodic=True)
    # no wall layer: the stop reasons hold no "wall", the left and right halves alike
    assert p.stop_counts()["wall"] == 0


def test_a_shift_of_every_drop_shifts_the_packing():
    """Periodic deposition has no preferred abscissa: drops shifted by s (mod W) give the
    packing shifted by s (mod W), to rounding (continuous radii: no exact ties to flip)."""
    rng = np.random.default_rng(7)
    r = rng.uniform(0.01, 0.03, 400)
    x = rng.random(400)
    p = granpack.deposit(r, x, theta=0.4, periodic=True)
    s = 0.37
    q = granpack.deposit(r, (x + s) % 1.0, theta=0.4, periodic=True)
    np.testing.assert_array_equal(p.supports, q.supports)
    dx = (q.centers[:, 0] - p.centers[:, 0] - s + 0.5) % 1.0 - 0.5
    np.testing.assert_allclose(dx, 0.0, atol=1e-12)
    np.testing.assert_allclose(q.centers[:, 1], p.centers[:, 1], rtol=0, atol=1e-12)


def test_layers_continue_on_a_periodic_packing():
    rng = np.random.default_rng(3)
    r, x = rng.uniform(0.01, 0.02, 600), rng.random(600)
    whole = granpack.deposit(r, x, theta=0.3, periodic=True)
    lower = granpack.deposit(r[:250], x[:250], theta=0.3, periodic=True)
    assert granpack.deposit(r[250:], x[250:], theta=0.3, periodic=True, onto=lower) == whole
    q = granpack.oracle.deposit(r[250:300], x[250:300], theta=0.3, periodic=True, onto=lower)
    np.testing.assert_allclose(q.centers, whole.centers[:300], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="periodic=False; the new deposit has .*periodic=True"):
        granpack.deposit(r[:5], x[:5], onto=granpack.deposit(r[:5], x[:5], walls=False), periodic=True)


@pytest.mark.parametrize("call,match", [
    (lambda: granpack.pack(10, "S", periodic=True, walls=True), "walls=True with periodic=True"),
    (lambda: granpack.pack(10, "S", periodic=True, drop_window=(0.4, 0.6)), "drop_window=.* periodic"),
    (lambda: granpack.pack(10, "S", r_max=0.25, periodic=True), "r_max = 0.25 is not below a quarter"),
    (lambda: granpack.pack(10, "S", periodic="yes"), "periodic must be True or False"),
    (lambda: granpack.deposit([0.1], [1.0], periodic=True), r"x_drop\[0\] = 1.0 is outside the period"),
    (lambda: granpack.deposit([0.1], [-0.1], periodic=True), r"x_drop\[0\] = -0.1 is outside"),
    (lambda: granpack.deposit([0.3], [0.5], periodic=True), r"radii\[0\] = 0.3 is not below a quarter"),
    (lambda: granpack.Packing.from_arrays([[1.2, 0.1]], [0.1], width=1.0, periodic=True),
     r"centers\[0, 0\] = 1.2 is outside the period"),
    (lambda: granpack.oracle.deposit([0.1], [1.0], periodic=True), "outside the period"),
])
def test_bad_periodic_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_from_arrays_periodic_finds_seam_contacts():
    r = 0.1  # a row of five disks around a period of 1: each touches two, across the seam too
    c = np.column_stack([np.arange(5) * 0.2 + 0.05, np.full(5, r)])
    p = granpack.Packing.from_arrays(c, np.full(5, r), width=1.0, periodic=True)
    assert p.periodic and not p.walls
    pairs = {(int(a), int(b)) for a, b in zip(p.contacts().i, p.contacts().j) if b >= 0}
    assert pairs == {(0, 1), (1, 2), (2, 3), (3, 4), (0, 4)}
    with pytest.raises(ValueError, match="overlaps disk 4"):
        granpack.Packing.from_arrays(c - [[0.0, 0], [0, 0], [0, 0], [0, 0], [-0.02, 0]],
                                     np.full(5, r), width=1.0, periodic=True)


# -- every stage on a periodic packing --------------------------------------------------------
@pytest.fixture(scope="module")
def periodic():
    return granpack.pack(150, "G", r_max=0.06, theta=0.4, seed=2, periodic=True)


def test_void_ratio_over_windows_that_span_the_seam(periodic):
    from granpack import measure

    p = periodic
    y0, y1 = 0.05, 0.5
    full = [measure.void_ratio(p, (s, s + 1.0, y0, y1))["e"] for s in (0.0, 0.31, -0.45, 7.2)]
    np.testing.assert_allclose(full, full[0], rtol=1e-13)  # a whole period: any start
    # a window across the seam holds the disks and their images one period over
    for w in ((-0.2, 0.3, y0, y1), (0.8, 1.3, y0, y1), (0.6, 0.9, y0, y1)):
        want = sum(measure.disk_rectangle_area(p.centers + [k, 0.0], p.radii, *w).sum()
                   for k in (-1.0, 0.0, 1.0))
        assert measure.void_ratio(p, w)["solid"] == pytest.approx(want, rel=1e-13)
    assert measure.void_ratio(p, (-0.2, 0.3, y0, y1))["solid"] == pytest.approx(
        measure.void_ratio(p, (0.8, 1.3, y0, y1))["solid"], rel=1e-13)
    with pytest.raises(ValueError, match="wider than the period"):
        measure.void_ratio(p, (0.0, 1.5, y0, y1))
    assert measure.default_window(p)[:2] == (0.0, 1.0)
    x, h = measure.surface_profile(p)
    assert x.min() >= 0 and x.max() <= 1 and h.min() > 0  # no ray misses at the seam


@pytest.mark.parametrize("load", ["self-weight", "surcharge", "point"])
def test_frame_matches_the_oracle_across_the_seam(periodic, load):
    from granpack import frame, loads
    from granpack.oracle import frame as oracle

    p = periodic
    ld = {"self-weight": None, "surcharge": loads.Surcharge(1.0),
          "point": loads.PointLoad([3, 7], fx=0.1, fy=-1.0)}[load]
    a = frame.analyze(p, G=1e5, nu=0.3, P=0.01, loads=ld)
    b = oracle.analyze(p, G=1e5, nu=0.3, P=0.01, loads=ld)
    seam = (a.j >= 0) & (np.abs(p.centers[a.i, 0] - p.centers[np.maximum(a.j, 0), 0]) > 0.5)
    assert seam.sum() >= 3
    np.testing.assert_array_equal(a.i, b.i)
    np.testing.assert_array_equal(a.j, b.j)
    np.testing.assert_allclose(a.u, b.u, rtol=0, atol=1e-9 * np.abs(b.u).max())
    np.testing.assert_allclose(a.N, b.N, rtol=0, atol=1e-9 * np.abs(b.N).max())
    assert a.equilibrium_error < frame.EQUILIBRIUM_GOAL and b.equilibrium_error < 1e-12


def test_frame_equilibrium_error_sees_the_seam(periodic):
    """Without the seam members' moment the loads would not balance: the error must count it."""
    from granpack import frame

    res = frame.analyze(periodic, G=1e5, nu=0.3, P=0.01)
    flat = granpack.Packing.from_arrays(periodic.centers, periodic.radii, width=1.0, walls=False,
                                        theta=0.4)
    assert res.equilibrium_error < 1e-12
    assert frame.equilibrium_error(flat, res) > 1e-6  # the same forces, the seam ignored


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_check_matches_the_oracle(rotation):
    from granpack import certificate, stability
    from granpack.oracle import stability as oracle

    for seed in range(4):
        p = granpack.pack(100, "G", r_max=0.06, theta=[0.3, 0.8][seed % 2], seed=seed, periodic=True)
        res = stability.check(p, rotation=rotation, method="lp")
        stable, unbalanced = oracle.check(p, rotation)
        assert res.stable == stable
        assert res.unbalanced == pytest.approx(unbalanced, rel=1e-6, abs=1e-12)
        if res.stable:
            assert certificate.verify(p, res.i, res.j, res.N, res.T, rotation=rotation).ok


def test_files_export_and_figures_keep_the_period(periodic, tmp_path):
    from granpack import export, io, plot
    from helpers import lammps_instance

    p = periodic
    for ext in ("npz", "csv"):
        p.save(tmp_path / f"p.{ext}")
        assert granpack.Packing.load(tmp_path / f"p.{ext}") == p
    data = export.lammps(p, tmp_path / "p.data")
    assert export.read_lammps(data)["box"]["xhi"] == p.width  # the period exactly
    q = io.read_lammps_data(data, theta=p.theta)  # granpack's header says periodic
    assert q.periodic and np.array_equal(q.centers, p.centers)
    L = lammps_instance()
    try:
        L.commands_string(f"dimension 2\natom_style sphere\nboundary p f p\nread_data {data}\n"
                          f"write_dump all custom {tmp_path / 'p.dump'} id x y radius modify sort "
                          f"id format float %.17g")
        assert L.get_natoms() == p.n and L.extract_box()[1][0] == p.width
    finally:
        L.close()
    d = io.read_lammps_dump(tmp_path / "p.dump", theta=p.theta)  # "pp" bounds: periodic
    assert d.periodic and np.array_equal(d.centers, p.centers)
    x = export.xyz(p, tmp_path / "p.xyz")
    assert 'pbc="T F F"' in x.read_text().splitlines()[1]
    assert io.read_xyz(x, theta=p.theta).periodic
    import meshio
    from granpack import frame

    m = meshio.read(export.vtk(p, tmp_path / "p.vtu", frame=frame.analyze(p, G=1e5, nu=0.3, P=0.01)))
    ends = m.points[m.cells_dict["line"], :2]
    assert np.hypot(*(ends[:, 1] - ends[:, 0]).T).max() <= 2 * p.radii.max() * (1 + 1e-9)  # no line across the box
    fig = plot.packing_figure(p)
    coll = fig.axes[0].collections[0]
    assert len(coll.get_offsets()) > p.n  # the images across the seam are drawn too
    assert any(t.get_text().strip() == "periodic seam" for t in fig.axes[0].texts)


def test_scene_key_periodic(tmp_path):
    from granpack import cli, scene

    f = tmp_path / "s.toml"
    f.write_text('[pack]\nn = 200\ngradation = "S"\nr_max = 0.03\ntheta = 0.4\nperiodic = true\n'
                 'seed = 5\n[measure]\n[export]\nto = ["lammps", "xyz"]\n')
    assert cli.main(["run", str(f), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    q = granpack.Packing.load(tmp_path / "o" / "packing.npz")
    assert q.periodic and q == granpack.pack(200, "S", r_max=0.03, theta=0.4, periodic=True, seed=5)
    for bad, match in [("walls = true", "pack.periodic = true with pack.walls"),
                       ("drop_window = [0.4, 0.6]", "pack.periodic = true with pack.drop_window"),
                       ("r_max = 0.3", "not below a quarter of the period")]:
        f.write_text(f'[pack]\nn = 20\ngradation = "S"\nperiodic = true\n{bad}\n')
        with pytest.raises(ValueError, match=match):
            scene.load(f)


@pytest.mark.parametrize("gradation,theta,cohesion,rotation", [
    ("S", 0.4, 0.0, "free"), ("G", 0.4, 0.0, "locked"), ("S", 0.0, 0.0, "free"),
    ("M", 0.2, 0.001, "free"), ("G", 0.0, 0.0, "locked")])
def test_settle_ends_stable_in_a_periodic_box(gradation, theta, cohesion, rotation):
    from granpack import stability

    r_max = {"S": 0.03, "G": 0.04, "M": 0.06}[gradation]
    p = granpack.pack(250, gradation, r_max=r_max, theta=theta, cohesion=cohesion, seed=3,
                      periodic=True)
    s, record = granpack.settle(p, rotation=rotation, time_limit=300)
    assert record.converged and record.stop_reason == "stable"
    assert s.periodic and stability.check(s, rotation=rotation).stable
    check_periodic_invariants(s)
    assert s.height < p.height


def test_a_sweep_task_over_the_period():
    from granpack import sweep

    base = {"pack": {"n": 300, "gradation": "S", "r_max": 0.03, "theta": 0.4}, "measure": {}}
    rows = [sweep.run_task(base, {"pack.periodic": per, "pack.seed": 1}) for per in (False, True)]
    assert rows[0]["error"] == rows[1]["error"] == ""
    assert rows[0]["stop_wall"] > 0 and rows[1]["stop_wall"] == 0  # no wall layer when periodic
    assert rows[1]["e"] == granpack.measure.void_ratio(
        granpack.pack(300, "S", r_max=0.03, theta=0.4, seed=1, periodic=True))["e"]
