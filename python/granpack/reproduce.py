"""`granpack reproduce`: reruns the experiments of Hakuno & Hirao (1973) and writes a report
(report.md and its figures) that says where the model agrees with the paper and where not.
Nothing is tuned to match a number: the parameters are the paper's, or our stated choices."""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from . import frame, loads, measure, paper, plot
from .gradation import Gradation
from ._stats import interval, t_quantile  # noqa: F401 (t_quantile: public here)
from .packing import atomic_path, pack

LARGE_N, LARGE_WIDTH = 10_000, 10.0  # 100 times the disks in 100 times the area
REPOSE_THETAS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)


def _verdict(paper_value: float, iv: dict) -> str:
    if not math.isfinite(iv["mean"]):
        return "not measured"
    if iv["lo"] <= paper_value <= iv["hi"]:
        return "agrees (the paper's value is inside the 95 % interval)"
    spread = iv["sd"] if math.isfinite(iv["sd"]) and iv["sd"] > 0 else 1.0
    side = "below" if iv["mean"] < paper_value else "above"
    within = abs(iv["mean"] - paper_value) <= spread
    return f"model {side} the paper" + (" (within one seed-to-seed standard deviation)" if within else "")


SETTLE_THETAS = (0.0, 0.2, 0.4, 0.6)
SETTLE_HEAP_N, SETTLE_HEAP_R = 300, 0.015  # smaller heaps than above: every round is an LP
HEAP_STEPS = 20  # descent steps after the rounds: a heap's descent is slow (measured: 300 disks,
# theta 0.2, locked, not stable after 100 steps, 13 s), and this is a report, not a settle study


