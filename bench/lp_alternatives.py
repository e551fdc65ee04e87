"""The slack LP of stability.check solved other ways: is there a faster route than HiGHS's
interior point (IPX), which is 95 % of check's time on unstable packings?

    python bench/lp_alternatives.py                  # pack(10_000, "S", theta=0.4, seed=1), locked
    python bench/lp_alternatives.py --n 1000 --rotation free

Each row solves the same LP (check's own scaled slack LP, built by stability.assemble) and
reports its optimum against the default's. Rows whose solver is not installed (Clarabel and
CLP are not granpack dependencies: `pip install clarabel cylp` to include them) are skipped and
say so. Prints a markdown table; nothing is written.
"""
from __future__ import annotations

import argparse
import platform
import time

import numpy as np
import scipy.sparse as sp

import granpack
from granpack import stability


def scaled_lp(p, rotation):
    """check's LP: rows in units of each disk's weight, forces in units of the mean weight."""
    c = p.contacts()
    A, lo, up, _ = stability.assemble(p, c, rotation)
    dof = A.shape[0] // p.n
    w = p.gs * np.pi * p.radii**2
    total, row_w = w.sum(), np.repeat(w, dof)
    wbar = total / p.n
    As = (sp.diags(wbar / row_w) @ A).tocsc()
    b = np.zeros((p.n, dof))
    b[:, 1] = w
    # Each slack costs its force over the mean weight (as check: O(1) costs), so the optimum
    # is N times unbalanced.
    return As, b.ravel() / row_w, lo / wbar, up / wbar, row_w / wbar, c


def slack_form(A, b, lo, up, wt):
    rows = A.shape[0]
    eye = sp.identity(rows, format="csc")
    S = sp.hstack([A, eye, -eye], format="csc")
    return (S, b, np.concatenate([lo, np.zeros(2 * rows)]),
            np.concatenate([up, np.full(2 * rows, np.inf)]),
            np.concatenate([np.zeros(A.shape[1]), wt, wt]))


def highs(S, b, lo, up, cost, row_lo=None, row_up=None, **options):
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    for k, v in options.items():
        if h.setOptionValue(k, v) != highspy.HighsStatus.kOk:
            return h, None  # e.g. solver "hipo": not built into the highspy wheel
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = S.shape[1], S.shape[0]
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = cost, lo, up
    lp.row_lower_ = b if row_lo is None else row_lo
    lp.row_upper_ = b if row_up is None else row_up
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = S.indptr, S.indices, S.data
    h.passModel(lp)
    return h, lp


def run_highs(S, b, lo, up, cost, **options):
    h, lp = highs(S, b, lo, up, cost, **options)
    if lp is None:
        return None, "option refused (not in this HiGHS build)", 0.0
    t = time.perf_counter()
    h.run()
    t = time.perf_counter() - t
    status = h.modelStatusToString(h.getModelStatus())
    return h.getInfo().objective_function_value, status, t


