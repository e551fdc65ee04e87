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

import contextlib
import copy
import hashlib
import itertools
import json
import math
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import scene as scenes
from ._files import folder_lock
from .packing import _jsonable, atomic_path

RESULT_COLUMNS = ("n", "height", "e", "porosity", "z", "z_without_rattlers", "rattler_fraction",
                  "anisotropy", "stop_floor", "stop_wall", "stop_perched", "stop_cradled",
                  "run_time_s")
# Tasks a sweep runs at most: one row each is kept in memory and in rows.jsonl (a sweep of 10^9
# seeds exhausted the memory while listing them).
MAX_TASKS = 10**6


@dataclass
class Sweep:
    """A checked sweep: a base scene, the axes to vary and the seeds.

    Attributes
    ----------
    name : str
    base : dict
        Scene data (as in a scene TOML).
    axes : dict
        "section.key" -> list of values.
    seeds : list of int
    source : str
        Where it came from, for messages.
    tasks : list of dict
        The Cartesian product of the axes and the seeds, one dict of values per task.
    """
    name: str
    base: dict                 # scene data (as in a scene TOML)
    axes: dict                 # "section.key" -> list of values
    seeds: list
    source: str = "<dict>"
    tasks: list = field(default_factory=list)

    def __repr__(self) -> str:
        axes = ", ".join(f"{k} x{len(v)}" for k, v in self.axes.items())
        return f"Sweep({self.name!r}, {len(self.tasks)} tasks: {axes + ', ' if axes else ''}{len(self.seeds)} seeds)"

    def __post_init__(self):
        self.tasks = [dict(zip(self.axes, combo), **{"pack.seed": s})
                      for combo in itertools.product(*self.axes.values()) for s in self.seeds]


def _label(value):
    return value if isinstance(value, (int, float, str, bool)) else json.dumps(value, sort_keys=True)


def _canonical(data) -> str:
    return json.dumps(_jsonable(data), sort_keys=True, default=repr)


def task_id(base: dict, params: dict) -> str:
    """The key of one task: a hash of its whole scene.

    The base with the task's axis values and seed applied, so that a changed base scene never
    matches rows of the old one.

    Parameters
    ----------
    base : dict
    params : dict
        The task's "section.key" values.

    Returns
    -------
    str
    """
    return hashlib.sha1(_canonical(_apply(base, params)).encode()).hexdigest()[:16]


def _apply(base: dict, params: dict) -> dict:
    data = copy.deepcopy(base)
    for path, value in params.items():
        section, key = path.split(".", 1)
        data.setdefault(section, {})[key] = copy.deepcopy(value)
    return data


