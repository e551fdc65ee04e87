"""Frame benchmark: time of each stage, nnz of the factor and peak memory against N, and error
against run time for SimplicialLDLT under every ordering (frame.ORDERINGS but 'natural', METIS
included where the build has it) and for alternatives on the same
matrix (SciPy's spsolve; Eigen's conjugate gradient, Jacobi and incomplete-Cholesky
preconditioned, at several tolerances, with the true residual recomputed). Then the stiff and
extreme cases with and without diagonal scaling and iterative refinement.

    python bench/bench_frame.py            # N = 1e3, 1e4, 1e5 (~3 minutes)
    python bench/bench_frame.py --quick    # N <= 1e4
    python bench/bench_frame.py --orderings --sizes 1e5 --out bench/results/frame-orderings.md
                                           # the orderings alone (fill, flops, times), one run

Writes bench/results/frame.md. Each N runs in a fresh subprocess (peak memory is its own).
The reference solution is SimplicialLDLT (disk-amd) with 3 refinement steps.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

CHILD = r"""
import json, math, resource, sys, time
import numpy as np
import granpack
from granpack import frame, _core
n, kind, with_alternatives = json.loads(sys.argv[1])
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * resource.getpagesize() / 2**20
gradation, theta = ("G", 0.4) if kind == "G" else ("S", 0.0)
p = granpack.pack(n, gradation, r_max=0.4 / math.sqrt(n), theta=theta, seed=1)
G, NU, P = 1e6, 0.3, 0.01
base = rss()
rows = []
t = time.perf_counter(); ref = frame.analyze(p, G=G, nu=NU, P=P, refine=3); t_ref = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
u_ref = ref.u.reshape(-1)
def dev(u):
    return float(np.abs(u - u_ref).max() / np.abs(u_ref).max())
m = frame.members(p, G=G, nu=NU, P=P)
c = m["contacts"]
def core_frame(ordering):
    return _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0], c.normal[:, 1],
                       m["length"], m["K"], m["L_t"], np.zeros(len(c), np.uint8), False, ordering, False, 1)
orderings = [o for o in frame.ORDERINGS if o != "natural"]
by = {o: [] for o in orderings}
for _ in range(3):  # interleaved, so that a change of load on the machine hits every ordering alike
    for ordering in orderings:
        t, cpu = time.perf_counter(), time.thread_time()
        res = frame.analyze(p, G=G, nu=NU, P=P, ordering=ordering)
        by[ordering].append((time.perf_counter() - t, time.thread_time() - cpu, res))
for ordering in orderings:
    runs = sorted(by[ordering], key=lambda x: x[0])
    res = runs[1][2]
    med = lambda key: sorted(r[2].timings[key] for r in runs)[1]
    fr = core_frame(ordering)  # the ordering time and the flop count, not in FrameResult
    rows.append(dict(method=f"SimplicialLDLT, {ordering}", ordering=ordering, total=runs[1][0],
                     cpu=sorted(r[1] for r in runs)[1],
                     timings={k: med(k) for k in res.timings}, order=fr.order_time, flops=fr.factor_flops,
                     nnz=res.factor_nonzeros, residual=res.residual, backward=res.backward_error,
                     deviation=dev(res.u.reshape(-1)), equilibrium=res.equilibrium_error))
    del fr
if not with_alternatives:
    print(json.dumps(dict(n=n, kind=kind, contacts=len(c), dofs=3 * p.n, peak_mb=peak, t_ref=t_ref, rows=rows)))
    sys.exit()
# the same matrix and load for the alternatives
fr = _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0], c.normal[:, 1],
                 m["length"], m["K"], m["L_t"], np.zeros(len(c), np.uint8), False, "disk-amd", True, 1)
f = ref.loads.reshape(-1)
ri, ci, v = fr.stiffness_coo()
import scipy.sparse as sp, scipy.sparse.linalg as spla
K = sp.csc_matrix((v, (ri, ci)), shape=(3 * p.n, 3 * p.n))
def true_residual(u):
    return float(np.abs(K @ u - f).max() / np.abs(f).max())
