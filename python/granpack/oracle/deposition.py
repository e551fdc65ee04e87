"""The deposition rule of SPEC section 3, in plain Python: every placed disk is checked at
every step (no spatial index), every event is computed on its own and then ranked. This is the
reference the C++ engine is tested against; it is written to be read, not to be fast. It shares
no code with the package: its own checks, its own tolerances, its own formulas.
"""
from __future__ import annotations

import math

import numpy as np

from ..packing import Packing  # the result container only

FLOOR, LEFT_WALL, RIGHT_WALL, NO_SUPPORT = -1, -2, -3, -4
FLOOR_STOP, WALL_STOP, PERCHED, CRADLED = 0, 1, 2, 3
RANK = {"floor": 0, "wall": 1, "disk": 2, "equator": 3}
# Numerical limits (README, "Numerical limits"): lengths in [1e-100, 1e100]; every radius at
# least 5e-9 of the scene scale (largest |x| + r, y + r, and the width with walls).
SMALLEST, LARGEST, RESOLVE = 1e-100, 1e100, 5e-9
# Ties: events of a disk of radius r within 2.5e-10 r + 8 units of 2^-52 of the scene scale
# happen at the same point (a quarter and an eighth of the contact rule, 1e-9 (r_i + r_j) +
# 64 units).
TIE_REL, TIE_ULPS, ULP = 2.5e-10, 8.0, 2.0 ** -52


def deposit(radii, x_drop, *, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=None, onto=None,
            progress=None, periodic=False) -> Packing:
    """Same signature and result as :func:`granpack.deposit`.

    Periodic (x has period width): every image of every disk is tried, and the falling disk is
    brought back into [0, width) by one period whenever a fall or a rest on a disk begins
    there (the image of its support moves with it), and once more where it stops."""
    if walls is None:
        walls = not periodic
    scene = _scene(width, theta, cohesion, gs, walls, periodic)
    disks = []  # [x, y, r]
    stops, supports = [], []
    if onto is not None:
        if not isinstance(onto, Packing):
            raise ValueError(f"onto must be a Packing or None, got {type(onto).__name__}")
        if (onto.width != scene["width"] or onto.walls != scene["walls"]
                or bool(onto.params.get("periodic", False)) != scene["periodic"]):
            raise ValueError(f"onto has width={onto.width!r}, walls={onto.walls!r}; the new deposit "
                             f"has width={scene['width']!r}, walls={scene['walls']!r}: they must match")
        disks = [[float(c[0]), float(c[1]), float(r)] for c, r in zip(onto.centers, onto.radii)]
        stops = [int(s) for s in onto.stop_code]
        supports = [tuple(int(v) for v in s) for s in onto.supports]
    extent = _onto_extent(disks, stops, supports, scene)
    r_new, x_new = _drops(radii, x_drop, scene, extent)
    for k, (r, x) in enumerate(zip(r_new, x_new)):
        # the scene scale while this disk is placed: all it can reach
        scale = max(extent, abs(x) + r) + r
        if not r >= RESOLVE * scale:
            raise ValueError(f"radii[{k}] = {r!r} is below {RESOLVE!r} of the scene scale {scale!r}")
        (cx, cy), stop, sup = _place(disks, r, x, scene, scale)
        disks.append([cx, cy, r])
        stops.append(stop)
        supports.append(sup)
        extent = max(extent, abs(cx) + r, abs(cy) + r)
    centers = np.array([[d[0], d[1]] for d in disks], dtype=np.float64).reshape(-1, 2)
    radii_all = np.array([d[2] for d in disks], dtype=np.float64)
    params = dict(scene, n=len(disks))
    if params.pop("periodic"):  # the package keeps the key only for periodic packings
        params["periodic"] = True
    return Packing(centers, radii_all, np.array(stops, np.int8),
                   np.array(supports, np.int64).reshape(-1, 2), params)


def _real(name, v, lo, hi=math.inf, lo_open=False, hi_open=False):
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {v!r}") from None
    if isinstance(v, bool) or not math.isfinite(f):
        raise ValueError(f"{name} must be a finite real number, got {v!r}")
    if f < lo or (lo_open and f == lo):
        raise ValueError(f"{name} must be {'>' if lo_open else '>='} {lo}, got {v!r}")
    if f > hi or (hi_open and f == hi):
        raise ValueError(f"{name} must be {'<' if hi_open else '<='} {hi}, got {v!r}")
    return f


