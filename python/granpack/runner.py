"""Runs a scene's stages in order -- deposit, measure, frame, figures, export -- and writes what
each asks for into one folder. Every file is written to a temporary name and renamed, so Ctrl-C
leaves complete files or none; summary.json is written last, then manifest.json: the files this
run wrote. Files an earlier run listed in its manifest and this run did not write are removed
(they would otherwise pass for this run's); other files already there are left, with a note."""
from __future__ import annotations

import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import __version__
from ._files import folder_lock
from .packing import _jsonable, atomic_path, pack
from .scene import Scene


def _write_json(path, data):
    """JSON with every NaN or infinity written as null (not measurable; a key beside it says
    why), so that the file is valid JSON for every reader."""
    with atomic_path(path) as tmp, open(tmp, "w") as fh:
        json.dump(_finite(_jsonable(data)), fh, indent=2, default=_default, allow_nan=False)


def _finite(obj):
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)) and not math.isfinite(float(obj)):
        return None
    if isinstance(obj, np.ndarray):
        return _finite(obj.tolist())
    return obj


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


def measure_stage(packing, spec: dict, contacts=None) -> tuple:
    """The [measure] stage: (what measure.json holds, the fabric for the rose figure)."""
    from . import measure

    window = spec.get("window")
    c = packing.contacts() if contacts is None else contacts
    m = measure.summary(packing, window, c)
    fab = measure.fabric(packing, c, bins=spec.get("bins", 18))
    z = measure.coordination(packing, c)
    detail = {**m, "window_rule": measure.WINDOW_RULE if window is None else "given",
              "coordination_distribution": z["distribution"],
              "fabric_tensor": fab["tensor"], "orientation_histogram": fab["histogram"],
              "orientation_edges": fab["edges"]}
    if spec.get("repose"):
        detail["repose"] = measure.angle_of_repose(packing)
    if packing.draws is not None:
        rc = measure.random_check(packing.draws)
        detail["random_check"] = {k: rc[k] for k in ("chi2", "dof", "p_value", "n")}
    return detail, fab


def frame_stage(packing, spec: dict):
    """The [frame] stage: the FrameResult of the scene's frame table (runner and sweeps)."""
    from . import frame

    return frame.analyze(packing, G=spec["G"], nu=spec["nu"], P=spec["P"],
                         loads=_frame_loads(spec, packing), supports=spec.get("supports", "fixed"),
                         model=spec.get("model", "frame"), ordering=spec.get("ordering", "auto"),
                         solver=spec.get("solver", "ldlt"))


def check_stages(scene: Scene) -> None:
    """What can be checked before the deposit runs (so that a bad scene writes nothing)."""
    from . import frame, measure

    if scene.frame is not None and scene.frame.get("ordering", "auto") not in frame.ORDERINGS:
        raise ValueError(f"scene {scene.source}: key 'frame.ordering' must be one of "
                         f"{frame.ORDERINGS}, got {scene.frame['ordering']!r}")
    if scene.frame is not None and scene.frame.get("solver") == "pardiso":
        from ._extras import need

        need("pypardiso")
        if scene.frame.get("ordering", "auto") != "auto":
            raise ValueError(f"scene {scene.source}: key 'frame.solver' 'pardiso' orders the "
                             f"matrix itself: leave 'frame.ordering' at 'auto', got "
                             f"{scene.frame['ordering']!r}")
    if scene.measure is not None and scene.measure.get("window") is not None:
        try:
            measure.check_window(scene.measure["window"])
        except ValueError as e:
            raise ValueError(f"scene {scene.source}: key 'measure.window': {e}") from None


LARGE = 20_000  # from this many disks on, every stage shows progress


class _Stages:
    """One progress line for the stages after deposition (measure, frame, figures, export)."""

    def __init__(self, scene: Scene, n: int, quiet: bool):
        from ._progress import bar

        total = (scene.measure is not None) + (scene.frame is not None) + len(scene.figures) + \
            len((scene.export or {}).get("to", []))
        self.bar = bar(total=total, desc=f"{scene.name}", unit="step",
                       disable=quiet or n < LARGE)

    def __call__(self, what: str):
        self.bar.set_postfix_str(what, refresh=True)

    def done(self):
        self.bar.update()

    def close(self):
        self.bar.close()