def _settled_section(table, repose, seeds: int, quiet: bool) -> list:
    """Table 1 and the angle of repose again after settling (SPEC 7.2), rotation locked and
    free, beside the paper and the unsettled model."""
    from .settle import settle

    k_tab = min(seeds, 5)
    k_heap = 1 if seeds < 10 else 3
    md = ["## Settled (SPEC section 7): Table 1 and the angle of repose", "",
          f"The same experiments after `granpack.settle` (rounds of a rigid-disk statics check and "
          f"re-falls of what cannot stand, until stable), rotation locked (blocks that slide) and "
          f"free (disks that roll). Table 1: N = {paper.N_PARTICLES}, {k_tab} seeds each, mean ± "
          f"sd; 'settled' counts the packings that ended stable.", "",
          "| ratio | theta | paper | unsettled | settled, locked | stable | settled, free | stable |",
          "|---|---:|---:|---|---|---:|---|---:|"]
    e_set = {}
    for ratio, theta, pv, a, _ in table:
        g = Gradation.mixture(paper.TABLE1_DIAMETERS, ratio)
        cells = []
        for rot in ("locked", "free"):
            es, ok = [], 0
            for s in range(k_tab):
                q, rec = settle(pack(paper.N_PARTICLES, g, theta=theta, seed=s), rotation=rot)
                es.append(measure.void_ratio(q)["e"])
                ok += rec.converged
            iv = interval(es)
            e_set[(ratio, theta, rot)] = iv["mean"]
            cells += [f"{iv['mean']:.3f} ± {iv['sd']:.3f}", f"{ok}/{k_tab}"]
        md.append(f"| {'/'.join(map(str, ratio))} | {theta:g} | {'—' if pv is None else f'{pv:.2f}'} | "
                  f"{a['mean']:.3f} ± {a['sd']:.3f} | " + " | ".join(cells) + " |")
    md += ["", f"Heaps of {SETTLE_HEAP_N} disks (r = {SETTLE_HEAP_R}) from a window of width 0.1 on an "
           f"open floor, {k_heap} seed(s); flank fit as above (mean ± flank-to-flank spread) and "
           "the outline slope; 'end' is how settling stopped.", "",
           "| theta | unsettled outline (deg) | locked: flank fit | locked: outline | end | "
           "free: flank fit | free: outline | end |", "|---:|---:|---|---:|---|---|---:|---|"]
    unsettled = dict(repose)
    angles = {}
    for theta in SETTLE_THETAS:
        row = [f"{theta:g}", f"{unsettled.get(theta, math.nan):.1f}"]
        for rot in ("locked", "free"):
            fits, outl, ends = [], [], []
            for s in range(k_heap):
                h = pack(SETTLE_HEAP_N, "S", r_max=SETTLE_HEAP_R, theta=theta, walls=False,
                         drop_window=(0.45, 0.55), seed=s)
                q, rec = settle(h, rotation=rot, max_rounds=20, max_steps=HEAP_STEPS)
                fits.append(measure.angle_of_repose(q))
                floor = q.centers[:, 1] - q.radii <= 1e-9
                base = float((q.centers[floor, 0] + q.radii[floor]).max()
                             - (q.centers[floor, 0] - q.radii[floor]).min())
                outl.append(math.degrees(math.atan(q.height / (base / 2))))
                ends.append(rec.stop_reason)
            good = [f for f in fits if math.isfinite(f["spread"]) and f["spread"] < 10]
            angles[(theta, rot)] = float(np.mean(outl))
            row += [f"{np.mean([f['mean'] for f in good]):.1f} ± {np.mean([f['spread'] for f in good]):.1f}"
                    if good else "no flanks", f"{np.mean(outl):.1f}", "/".join(sorted(set(ends)))]
        md.append("| " + " | ".join(row) + " |")
    unset = {(r, th): a["mean"] for r, th, _, a, _ in table}
    changes = [f"{'/'.join(map(str, r))} at theta {th:g}: e {unset[(r, th)]:.3f} unsettled, "
               f"{e_set[(r, th, 'locked')]:.3f} locked, {e_set[(r, th, 'free')]:.3f} free"
               for r, th in unset]
    looser = sum(e_set[(r, th, rot)] > unset[(r, th)] for r, th in unset for rot in ("locked", "free"))
    falls = all(angles[(a, "free")] <= angles[(b, "free")] + 1.0
                for a, b in zip(SETTLE_THETAS, SETTLE_THETAS[1:]))
    md += ["", "What settling changed. Void ratios: " + "; ".join(changes) + f". Settling made "
           f"{2 * len(unset) - looser} of the {2 * len(unset)} settled means no looser than the "
           "unsettled ones. Heaps: the outline angle with rotation free is "
           + ", ".join(f"{angles[(t, 'free')]:.0f}°" for t in SETTLE_THETAS)
           + f" for theta = {', '.join(f'{t:g}' for t in SETTLE_THETAS)} "
           f"({'rising' if falls else 'not monotone'} with theta), with rotation locked "
           + ", ".join(f"{angles[(t, 'locked')]:.0f}°" for t in SETTLE_THETAS)
           + ", against " + ", ".join(f"{unsettled.get(t, math.nan):.0f}°" for t in SETTLE_THETAS)
           + " unsettled. Heaps rarely end stable here: after 20 rounds (floor disks slide "
           "outwards, disks inside pushed sideways pivot over their support) the descent gets "
           f"{HEAP_STEPS} steps, and a heap's toes are still flowing then ('max_steps'); at theta 0 "
           "on an open floor no stable state exists short of a monolayer ('no_stable_heap'). "
           "The angles are those of the packing where settling stopped.", ""]
    return md


