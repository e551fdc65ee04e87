"""granpack.settle: settled packings stand (by the independent oracle), overlap nothing, stay in
the box, and every stop reason matches the contacts the disk has."""
import math

import numpy as np
import pytest

import granpack
from granpack import stability
from granpack.oracle import stability as oracle
from granpack.settle import resting_on, settle
from helpers import random_scene


def assert_settled_geometry(p, rel=1e-9):
    c, r = p.centers, p.radii
    assert np.all(c[:, 1] - r >= -rel * r), "a disk is below the floor"
    if p.walls:
        assert np.all(c[:, 0] - r >= -rel * r) and np.all(c[:, 0] + r <= p.width + rel * r)
    d = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1))
    gap = d - (r[:, None] + r[None, :])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() >= -rel * r.max(), f"overlap {gap.min():.3g}"

    def touches(k, s):
        if s == granpack.FLOOR:
            return abs(c[k, 1] - r[k]) <= rel * r[k]
        if s == granpack.LEFT_WALL:
            return abs(c[k, 0] - r[k]) <= rel * r[k]
        if s == granpack.RIGHT_WALL:
            return abs(p.width - c[k, 0] - r[k]) <= rel * r[k]
        assert 0 <= s < p.n and s != k
        return abs(math.dist(c[k], c[s]) - r[k] - r[s]) <= rel * (r[k] + r[s])

    for k, (stop, (s0, s1)) in enumerate(zip(p.stop, p.supports.tolist())):
        assert touches(k, s0), f"disk {k} ({stop}) does not touch support {s0}"
        if s1 != granpack.NO_SUPPORT:
            assert touches(k, s1), f"disk {k} ({stop}) does not touch support {s1}"
        if stop == "floor":
            assert granpack.FLOOR in (s0, s1)
        elif stop == "wall":
            assert s0 >= 0 and s1 in (granpack.LEFT_WALL, granpack.RIGHT_WALL)
        elif stop == "perched":
            assert s0 >= 0 and s1 == granpack.NO_SUPPORT
        else:
            assert s0 >= 0 and s1 >= 0
            lo, hi = sorted((c[s0, 0], c[s1, 0]))
            assert lo - rel <= c[k, 0] <= hi + rel, f"disk {k} not bracketed"


def test_settled_random_scenes_stand_by_the_oracle():
    """Every box scene ends stable (by the independent oracle); on an open floor only a
    frictionless, cohesionless heap may end unstable, and says why ("no_stable_heap")."""
    rng = np.random.default_rng(7)
    done = {"converged": 0, "moved": 0, "theta0": 0, "descent": 0}
    for _ in range(40):
        r, x, kw = random_scene(rng, 50)
        p = granpack.deposit(r, x, **kw)
        for rot in ("locked", "free"):
            q, rec = settle(p, rotation=rot, max_rounds=40)
            assert_settled_geometry(q)
            assert np.array_equal(q.radii, p.radii)
            st, unb = oracle.check(q, rot)
            assert st == rec.converged == rec.final.stable, (kw, rot, rec, unb)
            assert abs(unb - rec.unbalanced[-1]) <= 1e-9
            assert (rec.stop_reason == "stable") == rec.converged
            open_frictionless = not q.walls and q.theta == 0 and q.cohesion == 0
            if open_frictionless:
                assert rec.stop_reason in ("stable", "no_stable_heap"), (kw, rot, rec)
            else:
                assert rec.converged, (kw, rot, rec)
            done["converged"] += rec.converged
            done["moved"] += not np.array_equal(q.centers, p.centers)
            done["theta0"] += rec.converged and kw["theta"] == 0.0
            done["descent"] += int(rec.steps.sum() > 0)
    # Measured: 76 of 80 settled by the rounds alone (16 of the 18 at theta 0); the descent
    # finishes the rest except on open frictionless floors.
    assert done["moved"] >= 20 and done["descent"] >= 1, done


