"""Settling's descent (SPEC 7.2, our choice where the SPEC is silent): quasi-static steps, each a
linear program that only lowers the potential energy, run until ``stability.check`` proves the
packing stable.

One step, with every disk free to move by at most RHO of its radius in x, y (and in its rim
turn ``w = omega r`` with rotation "free"):

    minimise   sum_i W_i dy_i  +  sum_k s_k |dt_k|
    subject to g_k + n_k . (u_j - u_i) >= 0           for every pair k within SKIN,

where ``g_k`` is the pair's gap, ``n_k`` the unit normal from i to j (into the floor or wall),
``dt_k = t_k . (u_i - u_j) + w_i + w_j`` the slip at the contact (t = (-n_y, n_x)) and
``s_k = mu N_k + C`` a Tresca threshold: the contact's friction with its normal force N_k taken
from the previous step's LP (its duals; for the first step, the forces of the rounds' last check),
plus the cohesion, on pairs that touch (zero on open pairs).

- The constraint is the pair's distance linearised, and the distance is a convex function of the
  centres, so a step that satisfies it never makes two disks overlap (only the LP's own tolerance,
  1e-10 of rho (r_i + r_j), can): no step needs to be undone. Every pair nearer than SKIN
  (r_i + r_j) is in the LP, and no pair can close more than sqrt(2) rho (r_i + r_j) in one step
  (each disk moves at most sqrt(2) rho of its own radius), nor a disk and a boundary rho r_i.
- The objective is the weight's work plus what friction and cohesion dissipate, so a step is
  taken only where the load does more work than the contacts can absorb. u = 0 is feasible; the
  optimum is 0 exactly when no such motion exists, which (with s_k = mu N_k + C at the same N as
  the check's forces) is the stability of SPEC 7.1. With theta = 0 the thresholds are the
  cohesion alone and the descent is an exact sequential-LP minimisation of the potential energy
  under non-overlap (and cohesive dissipation); with friction, the thresholds come from the
  normal forces of the step before (a fixed point on N: Coulomb's law is not convex, Tresca's
  is), and the check, with Coulomb's law, decides.
- Sliding does not dilate: the same LP with Coulomb's cone as the constraint (associated flow,
  the dual of the stability LP) opens every sliding contact by mu |dt| and the disks hop (measured
  on pack(300, "S", theta=0.2, seed=2), rotation free: 200 steps, unbalanced 0.9 at the end,
  against 112 steps to a stable packing with these thresholds, in a first version with the
  step's box as bounds).
- Every CHECK_EVERY steps, and whenever a step gains less than GAIN_TOL of the weight's work
  over a full step, ``stability.check`` runs on the packing as it stands; it decides the end.
"""
from __future__ import annotations

import time

import numpy as np

from . import stability
from .packing import FLOOR, LEFT_WALL, NO_SUPPORT, RIGHT_WALL, Packing

RHO = 0.1          # the step: each disk moves at most RHO r_i per coordinate
SKIN = 0.3         # pairs with gap < SKIN (r_i + r_j) (SKIN r_i to floor, walls) enter the LP
TOUCH = 1e-3       # a pair within TOUCH (r_i + r_j) carries friction and cohesion in a step
GAIN_TOL = 1e-13   # a step gaining less than this of sum W_i RHO r_i ends the descent (then check)
CHECK_EVERY = 10   # steps between checks (each check is a row of the settling record)
LOCAL_ABOVE = 2000  # disks: above this, steps move only a region around the unstable disks
REGION = 4.0       # ... within this many largest diameters of them at first
_STOP_CODE = {"floor": 0, "wall": 1, "perched": 2, "cradled": 3}


def candidates(centers, radii, width, walls, skin=SKIN, periodic=False):
    """Pairs nearer than skin (r_i + r_j), and disks nearer than skin r_i to the floor or a wall:
    (i, j, nx, ny, gap), j as in ``Contacts`` (FLOOR, LEFT_WALL, RIGHT_WALL for the boundaries).
    Periodic: under the minimum image (centres in [0, width))."""
    from scipy.spatial import cKDTree

    c, r = centers, radii
    reach = 2.0 * r.max() * (1.0 + skin)
    box = [width, 2.0 * float(c[:, 1].max()) + 4.0 * reach] if periodic else None
    pairs = cKDTree(c, boxsize=box).query_pairs(reach, output_type="ndarray")
    i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    d = c[j] - c[i]
    if periodic:
        d[:, 0] -= width * np.round(d[:, 0] / width)
    dist = np.hypot(d[:, 0], d[:, 1])
    gap = dist - r[i] - r[j]
    near = gap < skin * (r[i] + r[j])
    parts = [(i[near], j[near], d[near, 0] / dist[near], d[near, 1] / dist[near], gap[near])]
    bounds = [(FLOOR, c[:, 1] - r, 0.0, -1.0)]
    if walls:
        bounds += [(LEFT_WALL, c[:, 0] - r, -1.0, 0.0), (RIGHT_WALL, width - c[:, 0] - r, 1.0, 0.0)]
    for ident, g, nx, ny in bounds:
        k = np.flatnonzero(g < skin * r)
        parts.append((k, np.full(k.size, ident, np.int64), np.full(k.size, nx),
                      np.full(k.size, ny), g[k]))
    return tuple(np.concatenate(a) for a in zip(*parts))


