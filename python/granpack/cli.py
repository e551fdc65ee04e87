"""The ``granpack`` command line.

    granpack run [SCENE.toml] [--out DIR]

runs a scene (default: the paper's Fig. 9(a)) and writes packing.csv, packing.npz,
summary.json and packing.png into DIR (default ./granpack-out). Every file is written to a
temporary name and renamed, so an interrupted run leaves no half-written file.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import __version__, scene as scenes
from .packing import atomic_path, pack


def run(scene: scenes.Scene, out: Path, *, quiet: bool = False) -> dict:
    """Build the scene's packing and write its files into ``out``; returns the summary."""
    out = Path(out)
    n = scene.pack["n"]
    show = not quiet and sys.stderr.isatty() and isinstance(n, int) and n >= 200_000
    progress = (lambda k: print(f"\rplaced {k:,}/{n:,} disks", end="", file=sys.stderr)) if show else None
    t0 = time.perf_counter()
    packing = pack(**scene.pack, progress=progress)
    elapsed = time.perf_counter() - t0
    if show:
        print(file=sys.stderr)
    summary = {"scene": scene.name, "title": scene.title, "source": scene.source,
               **packing.summary(), "run_time_s": elapsed, "granpack": __version__}
    out.mkdir(parents=True, exist_ok=True)
    packing.save(out / "packing.csv")
    packing.save(out / "packing.npz")
    with atomic_path(out / "summary.json") as tmp, open(tmp, "w") as fh:
        json.dump(summary, fh, indent=2)
    from . import plot  # matplotlib only now, when drawing

    plot.save(plot.packing_figure(packing, title=scene.title), out / "packing.png")
    if not quiet:
        counts = ", ".join(f"{k} {v}" for k, v in summary["stop_counts"].items())
        print(f"{scene.name}: {packing.n} disks in {elapsed * 1e3:.1f} ms, height "
              f"{packing.height:.4g} ({counts}) -> {out}/")
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="granpack", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"granpack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="build a scene's packing and write its files")
    p_run.add_argument("scene", nargs="?", help="scene TOML file (default: Fig. 9(a) of the paper)")
    p_run.add_argument("--out", default="granpack-out", help="output folder (default: %(default)s)")
    p_run.add_argument("--quiet", action="store_true", help="print nothing on success")
    args = parser.parse_args(argv)
    try:
        sc = scenes.load(args.scene) if args.scene else scenes.default()
        run(sc, Path(args.out), quiet=args.quiet)
    except ValueError as e:
        print(f"granpack: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ngranpack: interrupted; no partial files were left", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