def _scene(width, theta, cohesion, gs, walls, periodic):
    if walls is not True and walls is not False and not isinstance(walls, np.bool_):
        raise ValueError(f"walls must be True or False, got {walls!r}")
    if periodic is not True and periodic is not False:
        raise ValueError(f"periodic must be True or False, got {periodic!r}")
    if walls and periodic:
        raise ValueError("walls=True with periodic=True: a periodic box has no side walls")
    w = _real("width", width, 0, lo_open=True)
    if not SMALLEST <= w <= LARGEST:
        raise ValueError(f"width = {w!r} is outside [1e-100, 1e100]")
    return {"width": w, "theta": _real("theta", theta, 0, math.pi / 2, hi_open=True),
            "cohesion": _real("cohesion", cohesion, 0), "gs": _real("gs", gs, 0, lo_open=True),
            "walls": bool(walls), "periodic": periodic}


def _floats(name, v):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 1-D array of numbers, got {v!r}") from None
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array, got shape {a.shape}")
    return [float(t) for t in a]


def _onto_extent(disks, stops, supports, scene):
    # periodic: the images computed with reach 2.5 widths out; the scale is three widths
    extent = scene["width"] if scene["walls"] else 3.0 * scene["width"] if scene["periodic"] else 0.0
    for k, ((x, y, r), stop, sup) in enumerate(zip(disks, stops, supports)):
        if not (SMALLEST <= r <= LARGEST and abs(x) <= LARGEST and abs(y) <= LARGEST):
            raise ValueError(f"onto disk {k} (x={x!r}, y={y!r}, r={r!r}) is outside the limits")
        if stop not in (0, 1, 2, 3) or not all(-4 <= s < k for s in sup):
            raise ValueError(f"onto disk {k} has stop {stop!r} and supports {sup!r}")
        extent = max(extent, abs(x) + r, abs(y) + r)
    for k, (x, y, r) in enumerate(disks):
        if not r >= RESOLVE * extent:
            raise ValueError(f"onto disk {k} radius {r!r} is below {RESOLVE!r} of the scene scale")
    return extent


def _drops(radii, x_drop, scene, extent):
    r, x = _floats("radii", radii), _floats("x_drop", x_drop)
    if len(r) != len(x):
        raise ValueError(f"radii and x_drop must have the same length, got {len(r)} and {len(x)}")
    w = scene["width"]
    for k, rk in enumerate(r):
        if not rk > 0 or rk == math.inf:
            raise ValueError(f"radii[{k}] must be positive and finite, got {rk!r}")
        if not SMALLEST <= rk <= LARGEST:
            raise ValueError(f"radii[{k}] = {rk!r} is outside [1e-100, 1e100]")
    for k, xk in enumerate(x):
        if not math.isfinite(xk):
            raise ValueError(f"x_drop[{k}] must be finite, got {xk!r}")
        if not abs(xk) <= LARGEST:
            raise ValueError(f"x_drop[{k}] = {xk!r} is beyond 1e100")
    if scene["periodic"]:
        for k, (rk, xk) in enumerate(zip(r, x)):
            if not 4 * rk < w:
                raise ValueError(f"radii[{k}] = {rk!r} is not below a quarter of the period {w!r}")
            if not 0 <= xk < w:
                raise ValueError(f"x_drop[{k}] = {xk!r} is outside the period [0, {w!r})")
    if scene["walls"]:
        for k, rk in enumerate(r):
            if 2 * rk > w:
                raise ValueError(f"radii[{k}] = {rk!r} is more than half the width {w!r}")
        for k, (rk, xk) in enumerate(zip(r, x)):
            if not rk <= xk <= w - rk:
                raise ValueError(f"x_drop[{k}] = {xk!r} is outside [r, width - r] for r = {rk!r}")
    extent = max([extent] + [abs(xk) + rk for rk, xk in zip(r, x)])
    for k, rk in enumerate(r):
        if not rk >= RESOLVE * (extent + rk):
            raise ValueError(f"radii[{k}] = {rk!r} is below {RESOLVE!r} of the scene scale")
    return r, x


