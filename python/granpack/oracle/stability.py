"""Reference for granpack.stability.check (SPEC section 7.1), written from the SPEC alone and
sharing no code with the package: its own brute-force contact search, its own dense equilibrium
matrix with the plain formulation (N >= 0 and T free per contact, two Coulomb rows
|T| <= N tan(theta) + C, and an L1 slack pair on every equation), one dense LP through SciPy.
Slow: for packings of up to a few hundred disks.
"""
from __future__ import annotations

import math

import numpy as np


def contacts(centers, radii, width, walls, tol=1e-9, periodic=False):
    """All touching pairs by brute force: (i, j, nx, ny) with j a disk, or "floor", "left",
    "right"; the normal points from disk i towards j (its nearest image, with a period)."""
    out = []
    n = len(radii)
    for a in range(n):
        xa, ya, ra = float(centers[a][0]), float(centers[a][1]), float(radii[a])
        if ya - ra <= tol * ra:
            out.append((a, "floor", 0.0, -1.0))
        if walls and xa - ra <= tol * ra:
            out.append((a, "left", -1.0, 0.0))
        if walls and width - xa - ra <= tol * ra:
            out.append((a, "right", 1.0, 0.0))
        for b in range(a + 1, n):
            dx, dy = float(centers[b][0]) - xa, float(centers[b][1]) - ya
            if periodic:
                dx -= width * round(dx / width)
            d = math.hypot(dx, dy)
            s = ra + float(radii[b])
            if d - s <= tol * s and d > 0:
                out.append((a, b, dx / d, dy / d))
    return out


def check(packing, rotation="locked"):
    """(stable, unbalanced) for a packing (anything with centers, radii, width, walls, theta,
    cohesion, gs), self-weight only."""
    from scipy.optimize import linprog

    centers, radii = np.asarray(packing.centers), np.asarray(packing.radii)
    n = len(radii)
    cl = contacts(centers, radii, packing.width, packing.walls,
                  periodic=bool(getattr(packing, "periodic", False)))
    m = len(cl)
    mu = math.tan(packing.theta)
    coh = packing.cohesion
    per = 3 if rotation == "free" else 2
    weights = [packing.gs * math.pi * float(r) ** 2 for r in radii]
    total = sum(weights)
    # Variables: N_0..N_m-1, T_0..T_m-1, then s+ and s- for every equation.
    neq = per * n
    nv = 2 * m + 2 * neq
    Aeq = np.zeros((neq, nv))
    beq = np.zeros(neq)
    for k in range(n):
        beq[per * k + 1] = weights[k]  # sum of contact forces balances the weight: F_y = +W
    for c, (a, b, nx, ny) in enumerate(cl):
        tx, ty = -ny, nx
        # On disk a: f = -N n + T t.
        Aeq[per * a, c] += -nx
        Aeq[per * a + 1, c] += -ny
        Aeq[per * a, m + c] += tx
        Aeq[per * a + 1, m + c] += ty
        if per == 3:
            Aeq[per * a + 2, m + c] += 1.0  # (r n) x (T t) = r T, over r
        if isinstance(b, int):
            Aeq[per * b, c] += nx
            Aeq[per * b + 1, c] += ny
            Aeq[per * b, m + c] += -tx
            Aeq[per * b + 1, m + c] += -ty
            if per == 3:
                Aeq[per * b + 2, m + c] += 1.0  # (-r_b n) x (-T t) = r_b T, over r_b
    for e in range(neq):
        Aeq[e, 2 * m + e] = 1.0
        Aeq[e, 2 * m + neq + e] = -1.0
    Aub = np.zeros((2 * m, nv))
    bub = np.full(2 * m, coh)
    for c in range(m):
        Aub[2 * c, m + c], Aub[2 * c, c] = 1.0, -mu     # T - mu N <= C
        Aub[2 * c + 1, m + c], Aub[2 * c + 1, c] = -1.0, -mu  # -T - mu N <= C
    cost = np.zeros(nv)
    cost[2 * m:] = 1.0
    bounds = [(0, None)] * m + [(None, None)] * m + [(0, None)] * (2 * neq)
    # Scale forces to the mean weight so that HiGHS's tolerances mean the same at any size.
    s = total / n
    res = linprog(cost, A_ub=Aub if m else None, b_ub=bub / s if m else None, A_eq=Aeq,
                  b_eq=beq / s, bounds=bounds, method="highs")
    if res.status != 0:
        raise RuntimeError(f"oracle LP failed: {res.message}")
    unbalanced = res.fun * s / total
    return unbalanced <= 1e-9, unbalanced