def test_settling_a_friction_pile_converges():
    p = granpack.pack(400, "S", theta=0.4, seed=1)
    assert not stability.check(p).stable
    for rot in ("locked", "free"):
        q, rec = settle(p, rotation=rot)
        assert rec.converged and stability.check(q, rotation=rot).stable
        assert rec.released[0] == 0 and rec.released[1:].min() > 0
        assert rec.unbalanced[0] > 0 and rec.unbalanced[-1] == 0
        assert np.all(np.diff(rec.time) >= 0)
        assert q.height < p.height  # towers come down
        assert_settled_geometry(q)


def test_a_stable_packing_is_left_alone():
    c = [(0.05 + 0.1 * i, 0.05) for i in range(10)]
    p = granpack.Packing(np.array(c), np.full(10, 0.05), np.zeros(10, np.int8),
                         np.tile([granpack.FLOOR, granpack.NO_SUPPORT], (10, 1)),
                         dict(width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, n=10))
    q, rec = settle(p)
    assert q == p and rec.rounds == 0 and rec.converged


def test_resting_on_follows_supports_transitively():
    sup = np.array([[-1, -4], [-1, -4], [0, 1], [2, -4], [1, -1], [4, 3]])
    p = granpack.Packing(np.zeros((6, 2)), np.ones(6), np.zeros(6, np.int8), sup,
                         dict(width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, n=6))
    assert resting_on(p, np.array([0])).tolist() == [0, 2, 3, 5]
    assert resting_on(p, np.array([4])).tolist() == [4, 5]


def test_progress_is_called_every_round():
    p = granpack.pack(150, "S", theta=0.4, seed=2)
    calls = []
    q, rec = settle(p, progress=lambda k, row: calls.append((k, row["released"])))
    assert [k for k, _ in calls] == list(range(1, rec.rounds + 1))
    assert [n for _, n in calls] == rec.released[1:].tolist()


def test_bad_input():
    p = granpack.pack(20, "S", theta=0.4, seed=0)
    with pytest.raises(ValueError, match="rotation"):
        settle(p, rotation="roll")
    with pytest.raises(ValueError, match="max_rounds"):
        settle(p, max_rounds=0)
    with pytest.raises(ValueError, match="no disks"):
        settle(p.first(0))


def test_pack_settle_and_the_scene_stage(tmp_path):
    p = granpack.pack(120, "S", theta=0.4, seed=3, settle="locked")
    assert p.params["settle"]["converged"] and stability.check(p).stable
    assert p.settle_record.final.stable
    with pytest.raises(ValueError, match="settle"):
        granpack.pack(10, "S", settle="rolled")
    from granpack import runner, scene

    sc = scene.from_dict({"pack": {"n": 80, "theta": 0.4, "seed": 1},
                          "settle": {"rotation": "free", "max_rounds": 50},
                          "figures": {"draw": ["settle", "rigid"], "dpi": 40}})
    summary = runner.run(sc, tmp_path, quiet=True)
    s = summary["settle"]
    assert s["rotation"] == "free" and s["rounds"] == len(s["released"])
    assert s["converged"] == (s["stop_reason"] == "stable")
    assert s["unbalanced_before"] > 10 * s["unbalanced_after"]
    assert (tmp_path / "settle.json").is_file() and (tmp_path / "rigid.png").is_file()
    assert (tmp_path / "settle.png").is_file()
    for bad, key in (({"rotation": "spin"}, "settle.rotation"), ({"max_rounds": 0}, "settle.max_rounds"),
                     ({"max_steps": 0}, "settle.max_steps"),
                     ({"rounds": 3}, "settle.rounds")):
        with pytest.raises(ValueError, match=key):
            scene.from_dict({"pack": {"n": 5}, "settle": bad})
    with pytest.raises(ValueError, match="needs a \\[settle\\] table"):
        scene.from_dict({"pack": {"n": 5}, "figures": {"draw": ["settle"]}})


def test_sweep_axis_settle():
    from granpack import sweep

    sw = sweep.from_dict({"base": {"pack": {"n": 60, "theta": 0.4}, "settle": {}},
                          "axes": {"settle.rotation": ["locked", "free"]}, "seeds": 1})
    rows = [sweep.run_task(sw.base, t) for t in sw.tasks]
    assert all(r["error"] == "" for r in rows), rows
    assert {r["settle.rotation"] for r in rows} == {"locked", "free"}
    assert all(r["settle_unbalanced_before"] > r["settle_unbalanced_after"] for r in rows)


