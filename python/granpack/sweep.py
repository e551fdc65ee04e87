"""Parameter sweeps over scenes, run on Dask (dask.distributed): a LocalCluster by default, or
any cluster by its scheduler address -- the same code path for both.

A sweep file names a base scene and the axes to vary; the sweep is their Cartesian product:

    name = "friction"
    scene = "../examples/fig9a.toml"   # a scene file (relative to this file), or a [base] table
    seeds = 20                         # n seeds 0..n-1, or a list; sets pack.seed
    [axes]
    "pack.theta" = [0.0, 0.2, 0.4]                     # a list of values ...
    "pack.width" = {start = 1.0, stop = 3.0, num = 3}  # ... or an evenly spaced range

Each task builds one packing on a worker, runs the stages its scene asks for and returns one
row of scalars (parameters, e, z, anisotropy, stop-reason fractions, height, run time, frame
summaries); packings stay on the workers. Rows are appended to DIR/rows.jsonl as they arrive, so
an interrupted sweep resumes where it stopped; a failed task is recorded with its error and the
others go on. At the end: DIR/results.csv and .parquet (one row per task), DIR/summary.csv
(grouped over seeds: mean, sd, 95 % interval, count) and one figure per varied parameter.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import scene as scenes
from .packing import atomic_path

RESULT_COLUMNS = ("n", "height", "e", "porosity", "z", "z_without_rattlers", "rattler_fraction",
                  "anisotropy", "stop_floor", "stop_wall", "stop_perched", "stop_cradled",
                  "run_time_s")


@dataclass
class Sweep:
    name: str
    base: dict                 # scene data (as in a scene TOML)
    axes: dict                 # "section.key" -> list of values
    seeds: list
    source: str = "<dict>"
    tasks: list = field(default_factory=list)

    def __post_init__(self):
        self.tasks = [dict(zip(self.axes, combo), **{"pack.seed": s})
                      for combo in itertools.product(*self.axes.values()) for s in self.seeds]


def _label(value):
    return value if isinstance(value, (int, float, str, bool)) else json.dumps(value, sort_keys=True)


def task_id(params: dict) -> str:
    return hashlib.sha1(json.dumps(params, sort_keys=True).encode()).hexdigest()[:16]


def _apply(base: dict, params: dict) -> dict:
    data = copy.deepcopy(base)
    for path, value in params.items():
        section, key = path.split(".", 1)
        data.setdefault(section, {})[key] = copy.deepcopy(value)
    return data


def from_dict(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> Sweep:
    allowed = {"name", "scene", "base", "axes", "seeds"}
    for key in data:
        if key not in allowed:
            raise ValueError(f"sweep {source}: unknown key {key!r} (allowed: {', '.join(sorted(allowed))})")
    if ("scene" in data) == ("base" in data):
        raise ValueError(f"sweep {source}: give exactly one of 'scene' (a file) or 'base' (a table)")
    if "scene" in data:
        path = Path(data["scene"])
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        if not path.is_file():
            raise ValueError(f"sweep {source}: key 'scene': file {str(path)!r} does not exist")
        base = scenes.read_toml(path, "scene")
    else:
        base = data["base"]
    seeds = data.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds)):
        raise ValueError(f"sweep {source}: key 'seeds' must be a positive integer or a non-empty "
                         f"list of integers, got {data.get('seeds')!r}")
    axes = {}
    for path, values in data.get("axes", {}).items():
        section, _, key = path.partition(".")
        known = {"pack": scenes._PACK, "measure": scenes._MEASURE, "frame": scenes._FRAME,
                 "settle": scenes._SETTLE}
        if section not in known or key not in known[section] or path == "pack.seed":
            raise ValueError(f"sweep {source}: axis {path!r} is not a scene parameter (use "
                             "'pack.<key>', 'measure.<key>', 'frame.<key>' or 'settle.<key>'; seeds go in 'seeds')")
        if isinstance(values, dict):
            try:
                values = np.linspace(values["start"], values["stop"], int(values["num"])).tolist()
            except (KeyError, TypeError, ValueError):
                raise ValueError(f"sweep {source}: axis {path!r}: a range needs start, stop and num, "
                                 f"got {values!r}") from None
        if not isinstance(values, list) or not values:
            raise ValueError(f"sweep {source}: axis {path!r} is empty or not a list: {values!r}")
        axes[path] = values
    sweep = Sweep(name=data.get("name", Path(source).stem if source[:1] != "<" else "sweep"),
                  base=base, axes=axes, seeds=seeds, source=source)
    for params in sweep.tasks[:1] + sweep.tasks[-1:]:  # every axis value is checked early
        scenes.from_dict(_apply(base, params), f"{source} (task {params})")
    for path, values in axes.items():
        for v in values:
            scenes.from_dict(_apply(base, {path: v}), f"{source} (axis {path} = {v!r})")
    return sweep


def load(path) -> Sweep:
    path = Path(path)
    return from_dict(scenes.read_toml(path, "sweep"), str(path), path.parent)


def run_task(base: dict, params: dict) -> dict:
    """One task, on a worker: build the packing, run the scene's stages, return scalars."""
    from . import frame as frame_mod, measure
    from .packing import pack
    from .runner import _frame_loads

    row = {"task": task_id(params), **{k: _label(v) for k, v in params.items()}, "error": ""}
    try:
        t0 = time.perf_counter()
        sc = scenes.from_dict(_apply(base, params), "<sweep task>")
        p = pack(**sc.pack)
        if sc.settle is not None:
            from .settle import settle

            p, rec = settle(p, **sc.settle)
            row.update({f"settle_{k}": v for k, v in rec.summary().items() if np.isscalar(v)})
        row["run_time_s"] = time.perf_counter() - t0
        window = (sc.measure or {}).get("window")
        row.update({k: v for k, v in measure.summary(p, window).items() if np.isscalar(v)})
        if sc.frame is not None:
            spec = sc.frame
            res = frame_mod.analyze(p, G=spec["G"], nu=spec["nu"], P=spec["P"],
                                    loads=_frame_loads(spec, p), supports=spec.get("supports", "fixed"),
                                    model=spec.get("model", "frame"))
            for k, v in res.summary().items():
                if np.isscalar(v):
                    row[f"frame_{k}"] = v
        row["run_time_s"] = time.perf_counter() - t0
    except Exception as e:  # recorded, so that one bad task does not stop the sweep
        row["error"] = f"{type(e).__name__}: {e}"
        row["traceback"] = traceback.format_exc(limit=3)
    return row