t = time.perf_counter(); u = spla.spsolve(K, f); ts = time.perf_counter() - t
rows.append(dict(method="scipy spsolve (SuperLU)", total=ts, residual=true_residual(u), deviation=dev(u)))
for ichol in (False, True):
    for tol in (1e-6, 1e-10, 1e-14):
        if ichol and n > 20000:
            continue
        t = time.perf_counter(); u, it, err = fr.solve_cg(f, tol, 200000, ichol); tc = time.perf_counter() - t
        rows.append(dict(method=f"CG, {'incomplete Cholesky' if ichol else 'Jacobi'}, tol {tol:g}", total=tc,
                         iterations=it, reported=err, residual=true_residual(u), deviation=dev(u)))
print(json.dumps(dict(n=n, kind=kind, contacts=len(c), dofs=3 * p.n, peak_mb=peak, t_ref=t_ref, rows=rows)))
"""

STIFF = r"""
import json, math
import numpy as np
import granpack
from granpack import frame, loads
G, NU, P = 1e6, 0.3, 0.01
g1000 = granpack.Gradation([0, 0.001, 0.001, 0.01, 1.0], [0, 0, 0.5, 0.9, 1.0])
r = 0.05
cases = {
  "radius ratio 1:1000 (3000 disks)": (granpack.pack(3000, g1000, r_max=0.05, theta=0.4, seed=7), {}),
  "G = 1e3": (granpack.pack(2000, "G", r_max=0.01, theta=0.4, seed=6), dict(G=1e3)),
  "G = 1e12": (granpack.pack(2000, "G", r_max=0.01, theta=0.4, seed=6), dict(G=1e12)),
  "P = 1e-12": (granpack.pack(500, "M", theta=0.4, seed=9), dict(P=1e-12)),
  "column of 300 perched disks": (granpack.deposit(np.full(300, r), np.full(300, 1.0), width=2.0), {}),
  "leaning chain of 100 perched disks": (granpack.deposit(np.full(100, r), 1 + 0.3 * r * np.arange(100), width=30.0, theta=1.0), {}),
  "leaning chain of 300 perched disks": (granpack.deposit(np.full(300, r), 1 + 0.3 * r * np.arange(300), width=30.0, theta=1.0), {}),
  "100,000 disks (G, theta 0.4)": (granpack.pack(100000, "G", r_max=0.4 / math.sqrt(1e5), theta=0.4, seed=1), {}),
}
out = []
for name, (p, kw) in cases.items():
    args = dict(G=G, nu=NU, P=P, loads=[loads.SelfWeight(), loads.fig12()]); args.update(kw)
    for scaling in (False, True):
        for refine in (0, 1, 2):
            res = frame.analyze(p, scaling=scaling, refine=refine, **args)
            out.append(dict(case=name, scaling=scaling, refine=refine, backward=res.backward_error,
                            residual=res.residual, equilibrium=res.equilibrium_error, pivot=res.pivot_ratio))