def _members_table(packing, result):
    """members.csv columns: the ends' coordinates (a support member ends at its contact point)
    and the member's angle from +x, in degrees."""
    from .frame import _support_normal

    a = packing.centers[result.i]
    disk = result.j >= 0
    b = np.where(disk[:, None], packing.centers[np.where(disk, result.j, 0)],
                 a + packing.radii[result.i, None] * _support_normal(result.j))
    angle = np.degrees(np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0]))
    return a, b, angle


def run(scene: Scene, out, *, quiet: bool = False) -> dict:
    """Run the scene's stages and write their files into ``out``; returns the summary.

    The folder is locked while the files are written: a second run into the same folder at
    the same time is refused (ValueError) instead of mixing its files with this one's."""
    from ._extras import need
    from ._progress import bar

    if scene.figures:  # a missing extra is found before any work
        try:
            need("matplotlib")
        except ImportError as e:
            if scene.figures_asked:
                raise
            import dataclasses

            scene = dataclasses.replace(scene, figures=[])  # the default packing.png is optional
            if not quiet:
                print(f"granpack: note: packing.png not drawn: {e}", file=sys.stderr)
    if "vtk" in (scene.export or {}).get("to", []):
        need("meshio")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a folder")
    check_stages(scene)
    timings = {}
    written = []
    n = scene.pack["n"]
    dep = bar(total=n, unit="disk", desc=f"{scene.name}: deposit", disable=quiet or n < 100_000)
    last = [0]

    def progress(k):
        dep.update(k - last[0])
        last[0] = k

    t0 = time.perf_counter()
    try:
        packing = pack(**scene.pack, progress=progress)
    except ValueError as e:  # name the scene and its table, as its own checks do
        raise ValueError(f"scene {scene.source}: [pack] {e}") from None
    finally:
        dep.close()
    timings["deposit"] = time.perf_counter() - t0
    record = None
    if scene.settle is not None:
        from .settle import settle

        t0 = time.perf_counter()
        packing, record = settle(packing, **scene.settle)
        timings["settle"] = time.perf_counter() - t0
    summary = {"scene": scene.name, "title": scene.title, "source": scene.source,
               **packing.summary(), "run_time_s": timings["deposit"], "granpack": __version__}
    with folder_lock(out):
        previous = _previous_manifest(out)
        stages = _Stages(scene, packing.n, quiet)
        try:
            _stages(scene, packing, out, summary, timings, written, stages, record)
        finally:
            stages.close()
        summary["timings"] = timings
        _write_json(out / "summary.json", summary)
        written.append("summary.json")
        _manifest(out, scene, written, previous, quiet)
    if not quiet:
        counts = ", ".join(f"{k} {v}" for k, v in summary["stop_counts"].items())
        extra = f", e = {summary['measure']['e']:.3f}" if "measure" in summary else ""
        print(f"{scene.name}: {packing.n} disks in {timings['deposit'] * 1e3:.1f} ms, height "
              f"{packing.height:.4g} ({counts}){extra} -> {out}/")
    return summary