def _best(events, tol, highest):
    """The winning event: key within tol of the extreme, then lowest (rank, id)."""
    keys = [e[0] for e in events]
    extreme = max(keys) if highest else min(keys)
    near = [e for e in events if (e[0] >= extreme - tol if highest else e[0] <= extreme + tol)]
    return min(near, key=lambda e: (e[1], e[2]))


def _images(bx, scene):
    """The images of an abscissa that can matter: itself, and with a period the copies up to
    two widths over (a disk's reach is below half a width)."""
    if not scene["periodic"]:
        return [(bx, 0)]
    w = scene["width"]
    return [(bx if k == 0 else bx + k * w, k) for k in (-2, -1, 0, 1, 2)]


def _wrap_x(ax, k_on, scene):
    """A periodic centre that left [0, width) moved back one period, its support's image too."""
    if not scene["periodic"]:
        return ax, k_on
    w = scene["width"]
    if ax >= w:
        return ax - w, k_on - 1
    if ax < 0:
        ax += w
        return (0.0 if ax >= w else ax), k_on + 1
    return ax, k_on


def _place(disks, r, x, scene, scale):
    width, walls = scene["width"], scene["walls"]
    tau = TIE_REL * r + TIE_ULPS * ULP * scale
    # Coulomb's HS <= S divided by the weight, which then cannot under- or overflow the test
    weight = scene["gs"] * math.pi * r * r
    c_over_w = scene["cohesion"] / weight if scene["cohesion"] > 0 else 0.0
    tan_theta = math.tan(scene["theta"])
    ax, ay = x, math.inf
    exclude = None
    for _ in range(100000 + 10 * len(disks)):
        ax, _k = _wrap_x(ax, 0, scene)
        # Fall straight down from (ax, ay) to the highest contact: floor or a disk.
        events = [(r, RANK["floor"], FLOOR, 0)] if r <= ay + tau else []
        for j, (bx0, by, rb) in enumerate(disks):
            if j == exclude:
                continue
            reach = r + rb
            for bx, k in _images(bx0, scene):
                dx = abs(ax - bx)
                if dx >= reach - tau:  # grazing: the fall does not press on it
                    continue
                yc = by + math.sqrt((reach - dx) * (reach + dx))
                if yc <= ay + tau:
                    events.append((yc, RANK["disk"], j, k))
        ay, rank, on, k_on = _best(events, tau, highest=True)
        if rank == RANK["floor"]:
            return (ax, ay), FLOOR_STOP, (FLOOR, NO_SUPPORT)
        # Rest on disk `on` (its image k_on); slide while the Coulomb check fails.
        while True:
            ax, k_on = _wrap_x(ax, k_on, scene)
            bx, by, rb = disks[on]
            bx = bx if k_on == 0 else bx + k_on * width
            # sine and cosine of the rest angle (from the upward vertical) from the centres
            dx, dy = abs(ax - bx), ay - by
            d = math.hypot(dx, dy)
            if dx / d <= dy / d * tan_theta + c_over_w:
                return (ax, ay), PERCHED, (on, NO_SUPPORT)
            a0 = math.atan2(dx, dy)
            side = 1 if ax - bx >= 0 else -1
            reach = r + rb
            tau_a = tau / reach
            ends = _arc_ends(ax, ay, r, bx, by, side, reach, a0, tau, tau_a, width, walls)
            arc_end = min(e[0] for e in ends)
            events = ends + _disk_events(disks, on, ax, ay, r, bx, by, side, reach, a0, tau,
                                         tau_a, arc_end, scene)
            a, rank, hit, k_hit = _best(events, tau_a, highest=False)
            if a > a0:
                ax, ay = bx + side * reach * math.sin(a), by + reach * math.cos(a)
            if rank == RANK["floor"]:
                return (_wrap_x(ax, 0, scene)[0], r), FLOOR_STOP, (on, FLOOR)
            if rank == RANK["wall"]:
                return (width - r if hit == RIGHT_WALL else r, ay), WALL_STOP, (on, hit)
            if rank == RANK["disk"]:
                cx = disks[hit][0] if k_hit == 0 else disks[hit][0] + k_hit * width
                # brackets within the tie tolerance: a centre exactly above C counts as cradled
                if bx - tau <= ax <= cx + tau or cx - tau <= ax <= bx + tau:
                    return (_wrap_x(ax, 0, scene)[0], ay), CRADLED, (on, hit)
                on, k_on = hit, k_hit
                continue
            # Equator reached: fall again from there, not onto the disk just left.
            ax, ay, exclude = bx + side * reach, by, on
            break
    raise RuntimeError(f"oracle: disk {len(disks)} did not come to rest")


