"""Test helpers: random deposition scenes, and the invariant checks of SPEC section 3."""
import math

import numpy as np
import granpack


def random_scene(rng: np.random.Generator, n_max: int = 250):
    """Radii, drops and keyword arguments for one random replay: mono or polydisperse up to 1:20,
    theta in {0, 0.2, 0.4, 1.0}, C in {0, 0.003, 0.05}, narrow and wide boxes, walls on and off,
    drop windows, and lattice-rounded drops (which make exact multi-contacts)."""
    n = int(rng.integers(1, n_max + 1))
    ratio = float(rng.choice([1, 1, 2, 4, 20]))
    width = float(rng.choice([0.3, 1.0, 3.0]))
    r_max = width * float(rng.choice([0.02, 0.05, 0.1]))
    r = r_max * (np.ones(n) if ratio == 1 else rng.uniform(1 / ratio, 1, n))
    lo, hi = 0.0, width
    if rng.random() < 0.3:  # a drop window, as for heaps
        lo = rng.uniform(0, 0.6 * width)
        hi = lo + rng.uniform(0, 0.3 * width)
    x_lo, x_hi = np.maximum(lo, r), np.minimum(hi, width - r)
    narrow = x_lo > x_hi
    x_lo[narrow], x_hi[narrow] = r[narrow], width - r[narrow]
    x = x_lo + rng.random(n) * (x_hi - x_lo)
    if rng.random() < 0.2:
        x = np.clip(np.round(x / r_max) * r_max, r, width - r)
    kw = dict(width=width, theta=float(rng.choice([0.0, 0.2, 0.4, 1.0])),
              cohesion=float(rng.choice([0.0, 0.003, 0.05])), walls=bool(rng.random() < 0.7))
    return r, x, kw


def check_invariants(p: granpack.Packing, rel: float = 1e-9) -> None:
    """No overlap, inside the box, every disk touching what its stop reason says, and the
    Coulomb inequality HS <= S for perched disks."""
    from scipy.spatial import cKDTree

    c, r = p.centers, p.radii
    scale = max(p.width, float(np.abs(c).max()) if p.n else 1.0)
    assert np.all(c[:, 1] - r >= -rel * scale), "a disk is below the floor"
    if p.walls:
        assert np.all(c[:, 0] - r >= -rel * scale), "a disk is through the left wall"
        assert np.all(c[:, 0] + r <= p.width + rel * scale), "a disk is through the right wall"
    pairs = cKDTree(c).query_pairs(2 * r.max(), output_type="ndarray")
    if len(pairs):
        i, j = pairs.T
        gap = np.hypot(*(c[i] - c[j]).T) - (r[i] + r[j])
        assert gap.min() >= -rel * (r[i] + r[j]).max(), f"overlap {gap.min():.3g}"

    def touches(k, s):
        if s == granpack.FLOOR:
            return abs(c[k, 1] - r[k]) <= rel * scale
        if s == granpack.LEFT_WALL:
            return abs(c[k, 0] - r[k]) <= rel * scale
        if s == granpack.RIGHT_WALL:
            return abs(p.width - c[k, 0] - r[k]) <= rel * scale
        assert 0 <= s < k, f"disk {k} supported by a later disk {s}"
        return abs(math.dist(c[k], c[s]) - r[k] - r[s]) <= rel * (r[k] + r[s])

    stop = p.stop
    expect_second = {"floor": None, "wall": (granpack.LEFT_WALL, granpack.RIGHT_WALL),
                     "perched": (granpack.NO_SUPPORT,), "cradled": None}
    for k in range(p.n):
        s0, s1 = (int(v) for v in p.supports[k])
        assert touches(k, s0), f"disk {k} ({stop[k]}) does not touch support {s0}"
        if s1 != granpack.NO_SUPPORT:
            assert touches(k, s1), f"disk {k} ({stop[k]}) does not touch support {s1}"
        if stop[k] == "floor":
            assert granpack.FLOOR in (s0, s1) and touches(k, granpack.FLOOR)
        elif stop[k] == "cradled":
            assert s0 >= 0 and s1 >= 0
            lo, hi = sorted((c[s0, 0], c[s1, 0]))
            assert lo - rel * scale <= c[k, 0] <= hi + rel * scale, f"disk {k} not bracketed"
        else:
            assert s0 >= 0 and s1 in expect_second[stop[k]]
        if stop[k] == "perched":
            dx, dy = c[k] - c[s0]
            a = math.atan2(abs(dx), dy)
            w = p.gs * math.pi * r[k] ** 2
            assert w * math.sin(a) <= w * math.cos(a) * math.tan(p.theta) + p.cohesion + 1e-12 * w