def run_chunk(base: dict, tasks: list) -> list:
    """Several tasks in one Dask task: the scheduler's cost per task (milliseconds) would
    otherwise match the cost of a small packing."""
    return [run_task(base, t) for t in tasks]


def _read_rows(path: Path) -> list:
    rows = []
    if path.is_file():
        with open(path) as fh:
            for line in fh:
                line = line.strip()
                if line:
                    try:
                        rows.append(json.loads(line))
                    except json.JSONDecodeError:  # a line cut by an interruption
                        pass
    return rows


def run(spec, client=None, *, out=None, workers: int | None = None, progress: bool = True,
        chunk: int | None = None):
    """Run a sweep (a Sweep, a sweep file path, or a dict in the sweep-file format) and return
    a pandas DataFrame, one row per task. ``client``: a dask.distributed Client; None starts a
    LocalCluster of ``workers`` processes (default: the cores). ``out``: a folder for rows,
    tables and figures (and for resuming); None keeps everything in memory. ``chunk``: tasks
    per Dask task (default: enough for about 20 chunks per worker, at most 50 tasks)."""
    import pandas as pd
    from dask.distributed import Client, LocalCluster, as_completed
    from tqdm.auto import tqdm

    sweep = spec if isinstance(spec, Sweep) else (load(spec) if isinstance(spec, (str, Path))
                                                  else from_dict(spec))
    out = None if out is None else Path(out)
    done = {}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for row in _read_rows(out / "rows.jsonl"):
            if not row.get("error"):
                done[row["task"]] = row
    todo = [t for t in sweep.tasks if task_id(t) not in done]
    own = client is None
    cluster = None
    if own and todo:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0")
        client = Client(cluster)
    rows = dict(done)
    sink = open(out / "rows.jsonl", "a") if out is not None else None
    futures = []
    try:
        if todo:
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            size = chunk or max(1, min(50, len(todo) // (20 * n_workers)))
            if not (isinstance(size, int) and size >= 1):
                raise ValueError(f"chunk must be a positive integer, got {chunk!r}")
            # the base scene is a small dict: it travels with each chunk (keys unique per run)
            futures = [client.submit(run_chunk, sweep.base, todo[k:k + size], pure=False)
                       for k in range(0, len(todo), size)]
            bar = tqdm(total=len(sweep.tasks), initial=len(done), desc=f"sweep {sweep.name}",
                       unit="task", disable=None if progress else True)
            try:
                for fut in as_completed(futures):
                    for row in fut.result():
                        rows[row["task"]] = row
                        if sink is not None:
                            sink.write(json.dumps(row) + "\n")
                        bar.update()
                    if sink is not None:
                        sink.flush()
            finally:
                bar.close()
    except KeyboardInterrupt:
        client.cancel([f for f in futures if not f.done()])
        raise
    finally:
        if sink is not None:
            sink.close()
        if out is not None:
            _write_tables(sweep, list(rows.values()), out)
        if own and client is not None:
            client.close()
            if cluster is not None:
                cluster.close()
    order = {task_id(t): k for k, t in enumerate(sweep.tasks)}
    frame = pd.DataFrame(sorted(rows.values(), key=lambda r: order.get(r["task"], 1 << 60)))
    return frame.drop(columns=[c for c in ("traceback",) if c in frame.columns])


def summarize(df, axes) -> "object":
    """Group over seeds: mean, sd, 95 % interval and count of every result column."""
    import pandas as pd

    from .reproduce import t_quantile

    ok = df[df["error"] == ""] if "error" in df else df
    keys = [a for a in axes if a in ok.columns]
    cols = [c for c in ok.columns if c not in keys and c not in ("task", "pack.seed", "error", "traceback")
            and pd.api.types.is_numeric_dtype(ok[c])]
    groups = ok.groupby(keys, sort=False, dropna=False) if keys else [((), ok)]
    out = []
    for key, g in groups:
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(keys, key))
        row["count"] = len(g)
        for c in cols:
            v = g[c].astype(float).dropna()
            mean = float(v.mean()) if len(v) else math.nan
            sd = float(v.std(ddof=1)) if len(v) > 1 else math.nan
            half = t_quantile(0.975, len(v) - 1) * sd / math.sqrt(len(v)) if len(v) > 1 else math.nan
            row.update({f"{c}_mean": mean, f"{c}_sd": sd, f"{c}_ci_lo": mean - half, f"{c}_ci_hi": mean + half})
        out.append(row)
    return pd.DataFrame(out)


def _write_tables(sweep: Sweep, rows: list, out: Path) -> None:
    import pandas as pd

    if not rows:
        return
    order = {task_id(t): k for k, t in enumerate(sweep.tasks)}
    df = pd.DataFrame(sorted(rows, key=lambda r: order.get(r["task"], 1 << 60)))
    df = df.drop(columns=[c for c in ("traceback",) if c in df.columns])
    with atomic_path(out / "results.csv") as tmp:
        df.to_csv(tmp, index=False)
    with atomic_path(out / "results.parquet") as tmp:
        df.to_parquet(tmp, index=False)
    summary = summarize(df, list(sweep.axes))
    with atomic_path(out / "summary.csv") as tmp:
        summary.to_csv(tmp, index=False)
    _figures(df, sweep, out)


def _figures(df, sweep: Sweep, out: Path) -> None:
    from matplotlib.figure import Figure

    from . import plot

    ok = df[df["error"] == ""]
    if ok.empty or "e" not in ok:
        return
    for axis in sweep.axes:
        s = summarize(ok, [axis])
        fig = Figure(figsize=(5, 3.5), layout="constrained")
        ax = fig.add_subplot()
        labels = [str(v) for v in s[axis]]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in s[axis])
        x = s[axis].astype(float).to_numpy() if numeric else np.arange(len(s))
        y, lo, hi = s["e_mean"].to_numpy(), s["e_ci_lo"].to_numpy(), s["e_ci_hi"].to_numpy()
        ax.errorbar(x, y, yerr=[np.nan_to_num(y - lo), np.nan_to_num(hi - y)], marker="o", capsize=3)
        if not numeric:
            ax.set_xticks(x, labels, rotation=20, fontsize=7)
        ax.set_xlabel(axis)
        ax.set_ylabel("void ratio e (mean, 95 % interval)")
        ax.set_title(f"{sweep.name}: e against {axis}", fontsize=10)
        plot.save(fig, out / f"e_vs_{axis.replace('.', '_')}.png", dpi=110)