def _thresholds(n, i, j, gap, scale, mu, cohesion, forces):
    """s_k = mu N_k + C on touching pairs, N_k from ``forces`` = (i, j, N) matched by pair."""
    s = np.zeros(i.size)
    if forces is not None and mu > 0:
        fi, fj, fN = forces
        key = i * (n + 4) + (j + 4)
        fkey = fi.astype(np.int64) * (n + 4) + (fj.astype(np.int64) + 4)
        order = np.argsort(fkey)
        pos = np.minimum(np.searchsorted(fkey[order], key), max(fkey.size - 1, 0))
        hit = (fkey[order][pos] == key) if fkey.size else np.zeros(key.size, bool)
        s[hit] = mu * fN[order][pos[hit]]
    return np.where(gap <= TOUCH * scale, s + cohesion, 0.0)


WARM = True  # descent steps start from the previous step's basis (False: cold, to compare)
_BASIC, _LOWER = 1, 0  # HighsBasisStatus codes


def _carry(prev_key, prev_status, key, default):
    """Statuses of the previous step's rows or columns keyed by contact, for this step's."""
    out = np.full(key.size, default, np.int8)
    if prev_key.size:
        order = np.argsort(prev_key, kind="stable")
        pos = np.minimum(np.searchsorted(prev_key[order], key), prev_key.size - 1)
        found = prev_key[order][pos] == key
        out[found] = prev_status[order[pos[found]]]
    return out


def _mapped(warm, key, nu, m, mf):
    """The previous step's basis on this step's LP: contacts and their friction rows matched by
    pair; a new contact's row starts basic (inactive), its friction unknown at 0."""
    (pk, pf), col, row, pm, pmf = warm["key"], warm["col"], warm["row"], warm["m"], warm["mf"]
    rows = np.concatenate([_carry(pk, row[:pm], key[0], _BASIC),
                           _carry(pf, row[pm:pm + pmf], key[1], _BASIC),
                           _carry(pf, row[pm + pmf:pm + 2 * pmf], key[1], _BASIC),
                           row[pm + 2 * pmf:]])
    cols = np.concatenate([col[:nu], _carry(pf, col[nu:], key[1], _LOWER)])
    return cols, rows


def _near(centers, radii, free, width, periodic, diameters=1.0 + SKIN):
    """The disks within ``diameters`` largest diameters of the disks ``free`` (those included;
    by default a candidate pair's reach)."""
    from scipy.spatial import cKDTree

    reach = 2.0 * float(radii.max()) * diameters
    c = centers
    box = None
    if periodic:
        c = centers.copy()
        c[:, 0] = np.mod(c[:, 0], width)
        box = [width, 2.0 * float(np.abs(c[:, 1]).max()) + 4.0 * reach]
    near = np.zeros(radii.size, bool)
    for hit in cKDTree(c, boxsize=box).query_ball_point(c[np.asarray(free, np.int64)], reach):
        near[hit] = True
    return np.flatnonzero(near)


