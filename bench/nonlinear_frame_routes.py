"""Issue 19 groundwork: routes to the nonlinear frame's fixed point, measured.

The fixed point (SPEC 7.4): every closed member has the Hertz-Mindlin stiffness of its own |N|
(K = k0 |N|^(1/3), L_t = lt0 |N|^(1/3)), members in tension open and carry nothing. In terms
of displacements u this is a continuous law, N = -(k0 delta)^(3/2) for an approach delta > 0
and 0 otherwise (L_t -> 0 with N), so it is also the root of R(u) = f - internal(u). Routes:

* ``picard-all``: Picard on P (P <- |N| of the last solve), every tensile member opened at once,
  an open member closed when its approach would carry more than the floor (1e-6 of the linear
  solution's mean compression), disks cut off from every support left out for good.
* ``picard-half``: the same, but each iteration opens only the more tensile half of the tensile
  members, and a member closes at most twice (against cycles).
* ``smoothed-newton``: Newton on R(u) = 0 with its exact (non-symmetric) Jacobian (SciPy's
  sparse LU), delta_+ smoothed as (delta + sqrt(delta^2 + eps^2)) / 2 and eps lowered tenfold
  per stage from the linear solution's median |delta| to 0; at most 50 steps per stage,
  backtracking on ||R||. A variant first fits the scale of the linear solution (the internal
  forces are homogeneous of degree 3/2 in u) and starts at eps = 1e-6 of the median |delta|.

* ``frozen-shear Newton``: Newton with the symmetric tangent that drops dL_t/d delta (the
  matrix SimplicialLDLT could factor), tangent stiffnesses floored; backtracking on ||R||.
* ``nested``: Picard on L_t alone; for fixed L_t the law is the gradient of a convex energy,
  minimised by Newton steps with Armijo on the energy (no active set for opening).
* ``Fischer-Burmeister``: semismooth Newton on (u, s = |N|^(1/3)), where the law is polynomial,
  with the complementarity of s and s^2/k0 - delta; Armijo on the merit 1/2 ||Phi||^2.
* Larger cases (300 disks deposited and settled, 1000 deposited) run the smoothed Newton only.

Prototype code for choosing a route, not the package's implementation: NumPy/SciPy, one fresh
frame per Picard iteration.

    python bench/nonlinear_frame_routes.py [N_LARGE]   # default 10000;
                                                      # writes bench/results/nonlinear-frame-routes.md
"""
from __future__ import annotations

import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spl
from scipy.sparse.csgraph import connected_components

import granpack
from granpack import _core, loads
from granpack.frame import members, nodal

G, NU, P0, FLOOR = 1e6, 0.3, 0.01, 1e-6


class Network:
    """The contact network's members, their Hertz constants and a dense local<->global map."""

    def __init__(self, p, load):
        m = members(p, G=G, nu=NU, P=P0)
        self.p, self.f = p, nodal(p, load)[:, :3]
        self.i, self.j, self.n, self.l = m["i"], m["j"], m["normal"], m["length"]
        c = np.cbrt(0.75 * (1 - NU) * m["R_eff"] / G)
        self.k0, self.lt0 = 2 * G / (1 - NU) * c, 4 * G / (2 - NU) * c  # K = k0 P^(1/3)
        self.jj = np.where(self.j >= 0, self.j, 0)
        self.ground = np.where(self.j >= 0, self.j, p.n)

    # -- Picard: one linear frame per iteration ------------------------------------------------
    def solve(self, P, active, excluded):
        """Linear frame of the active members with stiffness at P; floating parts excluded."""
        p, i, j = self.p, self.i, self.j
        touches = excluded[i] | np.where(j >= 0, excluded[self.jj], False)
        a = active & ~touches
        g = sp.coo_matrix((np.ones(a.sum()), (i[a], self.ground[a])), shape=(p.n + 1, p.n + 1))
        lab = connected_components(g, directed=False)[1]
        excluded |= lab[:p.n] != lab[p.n]
        if excluded.all():
            return np.zeros(i.size), np.full((p.n, 3), np.nan), np.zeros(i.size, bool)
        a &= ~(excluded[i] | np.where(j >= 0, excluded[self.jj], False))
        nodes = np.flatnonzero(~excluded)
        new = np.full(p.n, -1)
        new[nodes] = np.arange(nodes.size)
        jk = np.where(j[a] >= 0, new[self.jj[a]], j[a])
        fr = _core.Frame(nodes.size, p.centers[nodes, 0], p.centers[nodes, 1], new[i[a]], jk,
                         self.n[a, 0], self.n[a, 1], self.l[a], self.k0[a] * np.cbrt(P[a]),
                         self.lt0[a] * np.cbrt(P[a]), np.zeros(a.sum(), np.uint8), False, "auto",
                         False, 1)
        U = fr.solve(self.f[nodes].reshape(-1, 1))[0][:, 0]
        N = np.zeros(i.size)
        N[a] = fr.forces(U)["N"]
        u = np.full((p.n, 3), np.nan)
        u[nodes] = U.reshape(-1, 3)
        return N, u, a

    def approach(self, u):
        du = np.where((self.j >= 0)[:, None], u[self.jj, :2], 0.0) - u[self.i, :2]
        return -(du * self.n).sum(1)