def from_dict(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> Sweep:
    """A Sweep from data in the sweep-file format.

    Parameters
    ----------
    data : dict
        ``name``, ``scene`` (a scene file, relative to ``base_dir``) or ``base`` (a scene
        table), ``axes`` and ``seeds`` (n for 0..n-1, or a list).
    source : str, default "<dict>"
        For messages.
    base_dir : pathlib.Path, optional
        Where ``scene`` is looked up.

    Returns
    -------
    Sweep

    Raises
    ------
    ValueError
        Unknown keys, bad axes or seeds, or a base scene that does not check, naming the key.

    Examples
    --------
    >>> from granpack import sweep
    >>> s = sweep.from_dict({"name": "f", "base": {"pack": {"n": 50}}, "seeds": 2,
    ...                      "axes": {"pack.theta": [0.0, 0.4]}})
    >>> len(s.tasks)
    4
    """
    if not isinstance(data, dict):
        raise ValueError(f"sweep {source}: must be a table (dict), got {type(data).__name__}")
    allowed = {"name", "scene", "base", "axes", "seeds"}
    for key in data:
        if key not in allowed:
            raise ValueError(f"sweep {source}: unknown key {key!r} (allowed: {', '.join(sorted(allowed))})")
    if ("scene" in data) == ("base" in data):
        raise ValueError(f"sweep {source}: give exactly one of 'scene' (a file) or 'base' (a table)")
    if "scene" in data:
        if not isinstance(data["scene"], (str, os.PathLike)):
            raise ValueError(f"sweep {source}: key 'scene' must be a file name, got {data['scene']!r}")
        path = Path(data["scene"])
        if base_dir is not None and not path.is_absolute():
            path = base_dir / path
        if not path.is_file():
            raise ValueError(f"sweep {source}: key 'scene': file {str(path)!r} does not exist")
        base = scenes.read_toml(path, "scene")
    else:
        base = data["base"]
        if not isinstance(base, dict):
            raise ValueError(f"sweep {source}: key 'base' must be a table of scene sections, got "
                             f"{base!r}")
    if not isinstance(data.get("axes", {}), dict):
        raise ValueError(f"sweep {source}: key 'axes' must be a table of 'section.key' = [values], "
                         f"got {data['axes']!r}")
    if "name" in data and not isinstance(data["name"], str):
        raise ValueError(f"sweep {source}: key 'name' must be a string, got {data['name']!r}")
    seeds = data.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds > MAX_TASKS:
        raise ValueError(f"sweep {source}: key 'seeds' = {seeds} asks for more than the "
                         f"{MAX_TASKS} tasks a sweep runs at most")
    if isinstance(seeds, int) and not isinstance(seeds, bool) and seeds >= 1:
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and not isinstance(s, bool)
                                                      and s >= 0 for s in seeds)):
        raise ValueError(f"sweep {source}: key 'seeds' must be a positive integer or a non-empty "
                         f"list of non-negative integers, got {data.get('seeds')!r}")
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"sweep {source}: key 'seeds' repeats a seed: {seeds!r}")
    axes = {}
    for path, values in data.get("axes", {}).items():
        section, _, key = path.partition(".")
        known = {"pack": scenes._PACK, "measure": scenes._MEASURE, "frame": scenes._FRAME,
                 "settle": scenes._SETTLE}
        if section not in known or key not in known[section] or path == "pack.seed":
            raise ValueError(f"sweep {source}: axis {path!r} is not a scene parameter (use "
                             "'pack.<key>', 'measure.<key>', 'frame.<key>' or 'settle.<key>'; seeds go in 'seeds')")
        if isinstance(values, dict):
            bad_range = ValueError(f"sweep {source}: axis {path!r}: a range needs start, stop and "
                                   f"num, got {values!r}")
            try:
                num = int(values["num"])
            except (KeyError, TypeError, ValueError):
                raise bad_range from None
            if num > MAX_TASKS:  # before linspace builds it
                raise ValueError(f"sweep {source}: axis {path!r}: num = {num} asks for more "
                                 f"than the {MAX_TASKS} tasks a sweep runs at most")
            try:
                values = np.linspace(values["start"], values["stop"], num).tolist()
            except (KeyError, TypeError, ValueError):
                raise bad_range from None
        if not isinstance(values, list) or not values:
            raise ValueError(f"sweep {source}: axis {path!r} is empty or not a list: {values!r}")
        axes[path] = values
    count = len(seeds) * math.prod(len(v) for v in axes.values())
    if count > MAX_TASKS:
        sizes = " x ".join([str(len(v)) for v in axes.values()] + [f"{len(seeds)} seeds"])
        raise ValueError(f"sweep {source}: {sizes} = {count} tasks, more than the {MAX_TASKS} "
                         "a sweep runs at most: split it into several sweeps")
    sweep = Sweep(name=data.get("name", Path(source).stem if source[:1] != "<" else "sweep"),
                  base=base, axes=axes, seeds=seeds, source=source)
    from .runner import check_stages

    for params in sweep.tasks[:1] + sweep.tasks[-1:]:  # every axis value is checked early
        check_stages(scenes.from_dict(_apply(base, params), f"{source} (task {params})"))
    for path, values in axes.items():
        for v in values:
            check_stages(scenes.from_dict(_apply(base, {path: v}), f"{source} (axis {path} = {v!r})"))
    return sweep


def load(path) -> Sweep:
    """A Sweep from a sweep file (TOML; see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    Sweep

    Raises
    ------
    ValueError
        A missing file, bad TOML, or a sweep that does not check, naming the file.
    """
    path = Path(path)
    return from_dict(scenes.read_toml(path, "sweep"), str(path), path.parent)