def test_a_settled_packing_saves_loads_and_takes_a_layer(tmp_path):
    """After settling a disk may rest on one placed after it: Packing, its files and a layered
    deposit on top must all accept that (they once required supports to point backwards)."""
    p = granpack.pack(400, "S", theta=0.4, seed=1)
    q, rec = settle(p, rotation="locked")
    rows = np.arange(q.n)[:, None]
    assert (q.supports > rows).any(), "this scene no longer rests a disk on a later one"
    for name in ("q.csv", "q.npz"):
        assert granpack.Packing.load(q.save(tmp_path / name)) == q
    top = granpack.deposit(np.full(50, 0.02), np.linspace(0.05, 0.95, 50), onto=q, theta=0.4)
    assert top.n == q.n + 50 and np.array_equal(top.supports[:q.n], q.supports)
    assert_settled_geometry(top)


def _cradle(gap, theta, *, walls=True, extra=()):
    """Two floor disks 2 gap apart, a third cradled on them (supports recorded), and optional
    extra floor disks at the abscissae `extra`; r = 0.05 in a box of width 1."""
    r, dx = 0.05, 0.05 + gap
    c = [(0.5 - dx, r), (0.5 + dx, r), (0.5, r + math.sqrt(4 * r * r - dx * dx))] + \
        [(x, r) for x in extra]
    n = len(c)
    sup = np.tile([granpack.FLOOR, granpack.NO_SUPPORT], (n, 1))
    sup[2] = (0, 1)
    stop = np.zeros(n, np.int8)
    stop[2] = 3
    return granpack.Packing(np.array(c), np.full(n, r), stop, sup,
                            dict(width=1.0, theta=theta, cohesion=0.0, gs=1.0, walls=walls, n=n))


@pytest.mark.parametrize("rotation", ["locked", "free"])
@pytest.mark.parametrize("gap, theta", [(0.02, 0.0), (0.045, 0.0), (0.045, 0.6)])
def test_a_cradle_pushed_apart_opens_along_the_floor(gap, theta, rotation):
    """The floor disks slide (or roll) outwards to the walls, the top disk falls to the floor.
    A narrow cradle leaves the imbalance on the floor disks, a wide one (alpha > 45 deg) on the
    top disk (its supports are wedged apart once it is stuck); at theta 0.6 with rotation free
    the floor disks carry only a moment: they roll away by the sign of -M/r."""
    p = _cradle(gap, theta)
    if stability.check(p, rotation=rotation).stable:
        assert rotation == "locked" and theta > 0
        return
    q, rec = settle(p, rotation=rotation)
    assert rec.converged and oracle.check(q, rotation)[0]
    assert q.centers.tolist() == [[0.05, 0.05], [1.0 - 0.05, 0.05], [0.5, 0.05]]
    assert q.stop.tolist() == ["floor"] * 3
    assert q.supports.tolist() == [[granpack.FLOOR, granpack.NO_SUPPORT]] * 3
    assert_settled_geometry(q)


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_sliding_floor_disk_stops_at_the_first_disk_it_meets(rotation):
    q, rec = settle(_cradle(0.02, 0.0, extra=[0.2, 0.1]), rotation=rotation)
    assert rec.converged and oracle.check(q, rotation)[0]
    r = 0.05
    assert np.allclose(q.centers[:3], [[0.2 + 2 * r, r], [1 - r, r], [0.5, r]], rtol=0, atol=1e-15)
    assert q.centers[3:].tolist() == [[0.2, r], [0.1, r]]  # balanced: they stay
    assert_settled_geometry(q)


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_on_an_open_floor_a_disk_slides_one_diameter_per_round(rotation):
    q, rec = settle(_cradle(0.02, 0.0, walls=False), rotation=rotation)
    r, dx = 0.05, 0.07
    assert rec.converged and rec.rounds == 1
    assert np.allclose(q.centers, [[0.5 - dx - 2 * r, r], [0.5 + dx + 2 * r, r], [0.5, r]],
                       rtol=0, atol=1e-15)


