"""The deposition rule of SPEC section 3, in plain Python: every placed disk is checked at
every step (no spatial index), every event is computed on its own and then ranked. This is the
reference the C++ engine is tested against; it is written to be read, not to be fast.
"""
from __future__ import annotations

import math

import numpy as np

from ..packing import (FLOOR, LEFT_WALL, NO_SUPPORT, RIGHT_WALL, Packing, check_drops,
                       check_scene)

TIE = 1e-12  # events within TIE * (length scale) happen at the same point
FLOOR_STOP, WALL_STOP, PERCHED, CRADLED = 0, 1, 2, 3
RANK = {"floor": 0, "wall": 1, "disk": 2, "equator": 3}


def deposit(radii, x_drop, *, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, onto=None,
            progress=None) -> Packing:
    """Same signature and result as :func:`granpack.deposit`."""
    scene = check_scene(width, theta, cohesion, gs, walls)
    r_new, x_new = check_drops(radii, x_drop, scene, onto)
    disks = []  # [x, y, r]
    stops, supports = [], []
    if onto is not None:
        disks = [[float(c[0]), float(c[1]), float(r)] for c, r in zip(onto.centers, onto.radii)]
        stops = [int(s) for s in onto.stop_code]
        supports = [tuple(int(v) for v in s) for s in onto.supports]
    for r, x in zip(r_new.tolist(), x_new.tolist()):
        (cx, cy), stop, sup = _place(disks, r, x, scene)
        disks.append([cx, cy, r])
        stops.append(stop)
        supports.append(sup)
    centers = np.array([[d[0], d[1]] for d in disks], dtype=np.float64).reshape(-1, 2)
    radii_all = np.array([d[2] for d in disks], dtype=np.float64)
    params = dict(scene, n=len(disks))
    return Packing(centers, radii_all, np.array(stops, np.int8),
                   np.array(supports, np.int64).reshape(-1, 2), params)


def _best(events, tol, highest):
    """The winning event: key within tol of the extreme, then lowest (rank, id)."""
    keys = [e[0] for e in events]
    extreme = max(keys) if highest else min(keys)
    near = [e for e in events if (e[0] >= extreme - tol if highest else e[0] <= extreme + tol)]
    return min(near, key=lambda e: (e[1], e[2]))


def _place(disks, r, x, scene):
    width, walls = scene["width"], scene["walls"]
    top = max((d[1] + d[2] for d in disks), default=0.0)
    tau = TIE * max(width, abs(x) + 2 * r, top + 2 * r)
    weight = scene["gs"] * math.pi * r * r
    tan_theta = math.tan(scene["theta"])
    ax, ay = x, math.inf
    exclude = None
    for _ in range(100000 + 10 * len(disks)):
        # Fall straight down from (ax, ay) to the highest contact: floor or a disk.
        events = [(r, RANK["floor"], FLOOR)] if r <= ay + tau else []
        for j, (bx, by, rb) in enumerate(disks):
            reach = r + rb
            dx = abs(ax - bx)
            if j == exclude or dx >= reach - tau:  # grazing: the fall does not press on it
                continue
            yc = by + math.sqrt((reach - dx) * (reach + dx))
            if yc <= ay + tau:
                events.append((yc, RANK["disk"], j))
        ay, rank, on = _best(events, tau, highest=True)
        if rank == RANK["floor"]:
            return (ax, ay), FLOOR_STOP, (FLOOR, NO_SUPPORT)
        # Rest on disk `on`; slide while the Coulomb check fails.
        while True:
            bx, by, rb = disks[on]
            a0 = math.atan2(abs(ax - bx), ay - by)
            hs = weight * math.sin(a0)
            if hs <= weight * math.cos(a0) * tan_theta + scene["cohesion"]:
                return (ax, ay), PERCHED, (on, NO_SUPPORT)
            side = 1 if ax - bx >= 0 else -1
            reach = r + rb
            tau_a = tau / reach
            ends = _arc_ends(ax, ay, r, bx, by, side, reach, a0, tau, tau_a, width, walls)
            arc_end = min(e[0] for e in ends)
            events = ends + _disk_events(disks, on, ax, ay, r, bx, by, side, reach, a0, tau,
                                         tau_a, arc_end)
            a, rank, hit = _best(events, tau_a, highest=False)
            if a > a0:
                ax, ay = bx + side * reach * math.sin(a), by + reach * math.cos(a)
            if rank == RANK["floor"]:
                return (ax, r), FLOOR_STOP, (on, FLOOR)
            if rank == RANK["wall"]:
                return (width - r if hit == RIGHT_WALL else r, ay), WALL_STOP, (on, hit)
            if rank == RANK["disk"]:
                cx = disks[hit][0]
                # brackets within the tie tolerance: a centre exactly above C counts as cradled
                if bx - tau <= ax <= cx + tau or cx - tau <= ax <= bx + tau:
                    return (ax, ay), CRADLED, (on, hit)
                on = hit
                continue
            # Equator reached: fall again from there, not onto the disk just left.
            ax, ay, exclude = bx + side * reach, by, on
            break
    raise RuntimeError(f"oracle: disk {len(disks)} did not come to rest")


def _arc_ends(ax, ay, r, bx, by, side, reach, a0, tau, tau_a, width, walls):
    """Floor, wall and equator events on the arc about (bx, by) from angle a0."""
    ends = []
    if ay - r <= tau:
        ends.append((a0, RANK["floor"], FLOOR))
    elif by - r <= tau:  # the arc gets down to the floor before the equator
        c = min(max((r - by) / reach, 0.0), 1.0)
        ends.append((max(math.acos(c), a0), RANK["floor"], FLOOR))
    if walls:
        wall = RIGHT_WALL if side > 0 else LEFT_WALL
        gap = width - r - ax if side > 0 else ax - r
        q = (width - r - bx) / reach if side > 0 else (bx - r) / reach
        if gap <= tau:
            ends.append((a0, RANK["wall"], wall))
        elif abs(reach * (1.0 - q)) <= tau:  # the wall is reached at the equator
            ends.append((max(math.pi / 2, a0), RANK["wall"], wall))
        elif q < 1.0:
            ends.append((max(math.asin(q), a0), RANK["wall"], wall))
    ends.append((max(math.pi / 2, a0), RANK["equator"], NO_SUPPORT))
    return ends


def _disk_events(disks, on, ax, ay, r, bx, by, side, reach, a0, tau, tau_a, arc_end):
    """First touch of every other disk along the arc (angle, rank, index)."""
    events = []
    for j, (cx, cy, rc) in enumerate(disks):
        if j == on:
            continue
        reach_c = r + rc
        dc = math.hypot(cx - bx, cy - by)
        if dc > reach + reach_c or dc == 0.0:
            continue
        # The centre is inside the circle of radius reach_c about C for |a - alpha| < beta.
        k = (reach * reach + dc * dc - reach_c * reach_c) / (2.0 * reach * dc)
        # circles overlapping by no more than tau only graze (acos is ill-conditioned there)
        crosses = -1.0 < k < 1.0 and reach + reach_c - dc > tau
        if crosses:
            alpha = math.atan2(side * (cx - bx), cy - by)
            entry = _wrap(alpha - math.acos(k), a0 - tau_a)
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
        if e <= arc_end + tau_a:
            events.append((e, RANK["disk"], j))
    return events


def _wrap(e, lo):
    t = math.fmod(e - lo, 2 * math.pi)
    if t < 0:
        t += 2 * math.pi
    return lo + t