def step(centers, radii, width, walls, weight, rotation, mu, cohesion, forces, time_limit,
         periodic=False, warm=None, free=None):
    """One descent step: returns (displacements (n, 2), relative gain, normal forces of the LP's
    duals as (i, j, N)). ``free``: the disks that may move (indices; None: all); the others
    stay where they are, and only pairs with a free end enter the LP."""
    import scipy.sparse as sp

    n = radii.size
    dof = 3 if rotation == "free" else 2
    if free is None:
        i, j, nx, ny, g = candidates(centers, radii, width, walls, periodic=periodic)
        pos = np.arange(n)
    else:
        sub = _near(centers, radii, free, width, periodic)  # (a free disk's pairs lie in it)
        i, j, nx, ny, g = candidates(centers[sub], radii[sub], width, walls, periodic=periodic)
        i = sub[i]
        j = np.where(j >= 0, sub[np.maximum(j, 0)], j)
        free = np.asarray(free, np.int64)
        pos = np.full(n, -1, np.int64)
        pos[free] = np.arange(free.size)
        keep = (pos[i] >= 0) | ((j >= 0) & (pos[np.maximum(j, 0)] >= 0))
        i, j, nx, ny, g = i[keep], j[keep], nx[keep], ny[keep], g[keep]
    moving = pos if free is None else free  # the disk of each block of unknowns, in order
    m = i.size
    dj = j >= 0
    jj = np.where(dj, j, 0)
    sc = np.where(dj, radii[i] + radii[jj], radii[i])
    s = _thresholds(n, i, j, g, sc, mu, cohesion, forces)
    fr = np.flatnonzero(s > 0)
    mf = fr.size
    bnd = np.repeat(RHO * radii[moving], dof)  # unknowns in units of the step
    K = float((weight * RHO * radii).mean())  # work in units of a mean disk's full step
    rows, cols, vals = [], [], []
    k = np.arange(m)
    ui, uj = pos[i], np.where(dj, pos[jj], -1)  # unknowns' disk positions (-1: held, no term)
    on_i, on_j = ui >= 0, uj >= 0
    for comp, cn in ((0, nx), (1, ny)):  # n.(u_j - u_i) over RHO (r_i + r_j)
        a, b = dof * ui[on_i] + comp, dof * uj[on_j] + comp
        rows += [k[on_i], k[on_j]]
        cols += [a, b]
        vals += [-cn[on_i] * bnd[a] / (RHO * sc[on_i]), cn[on_j] * bnd[b] / (RHO * sc[on_j])]
    fi, fj, fs = ui[fr], uj[fr], RHO * sc[fr]
    fa, fb = fi >= 0, fj >= 0
    q = np.arange(mf)
    nu = dof * moving.size
    for sign, base in ((-1.0, m), (1.0, m + mf)):  # tau -/+ dt >= 0, tau in units of RHO sc
        row = base + q
        rows.append(row)
        cols.append(nu + q)
        vals.append(np.ones(mf))
        terms = [(0, -ny[fr], -1.0), (1, nx[fr], -1.0)]  # t = (-n_y, n_x); dt has +t.u_i, -t.u_j
        for comp, ct, side_j in terms:
            a, b = dof * fi[fa] + comp, dof * fj[fb] + comp
            rows += [row[fa], row[fb]]
            cols += [a, b]
            vals += [sign * ct[fa] * bnd[a] / fs[fa], side_j * sign * ct[fb] * bnd[b] / fs[fb]]
        if dof == 3:  # + w_i + w_j
            a, b = dof * fi[fa] + 2, dof * fj[fb] + 2
            rows += [row[fa], row[fb]]
            cols += [a, b]
            vals += [sign * bnd[a] / fs[fa], sign * bnd[b] / fs[fb]]
    # The step's box |u| <= 1 as rows, the unknowns free. Motions that do no work are not unique
    # and the simplex's vertex may still make them (a lone falling disk slides sideways a full
    # step), but far fewer than with the box as bounds, where a nonbasic column always sits at a
    # bound: measured on pack(300, "S", r_max=0.03, theta=0.4, seed=1), rotation free, 13
    # descent steps and 6.9 s against 99 steps and 42 s. (Presolve off, which keeps the rows
    # from turning back into bounds: 67 steps, 44 s.)
    rows.append(m + 2 * mf + np.arange(nu))
    cols.append(np.arange(nu))
    vals.append(np.ones(nu))
    nrow = m + 2 * mf + nu
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(nrow, nu + mf))
    row_lo = np.concatenate([-g / (RHO * sc), np.zeros(2 * mf), -np.ones(nu)])
    row_up = np.concatenate([np.full(m + 2 * mf, np.inf), np.ones(nu)])
    work = np.zeros(nu)
    work[1::dof] = weight[moving] * RHO * radii[moving] / K
    cost = np.concatenate([work, s[fr] * fs / K])
    lower = np.concatenate([np.full(nu, -np.inf), np.zeros(mf)])
    upper = np.full(nu + mf, np.inf)
    # The dual simplex is the fastest here (0.03-0.5 s a step at 300 disks), but on a degenerate
    # step it can pivot for minutes (10^6 pivots, measured with split variables): past a pivot
    # budget the interior point with crossover decides instead.
    # Consecutive steps differ a little: the previous step's basis, carried over by contact,
    # starts the simplex (bench/results/descent-warm.md: 0.36-0.96 of the cold time where the
    # descent runs). A warm start that fails to decide is retried cold.
    pair = i.astype(np.int64) * (n + 4) + (j.astype(np.int64) + 4)
    key = (pair, pair[fr])
    start = None
    if warm is not None and warm.get("col") is not None and warm["nu"] == nu and \
            np.array_equal(warm["moving"], moving):
        start = _mapped(warm, key, nu, m, mf)
    attempts = [("simplex", start), ("simplex", None), ("ipm", None)] if start is not None else \
        [("simplex", None), ("ipm", None)]
    for method, basis in attempts:
        options = (("simplex_iteration_limit", 5 * (nrow + nu + mf)),) if method == "simplex" else ()
        out = {}
        try:
            status, x = stability._highs_solve(
                A, row_lo, lower, upper, cost, time_limit, method, out=out, row_upper=row_up,
                start=basis, options=(("primal_feasibility_tolerance", 1e-10),) + options)
        except stability.StabilityError:  # HiGHS refused the carried basis
            status, x = "Not Set", None
        if status in ("Optimal", "Time limit reached"):
            break
    if warm is not None:
        warm.update(key=key, col=out.get("col"), row=out.get("row"), nu=nu, m=m, mf=mf,
                    moving=moving)
    if status != "Optimal":
        raise stability.StabilityError(f"settle: HiGHS could not solve a descent step: "
                                       f"{stability.status_text(status)}; the packing is not "
                                       "known to be stable")
    u = np.zeros((n, dof))
    u[moving] = (x[:nu] * bnd).reshape(moving.size, dof)
    gain = -float(u[:, 1] @ weight) - float(s[fr] @ (x[nu:] * fs))
    N = np.abs(out["row_dual"][:m]) * K / (RHO * sc)
    return u[:, :2], gain / (K * max(moving.size, 1)), (i, j, N)