def _slide_oracle(c, r, width, walls, order, slide):
    """Where each disk of `order` (all on the floor) ends, sliding in turn by brute force: the
    first disk whose circle its path y = r meets (every other disk where it is now), a wall,
    or one diameter on an open floor; blocked at once by a disk it touches on that side."""
    c = [list(map(float, p)) for p in c]
    for i, s in zip(order, slide):
        x, ri = c[i][0], float(r[i])
        run = ((width - ri - x) if s > 0 else (x - ri)) if walls else 2 * ri
        for j in range(len(r)):
            if j == i or s == 0:
                continue
            dx, dy, reach = s * (c[j][0] - x), c[j][1] - ri, ri + float(r[j])
            if dx <= 0 or abs(dy) >= reach:
                continue
            if math.hypot(dx, dy) - reach <= 1e-9 * reach:
                run = 0.0
            else:
                run = min(run, dx - math.sqrt(reach * reach - dy * dy))
        if s != 0 and run > 0:
            c[i][0] = x + s * run
        c[i][1] = ri
    return np.array(c)


def test_slide_geometry_matches_a_brute_force_oracle():
    rng = np.random.default_rng(11)
    checked = {"moved": 0, "blocked": 0, "walls": 0}
    for trial in range(150):
        walls = bool(rng.random() < 0.6)
        width, n = 1.0, int(rng.integers(2, 14))
        r, c = [], []
        while len(r) < n:  # floor disks and some low disks above, none overlapping
            ri = float(rng.uniform(0.01, 0.06))
            y = ri if rng.random() < 0.7 else float(rng.uniform(ri, 4 * ri + 0.05))
            x = float(rng.uniform(ri, width - ri))
            if all(math.hypot(x - a, y - b) >= ri + rb for (a, b), rb in zip(c, r)):
                r.append(ri)
                c.append((x, y))
        r, c = np.array(r), np.array(c)
        if rng.random() < 0.3:  # make exact contacts: put a floor disk against its neighbour
            fl = np.flatnonzero(np.abs(c[:, 1] - r) == 0)
            if fl.size >= 2:
                a, b = sorted(fl[:2], key=lambda k: c[k, 0])
                dy = r[b] - r[a]
                c[b, 0] = c[a, 0] + math.sqrt((r[a] + r[b]) ** 2 - dy * dy)
                if c[b, 0] + r[b] > width or any(
                        k != b and math.hypot(*(c[b] - c[k])) < r[b] + r[k] - 1e-12 for k in range(n)):
                    continue
        floor = np.flatnonzero(c[:, 1] == r)
        if floor.size == 0:
            continue
        rel = rng.permutation(floor)[:int(rng.integers(1, floor.size + 1))]
        slide = rng.integers(-1, 2, rel.size).astype(np.int8)
        cen, stop, sup = granpack._core.refall(
            c, r, np.zeros(n, np.int8), np.tile([granpack.FLOOR, granpack.NO_SUPPORT], (n, 1)),
            width, 0.0, 0.0, 1.0, walls, rel.astype(np.int64), np.zeros(rel.size, np.uint8),
            slide=slide)
        want = _slide_oracle(c, r, width, walls, rel.tolist(), slide.tolist())
        assert np.allclose(cen, want, rtol=0, atol=1e-12), (trial, cen - want)
        assert np.all(stop[rel] == 0) and np.all(sup[rel] == [granpack.FLOOR, granpack.NO_SUPPORT])
        moved = cen[rel, 0] != c[rel, 0]
        checked["moved"] += int(moved.sum())
        checked["blocked"] += int((~moved & (slide != 0)).sum())
        checked["walls"] += int(walls and np.any(np.isclose(cen[rel, 0], r[rel])
                                                 | np.isclose(cen[rel, 0], width - r[rel])))
    assert checked["moved"] > 100 and checked["blocked"] > 20 and checked["walls"] > 10, checked


