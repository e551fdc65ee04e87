"""Error against run time for every stage, as log-log figures (PNG) and markdown tables.

    python bench/report.py                       # full: N up to 1e5 (many minutes on 2 cores)
    python bench/report.py --quick               # small N, seconds: a smoke test
    python bench/report.py --stages frame --out /tmp/r

Writes, into bench/results/ (or --out): report-<stage>.png and report-<stage>.md for every stage,
report-<stage>.json (the rows), and report.md listing them. Every figure and table states the
machine, the command and the date.

A stage is a function registered with @stage("name"): it takes `quick` and returns a Stage (rows
of measurements, the error metrics to plot against time, and how to group rows into curves).
Stability checking and settling join by themselves when `granpack.stability` is importable; any
other stage is one more registered function.
"""
from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import math
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
FLOOR_PLOT = 1e-18  # an error of exactly 0 is drawn here (log axes), and said so


@dataclass
class Stage:
    title: str
    rows: list                     # dicts: method, n, time (s), one value per metric, extras
    metrics: list                  # (key, axis label)
    notes: str = ""                # what was measured, in words (goes under the table)
    columns: list = field(default_factory=list)  # extra (key, header) for the table
    point_label: str = "N"         # what the text beside each point says


STAGES: dict = {}


def stage(name):
    """Registers a stage function `f(quick) -> Stage` under `name` (the order is the report's)."""
    def register(f):
        STAGES[name] = f
        return f
    return register


def timed(f, repeats):
    """(median wall time, last result) of `repeats` calls of f()."""
    times, out = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


# ---------------------------------------------------------------------------------------------
# deposition