def rest_supports(packing: Packing, res) -> tuple:
    """Stop codes and supports that describe where each disk rests, from the contacts and forces
    of a check: floor if it touches the floor; cradled on the two disks below it, one on each side,
    that push it hardest; else against a wall, held by its hardest-pushing disk below; else
    perched on the disk below that pushes it hardest (or, with none below, the hardest of all)."""
    n = packing.n
    c = packing.centers
    i, j, N = res.i, res.j, res.N
    code = np.full(n, _STOP_CODE["perched"], np.int8)
    sup = np.full((n, 2), NO_SUPPORT, np.int64)
    floor = np.zeros(n, bool)
    floor[i[j == FLOOR]] = True
    wall = np.full(n, NO_SUPPORT, np.int64)
    wall[i[j == LEFT_WALL]] = LEFT_WALL
    wall[i[j == RIGHT_WALL]] = RIGHT_WALL
    pair = j >= 0
    a, b, f = np.concatenate([i[pair], j[pair]]), np.concatenate([j[pair], i[pair]]), \
        np.concatenate([N[pair], N[pair]])
    below = c[b, 1] < c[a, 1]
    dx = c[b, 0] - c[a, 0]
    if packing.periodic:  # to the nearest image of b
        dx -= packing.width * np.round(dx / packing.width)
    left, right = below & (dx <= 0), below & (dx >= 0)

    def hardest(mask):
        best = np.full(n, NO_SUPPORT, np.int64)
        sel = np.flatnonzero(mask)
        order = sel[np.lexsort((-f[sel], a[sel]))]  # per disk, largest force first
        first = np.ones(order.size, bool)
        first[1:] = a[order][1:] != a[order][:-1]
        best[a[order][first]] = b[order][first]
        return best

    lo, hi, any_below, any_at_all = hardest(left), hardest(right), hardest(below), \
        hardest(np.ones(a.size, bool))
    cradled = (lo >= 0) & (hi >= 0) & (lo != hi)
    on_wall = ~cradled & (wall != NO_SUPPORT) & (any_below >= 0)
    perched = ~cradled & ~on_wall
    code[cradled], sup[cradled, 0], sup[cradled, 1] = _STOP_CODE["cradled"], lo[cradled], hi[cradled]
    code[on_wall], sup[on_wall, 0], sup[on_wall, 1] = _STOP_CODE["wall"], any_below[on_wall], wall[on_wall]
    sup[perched, 0] = np.where(any_below[perched] >= 0, any_below[perched], any_at_all[perched])
    # (a disk with no disk contact at all keeps NO_SUPPORT: only an unstable packing has one)
    code[floor], sup[floor, 0], sup[floor, 1] = _STOP_CODE["floor"], FLOOR, NO_SUPPORT
    return code, sup