def test_refall_slide_bad_input():
    p = _cradle(0.02, 0.0)
    args = (p.centers, p.radii, p.stop_code, p.supports, 1.0, 0.0, 0.0, 1.0, True,
            np.array([0, 1], np.int64), np.zeros(2, np.uint8))
    for bad, what in (([1], "same length"), ([0, 2], r"slide\[1\] = 2"), ([-3, 0], r"slide\[0\]"),
                      ([257, 0], r"slide\[0\] = 257"), ([0.5, 0], "integers"),
                      (["a", "b"], "integers"), ([[0, 1]], "1-D")):
        with pytest.raises(ValueError, match=what):
            granpack._core.refall(*args, slide=np.array(bad))
    cen, _, _ = granpack._core.refall(*args, slide=[-1, 1])
    assert cen[0, 0] == 0.05 and cen[1, 0] == 0.95


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_row_pushed_apart_opens_from_its_outer_ends(rotation):
    """Two touching pairs on a frictionless floor, a disk cradled between them: each pair is
    pushed to its wall as a block (the outer disk first), the top disk falls to the floor."""
    r = 0.05
    p = _cradle(0.02, 0.0, extra=[0.5 - 0.07 - 2 * r, 0.5 + 0.07 + 2 * r])
    q, rec = settle(p, rotation=rotation)
    assert rec.converged and oracle.check(q, rotation)[0]
    assert np.allclose(q.centers, [[3 * r, r], [1 - 3 * r, r], [0.5, r], [r, r], [1 - r, r]],
                       rtol=0, atol=1e-15)
    assert rec.rounds <= ROW_ROUNDS[rotation], rec


ROW_ROUNDS = {"locked": 2, "free": 2}  # measured: the pairs move as blocks in round 2


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_frictionless_pile_settles(rotation):
    """pack(400, "S", theta=0) does not settle by the rounds alone: disks inside the pile pushed
    sideways stay where SPEC 3 puts them back (measured: unbalanced 0.09 to 0.46 left). The
    descent finishes it: stable by the oracle, every step lowering the potential energy."""
    p = granpack.pack(400, "S", theta=0.0, seed=1)
    q, rec = settle(p, rotation=rotation, max_rounds=30)
    assert rec.converged and rec.stop_reason == "stable", rec
    assert rec.steps.sum() > 0
    assert oracle.check(q, rotation)[0]
    assert_settled_geometry(q)
    energy = lambda pk: float((pk.radii**2 * pk.centers[:, 1]).sum())  # noqa: E731
    assert energy(q) < energy(p)


def test_released_floor_disks_go_first_outer_ends_first():
    from granpack.settle import _order

    r = 0.05
    xs = [0.9, 0.1, 0.5, 0.3, 0.7]
    c = [(x, r) for x in xs] + [(0.6, 0.2), (0.2, 0.15)]
    p = granpack.Packing(np.array(c), np.full(7, r), np.zeros(7, np.int8),
                         np.tile([granpack.FLOOR, granpack.NO_SUPPORT], (7, 1)),
                         dict(width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, n=7))
    floor = np.array([True] * 5 + [False] * 2)
    direction = np.array([1, -1, 0, -1, 1, 1, -1], np.int8)
    order, slide = _order(p, np.arange(7), floor, direction)
    # the one that stays, then -x left-most first, +x right-most first, then the rest lowest first
    assert order.tolist() == [2, 1, 3, 0, 4, 6, 5]
    assert slide.tolist() == [0, -1, -1, 1, 1, 0, 0]


def _refall(p, order, frictionless=None, **kw):
    order = np.asarray(order, np.int64)
    fr = np.ones(order.size, np.uint8) if frictionless is None else np.asarray(frictionless, np.uint8)
    return granpack._core.refall(p.centers, p.radii, p.stop_code, p.supports, p.width, p.theta,
                                 p.cohesion, p.gs, p.walls, order, fr, **kw)


