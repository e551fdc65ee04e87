"""Test helpers: random deposition scenes, and the invariant checks of SPEC section 3."""
import ctypes
import math
import platform
import sys
import time
from importlib import metadata

import numpy as np
import pytest

import granpack
from granpack.packing import Packing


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


def hand_packing(centers, radii, width=1.0, walls=True):
    """A packing built by hand: every disk 'floor' with no recorded support."""
    n = len(radii)
    return Packing(np.asarray(centers, float), np.asarray(radii, float), np.zeros(n, np.int8),
                   np.full((n, 2), granpack.NO_SUPPORT), dict(width=width, walls=walls, theta=0.0,
                                                               cohesion=0.0, gs=1.0))


ULP = 2.0 ** -52


def scene_scale(p: granpack.Packing) -> float:
    """The packing's largest |x| + r, y + r (and width, with walls): what its coordinates resolve."""
    if p.n == 0:
        return p.width if p.walls else 0.0
    ext = max(float((np.abs(p.centers[:, 0]) + p.radii).max()),
              float((np.abs(p.centers[:, 1]) + p.radii).max()))
    return max(ext, p.width) if p.walls else ext


def touch_tol(r_sum, scale):
    """The touching rule of docs/limits.md, written out here: 1e-9 (r_i + r_j) + 64 units of
    2^-52 of the scene scale (a boundary counts as radius 0)."""
    return 1e-9 * r_sum + 64 * ULP * scale


def check_invariants(p: granpack.Packing, contacts: bool = True) -> None:
    """No overlap, inside the box, every disk touching what its stop reason says, and the
    Coulomb inequality HS <= S for perched disks -- all to the touching rule, relative to the
    disks' own sizes (plus what the scene's coordinates can resolve). With ``contacts``, every
    recorded support is among ``p.contacts()``."""
    from scipy.spatial import cKDTree

    c, r = p.centers, p.radii
    if p.n == 0:
        return
    scale = scene_scale(p)
    tol_r = touch_tol(r, scale)
    assert np.all(c[:, 1] - r >= -tol_r), "a disk is below the floor"
    if p.walls:
        assert np.all(c[:, 0] - r >= -tol_r), "a disk is through the left wall"
        assert np.all(c[:, 0] + r <= p.width + tol_r), "a disk is through the right wall"
    pairs = cKDTree(c).query_pairs(2 * float(r.max()), output_type="ndarray")  # holds every touching pair
    if len(pairs):
        i, j = pairs.T
        gap = np.hypot(*(c[i] - c[j]).T) - (r[i] + r[j])
        bad = gap < -touch_tol(r[i] + r[j], scale)
        assert not bad.any(), (f"overlap {gap[bad].min():.3g} between {i[bad][0]} and {j[bad][0]} "
                               f"(radii {r[i[bad][0]]:.3g}, {r[j[bad][0]]:.3g})")

    def touches(k, s):
        if s == granpack.FLOOR:
            return abs(c[k, 1] - r[k]) <= touch_tol(r[k], scale)
        if s == granpack.LEFT_WALL:
            return abs(c[k, 0] - r[k]) <= touch_tol(r[k], scale)
        if s == granpack.RIGHT_WALL:
            return abs(p.width - c[k, 0] - r[k]) <= touch_tol(r[k], scale)
        assert 0 <= s < k, f"disk {k} supported by a later disk {s}"
        return abs(math.dist(c[k], c[s]) - r[k] - r[s]) <= touch_tol(r[k] + r[s], scale)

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
            tol = touch_tol(r[k], scale)
            assert lo - tol <= c[k, 0] <= hi + tol, f"disk {k} not bracketed"
        else:
            assert s0 >= 0 and s1 in expect_second[stop[k]]
        if stop[k] == "perched":
            dx, dy = c[k] - c[s0]
            a = math.atan2(abs(dx), dy)
            w = p.gs * math.pi * r[k] ** 2
            assert w * math.sin(a) <= w * math.cos(a) * math.tan(p.theta) + p.cohesion + 1e-12 * w
    if contacts:
        missing = missing_supports(p)
        assert not missing, f"{len(missing)} supports are not contacts, e.g. {missing[:3]}"


def missing_supports(p: granpack.Packing) -> list:
    """Recorded supports (disk k, support s) that ``p.contacts()`` does not list."""
    con = p.contacts()
    have = set(zip(con.i.tolist(), con.j.tolist()))
    out = []
    for k, (s0, s1) in enumerate(p.supports.tolist()):
        for s in (s0, s1):
            if s == granpack.NO_SUPPORT:
                continue
            pair = (s, k) if s >= 0 else (k, s)
            if pair not in have:
                out.append((k, s))
    return out


# A sweep long enough to interrupt: 800 tasks of 3000 disks
BIG_SWEEP = ('name = "big"\nseeds = 400\n[base.pack]\nn = 3000\ngradation = "S"\n'
             'r_max = 0.01\n[base.measure]\n[axes]\n"pack.theta" = [0.0, 0.4]\n')


def wait_for_rows(rows, k, timeout=120.0):
    """Until a sweep's rows.jsonl holds k rows (or the timeout passes)."""
    deadline = time.time() + timeout
    while time.time() < deadline and not (rows.exists() and len(rows.read_text().splitlines()) >= k):
        time.sleep(0.2)


def sigint_default():
    """Popen keywords for a child that Ctrl-C reaches as a terminal's would. A job started in the
    background by a non-interactive shell (nohup, `&`, some CI runners) inherits SIGINT ignored,
    and Python then never installs its KeyboardInterrupt handler; the child resets it."""
    import signal
    import sys

    if sys.platform == "win32":
        return {}
    return {"preexec_fn": lambda: signal.signal(signal.SIGINT, signal.SIG_DFL)}


def lammps_instance():
    """A LAMMPS instance from the PyPI `lammps` wheel, its libmpi from the `mpich` wheel."""
    try:
        for f in metadata.files("mpich") or []:
            if f.name == "libmpi.so.12":
                ctypes.CDLL(str(f.locate()), mode=ctypes.RTLD_GLOBAL)
    except metadata.PackageNotFoundError:
        pass
    try:
        from lammps import lammps
        return lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    except (ImportError, OSError) as e:
        # [test] installs the lammps and mpich wheels on Linux x86-64: there a missing LAMMPS
        # is a failure, not a skip; elsewhere no wheel exists
        if sys.platform == "linux" and platform.machine() == "x86_64":
            pytest.fail(f"LAMMPS from the [test] extra cannot be imported ({e})")
        pytest.skip(f"no LAMMPS wheel for this platform ({e}); pip install lammps mpich")
