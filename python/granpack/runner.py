"""Runs a scene's stages in order -- deposit, measure, frame, figures -- and writes what each
asks for into one folder. Every file is written to a temporary name and renamed, so Ctrl-C
leaves complete files or none; summary.json is written last."""
from __future__ import annotations

import csv
import json
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from .packing import _jsonable, atomic_path, pack
from .scene import Scene


def _write_json(path, data):
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        json.dump(_jsonable(data), fh, indent=2, default=_default)


def _default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.integer, np.floating)):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _frame_loads(spec: dict, packing):
    from . import loads as L

    v, h = spec.get("vertical", 1.0), spec.get("horizontal", 0.5)
    table = {"self-weight": L.SelfWeight(), "fig12": L.fig12(v, h),
             "surcharge": L.Surcharge(v / packing.width), "side": L.SideLoad(h, "right", 1 / 3)}
    return [table[name] for name in spec["loads"]]


def run(scene: Scene, out, *, quiet: bool = False) -> dict:
    """Run the scene's stages and write their files into ``out``; returns the summary."""
    from tqdm.auto import tqdm

    out = Path(out)
    timings = {}
    n = scene.pack["n"]
    bar = tqdm(total=n, unit="disk", desc=f"{scene.name}: deposit", disable=None if n >= 100_000 else True,
               file=sys.stderr, leave=False)
    last = [0]

    def progress(k):
        bar.update(k - last[0])
        last[0] = k

    t0 = time.perf_counter()
    try:
        packing = pack(**scene.pack, progress=progress)
    finally:
        bar.close()
    timings["deposit"] = time.perf_counter() - t0
    record = None
    if scene.settle is not None:
        from .settle import settle

        t0 = time.perf_counter()
        packing, record = settle(packing, **scene.settle)
        timings["settle"] = time.perf_counter() - t0
    summary = {"scene": scene.name, "title": scene.title, "source": scene.source,
               **packing.summary(), "run_time_s": timings["deposit"], "granpack": __version__}
    out.mkdir(parents=True, exist_ok=True)
    packing.save(out / "packing.csv")
    packing.save(out / "packing.npz")
    if record is not None:
        summary["settle"] = {k: v for k, v in record.summary().items() if k not in ("unbalanced", "time_s")}
        _write_json(out / "settle.json", record.summary())

    fab = None
    if scene.measure is not None:
        from . import measure

        t0 = time.perf_counter()
        window = scene.measure.get("window")
        c = packing.contacts()
        m = measure.summary(packing, window, c)
        fab = measure.fabric(packing, c, bins=scene.measure.get("bins", 18))
        z = measure.coordination(packing, c)
        detail = {**m, "window_rule": measure.WINDOW_RULE if window is None else "given",
                  "coordination_distribution": z["distribution"],
                  "fabric_tensor": fab["tensor"], "orientation_histogram": fab["histogram"],
                  "orientation_edges": fab["edges"]}
        if scene.measure.get("repose"):
            detail["repose"] = measure.angle_of_repose(packing)
        if packing.draws is not None:
            rc = measure.random_check(packing.draws)
            detail["random_check"] = {k: rc[k] for k in ("chi2", "dof", "p_value", "n")}
        _write_json(out / "measure.json", detail)
        timings["measure"] = time.perf_counter() - t0
        summary["measure"] = {k: v for k, v in detail.items() if np.isscalar(v) or k == "repose"}

    result = None
    if scene.frame is not None:
        from . import frame

        t0 = time.perf_counter()
        spec = scene.frame
        result = frame.analyze(packing, G=spec["G"], nu=spec["nu"], P=spec["P"],
                               loads=_frame_loads(spec, packing),
                               supports=spec.get("supports", "fixed"),
                               model=spec.get("model", "frame"), ordering=spec.get("ordering", "auto"))
        kind = np.where(result.j >= 0, "disk", np.where(result.j == -1, "floor", "wall"))
        with atomic_path(out / "members.csv") as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["i", "j", "kind", "length", "K", "L_t", "N", "V", "M_i", "M_j"])
            w.writerows(zip(result.i.tolist(), result.j.tolist(), kind.tolist(),
                            *(getattr(result, k).tolist() for k in ("length", "K", "L_t", "N", "V", "M_i", "M_j"))))
        _write_json(out / "frame.json", result.summary())
        timings["frame"] = time.perf_counter() - t0
        summary["frame"] = result.summary()

    if scene.figures:
        from . import measure, plot

        t0 = time.perf_counter()
        for name in scene.figures:
            if name == "packing":
                fig = plot.packing_figure(packing, title=scene.title)
            elif name == "size":
                fig = plot.packing_figure(packing, color_by="size", title=scene.title)
            elif name == "gradation":
                g = scene.pack["gradation"]
                fig = plot.gradation_figure(g, packing.params["r_max"], packing.radii)
            elif name == "rose":
                fig = plot.rose_figure(fab if fab is not None else measure.fabric(packing))
            elif name == "settle":
                fig = plot.settle_figure(record)
            elif name == "rigid":
                from .stability import check

                rot = scene.settle.get("rotation", "locked") if scene.settle else "locked"
                fig = plot.rigid_network_figure(packing, record.final if record is not None else
                                                check(packing, rotation=rot))
            elif name in ("axial", "shear"):
                fig = plot.force_network_figure(packing, result, quantity="N" if name == "axial" else "V")
            else:  # random
                fig = plot.random_figure(measure.random_check(packing.draws))
            plot.save(fig, out / f"{'packing_size' if name == 'size' else name}.png", dpi=scene.dpi)
        timings["figures"] = time.perf_counter() - t0
    summary["timings"] = timings
    _write_json(out / "summary.json", summary)
    if not quiet:
        counts = ", ".join(f"{k} {v}" for k, v in summary["stop_counts"].items())
        extra = f", e = {summary['measure']['e']:.3f}" if "measure" in summary else ""
        print(f"{scene.name}: {packing.n} disks in {timings['deposit'] * 1e3:.1f} ms, height "
              f"{packing.height:.4g} ({counts}){extra} -> {out}/")
    return summary