def test_a_pivoting_disk_leaves_its_cradle_over_the_support_on_that_side():
    """The cradled disk turns about its support on the pivot side to just past the top of it,
    then rolls down the far side to the floor; without a pivot it stays in its cradle."""
    p = _cradle(0.0, 0.0)  # floor disks at 0.45 and 0.55 touching, the third on top of both
    r = 0.05
    for s, x, b in ((1, 0.55 + 2 * r, 1), (-1, 0.45 - 2 * r, 0)):
        cen, stop, sup = _refall(p, [2], pivot=[s])
        assert np.allclose(cen[2], [x, r], rtol=0, atol=1e-12), (s, cen[2])
        assert sup[2].tolist() == [b, granpack.FLOOR]  # on the floor against the one it passed
        assert np.array_equal(cen[:2], p.centers[:2])
    for piv in ([0], None):
        cen, _, sup = _refall(p, [2], pivot=piv)
        assert np.array_equal(cen, p.centers) and sup[2].tolist() == [0, 1]


def test_a_pivot_is_blocked_by_a_wall_and_by_a_disk_in_the_way():
    r = 0.05
    p = _cradle(0.0, 0.0)
    # the right support against the right wall: past its top is outside the box
    c = p.centers.copy()
    c[:, 0] += 0.95 - c[1, 0]
    walled = granpack.Packing(c, p.radii, p.stop_code, p.supports, p.params, p.draws)
    cen, _, _ = _refall(walled, [2], pivot=[1])
    assert np.allclose(cen, walled.centers, rtol=0, atol=1e-12)  # back in its cradle
    # a held disk touching the cradled one on the right, level with it
    q = _cradle(0.0, 0.0, extra=[])
    c = np.vstack([q.centers, [q.centers[2, 0] + 2 * r, q.centers[2, 1]]])
    sup = np.vstack([q.supports, [1, granpack.NO_SUPPORT]])
    blocked = granpack.Packing(c, np.full(4, r), np.r_[q.stop_code, 2].astype(np.int8), sup, q.params)
    cen, _, _ = _refall(blocked, [2], pivot=[1])
    assert np.allclose(cen, blocked.centers, rtol=0, atol=1e-12)
    cen, _, _ = _refall(blocked, [2], pivot=[-1])  # the other way is free: it touches, moves away
    assert np.allclose(cen[2], [0.45 - 2 * r, r], rtol=0, atol=1e-12)


def test_pivot_blocking_matches_a_brute_force_arc_oracle():
    """A third disk placed at random beside a cradle blocks the turn iff it overlaps some point
    of the densely sampled arc after its start (trials within 1e-6 of grazing it are skipped);
    a third of them touch the turning disk where it starts (they block iff it turns into them)."""
    rng = np.random.default_rng(5)
    base = _cradle(0.01, 0.0)
    A, B, C = base.centers[:3]
    r = 0.05
    counts = {"blocked": 0, "free": 0, "touching": 0}
    for _ in range(450):
        rf = float(rng.uniform(0.01, 0.08))
        s = int(rng.choice([-1, 1]))
        piv = B if s > 0 else A
        phi0 = math.atan2(C[1] - piv[1], C[0] - piv[0])
        a, w = rng.uniform(*sorted((phi0, math.pi / 2))), rng.uniform(0, 2 * math.pi)  # near the arc
        f = piv + 2 * r * np.array([math.cos(a), math.sin(a)]) + \
            (r + rf + rng.uniform(-0.03, 0.03)) * np.array([math.cos(w), math.sin(w)])
        touching = rng.random() < 1 / 3
        if touching:
            f = C + (r + rf) * np.array([math.cos(w), math.sin(w)])
        if min(np.hypot(*(f - z)) - r - rf for z in (A, B) + (() if touching else (C,))) < 1e-9 \
                or f[1] < rf:
            continue
        phi = np.linspace(phi0, math.pi / 2 - s * 1e-3, 20001)[1:]
        arc = piv + 2 * r * np.c_[np.cos(phi), np.sin(phi)]
        gap = float((np.hypot(*(arc - f).T) - r - rf).min())
        if abs(gap) < (1e-9 if touching else 1e-6):
            continue
        c = np.vstack([base.centers, f])
        p = granpack.Packing(c, np.r_[base.radii, rf], np.r_[base.stop_code, 0].astype(np.int8),
                             np.vstack([base.supports, [granpack.FLOOR, granpack.NO_SUPPORT]]),
                             base.params)
        cen, _, _ = _refall(p, [2], pivot=[s])
        moved = not np.allclose(cen[2], C, rtol=0, atol=1e-12)
        assert moved == (gap > 0), (f, rf, s, gap, cen[2])
        counts["free" if moved else "blocked"] += 1
        counts["touching"] += touching
    assert counts["blocked"] > 30 and counts["free"] > 30 and counts["touching"] > 30, counts