def rows(p, rotation):
    A, b, lo, up, wt, c = scaled_lp(p, rotation)
    S, b2, lo2, up2, cost = slack_form(A, b, lo, up, wt)
    out = []

    def add(name, fn):
        t0 = time.perf_counter()
        try:
            obj, status, t = fn()
        except ImportError as e:
            out.append((name, None, f"not installed ({e.name})", None))
            return
        out.append((name, obj, status, t if t else time.perf_counter() - t0))

    add("HiGHS interior point (IPX) + crossover (check's default, locked)",
        lambda: run_highs(S, b2, lo2, up2, cost, solver="ipm"))
    add("HiGHS HiPO (direct-factorisation interior point)",
        lambda: run_highs(S, b2, lo2, up2, cost, solver="hipo"))
    add("HiGHS dual simplex", lambda: run_highs(S, b2, lo2, up2, cost, solver="simplex"))

    # Columns scaled by the depth below the top (forces grow with the load carried).
    def scaled():
        y = p.centers[c.i, 1]
        s = np.tile(1.0 + (p.centers[:, 1].max() - y) / p.radii.mean(), A.shape[1] // len(c))
        S2, *_ = slack_form((A @ sp.diags(s)).tocsc(), b, lo, up, wt)
        return run_highs(S2, b2, lo2, up2, cost, solver="ipm")

    add("HiGHS IPX, columns scaled by depth", scaled)

    # The dual: max b.y, A^T y <= 0, |y| <= weight (without cohesion every column is x >= 0).
    def dual(solver, **tol):
        if np.isfinite(up).any():
            return None, "cohesion: not formulated", 0.0
        AT = A.T.tocsc()
        h, _ = highs(AT, None, -wt, wt, -b, row_lo=np.full(AT.shape[0], -np.inf),
                     row_up=np.zeros(AT.shape[0]), solver=solver, **tol)
        t = time.perf_counter()
        h.run()
        t = time.perf_counter() - t
        return -h.getInfo().objective_function_value, h.modelStatusToString(h.getModelStatus()), t

    add("dual LP (mechanism), HiGHS IPX", lambda: dual("ipm"))
    add("dual LP (mechanism), HiGHS dual simplex", lambda: dual("simplex"))
    add("dual LP (mechanism), HiGHS dual simplex, tolerances 1e-10 (check's default, free)",
        lambda: dual("simplex", primal_feasibility_tolerance=1e-10,
                                       dual_feasibility_tolerance=1e-10))

    # HiGHS's crossover called from the interior point's own (non-vertex) solution, then its
    # simplex to finish: what a warm start from an external interior point would cost.
    def crossover():
        import highspy

        h, _ = highs(S, b2, lo2, up2, cost, solver="ipm", run_crossover="off")
        t = time.perf_counter()
        h.run()
        sol = h.getSolution()
        t_ipm = time.perf_counter() - t
        h2, _ = highs(S, b2, lo2, up2, cost)
        given = highspy.HighsSolution()
        given.col_value, given.row_value = list(sol.col_value), list(sol.row_value)
        given.col_dual, given.row_dual = list(sol.col_dual), list(sol.row_dual)
        given.value_valid = given.dual_valid = True
        t = time.perf_counter()
        h2.crossover(given)
        h2.run()
        t_x = time.perf_counter() - t
        return (h2.getInfo().objective_function_value,
                f"{h2.modelStatusToString(h2.getModelStatus())} (IPX {t_ipm:.1f} s + crossover "
                f"and simplex {t_x:.1f} s)", t_ipm + t_x)

    add("HiGHS IPX without crossover, then Highs.crossover + simplex", crossover)

    def clarabel():
        import clarabel as cl

        n = S.shape[1]
        Acon = sp.vstack([S, -sp.identity(n, format="csc")], format="csc")
        st = cl.DefaultSettings()
        st.verbose = False
        t = time.perf_counter()
        sol = cl.DefaultSolver(sp.csc_matrix((n, n)), cost, Acon,
                               np.concatenate([b2, np.zeros(n)]),
                               [cl.ZeroConeT(S.shape[0]), cl.NonnegativeConeT(n)], st).solve()
        return sol.obj_val, str(sol.status), time.perf_counter() - t

    if np.isfinite(up).any():
        out.append(("Clarabel (direct-factorisation conic interior point)", None,
                    "cohesion: not formulated", None))
    else:
        add("Clarabel (direct-factorisation conic interior point)", clarabel)

    def clp():
        from cylp.cy import CyClpSimplex
        from cylp.py.modeling.CyLPModel import CyLPArray, CyLPModel

        m = CyLPModel()
        z = m.addVariable("z", S.shape[1])
        m.addConstraint(sp.csr_matrix(S) * z == CyLPArray(b2))
        m.addConstraint(z >= CyLPArray(lo2))
        m.objective = CyLPArray(cost) * z
        s = CyClpSimplex(m)
        s.logLevel = 0
        t = time.perf_counter()
        status = s.initialSolve()
        return s.objectiveValue, status, time.perf_counter() - t

    if np.isfinite(up).any():
        out.append(("CLP (COIN-OR), its default", None, "cohesion: not formulated", None))
    else:
        add("CLP (COIN-OR), its default", clp)
    return S, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--rotation", default="locked", choices=stability.ROTATIONS)
    ap.add_argument("--theta", type=float, default=0.4)
    args = ap.parse_args()
    p = granpack.pack(args.n, "S", theta=args.theta, seed=1)
    stamp = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    S, out = rows(p, args.rotation)
    out = [(name, None if obj is None else obj / p.n, status, t) for name, obj, status, t in out]
    ref = out[0][1]
    print(f"`python bench/lp_alternatives.py --n {args.n} --rotation {args.rotation} --theta "
          f"{args.theta}` ({stamp}, {platform.machine()}): the slack LP of "
          f"`pack({args.n}, \"S\", theta={args.theta}, seed=1)`, {S.shape[0]} rows, "
          f"{S.shape[1]} columns, {S.nnz} nonzeros.\n")
    print("| method | optimum (unbalanced) | minus IPX's | status | time (s) |")
    print("|---|---|---|---|---|")
    for name, obj, status, t in out:
        o = "" if obj is None else f"{obj:.9f}"
        d = "" if obj is None or ref is None else f"{obj - ref:.1e}"
        tt = "" if t is None else f"{t:.2f}"
        print(f"| {name} | {o} | {d} | {status} | {tt} |")


if __name__ == "__main__":
    main()