print(json.dumps(out))
"""


def ordering_table(rows):
    """Orderings side by side: fill, flops, ordering and factor time, rate, whole time."""
    lines = ["| ordering | nnz(L) | factor flops | ordering | order + analyse | factorise | flop rate | "
             "whole analyze (wall) | whole analyze (CPU) | backward error |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        if "flops" not in r:
            continue
        tm = r["timings"]
        lines.append(f"| {r['ordering']} | {r['nnz']:,} | {r['flops'] / 1e9:.2f} G | "
                     f"{'(in analyse)' if r['ordering'] == 'amd' else format(r['order'] * 1e3, '.0f') + ' ms'} | "
                     f"{tm['analyse'] * 1e3:.0f} ms | {tm['factorise'] * 1e3:.0f} ms | "
                     f"{r['flops'] / tm['factorise'] / 1e9:.2f} GF/s | {r['total'] * 1e3:.0f} ms | "
                     f"{r['cpu'] * 1e3:.0f} ms | {r['backward']:.1e} |")
    return lines


def child(code, arg=None):
    cmd = [sys.executable, "-c", code] + ([json.dumps(arg)] if arg is not None else [])
    return json.loads(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--orderings", action="store_true",
                    help="the orderings only (no iterative alternatives, no stiff cases)")
    ap.add_argument("--sizes", type=lambda s: [int(float(v)) for v in s.split(",")],
                    help="comma-separated N (default 1e3,1e4,1e5; --quick 1e3,1e4)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "frame.md"))
    args = ap.parse_args()
    sizes = args.sizes or ([1_000, 10_000] if args.quick else [1_000, 10_000, 100_000])
    lines = [f"Measured {time.strftime('%Y-%m-%d')} on {platform.machine()}, Python "
             f"{platform.python_version()}, command `python {' '.join(['bench/bench_frame.py'] + sys.argv[1:])}`. "
             f"Load average at the start: {' '.join(f'{x:.1f}' for x in os.getloadavg())} on "
             f"{os.cpu_count()} cores (the machine was shared). Packings `pack(N, 'G', r_max=0.4/sqrt(N), "
             "theta=0.4, seed=1)` (and 'S', theta 0: one size, more contacts), G = 1e6, nu = 0.3, "
             "P = 0.01, self-weight. Times are medians of 3 (whole `frame.analyze`, Python "
             "included); residual = ||Ku - f||_inf / ||f||_inf (recomputed for every method); "
             "deviation = ||u - u_ref||_inf / ||u_ref||_inf.\n"]
    for n in sizes:
        for kind in ("G", "S"):
            o = child(CHILD, [n, kind, not args.orderings])
            print(f"N={n} {kind}: {o['contacts']} contacts, {o['dofs']} dofs, peak {o['peak_mb']:.0f} MB", flush=True)
            lines.append(f"\n**N = {n:,} ({'G, theta 0.4' if kind == 'G' else 'S, theta 0'}):** "
                         f"{o['contacts']:,} contacts, {o['dofs']:,} unknowns, peak memory of one "
                         f"analysis {o['peak_mb']:.0f} MB.\n")
            lines.append("| method | total time | contacts | assemble | order + analyse | factorise | "
                         "solve + forces | nnz(L) | residual | backward error | deviation |")
            lines.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
            for r in o["rows"]:
                tm = r.get("timings")
                stage = (f"{tm['contacts'] * 1e3:.0f} ms | {tm['assemble'] * 1e3:.0f} ms | "
                         f"{tm['analyse'] * 1e3:.0f} ms | {tm['factorise'] * 1e3:.0f} ms | "
                         f"{tm['solve'] * 1e3:.0f} ms" if tm else
                         " | ".join(["—"] * 5))
                note = (f" ({r['iterations']} it., reported {r['reported']:.1e})" if "iterations" in r else "")
                lines.append(f"| {r['method']}{note} | {r['total'] * 1e3:.0f} ms | {stage} | "
                             f"{r.get('nnz', '—') if isinstance(r.get('nnz'), str) else format(r.get('nnz', 0), ',') if 'nnz' in r else '—'} | "
                             f"{r['residual']:.1e} | {r['backward']:.1e} | {r['deviation']:.1e} |"
                             if "backward" in r else
                             f"| {r['method']}{note} | {r['total'] * 1e3:.0f} ms | {stage} | — | "
                             f"{r['residual']:.1e} | — | {r['deviation']:.1e} |")
                print("  ", lines[-1], flush=True)
            lines.append("\nOrderings (medians of 3, interleaved; flops counted from the column counts of L; "
                         "CPU = this thread's CPU time):\n")
            lines += ordering_table(o["rows"])
            print("\n".join(lines[-len(o["rows"]) - 2:]), flush=True)
    if args.orderings:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text("\n".join(lines) + "\n")
        print(f"wrote {args.out}")
        return
    stiff = child(STIFF)
    lines.append("\n**Stiff and extreme cases** (load: self-weight + Fig. 12; SimplicialLDLT, "
                 "the default ordering): backward error / relative residual / equilibrium error, without and "
                 "with diagonal scaling, after 0, 1 and 2 refinement steps.\n")
    lines.append("| case | pivot ratio | scaling | refine 0 | refine 1 | refine 2 |")
    lines.append("|---|---:|:---:|---|---|---|")
    by = {}
    for r in stiff:
        by.setdefault((r["case"], r["scaling"]), []).append(r)
    for (case, scaling), rs in by.items():
        cells = " | ".join(f"{r['backward']:.1e} / {r['residual']:.1e} / {r['equilibrium']:.1e}" for r in rs)
        lines.append(f"| {case} | {rs[0]['pivot']:.1e} | {'yes' if scaling else 'no'} | {cells} |")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-(len(by) + 2):]))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