def test_refall_pivot_bad_input():
    p = _cradle(0.02, 0.0)
    args = (p.centers, p.radii, p.stop_code, p.supports, 1.0, 0.0, 0.0, 1.0, True,
            np.array([2], np.int64), np.ones(1, np.uint8))
    for bad, what in (([1, 0], "pivot must be a 1-D array of the same length"),
                      ([2], r"pivot\[0\] = 2"), ([257], r"pivot\[0\] = 257"), ([0.5], "pivot must hold integers")):
        with pytest.raises(ValueError, match=what):
            granpack._core.refall(*args, pivot=np.array(bad))


def _pushed_cradle(theta):
    """A big disk between the left wall and a cradled disk pushes it to the right (rotation
    either way); the cradle's right support is held by a floor disk against the right wall."""
    r, rd = 0.05, 0.16
    cc = (0.35, r + math.sqrt(3) * r)
    dx = cc[0] - rd
    c = np.array([(0.3, r), (0.4, r), cc, (rd, cc[1] + math.sqrt((r + rd) ** 2 - dx * dx)), (0.5, r)])
    sup = np.array([[granpack.FLOOR, granpack.NO_SUPPORT]] * 2 + [[0, 1], [2, granpack.LEFT_WALL],
                                                                    [granpack.FLOOR, granpack.NO_SUPPORT]])
    return granpack.Packing(c, np.array([r, r, r, rd, r]), np.array([0, 0, 3, 2, 0], np.int8), sup,
                            dict(width=0.55, theta=theta, cohesion=0.0, gs=1.0, walls=True, n=5))


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_a_cradled_disk_pushed_sideways_leaves_its_cradle_on_the_push_side(rotation):
    p = _pushed_cradle(0.2)
    res = stability.check(p, rotation=rotation)
    assert 2 in res.unstable and res.imbalance[2, 0] > 0  # pushed to +x
    q, rec = settle(p, rotation=rotation)
    assert rec.converged and rec.rounds == 1 and oracle.check(q, rotation)[0]
    r = 0.05
    assert np.allclose(q.centers[2], [0.45, r + math.sqrt(3) * r], rtol=0, atol=1e-12)
    assert q.supports[2].tolist() == [1, 4] and q.stop[2] == "cradled"
    assert_settled_geometry(q)


def test_a_disk_perched_on_top_pivots_off_on_the_drive_side():
    r = 0.05
    c = np.array([(0.5, r), (0.5, 3 * r)])
    p = granpack.Packing(c, np.full(2, r), np.array([0, 2], np.int8),
                         np.array([[granpack.FLOOR, granpack.NO_SUPPORT], [0, granpack.NO_SUPPORT]]),
                         dict(width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, n=2))
    for s in (1, -1):
        cen, _, sup = _refall(p, [1], pivot=[s])
        assert np.allclose(cen[1], [0.5 + s * 2 * r, r], rtol=0, atol=1e-12), (s, cen[1])
    cen, _, _ = _refall(p, [1], pivot=[0])
    assert np.array_equal(cen, c)  # on top: the fall alone leaves it there