def run_task(base: dict, params: dict) -> dict:
    """One task, on a worker: build the packing, run the scene's stages (the runner's own stage
    code), return scalars.

    Parameters
    ----------
    base : dict
    params : dict

    Returns
    -------
    dict
        One row: the task's parameters and ``RESULT_COLUMNS`` (and frame summaries when the
        scene has a frame stage); ``error`` and ``traceback`` when the task failed.
    """
    from .packing import pack
    from .runner import check_stages, frame_stage, measure_stage

    row = {"task": task_id(base, params), **{k: _label(v) for k, v in params.items()}, "error": ""}
    try:
        t0 = time.perf_counter()
        sc = scenes.from_dict(_apply(base, params), "<sweep task>")
        check_stages(sc)
        p = pack(**sc.pack)
        if sc.settle is not None:
            from .settle import settle

            p, rec = settle(p, **sc.settle)
            row.update({f"settle_{k}": v for k, v in rec.summary().items() if np.isscalar(v)})
        row["run_time_s"] = time.perf_counter() - t0
        detail, _ = measure_stage(p, sc.measure or {})  # a sweep always measures
        row.update({k: v for k, v in detail.items() if np.isscalar(v)})
        if sc.frame is not None:
            for k, v in frame_stage(p, sc.frame).summary().items():
                if np.isscalar(v):
                    row[f"frame_{k}"] = v
        row["run_time_s"] = time.perf_counter() - t0
    except Exception as e:  # recorded, so that one bad task does not stop the sweep
        row["error"] = f"{type(e).__name__}: {e}"
        row["traceback"] = traceback.format_exc(limit=3)
    return row


def run_chunk(base: dict, tasks: list) -> list:
    """Several tasks in one Dask task: the scheduler's cost per task (milliseconds) would
    otherwise match the cost of a small packing.

    Parameters
    ----------
    base : dict
    tasks : list of dict

    Returns
    -------
    list of dict
        One row per task (``run_task``).
    """
    return [run_task(base, t) for t in tasks]


def _read_rows(path: Path) -> list:
    rows = []
    if path.is_file():
        with open(path) as fh:
            for k, line in enumerate(fh, 1):
                line = line.strip()
                if line:
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:  # a line cut by an interruption
                        continue
                    if not isinstance(row, dict):
                        raise ValueError(f"{path}, line {k}: not a row of a sweep (a JSON "
                                         f"{type(row).__name__}); remove the folder or choose "
                                         "another --out")
                    rows.append(row)
    return rows