def _arc_ends(ax, ay, r, bx, by, side, reach, a0, tau, tau_a, width, walls):
    """Floor, wall and equator events on the arc about (bx, by) from angle a0."""
    ends = []
    if ay - r <= tau:
        ends.append((a0, RANK["floor"], FLOOR, 0))
    elif by - r <= tau:  # the arc gets down to the floor before the equator
        # depth u below the support's centre: tan(a/2) = sqrt((reach - u) / (reach + u))
        u = min(max(r - by, 0.0), reach)
        ends.append((max(2.0 * math.atan2(math.sqrt(reach - u), math.sqrt(reach + u)), a0),
                     RANK["floor"], FLOOR, 0))
    if walls:
        wall = RIGHT_WALL if side > 0 else LEFT_WALL
        gap = width - r - ax if side > 0 else ax - r
        run = width - r - bx if side > 0 else bx - r  # sideways run to the wall
        if gap <= tau:
            ends.append((a0, RANK["wall"], wall, 0))
        elif abs(reach - run) <= tau:  # the wall is reached at the equator
            ends.append((max(math.pi / 2, a0), RANK["wall"], wall, 0))
        elif run < reach:
            # sin a = run / reach: tan(a/2) = run / (reach + cos a * reach)
            run = max(run, 0.0)
            a = 2.0 * math.atan2(run, reach + math.sqrt((reach - run) * (reach + run)))
            ends.append((max(a, a0), RANK["wall"], wall, 0))
    ends.append((max(math.pi / 2, a0), RANK["equator"], NO_SUPPORT, 0))
    return ends


def _disk_events(disks, on, ax, ay, r, bx, by, side, reach, a0, tau, tau_a, arc_end, scene):
    """First touch of every other disk (any image) along the arc (angle, rank, index, image)."""
    events = []
    for j, (cx0, cy, rc) in enumerate(disks):
        if j == on:
            continue
        for cx, k in _images(cx0, scene):
            e = _disk_event(cx, cy, rc, ax, ay, r, bx, by, side, reach, a0, tau, tau_a)
            if e <= arc_end + tau_a:
                events.append((e, RANK["disk"], j, k))
    return events


def _disk_event(cx, cy, rc, ax, ay, r, bx, by, side, reach, a0, tau, tau_a):
    """The angle at which the arc first touches the disk at (cx, cy), or inf."""
    reach_c = r + rc
    dc = math.hypot(cx - bx, cy - by)
    if dc > reach + reach_c or dc == 0.0:
        return math.inf
    # The centre is inside the circle of radius reach_c about C for |a - alpha| < beta, beta
    # the angle at B of the triangle (reach, dc, reach_c): atan2 of its sine (Heron: each
    # factor a difference of sides, exact for a small C) and its cosine (law of cosines,
    # whose rounding only matters where the cosine is not near +-1).
    f1, f2 = reach + reach_c - dc, dc - reach + reach_c
    f3 = dc + reach - reach_c
    # circles overlapping by no more than tau only graze: rounding would decide
    crosses = f1 > tau and f2 > 0.0 and f3 > 0.0
    if crosses:
        alpha = math.atan2(side * (cx - bx), cy - by)
        beta = math.atan2(math.sqrt(f1 * f2) * math.sqrt(f3 * (reach + reach_c + dc)),
                          reach * reach + dc * dc - reach_c * reach_c)
        entry = _wrap(alpha - beta, a0 - tau_a)
    gap = math.hypot(ax - cx, ay - cy) - reach_c
    e = math.inf
    if gap <= tau:  # touching now: an event at once if the motion presses into C
        vx, vy = side * math.cos(a0), -math.sin(a0)
        if vx * (cx - ax) + vy * (cy - ay) > 0.0:
            e = a0
        elif crosses and entry > a0 + tau_a:
            e = entry
    elif crosses:
        e = max(entry, a0)
    return e


def _wrap(e, lo):
    t = math.fmod(e - lo, 2 * math.pi)
    if t < 0:
        t += 2 * math.pi
    return lo + t