def test_a_cycling_pile_is_finished_by_the_descent():
    """This box pile (rotation free) repeats a state in the rounds: without detecting it,
    settling ran all 200 rounds at unbalanced 0.052 (measured); the repeated state escalates,
    the rounds end, and the descent takes it to a stable packing."""
    p = granpack.pack(150, "S", r_max=0.05, theta=0.0, drop_window=(0.45, 0.55), seed=9)
    q, rec = settle(p, rotation="free", max_rounds=40)
    assert rec.converged and rec.steps.sum() > 0, rec
    assert rec.steps[:rec.rounds - np.count_nonzero(rec.steps) + 1].sum() == 0  # rounds first
    assert oracle.check(q, "free")[0]
    assert_settled_geometry(q)


def test_stuck_depth_counts_rounds_without_moving_and_repeated_states():
    from granpack.settle import _stuck_depth

    n = 4
    c = np.zeros((n, 2))
    depth, seen, cycled = np.zeros(n, np.int64), {}, np.zeros(n, bool)
    _stuck_depth(depth, np.array([0, 1]), c, np.full((n, 2), np.nan), seen, cycled)
    assert depth.tolist() == [0, 0, 0, 0]  # first seen: not stuck
    _stuck_depth(depth, np.array([0, 1]), c, c.copy(), seen, cycled)
    _stuck_depth(depth, np.array([0, 1]), c, c.copy(), seen, cycled)
    assert depth.tolist() == [2, 2, 0, 0] and not cycled.any()
    # disk 1 moves while it is not unstable, then is unstable at its new place: from 0 again
    c1 = c.copy()
    c1[1] = (1.0, 0.0)
    _stuck_depth(depth, np.array([0]), c1, c, seen, cycled)
    assert depth.tolist() == [3, 0, 0, 0]
    _stuck_depth(depth, np.array([0, 1]), c1, c1.copy(), seen, cycled)
    assert depth.tolist() == [4, 1, 0, 0]
    # a state that comes back (disks 2 and 3 moved away and back): one deeper than then
    c2 = c1.copy()
    c2[2:] = (5.0, 5.0)
    _stuck_depth(depth, np.array([2, 3]), c2, c1, seen, cycled)
    assert depth[2:].tolist() == [0, 0]
    c3 = c1.copy()
    c3[2:] = (6.0, 6.0)
    _stuck_depth(depth, np.array([2, 3]), c3, c2, seen, cycled)
    _stuck_depth(depth, np.array([2, 3]), c2, c3, seen, cycled)
    assert depth[2:].tolist() == [1, 1] and cycled.tolist() == [False, False, True, True]
    _stuck_depth(depth, np.array([2, 3]), c3, c2, seen, cycled)
    _stuck_depth(depth, np.array([2, 3]), c2, c3, seen, cycled)
    assert depth[2:].tolist() == [2, 2]


def test_a_check_cut_short_by_the_time_limit_ends_settle_with_what_it_had(monkeypatch):
    """A round's check that runs past the time limit (HiGHS stops it) ends settle with a
    StabilityError carrying the packing and record as last checked; a check that fails for
    another reason carries them too."""
    import time

    from granpack import stability

    p = granpack.pack(200, "S", theta=0.2, seed=4)
    real = stability.check
    calls = []

    def slow(packing, **kw):
        calls.append(kw.get("time_limit"))
        if len(calls) == 2:  # the first round's check: past the limit, as HiGHS would stop
            time.sleep(kw["time_limit"] + 0.01)
            raise stability.StabilityError("HiGHS could not decide the stability LP: status "
                                           "'Time limit reached'")
        return real(packing, **kw)

    monkeypatch.setattr(stability, "check", slow)
    with pytest.raises(stability.StabilityError, match="not stable within time_limit=2") as e:
        settle(p, time_limit=2)
    assert e.value.packing == p and e.value.record.rounds == 0
    assert calls[1] < 2  # the round's check had only what was left of the limit
    calls.clear()

    def broken(packing, **kw):
        calls.append(1)
        if len(calls) == 2:
            raise stability.StabilityError("HiGHS could not solve the slack LP: status 'Unknown'")
        return real(packing, **kw)

    monkeypatch.setattr(stability, "check", broken)
    with pytest.raises(stability.StabilityError, match="Unknown") as e:
        settle(p, time_limit=600)
    assert e.value.packing == p and e.value.record.stop_reason == "error"
