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
    rng = np.random.default_rng(7)
    done = {"converged": 0, "moved": 0}
    for _ in range(40):
        r, x, kw = random_scene(rng, 50)
        kw["theta"] = max(kw["theta"], 0.2)  # a frictionless floor cannot hold a pushed row
        p = granpack.deposit(r, x, **kw)
        for rot in ("locked", "free"):
            q, rec = settle(p, rotation=rot, max_rounds=40)
            assert_settled_geometry(q)
            assert np.array_equal(q.radii, p.radii)
            st, unb = oracle.check(q, rot)
            assert st == rec.converged == rec.final.stable, (kw, rot, rec, unb)
            assert abs(unb - rec.unbalanced[-1]) <= 1e-9
            assert rec.stop_reason in ("stable", "stalled", "max_rounds")
            assert (rec.stop_reason == "stable") == rec.converged
            done["converged"] += rec.converged
            done["moved"] += not np.array_equal(q.centers, p.centers)
    assert done["converged"] >= 60 and done["moved"] >= 20, done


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