def run(spec, client=None, *, out=None, workers: int | None = None, progress: bool = True,
        chunk: int | None = None):
    """Run a sweep and return its table, one row per task.

    Parameters
    ----------
    spec : Sweep, str, os.PathLike or dict
        A Sweep, a sweep file's path, or a dict in the sweep-file format.
    client : dask.distributed.Client, optional
        None starts a LocalCluster of ``workers`` processes (threads in one process when called
        from a script's top level without an ``if __name__ == "__main__":`` guard).
    out : str or os.PathLike, optional
        A folder for rows, tables and figures, and for resuming; None keeps everything in
        memory.
    workers : int, optional
        Default: the cores.
    progress : bool, default True
        A progress bar on a terminal.
    chunk : int, optional
        Tasks per Dask task; default: enough for about 20 chunks per worker, at most 50 tasks.

    Returns
    -------
    pandas.DataFrame
        One row per task (the task's parameters, ``task``, ``error``, and the result columns).

    Raises
    ------
    ValueError
        A bad sweep, bad options, or an ``out`` folder whose earlier sweep had another base
        scene (naming what changed).
    KeyboardInterrupt
        Ctrl-C cancels what is outstanding; the finished rows are kept in ``out``.
    """
    sweep = spec if isinstance(spec, Sweep) else (load(spec) if isinstance(spec, (str, Path))
                                                  else from_dict(spec))
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1):
        raise ValueError(f"chunk must be a positive integer or None, got {chunk!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValueError(f"workers must be a positive integer or None, got {workers!r}")
    if out is None:
        return _run(sweep, client, None, workers, progress, chunk)
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out {str(out)!r} exists and is not a folder")
    with folder_lock(out, "sweep out"):
        return _run(sweep, client, out, workers, progress, chunk)


def _spec_record(sweep: Sweep) -> dict:
    return json.loads(_canonical({"name": sweep.name, "base": sweep.base, "axes": sweep.axes,
                                  "seeds": sweep.seeds}))


def _diff(old, new, path="") -> list:
    """The keys where two nested dicts differ, as 'a.b: old -> new'."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for k in sorted(set(old) | set(new)):
            out += _diff(old.get(k, "<absent>"), new.get(k, "<absent>"), f"{path}.{k}" if path else k)
        return out
    return [] if old == new else [f"{path}: {old!r} -> {new!r}"]


def _resume(sweep: Sweep, out: Path, ids: list) -> dict:
    """The finished rows in ``out`` that belong to this sweep. A folder holding another sweep
    (its base scene differs, or rows that no task of this sweep has) is refused, naming what
    changed: its rows would otherwise be mixed with this sweep's."""
    record, rows_path = out / "sweep.json", out / "rows.jsonl"
    rows = _read_rows(rows_path)
    spec = _spec_record(sweep)
    if record.is_file():
        try:
            old = json.loads(record.read_text(encoding="utf-8"))
            old_base = old["base"]
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            raise ValueError(f"sweep out folder {str(out)!r}: {record.name} is damaged; remove "
                             "the folder or choose another --out") from None
        changed = _diff(old_base, spec["base"], "base")
        if changed:
            raise ValueError(f"sweep out folder {str(out)!r} holds a sweep of a different base "
                             f"scene ({'; '.join(changed[:5])}): refusing to resume; choose "
                             "another --out or remove the folder to start again")
    known = set(ids)
    foreign = [r for r in rows if r.get("task") not in known]
    if foreign and not record.is_file():
        raise ValueError(f"sweep out folder {str(out)!r}: rows.jsonl holds {len(foreign)} rows "
                         "that no task of this sweep has (written by another sweep, or by an "
                         "older granpack): choose another --out or remove the folder")
    with atomic_path(record) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        json.dump(spec, fh, indent=1)
    return {r["task"]: r for r in rows if r.get("task") in known and not r.get("error")}


def _run(sweep: Sweep, client, out, workers, progress, chunk):
    from ._extras import need
    from ._progress import bar as progress_bar

    pd = need("pandas")
    need("pyarrow")
    Client, LocalCluster, as_completed = (getattr(need("dask.distributed"), k) for k in
                                          ("Client", "LocalCluster", "as_completed"))

    ids = [task_id(sweep.base, t) for t in sweep.tasks]
    done = _resume(sweep, out, ids) if out is not None else {}
    todo = [t for t, i in zip(sweep.tasks, ids) if i not in done]
    own = client is None
    cluster = None
    if own and todo:
        from . import _dask

        n = workers or os.cpu_count() or 1
        processes = not _dask.unguarded_script_call()
        if not processes:
            print("granpack.sweep: sweep.run is called outside `if __name__ == \"__main__\":`, so "
                  "its workers run as threads (guard the call for worker processes)", file=sys.stderr)
        with _dask.sigint_ignored_in_children():
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                   dashboard_address=":0")
        client = Client(cluster)
    rows = dict(done)
    sink = open(out / "rows.jsonl", "a", encoding="utf-8") if out is not None else None
    futures = []
    try:
        if todo:
            n_workers = max(1, len(client.scheduler_info().get("workers", {})))
            size = chunk or max(1, min(50, len(todo) // (20 * n_workers)))
            # the base scene is a small dict: it travels with each chunk (keys unique per run)
            futures = [client.submit(run_chunk, sweep.base, todo[k:k + size], pure=False)
                       for k in range(0, len(todo), size)]
            bar = progress_bar(total=len(sweep.tasks), initial=len(done), desc=f"sweep {sweep.name}",
                               unit="task", disable=not progress)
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
        from . import _dask

        _dask.quiet_logs()
        if own:  # our own workers: their logs of the cancelled tasks would follow the one line
            with contextlib.suppress(Exception):
                client.run(_dask.quiet_logs)
        client.cancel([f for f in futures if not f.done()])
        raise
    finally:
        if sink is not None:
            sink.close()
        if out is not None:
            _write_tables(sweep, list(rows.values()), out)
        if own and client is not None:
            from . import _dask

            with _dask.quiet_shutdown():
                client.close()
                if cluster is not None:
                    cluster.close()
    order = {i: k for k, i in enumerate(ids)}
    frame = pd.DataFrame(sorted(rows.values(), key=lambda r: order.get(r["task"], 1 << 60)))
    return frame.drop(columns=[c for c in ("traceback",) if c in frame.columns])


def summarize(df, axes) -> "object":
    """Group over seeds: mean, sd, 95 % interval and count of every result column.

    Parameters
    ----------
    df : pandas.DataFrame
        Of ``run``.
    axes : list of str
        The columns to group by.

    Returns
    -------
    pandas.DataFrame
        One row per group: the axes, ``count``, and ``<column>_mean``, ``_sd``, ``_ci_lo``,
        ``_ci_hi`` (exact Student-t quantiles) for every numeric result column.
    """
    import pandas as pd

    from ._stats import t_quantile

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
    order = {task_id(sweep.base, t): k for k, t in enumerate(sweep.tasks)}
    df = pd.DataFrame(sorted(rows, key=lambda r: order.get(r["task"], 1 << 60)))
    df = df.drop(columns=[c for c in ("traceback",) if c in df.columns])
    with atomic_path(out / "results.csv") as tmp:
        df.to_csv(tmp, index=False)
    with atomic_path(out / "results.parquet") as tmp:
        df.to_parquet(tmp, index=False)
    summary = summarize(df, list(sweep.axes))
    with atomic_path(out / "summary.csv") as tmp:
        summary.to_csv(tmp, index=False)
    try:
        from ._extras import need

        need("matplotlib")
    except ImportError as e:  # the tables are the result; figures are a bonus
        print(f"granpack.sweep: note: no figures: {e}", file=sys.stderr)
        return
    _figures(df, sweep, out)


def _unit(axis: str) -> str:
    from .scene import _RANGES

    spec = _RANGES.get(axis)
    return f" ({spec[2]})" if spec else ""


def _figures(df, sweep: Sweep, out: Path) -> None:
    """e against each varied parameter: one curve per combination of the other varied
    parameters (a point never pools them), 95 % intervals over seeds."""
    from matplotlib.figure import Figure

    from . import plot

    ok = df[df["error"] == ""]
    if ok.empty or "e" not in ok:
        return
    varied = [a for a, v in sweep.axes.items() if len(v) > 1]  # a one-value axis is a constant
    for axis in varied:
        others = [a for a in varied if a != axis]
        s = summarize(ok, [axis] + others)
        fig = Figure(figsize=(7.5 if others else 5.5, 3.6), layout="constrained")
        ax = fig.add_subplot()
        # a (2, N) array, not a list of arrays (which newer Matplotlib probes element by element)
        values = list(dict.fromkeys(s[axis]))
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        groups = s.groupby(others, sort=False) if others else [((), s)]
        for k, (key, g) in enumerate(groups):
            key = key if isinstance(key, tuple) else (key,)
            x = g[axis].astype(float).to_numpy() if numeric else np.array([values.index(v) for v in g[axis]])
            y, lo, hi = g["e_mean"].to_numpy(), g["e_ci_lo"].to_numpy(), g["e_ci_hi"].to_numpy()
            label = ", ".join(f"{a} = {v}" for a, v in zip(others, key)) or None
            ax.errorbar(x, y, yerr=np.array([np.nan_to_num(y - lo), np.nan_to_num(hi - y)]), marker="os^vDP"[k % 6],
                        capsize=3, label=label, color=plot.PALETTE[k % len(plot.PALETTE)])
        if not numeric:
            ax.set_xticks(np.arange(len(values)), [str(v) for v in values], rotation=20, fontsize=7)
        ax.set_xlabel(f"{axis}{_unit(axis)}")
        ax.set_ylabel("void ratio e (mean, 95 % interval)")
        if others:
            ax.legend(fontsize=7, title="other parameters", title_fontsize=7, loc="upper left",
                      bbox_to_anchor=(1.01, 1.0), frameon=False)
        n_seeds = len(sweep.seeds)
        ax.set_title(f"{sweep.name}: e against {axis} ({n_seeds} seeds per point)", fontsize=10)
        plot.save(fig, out / f"e_vs_{axis.replace('.', '_')}.png", dpi=110)