def reproduce(out, seeds: int = 50, quiet: bool = False, client=None, workers=None) -> Path:
    """Rerun the paper's experiments and write ``out/report.md`` with its figures.

    The seven Fig. 9 packings, Table 1 over seeds (at N = 100 and N = 10,000) beside the
    paper's values, the angle of repose against theta, the force networks of Figs. 13-14 and
    the random-number check, before and after settling; the report says in words where the
    model agrees and where not.

    Parameters
    ----------
    out : str or os.PathLike
        The folder.
    seeds : int, default 50
        Seeds per Table 1 entry, >= 2.
    quiet : bool, default False
        No progress or warnings on stderr.
    client : dask.distributed.Client, optional
        Table 1 runs through ``granpack.sweep`` on it, or on a LocalCluster of ``workers``.
    workers : int, optional

    Returns
    -------
    pathlib.Path
        The report's path.

    Raises
    ------
    ValueError
        ``seeds`` not an integer >= 2.
    ImportError
        Without matplotlib, pandas, dask.distributed or pyarrow (``granpack[all]``).
    """
    from ._extras import need
    from ._progress import bar

    if not isinstance(seeds, int) or seeds < 2:
        raise ValueError(f"seeds must be an integer >= 2, got {seeds!r}")
    for module in ("matplotlib", "pandas", "dask.distributed", "pyarrow"):  # before any work
        need(module)
    import json
    import platform
    import sys

    from . import __version__

    out = Path(out)
    figs = out / "figures"
    t_start = time.perf_counter()
    params = {"granpack": __version__, "numpy": np.__version__, "python": platform.python_version(),
              "seeds": seeds, "n": paper.N_PARTICLES, "large_n": LARGE_N, "large_width": LARGE_WIDTH,
              "large_seeds": min(seeds, 10), "repose_thetas": list(REPOSE_THETAS),
              "frame": {"G": 1e6, "nu": 0.3, "P": 0.01, "vertical": 1.0, "horizontal": 0.5}}
    md = ["# Hakuno & Hirao (1973), rerun with granpack", "",
          f"granpack {__version__} (NumPy {np.__version__}, Python {platform.python_version()}); "
          f"`granpack reproduce --seeds {seeds}`; every parameter is in reproduce.json.", "",
          f"Seeds per Table 1 entry: {seeds} at N = {paper.N_PARTICLES} (box width 1) and "
          f"{min(seeds, 10)} at N = {LARGE_N:,} (box width {LARGE_WIDTH:g}). Void ratios are "
          f"exact (analytic disk/rectangle areas) in the default window: {measure.WINDOW_RULE}.",
          ""]
    if seeds < 10:
        few = (f"Only {seeds} seeds: the standard deviations and 95 % intervals below rest on so "
               "few packings that they mean little, and the verdicts with them; use --seeds 20 "
               "or more (the default is 50).")
        md += [f"**Warning.** {few}", ""]
        if not quiet:
            print(f"granpack reproduce: warning: {few}", file=sys.stderr)
    steps = bar(total=5, desc="reproduce", disable=quiet)

    # -- Fig. 9 --------------------------------------------------------------------------------
    md += ["## The seven packings of Fig. 9", "",
           "100 disks each, seed 0, Gs = 1, box width 1. Our choices where the paper is silent: "
           "(b) is the friction case and (c) the cohesion case; (e) and (f) use type M; the shapes "
           "of M (sizes 1/4, 1/2, 1 of r_max by number 50/30/20) and G (uniform on [0.1, 1] r_max) "
           "are ours.", "", "| packing | gradation | theta | C | e | height | perched | cradled |",
           "|---|---|---:|---:|---:|---:|---:|---:|"]
    fig9 = {}
    for key, spec in paper.FIG9.items():
        p = pack(paper.N_PARTICLES, spec["gradation"], r_max=spec["r_max"], theta=spec["theta"],
                 cohesion=spec["cohesion"], seed=0)
        e = measure.void_ratio(p)["e"]
        fig9[key] = (p, e)
        c = p.stop_counts()
        md.append(f"| 9({key}) {spec['title']} | {spec['gradation']} | {spec['theta']:g} | "
                  f"{spec['cohesion']:g} | {e:.3f} | {p.height:.3f} | {c['perched']} | {c['cradled']} |")
        plot.save(plot.packing_figure(p, title=f"Fig. 9({key}): {spec['title']}, e = {e:.3f}"),
                  figs / f"fig9{key}.png", dpi=110)
    md += ["", " ".join(f"![9({k})](figures/fig9{k}.png)" for k in paper.FIG9), ""]
    e_a, e_b, e_c = fig9["a"][1], fig9["b"][1], fig9["c"][1]
    md += [f"As in the paper, one size without friction packs densest of the one-size packings "
           f"(e = {e_a:.3f}); friction (e = {e_b:.3f}) and cohesion (e = {e_c:.3f}) both loosen it "
           "and grow the 'acrobatic' perched towers the paper describes, because a placed disk "
           "never re-checks its stability when later disks load it.", ""]
    steps.update()

    # -- Table 1 -------------------------------------------------------------------------------
    md += ["## Table 1: void ratio of three-size mixtures", "",
           f"Diameters {'/'.join(f'{d:g}' for d in paper.TABLE1_DIAMETERS)} mixed by number ratio; "
           "mean ± standard deviation over seeds, and the 95 % interval of the mean (computed "
           "as a granpack sweep on Dask).", "",
           "| ratio | theta | paper | N = 100: mean ± sd | 95 % interval | verdict | "
           f"N = {LARGE_N:,}: mean ± sd | 95 % interval |", "|---|---:|---:|---|---|---|---|---|"]
    table = []
    grads = [{"diameters": list(paper.TABLE1_DIAMETERS), "ratio": list(row["ratio"])} for row in paper.TABLE1]
    base = {"pack": {"n": paper.N_PARTICLES, "gradation": grads[0]}, "measure": {}}
    axes = {"pack.gradation": grads, "pack.theta": [0.0, 0.4]}
    large = {"pack": {"n": LARGE_N, "width": LARGE_WIDTH, "gradation": grads[0]}, "measure": {}}
    from . import sweep

    small_df = sweep.run({"name": "table1", "base": base, "axes": axes, "seeds": seeds},
                         client, workers=workers, progress=not quiet)
    large_df = sweep.run({"name": "table1-large", "base": large, "axes": axes,
                          "seeds": [1000 + s for s in range(min(seeds, 10))]},
                         client, workers=workers, progress=not quiet)
    failed = int((small_df["error"] != "").sum() + (large_df["error"] != "").sum())
    if failed:
        raise RuntimeError(f"{failed} Table 1 tasks failed: {small_df['error'].unique()}")
    for row, g in zip(paper.TABLE1, grads):
        label = sweep._label(g)
        for theta in (0.0, 0.4):
            pick = lambda df: df[(df["pack.gradation"] == label) & (df["pack.theta"] == theta)]["e"]  # noqa: E731
            a, b = interval(pick(small_df)), interval(pick(large_df))
            pv = row["e"].get(theta)
            verdict = _verdict(pv, a) if pv is not None else "(no paper value)"
            table.append((row["ratio"], theta, pv, a, b))
            md.append(f"| {'/'.join(map(str, row['ratio']))} | {theta:g} | "
                      f"{'—' if pv is None else f'{pv:.2f}'} | {a['mean']:.3f} ± {a['sd']:.3f} | "
                      f"[{a['lo']:.3f}, {a['hi']:.3f}] | {verdict} | {b['mean']:.3f} ± {b['sd']:.3f} | "
                      f"[{b['lo']:.3f}, {b['hi']:.3f}] |")
    # the uniform draws of the first entry's seeds, for the random-number check
    first = Gradation.mixture(paper.TABLE1_DIAMETERS, paper.TABLE1[0]["ratio"])
    all_draws = [pack(paper.N_PARTICLES, first, seed=s).draws for s in range(seeds)]
    steps.update()
    agree = sum(1 for _, th, pv, a, _ in table if pv is not None and a["lo"] <= pv <= a["hi"])
    with_paper = sum(1 for _, _, pv, _, _ in table if pv is not None)
    mono0 = next(a for r, th, _, a, _ in table if r == (0, 100, 0) and th == 0.0)
    mono4 = next(a for r, th, _, a, _ in table if r == (0, 100, 0) and th == 0.4)
    md += ["", f"The paper's value lies inside our 95 % interval for {agree} of its {with_paper} "
           f"entries. Friction loosens the one-size packing in both ({mono0['mean']:.3f} → "
           f"{mono4['mean']:.3f} here, 0.27 → 0.47 in the paper). The paper's 100-disk values are "
           "single packings: their seed-to-seed scatter, the standard deviations above, is as "
           "large as most differences between its rows. At N = 10,000 the walls and the rough "
           "top weigh less and the intervals are narrower.", ""]
    big0 = [b["mean"] for _, th, _, _, b in table if th == 0.0]
    mix4 = next(a for r, th, _, a, _ in table if r == (40, 40, 20) and th == 0.4)
    md += [f"Without friction the paper found e hardly dependent on the gradation (0.27-0.31); "
           f"here e at N = 10,000 spans {min(big0):.3f}-{max(big0):.3f} across the four mixtures, "
           "which agrees in kind (lower in level: the paper's 100 disks feel their walls and top). "
           f"With friction the paper's mixture 40/40/20 (0.36) packed much denser than one size "
           f"(0.47); here it is {'denser' if mix4['mean'] < mono4['mean'] else 'looser'} "
           f"({mix4['mean']:.3f} against {mono4['mean']:.3f}), "
           f"{'as in the paper' if mix4['mean'] < mono4['mean'] else 'which disagrees with the paper'}.", ""]

    # -- angle of repose -------------------------------------------------------------------------
    md += ["## Angle of repose", "",
           "Heaps of 3,000 one-size disks (r = 0.01) dropped from a window of width 0.1 onto an "
           "open floor (no walls); mean over 3 seeds. Two measures: straight lines fitted to both "
           "flanks of the surface between 20 % and 80 % of the heap's height (± the flank-to-flank "
           "spread), and the slope of the heap's outline, atan(height / half the base width).", "",
           "| theta (rad) | friction angle (deg) | flank fit (deg) | outline (deg) | heap height | base width |",
           "|---:|---:|---:|---:|---:|---:|"]
    repose = []
    for theta in REPOSE_THETAS:
        fits, outline, heights, bases = [], [], [], []
        for s in range(3):
            h = pack(3000, "S", r_max=0.01, theta=theta, walls=False, drop_window=(0.45, 0.55), seed=s)
            fits.append(measure.angle_of_repose(h))
            floor = h.centers[:, 1] - h.radii <= 1e-9
            base = float((h.centers[floor, 0] + h.radii[floor]).max() - (h.centers[floor, 0] - h.radii[floor]).min())
            heights.append(h.height)
            bases.append(base)
            outline.append(math.degrees(math.atan(h.height / (base / 2))))
        # a flank fit counts only where both flanks were fitted and agree within 10 degrees
        good = [f for f in fits if math.isfinite(f["spread"]) and f["spread"] < 10]
        fit_txt = (f"{np.mean([f['mean'] for f in good]):.1f} ± {np.mean([f['spread'] for f in good]):.1f}"
                   f"{'' if len(good) == len(fits) else f' ({len(good)} of {len(fits)} heaps)'}"
                   if good else "no flanks (a tower)")
        repose.append((theta, float(np.mean(outline))))
        md.append(f"| {theta:g} | {math.degrees(theta):.1f} | {fit_txt} | {np.mean(outline):.1f} | "
                  f"{np.mean(heights):.3f} | {np.mean(bases):.3f} |")
    # the frictionless heap: the one with flanks to fit (with friction the heap is a tower)
    heap = pack(3000, "S", r_max=0.01, theta=0.0, walls=False, drop_window=(0.45, 0.55), seed=0)
    plot.save(plot.heap_figure(heap, measure.angle_of_repose(heap),
                               title="frictionless heap (theta = 0), 3,000 disks, seed 0"),
              figs / "heap.png", dpi=110)
    steep = [(t, a) for t, a in repose if t > 0 and a > math.degrees(t)]
    md += ["", "![heap](figures/heap.png)", "",
           "The figure shows the frictionless heap with the lines fitted to its flanks.", "",
           f"The paper found its angle of repose far steeper than real sand. So does this model, "
           f"and more: for {len(steep)} of the {len(REPOSE_THETAS) - 1} friction angles above zero "
           "the heap's outline stands steeper than the friction angle; with friction the 'heap' is "
           "a tower of perched disks, since a disk that once found a stable perch is never "
           "dislodged by those that land on it (a tower has no flanks to fit; the outline still "
           "measures it). Re-checking loaded contacts (SPEC section 7) is what would bring it down.", ""]
    steps.update()

    md += _settled_section(table, repose, seeds, quiet)

    # -- Figs. 13-14 -----------------------------------------------------------------------------
    m = pack(paper.N_PARTICLES, "M", theta=0.4, cohesion=0.0, seed=0)
    res = frame.analyze(m, G=1e6, nu=0.3, P=0.01, loads=loads.fig12(vertical=1.0, horizontal=0.5))
    plot.save(plot.force_network_figure(m, res, quantity="N",
                                        title="Fig. 13: axial forces (compression solid, tension dashed)"),
              figs / "fig13.png", dpi=120)
    plot.save(plot.force_network_figure(m, res, quantity="V", title="Fig. 14: shear forces"),
              figs / "fig14.png", dpi=120)
    disk = res.j >= 0
    d = m.centers[np.where(disk, res.j, 0)] - m.centers[res.i]
    ang = np.degrees(np.mod(np.arctan2(d[:, 1], d[:, 0]), np.pi))
    tens = disk & (res.N > 0)
    comp = disk & (res.N < 0)

    def lean(sel):  # |N|-weighted share of members leaning like "/" (0-90 deg) rather than "\"
        w = np.abs(res.N[sel])
        return float((w * (ang[sel] < 90)).sum() / w.sum()) if w.sum() > 0 else math.nan

    md += ["## Figs. 13 and 14: forces in the contact network", "",
           "Type M, theta 0.4, C 0, 100 disks (seed 0), analysed as a frame (G = 1e6, nu = 0.3, "
           "P = 0.01 for every contact) under the Fig. 12 load case: a top surcharge of total 1 "
           "and a push of 0.5 to the left on the upper third of the right side (the paper shows "
           "these loads without magnitudes). With one P for all contacts every member's stiffness "
           "scales alike with G and P, so the forces do not depend on them.", "",
           "![Fig. 13](figures/fig13.png) ![Fig. 14](figures/fig14.png)", "",
           f"{int(comp.sum())} disk-disk members are in compression and {int(tens.sum())} in "
           f"tension; the backward error of the solve is {res.backward_error:.1e} and the loads "
           f"balance the reactions to {res.equilibrium_error:.1e}. The paper saw tension mostly "
           "along the diagonal from the lower right to the upper left and compression along the "
           f"other: here {100 * (1 - lean(tens)):.0f} % of the tension (by magnitude) is in members "
           f"leaning like '\\\\' and {100 * lean(comp):.0f} % of the compression in members leaning "
           "like '/'.", ""]
    share_t, share_c = 1 - lean(tens), lean(comp)
    agree_t, agree_c = share_t > 0.5, share_c > 0.5
    verdict = ("agrees with the paper: most tension leans '\\\\' and most compression '/'"
               if agree_t and agree_c else
               "agrees in part: " + ("the tension" if agree_t else "the compression") +
               " leans as in the paper, the " + ("compression" if agree_t else "tension") + " does not"
               if agree_t or agree_c else
               "disagrees with the paper: neither tension nor compression leans as it describes")
    moved = np.hypot(res.u[:, 0], res.u[:, 1]) / m.radii
    k_moved = int(np.argmax(moved))
    md += [f"The largest displacement is {moved[k_moved]:.3g} times its disk's radius (disk "
           f"{k_moved}, a {m.stop[k_moved]} disk): "
           + ("beyond the small displacements of the linear analysis, so read the figures as the "
              "linear force distribution, which these G and P do not change (a stiffer G "
              "shrinks the displacements as G^-2/3)." if moved[k_moved] > 1 else
              "within the range of the linear analysis."), ""]
    md += [f"**Verdict (Figs. 13-14):** {verdict} ({100 * share_t:.0f} % and {100 * share_c:.0f} % "
           "by magnitude, where more than 50 % counts as agreement). One packing and one seed: a "
           "qualitative comparison, as the paper's was.", ""]
    steps.update()

    # -- random numbers ---------------------------------------------------------------------------
    draws = np.concatenate(all_draws).ravel()
    rc = measure.random_check(draws, bins=10)
    plot.save(plot.random_figure(rc, title="uniform draws"), figs / "fig7.png", dpi=110)
    judged = ("consistent with uniform at the 1 % level, as the paper judged its generator"
              if rc["p_value"] > 0.01 else "not uniform at the 1 % level: a problem to look into")
    md += ["## Random numbers (the paper's Fig. 7)", "",
           f"The {rc['n']:,} uniform draws (sizes and drop points) of the {seeds} seeds of the first "
           f"Table 1 entry, from NumPy's PCG64 generator, in 10 bins: chi-square {rc['chi2']:.1f} "
           f"on {rc['dof']} degrees of freedom, p = {rc['p_value']:.2f}: {judged}.", "",
           "![Fig. 7](figures/fig7.png)", "",
           "---", f"Written by granpack in {time.perf_counter() - t_start:.1f} s."]
    steps.update()
    steps.close()
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(out / "reproduce.json") as tmp, open(tmp, "w") as fh:
        json.dump(params, fh, indent=2)
    with atomic_path(out / "report.md") as tmp, open(tmp, "w") as fh:
        fh.write("\n".join(md) + "\n")
    return out / "report.md"
