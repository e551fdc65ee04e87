"""The frame analysis of SPEC section 5 in plain NumPy: brute-force contacts, dense assembly
member by member, numpy.linalg.solve. The reference the C++ frame is tested against."""
from __future__ import annotations

import math

import numpy as np

from ..frame import FrameResult, _check, equilibrium_error
from ..loads import nodal
from ..packing import FLOOR, LEFT_WALL, RIGHT_WALL


def contacts(packing, rel_tol=1e-9):
    """(i, j, normal) of every contact, ordered by i; floor, walls, then later disks."""
    c, r = packing.centers, packing.radii
    out = []
    for a in range(packing.n):
        if c[a, 1] - r[a] <= rel_tol * r[a]:
            out.append((a, FLOOR, (0.0, -1.0)))
        if packing.walls and c[a, 0] - r[a] <= rel_tol * r[a]:
            out.append((a, LEFT_WALL, (-1.0, 0.0)))
        if packing.walls and packing.width - c[a, 0] - r[a] <= rel_tol * r[a]:
            out.append((a, RIGHT_WALL, (1.0, 0.0)))
        for b in range(a + 1, packing.n):
            d = math.dist(c[a], c[b])
            if d - (r[a] + r[b]) <= rel_tol * (r[a] + r[b]):
                out.append((a, b, tuple((c[b] - c[a]) / d)))
    return out


def _local_stiffness(K, Lt, l):
    return np.array([
        [K, 0, 0, -K, 0, 0],
        [0, Lt, Lt * l / 2, 0, -Lt, Lt * l / 2],
        [0, Lt * l / 2, Lt * l * l / 3, 0, -Lt * l / 2, Lt * l * l / 6],
        [-K, 0, 0, K, 0, 0],
        [0, -Lt, -Lt * l / 2, 0, Lt, -Lt * l / 2],
        [0, Lt * l / 2, Lt * l * l / 6, 0, -Lt * l / 2, Lt * l * l / 3]])


def _rotation(nx, ny):
    R = np.array([[nx, ny, 0], [-ny, nx, 0], [0, 0, 1.0]])
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R
    return T


def analyze(packing, *, G, nu, P, loads=None, supports="fixed", model="frame", rel_tol=1e-9,
            **_solver_options) -> FrameResult:
    """Same arguments and result as granpack.frame.analyze (solver options are ignored)."""
    con = contacts(packing, rel_tol)
    G, nu, P = _check(G, nu, P, supports, model, "nd", len(con))
    r = packing.radii
    truss = model == "truss"
    members = []
    for k, (a, b, n) in enumerate(con):
        r_eff = r[a] * r[b] / (r[a] + r[b]) if b >= 0 else r[a]
        length = r[a] + r[b] if b >= 0 else r[a]
        rad = (3 * (1 - nu) * P[k] * r_eff / (4 * G)) ** (1 / 3)
        K, Lt = 2 * G * rad / (1 - nu), 4 * G * rad / (2 - nu)
        axial = truss or (supports == "slide" and b in (LEFT_WALL, RIGHT_WALL))
        members.append(dict(i=a, j=b, n=n, l=length, r_eff=r_eff, a=rad, K=K, Lt=0.0 if axial else Lt))
    removed = set()
    if truss:  # leave out, recursively, disks without two non-collinear members
        changed = True
        while changed:
            changed = False
            for v in range(packing.n):
                if v in removed:
                    continue
                dirs = [m["n"] for m in members if v in (m["i"], m["j"])]
                ok = any(abs(p[0] * q[1] - p[1] * q[0]) > 1e-9 for p in dirs for q in dirs)
                if not ok:
                    removed.add(v)
                    members = [m for m in members if v not in (m["i"], m["j"])]
                    changed = True
    nodes = [v for v in range(packing.n) if v not in removed]
    index = {v: k for k, v in enumerate(nodes)}
    d = 2 if truss else 3
    keep_dofs = [0, 1, 3, 4] if truss else list(range(6))
    ndof = d * len(nodes)
    Kg = np.zeros((ndof, ndof))
    for m in members:
        T = _rotation(*m["n"])
        ke = (T.T @ _local_stiffness(m["K"], m["Lt"], m["l"]) @ T)[np.ix_(keep_dofs, keep_dofs)]
        dofs = [d * index[m["i"]] + p for p in range(d)]
        ends = [dofs] + ([[d * index[m["j"]] + p for p in range(d)]] if m["j"] >= 0 else [])
        flat = sum(ends, [])
        Kg[np.ix_(flat, flat)] += ke[: len(flat), : len(flat)]
    f_all = nodal(packing, loads)
    f = f_all[nodes, :d].reshape(-1)
    # numpy.linalg.solve does not notice a numerically singular matrix: check the scaled one
    dscale = 1 / np.sqrt(np.abs(np.diag(Kg)))
    if np.linalg.cond(dscale[:, None] * Kg * dscale[None, :]) > 1e12:
        raise np.linalg.LinAlgError("singular stiffness matrix (a mechanism)")
    u = np.linalg.solve(Kg, f)
    N, V, Mi, Mj, reactions, sup = [], [], [], [], [], []
    for k, m in enumerate(members):
        ue = np.zeros(6)
        ue[[0, 1, 2][:d]] = u[d * index[m["i"]]: d * index[m["i"]] + d]
        if m["j"] >= 0:
            ue[[3, 4, 5][:d]] = u[d * index[m["j"]]: d * index[m["j"]] + d]
        T = _rotation(*m["n"])
        fl = _local_stiffness(m["K"], m["Lt"], m["l"]) @ (T @ ue)
        N.append(fl[3]), V.append(fl[4]), Mi.append(fl[2]), Mj.append(fl[5])
        if m["j"] < 0:
            fg = T.T @ fl
            reactions.append(fg[3:3 + d])
            sup.append(k)
    u_all = np.full((packing.n, d), np.nan)
    u_all[nodes] = u.reshape(-1, d)
    resid = np.abs(Kg @ u - f).max()
    col = lambda key: np.array([m[key] for m in members])  # noqa: E731
    E = 2 * G * (1 + nu)
    res = FrameResult(
        model=model, i=col("i").astype(np.int64), j=col("j").astype(np.int64), length=col("l"),
        R_eff=col("r_eff"), a=col("a"), K=col("K"), L_t=col("Lt"), E=np.full(len(members), E),
        A=col("K") * col("l") / E, I=col("Lt") * col("l") ** 3 / (12 * E), N=np.array(N),
        V=np.array(V), M_i=np.array(Mi), M_j=np.array(Mj), u=u_all, loads=f_all,
        reactions=np.array(reactions).reshape(-1, d), support_member=np.array(sup, np.int64),
        residual=float(resid / np.abs(f).max()), backward_error=float(
            resid / (np.abs(Kg).sum(1).max() * np.abs(u).max() + np.abs(f).max())),
        equilibrium_error=0.0, residual_unrefined=math.nan, backward_error_unrefined=math.nan,
        pivot_ratio=math.nan, factor_nonzeros=int(np.count_nonzero(Kg)),
        excluded=np.array(sorted(removed), np.int64))
    res.equilibrium_error = equilibrium_error(packing, res)
    return res
