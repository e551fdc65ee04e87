"""The frame's two solvers side by side: Eigen's SimplicialLDLT (the default, ordering "auto") and
Intel MKL PARDISO (``solver="pardiso"``, the optional extra), the whole ``frame.analyze`` of the
same packing, interleaved (LDLT, PARDISO, LDLT, ...) so that a change of load on the shared
machine hits both alike. Medians of the repeats, the median of the per-repeat ratios, the stage
times of the median run, the factor's entries, the accuracy of each and how far PARDISO's member
forces are from LDLT's.

    python bench/frame_solvers.py [--sizes 1e4,1e5] [--repeats 5] [--out bench/results/frame-solvers.md]

Packings: pack(N, "S", r_max=0.4/sqrt(N), theta=0, seed=1) (frictionless, one size: the dense
frame of issue 17) and pack(N, "G", r_max=0.4/sqrt(N), theta=0.4, seed=1); G 1e6, nu 0.3,
P 0.01, self-weight.
"""
from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import frame

KW = dict(G=1e6, nu=0.3, P=0.01)


def run(p, solver):
    t = time.perf_counter()
    res = frame.analyze(p, solver=solver, **KW)
    return time.perf_counter() - t, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="1e4,1e5")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "frame-solvers.md"))
    args = ap.parse_args()
    sizes = [int(float(v)) for v in args.sizes.split(",")]
    import pypardiso  # noqa: F401  (the extra must be installed)
    from importlib.metadata import version

    load0 = os.getloadavg()
    lines = [
        f"Measured {datetime.date.today()} on {platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()}, granpack {granpack.__version__}, pypardiso "
        f"{version('pypardiso')}, MKL {version('mkl')}; command `python bench/frame_solvers.py "
        f"{' '.join(sys.argv[1:])}`. Load average at the start: "
        f"{' '.join(f'{v:.1f}' for v in load0)} (the machine is shared). Whole `frame.analyze` "
        f"(contacts, members, assembly, factorisation, solve with one refinement step, forces), "
        f"{args.repeats} repeats interleaved; times are medians; ratio = the median of the "
        f"per-repeat PARDISO/LDLT ratios. Residual = ||Ku - f||/||f||, backward error = "
        f"||Ku - f||/(||K|| ||u|| + ||f||) (inf-norms); dN = max |N_pardiso - N_ldlt| / max |N|.",
        "",
        "| packing | N | solver | whole analyze | ratio | assemble | analyse | factorise | "
        "solve + forces | nnz(L) | residual | backward error | dN |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for n in sizes:
        for kind, theta in (("S", 0.0), ("G", 0.4)):
            p = granpack.pack(n, kind, r_max=0.4 / math.sqrt(n), theta=theta, seed=1)
            run(p, "pardiso")  # MKL loads once per process: not part of any repeat
            by = {"ldlt": [], "pardiso": []}
            for _ in range(args.repeats):
                for solver in by:
                    by[solver].append(run(p, solver))
                print(f"{kind} {n}: ldlt {by['ldlt'][-1][0]:.3f} s, pardiso "
                      f"{by['pardiso'][-1][0]:.3f} s", flush=True)
            ratio = statistics.median(b[0] / a[0] for a, b in zip(by["ldlt"], by["pardiso"]))
            ref = sorted(by["ldlt"], key=lambda x: x[0])[len(by["ldlt"]) // 2][1]
            for solver, runs in by.items():
                t, res = sorted(runs, key=lambda x: x[0])[len(runs) // 2]
                tm = res.timings
                dN = float(np.abs(res.N - ref.N).max() / np.abs(ref.N).max())
                lines.append(
                    f"| {kind}, theta {theta} | {n:,} | {solver} | {t * 1e3:.0f} ms | "
                    f"{'' if solver == 'ldlt' else f'{ratio:.2f}'} | {tm['assemble'] * 1e3:.0f} ms | "
                    f"{tm['analyse'] * 1e3:.0f} ms | {tm['factorise'] * 1e3:.0f} ms | "
                    f"{tm['solve'] * 1e3:.0f} ms | {res.factor_nonzeros:,} | {res.residual:.1e} | "
                    f"{res.backward_error:.1e} | {dN:.1e} |")
    lines += ["", f"Load average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}. "
              "PARDISO's analysis (METIS ordering, symbolic factorisation) is inside its "
              "'factorise'; its 'solve + forces' holds two solves (the solve and one refinement "
              "step) and the residuals computed in NumPy.", ""]
    Path(args.out).write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
