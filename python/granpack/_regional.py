"""Settling's regional check (issue 15 (b)): after a round that re-placed a few disks, the
stability LP over the region around them only, the forces elsewhere kept from the check before.

The check before balanced every disk it did not find unstable, and a round moves only the disks
it released, so every contact between two disks that stayed keeps its geometry and its force.
The region R is every disk within ``reach`` of a released disk (at its old or its new centre);
``reach`` is at least a largest diameter, so a disk that moved touches only disks of R. The
contacts with an end outside R keep their old forces; ``stability.check`` on the sub-packing of
R chooses the others, with the old forces of R's boundary contacts acting on R's disks as loads.

- That is the whole LP with the forces outside R fixed: a restriction. If the sub-check is
  stable, the merged network is checked by ``certificate.verify`` on the whole packing (polished
  onto exact equilibrium first if the old forces are off by a little, as ``check`` does); if
  it passes, the packing is proved stable without a global LP.
- If the sub-check is unstable, the merged network is one consistent network with slack, so its
  ``unbalanced`` is an upper bound on the optimum (``exact`` False), and its unstable disks are
  where settling re-places next. One near R's edge may be an artefact of the fixed boundary
  forces: then R grows (``reach`` doubles) and the sub-check runs again.
- ``None`` when it cannot decide (R would hold more than half the packing, a contact outside R
  has no force from before, or the merged network fails verification): the global check decides.
"""
from __future__ import annotations

import time

import numpy as np

from . import stability
from .packing import NO_SUPPORT, Packing

REACH = 4.0      # the first region: within this many largest diameters of a released disk
EDGE = 1.0       # an unstable disk within this many largest diameters of R's edge: R grows
MAX_SHARE = 0.5  # R may hold at most this share of the disks (else the global check)
MAX_GROW = 4     # times R may grow around unstable disks at its edge (else the global check)


def _lookup(keys, table):
    """Positions of ``keys`` in ``table`` (-1 where absent)."""
    order = np.argsort(table, kind="stable")
    pos = np.minimum(np.searchsorted(table[order], keys), max(table.size - 1, 0))
    found = table[order][pos] == keys if table.size else np.zeros(keys.size, bool)
    return np.where(found, order[pos], -1)


def _contact_loads(n, i, j, normal, N, T, radii, into):
    """The loads (Fx, Fy, M) that contacts (i, j) with forces N, T put on disks ``into`` (a
    mask): on i, -N n + T t and moment r_i T; on j, the opposite force and r_j T."""
    f = np.zeros((n, 3))
    tx, ty = -normal[:, 1], normal[:, 0]
    fx, fy = -N * normal[:, 0] + T * tx, -N * normal[:, 1] + T * ty
    on_i = into[i]
    np.add.at(f[:, 0], i[on_i], fx[on_i])
    np.add.at(f[:, 1], i[on_i], fy[on_i])
    np.add.at(f[:, 2], i[on_i], radii[i[on_i]] * T[on_i])
    on_j = (j >= 0) & into[np.maximum(j, 0)]
    jj = j[on_j]
    np.add.at(f[:, 0], jj, -fx[on_j])
    np.add.at(f[:, 1], jj, -fy[on_j])
    np.add.at(f[:, 2], jj, radii[jj] * T[on_j])
    return f