def square_scene(n, seed=12345):
    """Issue 11's scene: radii uniform in [0.02, 0.08], theta 0.4, a box about as tall as wide
    (width from the disks' area and a packing fraction of 0.64, measured at theta 0.4)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.02, 0.08, n)
    width = math.sqrt(math.pi * float((r**2).sum()) / 0.64)
    x = r + rng.random(n) * (width - 2 * r)
    return r, x, width


def invariants(p):
    """Exact geometric invariants of a deposit, computed from the result alone: the largest
    overlap (disk-disk, floor, walls) and the largest gap to a recorded support, both relative
    to the radii involved. Both are 0 for an exact deposit, up to rounding."""
    from scipy.spatial import cKDTree

    import granpack

    c, r, w = p.centers, p.radii, p.params["width"]
    per = p.params.get("periodic", False)  # then under the minimum image

    def dist(a, b):
        dx = c[a, 0] - c[b, 0]
        if per:
            dx = dx - w * np.round(dx / w)
        return np.hypot(dx, c[a, 1] - c[b, 1])

    box = [w, 2 * float(c[:, 1].max()) + 8 * float(r.max())] if per else None
    pairs = cKDTree(c, boxsize=box).query_pairs(2 * float(r.max()), output_type="ndarray")
    i, j = pairs[:, 0], pairs[:, 1]
    s = r[i] + r[j]
    d = dist(i, j)
    overlap = float(np.max((s - d) / s, initial=0.0))
    overlap = max(overlap, float(np.max((r - c[:, 1]) / r, initial=0.0)))
    if p.params.get("walls", True):
        overlap = max(overlap, float(np.max((r - c[:, 0]) / r, initial=0.0)),
                      float(np.max((c[:, 0] + r - w) / r, initial=0.0)))
    gap = 0.0
    for k in range(2):
        sup = p.supports[:, k]
        disk = sup >= 0
        a, b = np.flatnonzero(disk), sup[disk]
        if a.size:
            sab = r[a] + r[b]
            gap = max(gap, float(np.max(np.abs(dist(a, b) - sab) / sab)))
        fl = sup == granpack.FLOOR
        if fl.any():
            gap = max(gap, float(np.max(np.abs(c[fl, 1] - r[fl]) / r[fl])))
        lw, rw = sup == granpack.LEFT_WALL, sup == granpack.RIGHT_WALL
        if lw.any():
            gap = max(gap, float(np.max(np.abs(c[lw, 0] - r[lw]) / r[lw])))
        if rw.any():
            gap = max(gap, float(np.max(np.abs(w - r[rw] - c[rw, 0]) / r[rw])))
    return max(overlap, 0.0), gap


@stage("deposition")
def deposition_stage(quick):
    import granpack

    sizes = [200, 1_000] if quick else [1_000, 10_000, 100_000]
    replay_max = 200 if quick else 1_000      # the oracle replays the whole deposit up to here
    samples = 2 if quick else 10              # else: disk by disk on a sample of disks
    rows = []
    for n in sizes:
        r, x, width = square_scene(n)
        for theta, periodic in ((0.4, False), (0.0, False), (0.4, True)):
            box = dict(periodic=True) if periodic else {}
            label = f"theta {theta}" + (", periodic" if periodic else "")
            # periodic drops from the same uniforms: x in [r, W - r] is as uniform in [0, W)
            t, p = timed(lambda: granpack.deposit(r, x, width=width, theta=theta, **box), 3 if quick else 5)
            ov, gap = invariants(p)
            if n <= replay_max:
                t_o, q = timed(lambda: granpack.oracle.deposit(r, x, width=width, theta=theta, **box), 1)
                dev = float(np.abs(q.centers - p.centers).max() / r.max())
                how = "replay"
                ov_o, gap_o = invariants(q)
                rows.append(dict(method=f"Python oracle, {label}", n=n, time=t_o,
                                 deviation=math.nan, overlap=ov_o, gap=gap_o, how="—"))
            else:
                rng = np.random.default_rng(n)
                ks = sorted(set(rng.integers(n // 2, n, samples).tolist()))
                dev = 0.0
                for k in ks:
                    q = granpack.oracle.deposit(r[k:k + 1], x[k:k + 1], width=width, theta=theta,
                                                onto=p.first(k), **box)
                    dev = max(dev, float(np.abs(q.centers[k] - p.centers[k]).max() / r.max()))
                how = f"{len(ks)} disks"
            rows.append(dict(method=f"C++ engine, {label}", n=n, time=t, deviation=dev,
                             overlap=ov, gap=gap, how=how))
            print(f"  deposition N={n} {label}: {t * 1e3:.1f} ms, deviation {dev:.1e}, "
                  f"overlap {ov:.1e}, gap {gap:.1e}", flush=True)
    return Stage(
        title="Deposition: deviation and invariants against run time",
        rows=rows,
        metrics=[("deviation", "deviation from the oracle / r_max"),
                 ("overlap", "max overlap / (r_i + r_j)"),
                 ("gap", "max support gap / (r_i + r_j)")],
        columns=[("how", "oracle comparison")],
        notes=("Scene: N disks, radii uniform in [0.02, 0.08], a box about as tall as wide, theta "
               "0.4 and 0, and theta 0.4 in a periodic box of the same width (the same drops; "
               "the oracle's own periodic rule). Time: median of repeated `granpack.deposit` calls (the oracle: one "
               "call). Deviation: the largest centre difference from the pure-Python oracle, over "
               "a whole replay where feasible, else disk by disk (the oracle places disk k onto "
               "the engine's first k disks) on a sample; over r_max. Overlap and support gap are "
               "computed from the deposit alone (KD-tree over all pairs; supports as recorded). "
               "A support may touch within the tie tolerance of SPEC 3.6, tau = 1e-12 of the "
               "scene's extent (about the width: 3.7 at N = 1e3, 37 at 1e5), so gaps up to "
               "tau / (r_i + r_j), 1e-10 .. 1e-9 here, are within the rule; overlaps are not."))


# ---------------------------------------------------------------------------------------------
# frame

def _frame_case(n, kind):
    import granpack

    gradation, theta = ("G", 0.4) if kind == "G" else ("S", 0.0)
    return granpack.pack(n, gradation, r_max=0.4 / math.sqrt(n), theta=theta, seed=1)


@stage("frame")
def frame_stage(quick):
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from granpack import _core, _pardiso, frame

    G, NU, P = 1e6, 0.3, 0.01
    sizes = [200, 800] if quick else [1_000, 10_000, 100_000]
    iterative_max = 800 if quick else 10_000   # CG and SuperLU take minutes beyond
    orderings = [o for o in ("auto", "disk-amd", "nd", "amd", "metis") if o in frame.ORDERINGS]
    rows = []
    if _pardiso.available():  # MKL loads once per process: not in any timed run
        frame.analyze(_frame_case(50, "G"), G=G, nu=NU, P=P, solver="pardiso")
    for n in sizes:
        for kind in ("G", "S"):
            p = _frame_case(n, kind)
            label = f"{kind}"
            split = ("G, theta 0.4 (tree-like)" if kind == "G" else "S, theta 0 (one size, dense)")
            reps = 1 if quick or n >= 100_000 else 3
            for ordering in orderings:
                for refine in ((0, 1, 2) if ordering == "auto" else (1,)):
                    t, res = timed(lambda: frame.analyze(p, G=G, nu=NU, P=P, ordering=ordering,
                                                         refine=refine), reps)
                    sweep = ordering == "auto"  # a curve per N over the refinement steps
                    rows.append(dict(method=f"LDLT {ordering}, refine {refine}", n=n, kind=label,
                                     split=split, time=t, backward=res.backward_error,
                                     residual=res.residual, equilibrium=res.equilibrium_error,
                                     nnz=res.factor_nonzeros,
                                     curve=f"LDLT auto, refine 0-2, N={n:g}" if sweep else f"LDLT {ordering}",
                                     point=f"r{refine}" if sweep else f"{n:g}",
                                     order=refine if sweep else n))
            print(f"  frame N={n} {kind}: LDLT done", flush=True)
            if _pardiso.available():  # the [pardiso] extra: the whole analyze, as LDLT's rows
                t, res = timed(lambda: frame.analyze(p, G=G, nu=NU, P=P, solver="pardiso"), reps)
                rows.append(dict(method="PARDISO (solver='pardiso'), refine 1", n=n, kind=label,
                                 split=split, time=t, backward=res.backward_error,
                                 residual=res.residual, equilibrium=res.equilibrium_error,
                                 nnz=res.factor_nonzeros, curve="PARDISO", point=f"{n:g}", order=n))
            if n > iterative_max:
                continue
            m = frame.members(p, G=G, nu=NU, P=P)
            c = m["contacts"]
            fr = _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0],
                             c.normal[:, 1], m["length"], m["K"], m["L_t"],
                             np.zeros(len(c), np.uint8), False, "auto", False, 1)
            f = frame.nodal(p, None)[:, :3].reshape(-1)
            ri, ci, v = fr.stiffness_coo()
            K = sp.csr_matrix((v, (ri, ci)), shape=(3 * p.n, 3 * p.n))
            k_inf = fr.norm_inf

            def errors(u):
                rr = np.abs(K @ u - f).max()
                forces = fr.forces(u)
                sup = np.flatnonzero(c.j < 0)
                fake = SimpleNamespace(excluded=np.zeros(0, np.int64), loads=frame.nodal(p, None),
                                       reactions=forces["reactions"][sup], i=c.i, j=c.j,
                                       support_member=sup, length=m["length"])
                return dict(backward=float(rr / (k_inf * np.abs(u).max() + np.abs(f).max())),
                            residual=float(rr / np.abs(f).max()),
                            equilibrium=frame.equilibrium_error(p, fake))
            t, u = timed(lambda: spla.spsolve(K.tocsc(), f), reps)
            rows.append(dict(method="SuperLU (scipy spsolve)", n=n, kind=label, split=split, time=t,
                             **errors(u)))
            for tol in (1e-4, 1e-6, 1e-8, 1e-10, 1e-12):
                t, (u, it, _) = timed(lambda: fr.solve_cg(f, tol, 200_000, False), reps)
                rows.append(dict(method="CG Jacobi", n=n, kind=label, split=split, time=t, tol=tol,
                                 iterations=it, curve=f"CG Jacobi, tol 1e-4..1e-12, N={n:g}",
                                 point=f"{tol:.0e}", order=-math.log10(tol), **errors(np.asarray(u))))
            print(f"  frame N={n} {kind}: alternatives done", flush=True)
    return Stage(
        title="Frame: backward error, residual and equilibrium error against run time",
        rows=rows,
        metrics=[("backward", "backward error ||Ku-f|| / (||K|| ||u|| + ||f||)"),
                 ("residual", "residual ||Ku-f|| / ||f||"),
                 ("equilibrium", "equilibrium error (loads vs reactions)")],
        columns=[("kind", "packing"), ("tol", "CG tolerance"), ("iterations", "CG iterations"),
                 ("nnz", "nnz(L)")],
        point_label="N; r0-r2 refinement steps; CG tolerance",
        notes=("Packings `pack(N, 'G', r_max=0.4/sqrt(N), theta=0.4, seed=1)` (kind G) and 'S', "
               "theta 0 (one size, frictionless: dense). G = 1e6, nu = 0.3, P = 0.01, "
               "self-weight. LDLT rows: the whole `frame.analyze` (median of 3 below 1e5, one run "
               "at 1e5) for each ordering, and for 'auto' after 0, 1 and 2 refinement steps; "
               "PARDISO rows (where the [pardiso] extra is installed) the same with "
               "solver='pardiso'. "
               "SuperLU and conjugate gradient (Jacobi, at tolerances 1e-4 .. 1e-12: the points "
               "of its curve) on the same matrix and load, errors recomputed from K, up to "
               f"N = {iterative_max:,}; their time is the solve alone (no assembly)."))


# ---------------------------------------------------------------------------------------------
# stability (joins when granpack.stability exists)

if importlib.util.find_spec("granpack.stability") is not None:
    @stage("stability")
    def stability_stage(quick):
        from granpack import stability

        sizes = [100, 200] if quick else [300, 1_000, 3_000, 10_000]
        rows = []
        for n in sizes:
            p = _frame_case(n, "G")
            for method in ("simplex", "ipm"):
                t, res = timed(lambda: stability.check(p, method=method), 1)
                rows.append(dict(method=f"HiGHS {method}", n=n, time=t,
                                 residual=max(float(res.residual), 0.0),
                                 unbalanced=float(res.unbalanced), stable=bool(res.stable)))
            print(f"  stability N={n} done", flush=True)
        return Stage(
            title="Stability check: LP residual against run time",
            rows=rows,
            metrics=[("residual", "equilibrium residual / total weight"),
                     ("unbalanced", "unbalanced / total weight")],
            columns=[("stable", "stable")],
            notes=("`stability.check(pack(N, 'G', r_max=0.4/sqrt(N), theta=0.4, seed=1), "
                   "method=...)`, rotation locked, one run each."))


    @stage("settling")
    def settling_stage(quick):
        import granpack
        from granpack import settle

        from granpack.stability import StabilityError

        sizes = [100] if quick else [1_000, 10_000, 100_000]
        rows = []
        for n in sizes:
            p = granpack.pack(n, "S", theta=0.4, seed=1)
            # 10^5 locked does not settle within 400 s yet (bench/results/settle-scale.md)
            for rotation in ("locked", "free") if n <= 10_000 else ("free",):
                try:
                    _, rec = settle(p, rotation=rotation, max_rounds=20 if quick else 100,
                                    time_limit=600)
                except StabilityError as err:  # its rounds so far are still a curve
                    rec = err.record
                    if rec is None:
                        continue
                for k in range(rec.round.size):  # one point per round: its error, the time so far
                    rows.append(dict(method=f"settle, rotation {rotation}", curve=f"{rotation}, N = {n:,}",
                                     n=n, order=k, point=f"{k}", time=max(float(rec.time[k]), 1e-6),
                                     unbalanced=float(rec.unbalanced[k]),
                                     released=int(rec.released[k]), stable=bool(rec.stable[k])))
                print(f"  settling N={n} {rotation}: {rec.rounds} rounds, {rec.stop_reason}", flush=True)
        return Stage(
            title="Settling: unbalanced against run time, round by round",
            rows=rows,
            metrics=[("unbalanced", "unbalanced / total weight")],
            columns=[("released", "released"), ("stable", "stable")],
            point_label="round",
            notes=("`granpack.settle(pack(N, 'S', theta=0.4, seed=1), rotation=...)`; each point is "
                   "one round: the packing's unbalanced (SPEC 7.1) after it, against the run time "
                   "so far (round 0: the deposit as given). A stable round has unbalanced 0, drawn "
                   f"at {FLOOR_PLOT:g}."))


# ---------------------------------------------------------------------------------------------
# output

def machine():
    model = platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            model = next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), model)
    except OSError:
        pass
    load = " ".join(f"{v:.1f}" for v in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return (f"{model}, {os.cpu_count()} cores, load average {load} at the start (shared machine); "
            f"Python {platform.python_version()}")


def curves(rows):
    """Rows grouped into curves (a row's "curve", else its method), each in the order of its
    sweep (a row's "order", else N)."""
    out = {}
    for r in rows:
        out.setdefault(r.get("curve", r["method"]), []).append(r)
    return {k: sorted(v, key=lambda r: r.get("order", r["n"])) for k, v in out.items()}


def figure(name, st, stamp, out):
    """One row of log-log panels (one per metric) per value of a row's "split" key."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    splits = list(dict.fromkeys(r.get("split", "") for r in st.rows))
    k = len(st.metrics)
    fig, axes = plt.subplots(len(splits), k, figsize=(5.0 * k + 3.2, 4.2 * len(splits) + 0.6), squeeze=False)
    cmap = plt.get_cmap("tab20")
    for row, split in enumerate(splits):
        cs = curves([r for r in st.rows if r.get("split", "") == split])
        handles = {}
        for ax, (key, label) in zip(axes[row], st.metrics):
            for c, (curve, rs) in enumerate(cs.items()):
                pts = [(r["time"], r[key], r.get("point", f"{r['n']:g}")) for r in rs
                       if not math.isnan(r.get(key, math.nan))]
                if not pts:
                    continue
                line, = ax.plot([t for t, _, _ in pts], [max(v, FLOOR_PLOT) for _, v, _ in pts],
                                "o-", color=cmap(c % 20), label=curve, ms=4, lw=1)
                handles.setdefault(curve, line)
                for t, v, tag in pts:
                    ax.annotate(tag, (t, max(v, FLOOR_PLOT)), fontsize=6, alpha=0.6,
                                xytext=(2, 2), textcoords="offset points")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("run time (s)")
            ax.set_ylabel(label, fontsize=8)
            if split:
                ax.set_title(split, fontsize=9)
            ax.grid(True, which="both", alpha=0.25)
        axes[row][-1].legend(handles.values(), handles.keys(), fontsize=6, loc="upper left",
                             bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    fig.suptitle(st.title, fontsize=11)
    fig.text(0.01, 0.005, f"{stamp['machine']}\n`{stamp['command']}`, {stamp['date']}. Point labels: "
             f"{st.point_label}. An error of 0 is drawn at {FLOOR_PLOT:g}.", fontsize=6, va="bottom")
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    path = out / f"report-{name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "—"
        return f"{v:.1e}" if v == 0 or abs(v) < 1e-2 or abs(v) >= 1e5 else f"{v:.3g}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def table(name, st, stamp, png):
    head = ["method", "n", "time"] + [k for k, _ in st.metrics] + [k for k, _ in st.columns]
    names = ["method", "N", "run time"] + [k for k, _ in st.metrics] + [h for _, h in st.columns]
    lines = [f"# {st.title}", "",
             f"Measured {stamp['date']} on {stamp['machine']}; command `{stamp['command']}`.", "",
             st.notes, "", f"![{name}]({png.name})", "",
             "| " + " | ".join(names) + " |", "|" + "---|" * len(names)]
    for r in st.rows:
        cells = []
        for k in head:
            v = r.get(k, "—")
            cells.append(f"{v * 1e3:.1f} ms" if k == "time" else fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="small N only (a smoke test)")
    ap.add_argument("--out", default=str(RESULTS), help="folder for figures and tables")
    ap.add_argument("--stages", default=",".join(STAGES), help=f"comma-separated, of {list(STAGES)}")
    args = ap.parse_args(argv)
    names = [s for s in args.stages.split(",") if s]
    unknown = [s for s in names if s not in STAGES]
    if unknown:
        ap.error(f"unknown stage(s) {unknown}; known: {list(STAGES)}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stamp = dict(machine=machine(), date=datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
                 command=" ".join(["python bench/report.py"] + (argv if argv is not None else sys.argv[1:])))
    for name in names:
        print(f"{name} ...", flush=True)
        st = STAGES[name](args.quick)
        (out / f"report-{name}.json").write_text(json.dumps(st.rows, indent=0))  # the raw rows
        png = figure(name, st, stamp, out)
        md = out / f"report-{name}.md"
        tmp = md.with_suffix(".md.tmp")  # a failed run leaves no half-written table
        tmp.write_text(table(name, st, stamp, png))
        tmp.replace(md)
        print(f"wrote {png} and {md}", flush=True)
    # the index lists every stage's table in the folder (a run of some stages keeps the others)
    index = ["# Error against run time, every stage", "",
             "Each table says when, where and by which command it was measured.", ""]
    for name in STAGES:
        md = out / f"report-{name}.md"
        if md.exists():
            title = md.read_text().splitlines()[0].lstrip("# ")
            index += [f"- [{title}]({md.name})", "", f"  ![{name}](report-{name}.png)", ""]
    (out / "report.md").write_text("\n".join(index))
    return 0


if __name__ == "__main__":
    sys.exit(main())