def _merged(n, new, old):
    """Forces (i, j, N) of ``new``, and of ``old`` for the pairs ``new`` lacks."""
    extra = ~np.isin(stability._pair_key(n, *old[:2]), stability._pair_key(n, *new[:2]))
    return tuple(np.concatenate([a, b[extra]]) for a, b in zip(new, old))


def descend(packing: Packing, res, rotation: str, *, max_steps: int, deadline: float, record):
    """Descent steps from ``packing`` (``res``: its check) until a check proves it stable.
    ``record(res, moved, steps)`` is called after every check with the disks moved and the steps
    taken since the one before. Returns (packing, check, stop reason): "stable", "max_steps" or
    "time_limit".

    Above LOCAL_ABOVE disks the steps move only the region within REGION largest diameters of
    the last check's unstable disks (the rest held), and the checks are regional
    (``_regional.check``: the LP over the disks around those that moved, a stable verdict
    verified on the whole packing). A region whose steps gain nothing while its disks stay
    unstable doubles its reach; past half the disks the steps and checks are global. (A global
    step of a 10^4-disk box with one stuck disk did not finish in 262 s.)"""
    from . import _regional

    r = packing.radii
    weight = packing.gs * np.pi * r**2
    mu = float(np.tan(packing.theta))
    c = packing.centers.copy()
    forces = (res.i, res.j, res.N)
    moved = np.zeros(packing.n, bool)
    current, since = packing, 0
    warm = {}
    local = packing.n > LOCAL_ABOVE
    reach = REGION
    last = c.copy()  # the centres at the last check

    def region():
        nonlocal local
        if local:
            free = _near(c, r, res.unstable, packing.width, packing.periodic, reach)
            if free.size <= _regional.MAX_SHARE * packing.n:
                return free
            local = False
        return None

    free = region()

    def checked():
        nonlocal current, res, since, last
        trial = Packing(c, r, current.stop_code, current.supports, packing.params, packing.draws)
        left = max(deadline - time.perf_counter(), 1e-3)
        new = None
        if local and moved.any():
            new = _regional.check(trial, res, np.flatnonzero(moved), last, rotation, left)
        # the LP alone: these packings are nearly stable, where the splitting's polish tries
        # and fails (measured: settling pack(300, "S", theta=0) took 3.9 s with it, 2.2 s
        # without); with the region, a bound will do for an unstable verdict (the exact route
        # took 35 s, the bound 2.5 s, on a 10^4-disk box with one stuck disk)
        res = new if new is not None else stability.check(trial, rotation=rotation, method="lp",
                                                          time_limit=left, exact=not local)
        code, sup = rest_supports(trial, res)
        current = Packing(c, r, code, sup, packing.params, packing.draws)
        record(res, int(moved.sum()), since)
        moved[:] = False
        since = 0
        last = c.copy()
        return res.stable

    try:
        for _ in range(max_steps):
            left = deadline - time.perf_counter()
            if left <= 0:  # the packing as last checked
                return current, res, "time_limit"
            u, gain, step_forces = step(c, r, packing.width, packing.walls, weight, rotation, mu,
                                        packing.cohesion, forces, left, packing.periodic,
                                        warm=warm if WARM else None, free=free)
            # (held disks keep the check's forces: a region that grows finds them there)
            forces = step_forces if free is None else _merged(packing.n, step_forces, forces)
            c = c + u
            if packing.periodic:  # back into [0, width)
                c[:, 0] = np.mod(c[:, 0], packing.width)
                c[c[:, 0] >= packing.width, 0] = 0.0
            moved |= np.abs(u).max(axis=1) > 1e-12 * r
            since += 1
            stalled = gain < GAIN_TOL
            if local and stalled and not moved.any() and res.status != "regional":
                # nothing in the region can move, and the global check stands: a wider region
                reach *= 2.0
                free = region()
                continue
            if stalled or since >= CHECK_EVERY:
                # (a regional "unstable" is a bound: where the region cannot move, the global
                # check decides)
                if checked():
                    return current, res, "stable"
                if local:
                    if stalled:
                        reach *= 2.0
                    free = region()
        if since and checked():
            return current, res, "stable"
    except stability.StabilityError:
        if time.perf_counter() >= deadline:  # a solve cut short by the deadline
            return current, res, "time_limit"
        raise
    return current, res, "max_steps"