def check(trial: Packing, prev: stability.StabilityResult, released: np.ndarray,
          old_centers: np.ndarray, rotation: str, time_limit: float):
    """The check of ``trial``, the packing ``prev`` was the check of with the disks
    ``released`` re-placed (from ``old_centers``), over the region around them (module
    docstring). Returns a StabilityResult, or None when the global check must decide."""
    from scipy.spatial import cKDTree

    t0 = time.perf_counter()
    if prev.status == "local":  # its forces are the disks' own optima, not one network
        return None
    n = trial.n
    c = trial.contacts()
    stability.refuse_overlaps(trial, c, trial.contact_tol, "check: packing")
    key = stability._pair_key(n, c.i, c.j)
    old = _lookup(key, stability._pair_key(n, prev.i, prev.j))
    radii = trial.radii
    f = np.zeros((n, 3))
    f[:, 1] = -trial.gs * np.pi * radii**2
    dof = 3 if rotation == "free" else 2
    weight = stability._load_scale(f, radii, dof)
    total = float(weight.sum())
    released = np.asarray(released, np.int64)
    pts = np.vstack([trial.centers[released], old_centers[released]])
    reach = REACH * 2.0 * float(radii.max())
    box = None
    if trial.periodic:  # distances under the minimum image, as the contacts see them
        box = [trial.width, 2.0 * float(np.abs(pts[:, 1]).max() + trial.centers[:, 1].max())
               + 4.0 * reach]
        pts = pts.copy()
        pts[:, 0] = np.mod(pts[:, 0], trial.width)
    tree = cKDTree(trial.centers, boxsize=box)
    grown = 0
    while True:
        inside = np.zeros(n, bool)
        for near in tree.query_ball_point(pts, reach):
            inside[near] = True
        if inside.sum() > MAX_SHARE * n:
            return None
        jj = np.maximum(c.j, 0)
        interior = inside[c.i] & np.where(c.j >= 0, inside[jj], True)
        fixed = ~interior
        if np.any(old[fixed] < 0) or np.any(
                np.abs(prev.normal[old[fixed]] - c.normal[fixed]) > 1e-12):
            return None  # (cannot happen by the construction of R: kept as a guard)
        N = np.zeros(len(c))
        T = np.zeros(len(c))
        N[fixed], T[fixed] = prev.N[old[fixed]], prev.T[old[fixed]]
        idx = np.flatnonzero(inside)
        local = np.full(n, -1, np.int64)
        local[idx] = np.arange(idx.size)
        sup = trial.supports[idx].copy()
        disk = sup >= 0
        sup[disk] = local[sup[disk]]
        sup[disk & (sup < 0)] = NO_SUPPORT  # a support outside R
        sub = Packing._from_engine(np.ascontiguousarray(trial.centers[idx]),
                                   np.ascontiguousarray(radii[idx]), trial.stop_code[idx].copy(),
                                   np.ascontiguousarray(sup, dtype=np.int64),
                                   dict(trial.params, n=int(idx.size)))
        loads = f[idx] + _contact_loads(n, c.i, c.j, c.normal, N, T, radii, inside)[idx]
        left = time_limit - (time.perf_counter() - t0)
        if left <= 0:
            return None
        try:
            # exact: the vertex's unstable set (the interior point's spreads to R's edge)
            res = stability.check(sub, rotation=rotation, loads=loads, time_limit=left)
        except stability.StabilityError:
            return None  # (e.g. out of time): the global check decides
        # the sub-check's contacts in the whole packing's order
        sub_j = np.where(res.j >= 0, idx[np.maximum(res.j, 0)], res.j)
        pos = _lookup(key[interior], stability._pair_key(n, idx[res.i], sub_j))
        if np.any(pos < 0):
            return None
        N[interior], T[interior] = res.N[pos], res.T[pos]
        # A disk whose held boundary forces nearly cancel its weight has a tiny load scale in
        # the sub-check, which may then call a rounding-size slack unstable: if every unstable
        # disk's slack is within tolerance of its own weight, the whole packing's verification
        # of the merged network decides.
        nearly = not res.stable and bool(np.all(
            res.slack[res.unstable] <= stability._SLACK_TOL * weight[idx[res.unstable]]))
        if res.stable or nearly:
            N2, T2, _, v = stability._polished(trial, c, f, rotation, N, T, weight)
            if v.ok:
                return _result(trial, c, f, rotation, N2, T2, np.zeros(n), np.zeros((n, 3)),
                               total, idx.size, t0, stable=True, certificate=v)
            if not nearly:
                return None
        unstable = idx[res.unstable]
        outside = np.flatnonzero(~inside)
        if outside.size:
            gap, _ = cKDTree(trial.centers[outside], boxsize=box).query(trial.centers[unstable])
            edge = gap < EDGE * 2.0 * float(radii.max())
            if edge.any():  # R grows around them
                grown += 1
                if grown > MAX_GROW:
                    return None
                pts = np.vstack([pts, trial.centers[unstable[edge]]])
                continue
        slack = np.zeros(n)
        slack[idx] = res.slack
        imbalance = np.zeros((n, 3))
        imbalance[idx] = res.imbalance
        return _result(trial, c, f, rotation, N, T, slack, imbalance, total, idx.size, t0,
                       stable=False, unstable=unstable)


def _result(trial, c, f, rotation, N, T, slack, imbalance, total, region, t0, *, stable,
            unstable=None, certificate=None):
    n = trial.n
    dof = 3 if rotation == "free" else 2
    g = f + _contact_loads(n, c.i, c.j, c.normal, N, T, trial.radii, np.ones(n, bool))
    g[:, 2] /= trial.radii
    mu = float(np.tan(trial.theta))
    return stability.StabilityResult(
        stable=stable, unbalanced=float(slack.sum() / total),
        unstable=np.zeros(0, np.int64) if unstable is None else unstable, slack=slack,
        imbalance=imbalance, i=c.i, j=c.j, normal=c.normal, N=N, T=T,
        margin=N * mu + trial.cohesion - np.abs(T), rotation=rotation,
        status="feasible" if stable else "regional",
        residual=float(np.abs(g[:, :dof]).sum() / total), total_weight=total,
        timings={"regional": time.perf_counter() - t0, "region_disks": region,
                 "total": time.perf_counter() - t0},
        exact=stable, certificate=certificate)
