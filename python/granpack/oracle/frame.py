"""The frame analysis of SPEC section 5 in plain NumPy, written from SPEC.md and the README
alone: brute-force contacts, its own loads, dense assembly member by member,
numpy.linalg.solve, its own equilibrium check and result type. It shares no code with
granpack.frame or granpack.loads (not even constants): the reference the C++ frame is tested
against. It reads the parameters of the package's Load objects (their public fields) and
computes the loads from them itself."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

FLOOR, LEFT_WALL, RIGHT_WALL = -1, -2, -3  # the support codes, as the README documents them


@dataclass
class Result:
    """Same field names as granpack.frame.FrameResult, for comparison."""

    model: str
    i: np.ndarray
    j: np.ndarray
    length: np.ndarray
    R_eff: np.ndarray
    a: np.ndarray
    K: np.ndarray
    L_t: np.ndarray
    E: np.ndarray
    A: np.ndarray
    I: np.ndarray
    N: np.ndarray
    V: np.ndarray
    M_i: np.ndarray
    M_j: np.ndarray
    u: np.ndarray
    loads: np.ndarray
    reactions: np.ndarray
    support_member: np.ndarray
    residual: float
    backward_error: float
    equilibrium_error: float
    excluded: np.ndarray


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
            dx, dy = c[b, 0] - c[a, 0], c[b, 1] - c[a, 1]
            if packing.params.get("periodic"):  # the nearest image of b
                dx -= packing.width * round(dx / packing.width)
            d = math.hypot(dx, dy)
            if d - (r[a] + r[b]) <= rel_tol * (r[a] + r[b]):
                out.append((a, b, (dx / d, dy / d)))
    return out


# -- loads (SPEC section 5 and the README's rules), disk by disk and ray by ray ----------------
def _rays(lo, hi, r_min):
    """The README's ray rule: rays at most r_min / 4 apart, at the midpoints of equal intervals
    of [lo, hi]; returns (positions, width per ray)."""
    n = max(1, math.ceil((hi - lo) / (r_min / 4)))
    h = (hi - lo) / n
    return [lo + (k + 0.5) * h for k in range(n)], h


def tributary(packing, side, lo, hi):
    """{disk: tributary length} for rays from `side` ("top", "left", "right") over [lo, hi]: each
    ray belongs to the disk it meets first (the last in disk order on an exact tie)."""
    out = {}
    if packing.n == 0 or hi <= lo:
        return out
    c, r = packing.centers, packing.radii
    pos, h = _rays(lo, hi, float(min(r)))
    for t in pos:
        best, best_reach = None, -math.inf
        for k in range(packing.n):
            across, along = (c[k, 0], c[k, 1]) if side == "top" else (c[k, 1], c[k, 0])
            off = t - across
            if side == "top" and packing.params.get("periodic"):  # the nearest image of k
                off -= packing.width * round(off / packing.width)
            if abs(off) > r[k]:
                continue
            half = math.sqrt(max(r[k] ** 2 - off**2, 0.0))
            reach = along + half if side in ("top", "right") else -(along - half)
            if reach >= best_reach:
                best, best_reach = k, reach
        if best is not None:
            out[best] = out.get(best, 0.0) + h
    return out


def nodal(packing, loads):
    """(N, 3) nodal loads (Fx, Fy, M) of None (self-weight), a package Load, a list of them, or
    an (N, 3) array."""
    n = packing.n
    if loads is None:
        loads = [_Weight(1.0)]
    is_load = lambda x: hasattr(x, "__dataclass_fields__")  # noqa: E731
    if is_load(loads):
        loads = [loads]
    if not (isinstance(loads, (list, tuple)) and loads and all(is_load(x) for x in loads)):
        return np.array(loads, dtype=float).reshape(n, 3)
    f = np.zeros((n, 3))
    for load in loads:
        kind = type(load).__name__
        if kind in ("SelfWeight", "_Weight"):  # W = Gs pi r^2 downwards (SPEC 1)
            for k in range(n):
                f[k, 1] -= load.factor * packing.gs * math.pi * packing.radii[k] ** 2
        elif kind == "Surcharge":
            _surcharge(packing, load.q, f)
        elif kind == "SideLoad":
            _side(packing, load.total, load.side, load.upper, f)
        elif kind == "_Fig12":  # a surcharge of total `vertical` over the width; push 1/3 right
            _surcharge(packing, load.vertical / packing.width, f)
            _side(packing, load.horizontal, "right", 1 / 3, f)
        elif kind == "PointLoad":
            ids = np.atleast_1d(load.disks)
            for col, v in enumerate((load.fx, load.fy, load.m)):
                vals = np.broadcast_to(np.asarray(v, float).reshape(-1), ids.shape)
                for k, val in zip(ids, vals):
                    f[k, col] += val
        else:
            raise ValueError(f"oracle: unknown load {load!r}")
    return f


@dataclass(frozen=True)
class _Weight:
    factor: float


def _surcharge(packing, q, f):
    c, r = packing.centers, packing.radii
    if packing.walls or packing.params.get("periodic"):
        lo, hi = 0.0, packing.width
    else:
        lo, hi = min(c[:, 0] - r), max(c[:, 0] + r)
    for k, w in tributary(packing, "top", lo, hi).items():
        f[k, 1] -= q * w


def _side(packing, total, side, upper, f):
    top = max(packing.centers[:, 1] + packing.radii)
    share = tributary(packing, side, (1 - upper) * top, top)
    whole = sum(share.values())
    for k, w in share.items():
        f[k, 0] += (-1.0 if side == "right" else 1.0) * total * w / whole


# -- the frame ---------------------------------------------------------------------------------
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


def _members(packing, G, nu, P, supports, model, rel_tol):
    if not (G > 0 and math.isfinite(G)) or not (-1 < nu <= 0.5):
        raise ValueError("oracle: G must be positive, -1 < nu <= 0.5")
    if supports not in ("fixed", "slide") or model not in ("frame", "truss"):
        raise ValueError("oracle: supports fixed/slide, model frame/truss")
    con = contacts(packing, rel_tol)
    P = np.full(len(con), float(P)) if np.ndim(P) == 0 else np.asarray(P, float)
    if P.shape != (len(con),) or not np.all(P > 0):
        raise ValueError("oracle: P must be positive, one value or one per contact")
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
    return members, removed


def _assemble(members, nodes, d):
    index = {v: k for k, v in enumerate(nodes)}
    keep_dofs = [0, 1, 3, 4] if d == 2 else list(range(6))
    Kg = np.zeros((d * len(nodes), d * len(nodes)))
    for m in members:
        T = _rotation(*m["n"])
        ke = (T.T @ _local_stiffness(m["K"], m["Lt"], m["l"]) @ T)[np.ix_(keep_dofs, keep_dofs)]
        dofs = [d * index[m["i"]] + p for p in range(d)]
        ends = [dofs] + ([[d * index[m["j"]] + p for p in range(d)]] if m["j"] >= 0 else [])
        flat = sum(ends, [])
        Kg[np.ix_(flat, flat)] += ke[: len(flat), : len(flat)]
    return Kg, index


def stiffness(packing, *, G, nu, P, supports="fixed", model="frame", rel_tol=1e-9):
    """The dense global stiffness matrix (node-major dofs, disks in their own order)."""
    members, removed = _members(packing, G, nu, P, supports, model, rel_tol)
    nodes = [v for v in range(packing.n) if v not in removed]
    return _assemble(members, nodes, 2 if model == "truss" else 3)[0]


def analyze(packing, *, G, nu, P, loads=None, supports="fixed", model="frame", rel_tol=1e-9,
            **_solver_options) -> Result:
    """Same arguments and fields as granpack.frame.analyze (solver options are ignored)."""
    members, removed = _members(packing, G, nu, P, supports, model, rel_tol)
    nodes = [v for v in range(packing.n) if v not in removed]
    d = 2 if model == "truss" else 3
    Kg, index = _assemble(members, nodes, d)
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
    reactions = np.array(reactions).reshape(-1, d)
    return Result(
        model=model, i=col("i").astype(np.int64), j=col("j").astype(np.int64), length=col("l"),
        R_eff=col("r_eff"), a=col("a"), K=col("K"), L_t=col("Lt"), E=np.full(len(members), E),
        A=col("K") * col("l") / E, I=col("Lt") * col("l") ** 3 / (12 * E), N=np.array(N),
        V=np.array(V), M_i=np.array(Mi), M_j=np.array(Mj), u=u_all, loads=f_all,
        reactions=reactions, support_member=np.array(sup, np.int64),
        residual=float(resid / np.abs(f).max()), backward_error=float(
            resid / (np.abs(Kg).sum(1).max() * np.abs(u).max() + np.abs(f).max())),
        equilibrium_error=_imbalance(packing, nodes, f_all, members, sup, reactions, d, N, V),
        excluded=np.array(sorted(removed), np.int64))


def _imbalance(packing, nodes, f, members, sup, reactions, d, N, V):
    """max(|sum of forces|, |sum of moments about the origin|) over the load's own magnitude:
    the applied loads on kept disks and the support forces at the contact points."""
    where = {FLOOR: (0.0, -1.0), LEFT_WALL: (-1.0, 0.0), RIGHT_WALL: (1.0, 0.0)}
    Fx = Fy = M = 0.0
    size = moment_size = 0.0
    for v in nodes:
        x, y = packing.centers[v]
        fx, fy, m = f[v]
        Fx, Fy, M = Fx + fx, Fy + fy, M + x * fy - y * fx + (m if d == 3 else 0.0)
        size += abs(fx) + abs(fy)
        moment_size += abs(x * fy) + abs(y * fx) + (abs(m) if d == 3 else 0.0)
    for k, R in zip(sup, reactions):
        mem = members[k]
        nx, ny = where[mem["j"]]
        x = packing.centers[mem["i"], 0] + packing.radii[mem["i"]] * nx
        y = packing.centers[mem["i"], 1] + packing.radii[mem["i"]] * ny
        Fx, Fy = Fx + R[0], Fy + R[1]
        M += x * R[1] - y * R[0] + (R[2] if d == 3 else 0.0)
        moment_size += abs(x * R[1]) + abs(y * R[0]) + (abs(R[2]) if d == 3 else 0.0)
    if packing.params.get("periodic"):
        # a member to an image of j carries its force to j one period away from that image
        w = packing.width
        for m, n_, v_ in zip(members, N, V):
            if m["j"] < 0:
                continue
            dx = packing.centers[m["j"], 0] - packing.centers[m["i"], 0]
            shift = -round(dx / w)
            if shift:
                # the force the member's end exerts at j, in global axes: N along, V across
                f_y = m["n"][1] * n_ + m["n"][0] * v_
                M += shift * w * f_y
                moment_size += abs(shift * w * f_y)
    if size == 0:
        return 0.0
    return max(math.hypot(Fx, Fy) / size, abs(M) / moment_size if moment_size else 0.0)
