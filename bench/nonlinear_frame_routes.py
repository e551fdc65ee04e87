"""Issue 19 groundwork: three routes to the nonlinear frame's fixed point, measured.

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


def smoothed_newton(net, stages=13, steps=50, first=0, scaled=False):
    t0 = time.perf_counter()
    p, m = net.p, net.i.size
    c, s = net.n[:, 0], net.n[:, 1]
    T = np.zeros((m, 6, 6))
    for b in (0, 3):
        T[:, b, b] = T[:, b + 1, b + 1] = c
        T[:, b, b + 1], T[:, b + 1, b] = s, -s
        T[:, b + 2, b + 2] = 1
    dof = np.empty((m, 6), np.int64)
    dof[:, :3] = 3 * net.i[:, None] + np.arange(3)
    dof[:, 3:] = np.where((net.j < 0)[:, None], -1, 3 * net.jj[:, None] + np.arange(3))
    ok = dof >= 0
    nd, f = 3 * p.n, net.f.reshape(-1)
    okk = ok[:, :, None] & ok[:, None, :]
    rows = np.broadcast_to(dof[:, :, None], (m, 6, 6))[okk]
    cols = np.broadcast_to(dof[:, None, :], (m, 6, 6))[okk]

    def assemble(kl):
        ke = np.einsum("mba,mbc,mcd->mad", T, kl, T)
        return sp.coo_matrix((ke[okk], (rows, cols)), shape=(nd, nd)).tocsc()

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
    cases = [("Fig. 12 packing, Fig. 12 load", fig12, loads.fig12(), True),
             ("Fig. 12 packing, self-weight", fig12, None, True),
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
        if small:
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