def picard(net, half, max_iter=200, tol=1e-10):
    t0 = time.perf_counter()
    m = net.i.size
    excluded = np.zeros(net.p.n, bool)
    N, u, active = net.solve(np.full(m, P0), np.ones(m, bool), excluded)
    floor = FLOOR * np.abs(N[N < 0]).mean()
    closes = np.zeros(m, int)
    for it in range(1, max_iter + 1):
        hertz = (net.k0 * np.maximum(net.approach(u), 0)) ** 1.5
        tense = np.sort(N[active & (N > 0)])[::-1]
        cut = tense[(tense.size - 1) // 2] if half and tense.size else 0.0
        opens = active & (N > 0) & (N >= cut)
        closing = ~active & (hertz >= floor) & ((closes < 2) if half else True)
        closes += closing
        P = np.where(active, np.maximum(np.abs(N), floor), floor)
        old = N
        if excluded.sum() == net.p.n:
            break
        N, u, new = net.solve(P, (active & ~opens) | closing, excluded)
        change = np.max(np.abs(N - old)[new] / np.maximum(np.abs(N[new]), 1e-300), initial=0.0)
        flips = int(np.sum(new != active))
        active = new
        if change < tol and flips == 0 and np.all(N[active] < 0) and active.any():
            return dict(converged=True, iterations=it, seconds=time.perf_counter() - t0,
                        open=int((~active).sum()), excluded=int(excluded.sum()), residual=np.nan)
    return dict(converged=False, iterations=it, seconds=time.perf_counter() - t0,
                open=int((~active).sum()), excluded=int(excluded.sum()), residual=np.nan)


# -- smoothed Newton on R(u) = 0 ---------------------------------------------------------------
def _local(K, Lt, l):
    k = np.zeros((K.size, 6, 6))
    k[:, 0, 0] = k[:, 3, 3] = K
    k[:, 0, 3] = k[:, 3, 0] = -K
    for a, b, v in ((1, 1, Lt), (1, 2, Lt * l / 2), (1, 4, -Lt), (1, 5, Lt * l / 2),
                    (2, 2, Lt * l * l / 3), (2, 4, -Lt * l / 2), (2, 5, Lt * l * l / 6),
                    (4, 4, Lt), (4, 5, -Lt * l / 2), (5, 5, Lt * l * l / 3)):
        k[:, a, b] = k[:, b, a] = v
    return k


class Local:
    """Members in local axes: rotations T, the global DOFs of each end, assembly, and the
    internal forces of the fixed-point law at displacements u."""

    def __init__(self, net):
        p, m = net.p, net.i.size
        self.net, self.m, self.nd, self.f = net, m, 3 * p.n, net.f.reshape(-1)
        c, s = net.n[:, 0], net.n[:, 1]
        T = np.zeros((m, 6, 6))
        for b in (0, 3):
            T[:, b, b] = T[:, b + 1, b + 1] = c
            T[:, b, b + 1], T[:, b + 1, b] = s, -s
            T[:, b + 2, b + 2] = 1
        dof = np.empty((m, 6), np.int64)
        dof[:, :3] = 3 * net.i[:, None] + np.arange(3)
        dof[:, 3:] = np.where((net.j < 0)[:, None], -1, 3 * net.jj[:, None] + np.arange(3))
        self.T, self.dof, self.ok = T, dof, dof >= 0
        self.okk = self.ok[:, :, None] & self.ok[:, None, :]
        self.rows = np.broadcast_to(dof[:, :, None], (m, 6, 6))[self.okk]
        self.cols = np.broadcast_to(dof[:, None, :], (m, 6, 6))[self.okk]
        self.S = _local(np.zeros(m), np.ones(m), net.l)  # the shear/bending block per unit L_t

    def assemble(self, kl):
        ke = np.einsum("mba,mbc,mcd->mad", self.T, kl, self.T)
        return sp.coo_matrix((ke[self.okk], (self.rows, self.cols)), shape=(self.nd, self.nd)).tocsc()

    def local(self, u):
        return np.einsum("mab,mb->ma", self.T, np.where(self.ok, u[np.maximum(self.dof, 0)], 0.0))

    def scatter(self, fl):
        F = np.zeros(self.nd)
        np.add.at(F, self.dof[self.ok], np.einsum("mba,mb->ma", self.T, fl)[self.ok])
        return F

    def internal(self, u, Lt=None):
        """Internal forces, approaches delta and |N| (Lt given: the shear law at that L_t)."""
        d = self.local(u)
        delta = d[:, 0] - d[:, 3]
        Nabs = (self.net.k0 * np.maximum(delta, 0)) ** 1.5
        Lt = self.net.lt0 * np.cbrt(Nabs) if Lt is None else Lt
        fl = Lt[:, None] * np.einsum("mab,mb->ma", self.S, d)
        fl[:, 0] += Nabs
        fl[:, 3] -= Nabs
        return self.scatter(fl), delta, Nabs, fl

    def judge(self, u, old, act, tol):
        """The iterate's state, and whether it is the fixed point: member forces changed by less
        than tol (relative), the same members closed, residual below 1e-9 of the load."""
        F, delta, Nabs, fl = self.internal(u)
        change = np.abs(fl - old).max() / np.abs(fl).max()
        flips = int(np.sum((delta > 0) != act))
        rn = np.linalg.norm(self.f - F) / np.linalg.norm(self.f)
        return F, delta, Nabs, fl, delta > 0, rn, bool(change < tol and flips == 0 and rn < 1e-9)

    def start(self):
        """The linear frame at P0, scaled to best balance the load under the law (the internal
        forces are homogeneous of degree 3/2 in u)."""
        ml = members(self.net.p, G=G, nu=NU, P=P0)
        u = spl.spsolve(self.assemble(_local(ml["K"], ml["L_t"], self.net.l)), self.f)
        F0 = self.internal(u)[0]
        return u * (self.f @ F0 / (F0 @ F0)) ** (2 / 3)


def _result(ok, it, t0, open_, rn, factorisations=None):
    return dict(converged=bool(ok), iterations=it if factorisations is None else f"{it} ({factorisations})",
                seconds=time.perf_counter() - t0, open=int(open_), excluded=0, residual=float(rn))


def frozen_newton(net, floor=1e-3, max_iter=300, tol=1e-10):
    """Newton on R(u) = f - F(u) with the symmetric tangent that leaves out dL_t/d delta (what
    SimplicialLDLT can factor): Hertz's axial tangent 1.5 K(|N|) and L_t(|N|), each floored at
    the stiffness of ``floor`` times the start's mean force; backtracking on ||R||."""
    t0, loc = time.perf_counter(), Local(net)
    u = loc.start()
    F, delta, Nabs, fl = loc.internal(u)
    pf = floor * Nabs[Nabs > 0].mean()
    nf, act = np.linalg.norm(loc.f), delta > 0
    for it in range(1, max_iter + 1):
        rn = np.linalg.norm(loc.f - F) / nf
        kt = np.maximum(1.5 * net.k0 ** 1.5 * np.sqrt(np.maximum(delta, 0)), net.k0 * np.cbrt(pf))
        lt = np.maximum(net.lt0 * np.cbrt(Nabs), net.lt0 * np.cbrt(pf))
        du = spl.splu(loc.assemble(_local(kt, lt, net.l))).solve(loc.f - F)
        step = 1.0
        while step > 1e-3 and np.linalg.norm(loc.f - loc.internal(u + step * du)[0]) / nf >= rn:
            step /= 2
        u = u + step * du
        F, delta, Nabs, fl, act, rn, done = loc.judge(u, fl, act, tol)
        if done:
            break
    return _result(done, it, t0, np.sum(~act), rn)


def nested(net, inner=30, outer=200, floor=1e-3, tol=1e-10):
    """Picard on L_t alone (L_t <- lt0 |N|^(1/3) after each inner solve); inside, for fixed L_t,
    the law is the gradient of a convex energy (Hertz's (2/5) k0^(3/2) delta_+^(5/2) per member
    plus the quadratic shear/bending energy), minimised by Newton steps (floored Hessian,
    Armijo backtracking on the energy): opening and closing need no active set."""
    t0, loc = time.perf_counter(), Local(net)
    u = loc.start()
    F, delta, Nabs, fl = loc.internal(u)
    pf = floor * Nabs[Nabs > 0].mean()
    kf, lf = net.k0 * np.cbrt(pf), net.lt0 * np.cbrt(pf)
    nf, act, Lt, count = np.linalg.norm(loc.f), delta > 0, net.lt0 * np.cbrt(Nabs), 0

    def energy(v):
        d = loc.local(v)
        dp = np.maximum(d[:, 0] - d[:, 3], 0)
        return (0.4 * net.k0 ** 1.5 * dp ** 2.5).sum() + 0.5 * (
            Lt * np.einsum("ma,mab,mb->m", d, loc.S, d)).sum() - loc.f @ v

    for it in range(1, outer + 1):
        for _ in range(inner):
            F, delta = loc.internal(u, Lt)[:2]
            g = F - loc.f
            if np.linalg.norm(g) / nf < 1e-12:
                break
            kt = np.maximum(1.5 * net.k0 ** 1.5 * np.sqrt(np.maximum(delta, 0)), kf)
            du = -spl.splu(loc.assemble(_local(kt, np.maximum(Lt, lf), net.l))).solve(g)
            count += 1
            e0, slope, step = energy(u), g @ du, 1.0
            while energy(u + step * du) > e0 + 1e-4 * step * slope and step > 1e-8:
                step /= 2
            u = u + step * du
        F, delta, Nabs, fl, act, rn, done = loc.judge(u, fl, act, tol)
        if done:
            break
        Lt = net.lt0 * np.cbrt(Nabs)
    return _result(done, it, t0, np.sum(~act), rn, count)


def fischer_burmeister(net, max_iter=200):
    """Semismooth Newton on (u, s) with s = |N|^(1/3), where the law is polynomial: N = s^3,
    L_t = lt0 s, and s >= 0 complementary to s^2/k0 - delta >= 0 (so s = sqrt(k0 delta_+)),
    written phi(s, g) = s + g - sqrt(s^2 + g^2) = 0; the exact (non-symmetric) Jacobian, sparse
    LU, Armijo on the merit 1/2 ||Phi||^2 (rows scaled by ||f|| and the median s)."""
    t0, loc = time.perf_counter(), Local(net)
    m, nd = loc.m, loc.nd
    u = loc.start()
    d = loc.local(u)
    s = np.sqrt(net.k0 * np.maximum(d[:, 0] - d[:, 3], 0))
    nf = np.linalg.norm(loc.f)
    w = np.concatenate([np.full(nd, 1 / nf), np.full(m, 1 / np.median(s[s > 0]))])
    e = loc.T[:, 0, :] - loc.T[:, 3, :]  # d delta / d (local end displacements)
    at = np.broadcast_to(np.arange(m)[:, None], (m, 6))[loc.ok]

    def phi(u, s):
        d = loc.local(u)
        Sd = np.einsum("mab,mb->ma", loc.S, d)
        fl = (net.lt0 * s)[:, None] * Sd
        fl[:, 0] += s ** 3
        fl[:, 3] -= s ** 3
        g = s * s / net.k0 - (d[:, 0] - d[:, 3])
        r = np.sqrt(s * s + g * g)
        return np.concatenate([loc.scatter(fl) - loc.f, s + g - r]) * w, Sd, g, r

    for it in range(1, max_iter + 1):
        P, Sd, g, r = phi(u, s)
        rn = np.linalg.norm(P[:nd])
        if rn < 1e-11 and np.abs(P[nd:]).max() < 1e-12:
            break
        rr = np.where(r > 0, r, 1.0)
        ps = np.where(r > 0, 1 - s / rr, 1 - 1 / np.sqrt(2))
        pg = np.where(r > 0, 1 - g / rr, 1 - 1 / np.sqrt(2))
        colloc = net.lt0[:, None] * Sd
        colloc[:, 0] += 3 * s * s
        colloc[:, 3] -= 3 * s * s
        B = sp.coo_matrix((np.einsum("mba,mb->ma", loc.T, colloc)[loc.ok], (loc.dof[loc.ok], at)), shape=(nd, m))
        C = sp.coo_matrix(((-pg[:, None] * e)[loc.ok], (at, loc.dof[loc.ok])), shape=(m, nd))
        J = sp.diags(w) @ sp.bmat([[loc.assemble(_local(np.zeros(m), net.lt0 * s, net.l)), B],
                                    [C, sp.diags(ps + pg * 2 * s / net.k0)]]).tocsc()
        J = J + 1e-10 * sp.diags(np.concatenate([np.full(nd, np.abs(J.diagonal()[:nd]).max()), np.zeros(m)]))
        dz = spl.splu(J).solve(-P)
        merit, step = 0.5 * P @ P, 1.0
        while step > 1e-10:
            P2 = phi(u + step * dz[:nd], s + step * dz[nd:])[0]
            if 0.5 * P2 @ P2 <= (1 - 1e-4 * step) * merit:
                break
            step /= 2
        u, s = u + step * dz[:nd], s + step * dz[nd:]
    P = phi(u, s)[0]
    rn = np.linalg.norm(P[:nd])
    return _result(rn < 1e-11 and np.abs(P[nd:]).max() < 1e-12, it, t0, np.sum(s < 1e-9 * s.max()), rn)


def smoothed_newton(net, stages=13, steps=50, first=0, scaled=False):
    t0 = time.perf_counter()
    p, m = net.p, net.i.size
    loc = Local(net)
    T, dof, ok, nd, f = loc.T, loc.dof, loc.ok, loc.nd, loc.f
    assemble = loc.assemble

    def state(u, eps):
        d = np.einsum("mab,mb->ma", T, np.where(ok, u[np.maximum(dof, 0)], 0.0))
        delta = d[:, 0] - d[:, 3]
        q = np.sqrt(delta * delta + eps * eps)
        dp, ddp = ((delta + q) / 2, (1 + delta / np.maximum(q, 1e-300)) / 2) if eps > 0 else \
            (np.maximum(delta, 0), (delta > 0).astype(float))
        Nabs = (net.k0 * dp) ** 1.5
        Lt = net.lt0 * np.cbrt(Nabs)
        fl = np.einsum("mab,mb->ma", _local(np.zeros(m), Lt, net.l), d)
        fl[:, 0] += Nabs
        fl[:, 3] -= Nabs
        F = np.zeros(nd)
        np.add.at(F, dof[ok], np.einsum("mba,mb->ma", T, fl)[ok])
        return F, d, dp, ddp, Lt, delta

    def jacobian(d, dp, ddp, Lt):
        kt = 1.5 * net.k0 ** 1.5 * np.sqrt(dp) * ddp
        kt = np.maximum(kt, 1e-12 * kt.max())
        kl = _local(kt, np.maximum(Lt, 1e-12 * max(Lt.max(), 1e-300)), net.l)
        w = np.einsum("mab,mb->ma", _local(np.zeros(m), np.ones(m), net.l), d)
        dLt = net.lt0 * np.sqrt(net.k0) * 0.5 / np.sqrt(np.maximum(dp, 1e-300)) * ddp
        kl[:, :, 0] += dLt[:, None] * w
        kl[:, :, 3] -= dLt[:, None] * w
        return assemble(kl)


    m_lin = members(p, G=G, nu=NU, P=P0)
    u = spl.spsolve(assemble(_local(m_lin["K"], m_lin["L_t"], net.l)), f)
    d0 = np.einsum("mab,mb->ma", T, np.where(ok, u[np.maximum(dof, 0)], 0.0))
    if scaled:  # the internal forces are homogeneous of degree 3/2 in u: fit the scale first
        F0 = state(u, 0.0)[0]
        u = u * (f @ F0 / (F0 @ F0)) ** (2 / 3)
        d0 = np.einsum("mab,mb->ma", T, np.where(ok, u[np.maximum(dof, 0)], 0.0))
    e0 = np.median(np.abs(d0[:, 0] - d0[:, 3]))
    norm_f, total, rn = np.linalg.norm(f), 0, np.inf
    for eps in [e0 * 10.0 ** -k for k in range(first, stages)] + [0.0]:
        for _ in range(steps):
            F, d, dp, ddp, Lt, delta = state(u, eps)
            rn = np.linalg.norm(f - F) / norm_f
            if rn < 1e-11:
                break
            du = spl.splu(jacobian(d, dp, ddp, Lt)).solve(f - F)
            total += 1
            step = 1.0
            while step > 1e-6 and np.linalg.norm(f - state(u + step * du, eps)[0]) / norm_f >= rn * (1 - 1e-4 * step):
                step /= 2
            u = u + step * du
    F, d, dp, ddp, Lt, delta = state(u, 0.0)
    rn = np.linalg.norm(f - F) / norm_f
    return dict(converged=bool(rn < 1e-10), iterations=total, seconds=time.perf_counter() - t0,
                open=int(np.sum(delta <= 0)), excluded=0, residual=float(rn))


def main(argv):
    n_large = int(float(argv[0])) if argv else 10_000
    fig12 = granpack.pack(100, "M", theta=0.4, seed=0)
    large = granpack.pack(n_large, "S", theta=0.4, seed=1)
    mid = granpack.pack(300, "S", theta=0.4, seed=1)
    cases = [("Fig. 12 packing, Fig. 12 load", fig12, loads.fig12(), True),
             ("Fig. 12 packing, self-weight", fig12, None, True),
             ("300 disks (S, theta 0.4), self-weight", mid, None, "newton"),
             ("the same settled (rotation free), self-weight", granpack.settle(mid)[0], None, "newton"),
             ("1000 disks (S, theta 0.4), self-weight", granpack.pack(1000, "S", theta=0.4, seed=1), None, "newton"),
             (f"{n_large} disks (S, theta 0.4), self-weight", large, None, False)]
    lines = ["# Nonlinear frame: routes to the fixed point (issue 19)", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/nonlinear_frame_routes.py {' '.join(argv)}`; G {G:g}, nu {NU}, "
             f"P {P0} for the linear start, floor {FLOOR:g} of its mean compression; one run each", "",
             "| case | members (tensile in the linear frame) | route | converged | iterations | s | open | excluded disks | residual |",
             "|---|---|---|---|---|---|---|---|---|"]
    import warnings
    warnings.simplefilter("ignore")
    for name, p, load, small in cases:
        net = Network(p, load)
        lin = granpack.frame.analyze(p, G=G, nu=NU, P=P0, loads=load)
        routes = [("picard-all", lambda: picard(net, False)), ("picard-half", lambda: picard(net, True))]
        if small == "newton":  # the one route that converged on Fig. 12
            routes.append(("smoothed-newton", lambda: smoothed_newton(net)))
            routes.append(("smoothed-newton, scaled start, eps from 1e-6", lambda: smoothed_newton(net, first=6, scaled=True)))
        elif small:
            routes.append(("frozen-shear Newton, floor 1e-3", lambda: frozen_newton(net, 1e-3)))
            routes.append(("frozen-shear Newton, floor 1e-6", lambda: frozen_newton(net, 1e-6)))
            routes.append(("nested: Picard on L_t, 30 convex Newton steps inside", lambda: nested(net, 30)))
            routes.append(("nested: Picard on L_t, 1 convex Newton step inside", lambda: nested(net, 1)))
            routes.append(("Fischer-Burmeister semismooth Newton on (u, N^(1/3))", lambda: fischer_burmeister(net)))
            routes.append(("smoothed-newton", lambda: smoothed_newton(net)))
            routes.append(("smoothed-newton, scaled start, eps from 1e-6", lambda: smoothed_newton(net, first=6, scaled=True)))
        for route, run in routes:
            r = run()
            lines.append(f"| {name} | {lin.n_members} ({int(np.sum(lin.N > 0))}) | {route} | "
                         f"{r['converged']} | {r['iterations']} | {r['seconds']:.2f} | {r['open']} | "
                         f"{r['excluded']} | {r['residual']:.1e} |")
            print(lines[-1], flush=True)
    out = Path(__file__).parent / "results" / "nonlinear-frame-routes.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main(sys.argv[1:])