def _previous_manifest(out: Path) -> list:
    try:
        return list(json.loads((out / "manifest.json").read_text())["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return []


def _manifest(out: Path, scene: Scene, written: list, previous: list, quiet: bool) -> None:
    stale = [f for f in previous if f not in written and (out / f).is_file()]
    for f in stale:
        (out / f).unlink()
    _write_json(out / "manifest.json", {"granpack": __version__, "scene": scene.name,
                                        "source": scene.source, "files": written,
                                        "removed_from_earlier_run": stale})
    others = sorted(f.name for f in out.iterdir() if f.is_file() and f.name not in written
                    and f.name != "manifest.json" and not f.name.startswith("."))
    if others and not quiet:
        print(f"granpack: note: {out}/ also holds {len(others)} file(s) this run did not write: "
              f"{', '.join(others[:5])}{' ...' if len(others) > 5 else ''}", file=sys.stderr)


def _stages(scene, packing, out, summary, timings, written, stages, record=None):
    packing.save(out / "packing.csv")
    packing.save(out / "packing.npz")
    written += ["packing.csv", "packing.npz"]
    if record is not None:
        summary["settle"] = {k: v for k, v in record.summary().items() if k not in ("unbalanced", "time_s")}
        _write_json(out / "settle.json", record.summary())
        written.append("settle.json")

    fab = None
    if scene.measure is not None:
        stages("measure")
        t0 = time.perf_counter()
        detail, fab = measure_stage(packing, scene.measure)
        _write_json(out / "measure.json", detail)
        written.append("measure.json")
        stages.done()
        timings["measure"] = time.perf_counter() - t0
        summary["measure"] = {k: v for k, v in detail.items() if np.isscalar(v) or k == "repose"}

    result = None
    if scene.frame is not None:
        stages("frame")
        t0 = time.perf_counter()
        result = frame_stage(packing, scene.frame)
        kind = np.where(result.j >= 0, "disk", np.where(result.j == -1, "floor", "wall"))
        a, b, angle = _members_table(packing, result)
        with atomic_path(out / "members.csv") as tmp, open(tmp, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["i", "j", "kind", "x_i", "y_i", "x_j", "y_j", "angle_deg", "length", "K",
                        "L_t", "N", "V", "M_i", "M_j"])
            w.writerows(zip(result.i.tolist(), result.j.tolist(), kind.tolist(), a[:, 0].tolist(),
                            a[:, 1].tolist(), b[:, 0].tolist(), b[:, 1].tolist(), angle.tolist(),
                            *(getattr(result, k).tolist() for k in ("length", "K", "L_t", "N", "V", "M_i", "M_j"))))
        _write_json(out / "frame.json", result.summary())
        written += ["members.csv", "frame.json"]
        stages.done()
        timings["frame"] = time.perf_counter() - t0
        summary["frame"] = result.summary()

    if scene.figures:
        from . import measure, plot

        t0 = time.perf_counter()
        window = None
        if scene.window:
            window = (scene.measure or {}).get("window") or measure.default_window(packing)
        for name in scene.figures:
            stages(f"figure {name}")
            if name == "packing":
                fig = plot.packing_figure(packing, title=scene.title, window=window)
            elif name == "size":
                fig = plot.packing_figure(packing, color_by="size", title=scene.title, window=window)
            elif name == "gradation":
                g = scene.pack["gradation"]
                fig = plot.gradation_figure(g, packing.params["r_max"], packing.radii)
            elif name == "rose":
                fig = plot.rose_figure(fab if fab is not None else measure.fabric(packing))
            elif name == "settle":
                fig = plot.settle_figure(record)
            elif name == "rigid":
                from .stability import check

                rot = scene.settle.get("rotation", "free") if scene.settle else "free"
                fig = plot.rigid_network_figure(packing, record.final if record is not None else
                                                check(packing, rotation=rot))
            elif name in ("axial", "shear"):
                fig = plot.force_network_figure(packing, result, quantity="N" if name == "axial" else "V")
            elif name == "heap":
                fig = plot.heap_figure(packing, measure.angle_of_repose(packing), title=scene.title)
            else:  # random
                fig = plot.random_figure(measure.random_check(packing.draws))
            fname = f"{'packing_size' if name == 'size' else name}.png"
            plot.save(fig, out / fname, dpi=scene.dpi)
            written.append(fname)
            stages.done()
        timings["figures"] = time.perf_counter() - t0

    if scene.export:
        from . import export
        from .scene import EXPORTS

        t0 = time.perf_counter()
        for to in scene.export["to"]:
            stages(f"export {to}")
            if to == "lammps":
                export.lammps(packing, out / EXPORTS[to], types=scene.export["types"],
                              mass=scene.export["mass"])
            elif to == "vtk":
                export.vtk(packing, out / EXPORTS[to], frame=result)
            elif to == "xyz":
                export.xyz(packing, out / EXPORTS[to], types=scene.export["types"])
            else:
                export.text(packing, out / EXPORTS[to])
            written.append(EXPORTS[to])
            stages.done()
        timings["export"] = time.perf_counter() - t0
