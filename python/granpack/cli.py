"""The ``granpack`` command line.

    granpack run [SCENE.toml] [--out DIR]
    granpack reproduce [--seeds K] [--out DIR]

`run` runs a scene (default: the paper's Fig. 9(a)) and writes what its stages ask for into DIR
(default ./granpack-out): packing.csv, packing.npz, summary.json and figures, and measure.json,
members.csv, frame.json when the scene measures or analyses. `reproduce` reruns the paper's
experiments and writes DIR/report.md (default ./granpack-reproduce). Every file is written to a
temporary name and renamed, so an interrupted run leaves no half-written file.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__, scene as scenes
from .runner import run


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="granpack", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"granpack {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p_run = sub.add_parser("run", help="build a scene's packing and write its files")
    p_run.add_argument("scene", nargs="?", help="scene TOML file (default: Fig. 9(a) of the paper)")
    p_run.add_argument("--out", default="granpack-out", help="output folder (default: %(default)s)")
    p_run.add_argument("--quiet", action="store_true", help="print nothing on success")
    p_rep = sub.add_parser("reproduce", help="rerun the paper's experiments and write a report")
    p_rep.add_argument("--seeds", type=int, default=50, help="seeds per Table 1 entry (default: %(default)s)")
    p_rep.add_argument("--out", default="granpack-reproduce", help="output folder (default: %(default)s)")
    p_rep.add_argument("--quiet", action="store_true", help="print nothing on success")
    args = parser.parse_args(argv)
    try:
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
