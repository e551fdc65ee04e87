"""The ``granpack`` command line.

    granpack run [SCENE.toml] [--out DIR]
    granpack sweep SWEEP.toml [--out DIR] [--workers N] [--scheduler ADDRESS]
    granpack reproduce [--seeds K] [--out DIR]

`run` runs a scene (default: the paper's Fig. 9(a)) and writes what its stages ask for into DIR
(default ./granpack-out): packing.csv, packing.npz, summary.json and figures, and measure.json,
members.csv, frame.json when the scene measures or analyses. `sweep` runs the Cartesian
product of a sweep file's axes on Dask and writes results.csv/.parquet and summary.csv
(granpack.sweep). `reproduce` reruns the paper's
experiments and writes DIR/report.md (default ./granpack-reproduce). Every file is written to a
temporary name and renamed, so an interrupted run leaves no half-written file.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__, scene as scenes
from .runner import run


def _sweep(args) -> int:
    from . import sweep

    spec = sweep.load(args.sweep)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    client = None
    if args.scheduler:
        from dask.distributed import Client

        try:
            client = Client(args.scheduler, timeout=30)
        except OSError as e:
            raise ValueError(f"--scheduler {args.scheduler!r}: cannot connect ({e})") from None
    try:
        df = sweep.run(spec, client, out=Path(args.out), workers=args.workers)
    finally:
        if client is not None:
            client.close()
    failed = int((df["error"] != "").sum())
    print(f"{spec.name}: {len(df)} tasks ({failed} failed) -> {args.out}/results.csv, summary.csv")
    return 0 if failed == 0 else 1


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="granpack", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Random packings of disks by sequential deposition (Hakuno & Hirao, 1973).",
        epilog=__doc__.split("\n\n", 1)[1])
    parser.add_argument("--version", action="version", version=f"granpack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="build a scene's packing and write its files")
    p_run.add_argument("scene", nargs="?", help="scene TOML file (default: Fig. 9(a) of the paper)")
    p_run.add_argument("--out", default="granpack-out", help="output folder (default: %(default)s)")
    p_run.add_argument("--quiet", action="store_true", help="print nothing on success")
    p_sw = sub.add_parser("sweep", help="run a parameter sweep on Dask")
    p_sw.add_argument("sweep", help="sweep TOML file")
    p_sw.add_argument("--out", default="granpack-sweep", help="output folder (default: %(default)s)")
    p_sw.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    p_sw.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    p_rep = sub.add_parser("reproduce", help="rerun the paper's experiments and write a report")
    p_rep.add_argument("--seeds", type=int, default=50, help="seeds per Table 1 entry (default: %(default)s)")
    p_rep.add_argument("--out", default="granpack-reproduce", help="output folder (default: %(default)s)")
    p_rep.add_argument("--quiet", action="store_true", help="print nothing on success")
    args = parser.parse_args(argv)
    try:
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "reproduce":
            from .reproduce import reproduce

            path = reproduce(Path(args.out), seeds=args.seeds, quiet=args.quiet)
            if not args.quiet:
                print(f"wrote {path}")
            return 0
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
