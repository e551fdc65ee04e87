"""The ``granpack`` command line (also ``python -m granpack``).

    granpack run [SCENE.toml] [--set section.key=VALUE ...] [--out DIR]
    granpack sweep SWEEP.toml [--out DIR] [--workers N] [--scheduler ADDRESS]
    granpack reproduce [--seeds K] [--out DIR]
    granpack export PACKING.npz --to lammps|vtk|xyz|yade OUT
    granpack export PACKING.npz --to lammps-input relax.in --G 1e6 --nu 0.3   # + relax.data
    granpack scene --example

`run` runs a scene (default: the paper's Fig. 9(a)) and writes what its stages ask for into DIR
(default ./granpack-out): packing.csv, packing.npz, summary.json, manifest.json and figures,
and measure.json, members.csv, frame.json, packing.data/.vtu/.xyz/.txt when the scene
measures, analyses or exports. `--set` overrides a scene key (checked like the file).
`sweep` runs the Cartesian product of a sweep file's axes on Dask and writes
results.csv/.parquet and summary.csv (granpack.sweep). `reproduce` reruns the paper's
experiments and writes DIR/report.md (default ./granpack-reproduce). `export` converts a saved
packing for LAMMPS, ParaView, OVITO or YADE/LIGGGHTS/MercuryDPM (granpack.export). `scene
--example` prints a scene with every key, commented. Every file is written to a temporary name
and renamed, so an interrupted run leaves no half-written file.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from . import __version__



def _types_option(t: str):
    """--types: size, stop, a number of size classes, or comma-separated diameter edges."""
    if t.isdigit():
        return int(t)
    if "," not in t:
        return t  # a name; export checks it
    try:
        return [float(v) for v in t.split(",")]
    except ValueError:
        raise ValueError(f"--types: diameter edges must be comma-separated numbers, got {t!r}") from None

def check_out(path, what: str = "--out", is_file: bool = False) -> Path:
    """An output folder (or, with ``is_file``, an output file) that can be written: a ValueError
    in one line otherwise, before any work starts."""
    path = Path(path)
    folder = path.parent if is_file else path
    if is_file and path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a folder; give a file name")
    if not is_file and path.exists() and not path.is_dir():
        raise ValueError(f"{what} {str(path)!r} is a file, not a folder")
    probe = folder
    while not probe.exists():  # the nearest existing ancestor must let us create the rest
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise ValueError(f"{what} {str(path)!r}: {str(probe)!r} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {str(path)!r}: {str(probe)!r} is not writable")
    return path


def _sweep(args) -> int:
    from . import sweep

    spec = sweep.load(args.sweep)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    client = None
    if args.scheduler:
        from ._extras import need

        Client = need("dask.distributed").Client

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


def _export(args) -> int:
    from . import export
    from .packing import Packing

    out = check_out(args.out, "OUT", is_file=True)
    p = Packing.load(args.packing)
    options = {}
    if args.types is not None and args.to in ("lammps", "xyz", "lammps-input"):
        options["types"] = _types_option(args.types)
    if args.to == "lammps-input":
        if args.G is None or args.nu is None:
            raise ValueError("--to lammps-input needs the contact model's --G and --nu")
        export.lammps_input(p, out, G=args.G, nu=args.nu, **options)
        if not args.quiet:
            print(f"wrote {out} and {out.with_suffix('.data')} ({p.n} disks): run `lmp -in "
                  f"{out.name}` in {out.parent}")
        return 0
    export.write(p, out, args.to, **options)
    if not args.quiet:
        print(f"wrote {out} ({args.to}, {p.n} disks)")
    return 0


def _command(sub, name: str, summary: str) -> argparse.ArgumentParser:
    """A subcommand whose own --help says what it does, as the top-level list does."""
    return sub.add_parser(name, help=summary, description=summary[0].upper() + summary[1:] + ".")


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="granpack", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Random packings of disks by sequential deposition (Hakuno & Hirao, 1973).",
        epilog=__doc__.split("\n\n", 1)[1])
    p.add_argument("--version", action="version", version=f"granpack {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    p_run = _command(sub, "run", "build a scene's packing and write its files")
    p_run.add_argument("scene", nargs="?", help="scene TOML file (default: Fig. 9(a) of the paper)")
    p_run.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                       help="override a scene key, e.g. --set pack.theta=0.3 (repeatable)")
    p_run.add_argument("--out", default="granpack-out", help="output folder (default: %(default)s)")
    p_run.add_argument("--quiet", action="store_true", help="print nothing on success")
    p_sw = _command(sub, "sweep", "run a parameter sweep on Dask")
    p_sw.add_argument("sweep", help="sweep TOML file")
    p_sw.add_argument("--out", default="granpack-sweep", help="output folder (default: %(default)s)")
    p_sw.add_argument("--workers", type=int, default=None, help="local worker processes (default: the cores)")
    p_sw.add_argument("--scheduler", default=None, help="address of a running Dask scheduler")
    p_rep = _command(sub, "reproduce", "rerun the paper's experiments and write a report")
    p_rep.add_argument("--seeds", type=int, default=50, help="seeds per Table 1 entry (default: %(default)s)")
    p_rep.add_argument("--out", default="granpack-reproduce", help="output folder (default: %(default)s)")
    p_rep.add_argument("--quiet", action="store_true", help="print nothing on success")
    p_ex = _command(sub, "export", "convert a saved packing for LAMMPS, ParaView, OVITO, YADE")
    p_ex.add_argument("packing", help="a packing saved by granpack (.npz or .csv)")
    p_ex.add_argument("--to", required=True, choices=["lammps", "vtk", "xyz", "yade", "lammps-input"],
                      help="lammps: data file (atom_style sphere); vtk: .vtu for ParaView; "
                           "xyz: extended XYZ for OVITO; yade: 'x y z r' text (YADE, LIGGGHTS, "
                           "MercuryDPM); lammps-input: an input script that relaxes the packing "
                           "to rest, and its data file beside it (needs --G and --nu)")
    p_ex.add_argument("--types", default=None,
                      help="LAMMPS/XYZ atom types: auto (default: one per diameter up to 10, else "
                           "10 size classes), size, stop, a number of size classes, or "
                           "comma-separated diameter edges")
    p_ex.add_argument("--G", type=float, default=None, help="lammps-input: shear modulus")
    p_ex.add_argument("--nu", type=float, default=None, help="lammps-input: Poisson's ratio")
    p_ex.add_argument("out", metavar="OUT", help="the file to write")
    p_ex.add_argument("--quiet", action="store_true", help="print nothing on success")
    p_sc = _command(sub, "scene", "print an example scene with every key, commented")
    p_sc.add_argument("--example", action="store_true", required=True,
                      help="print the example scene (save it and edit it)")
    return p


def _one_line_warnings() -> None:
    """Warnings on the command line as one line each, without the source line."""
    import warnings

    warnings.formatwarning = lambda message, category, *a, **k: \
        f"granpack: warning: {message} [{category.__name__}]\n"


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    _one_line_warnings()
    try:
        if args.command == "scene":
            from .scene import EXAMPLE

            print(EXAMPLE, end="")
            return 0
        if args.command == "export":
            return _export(args)
        check_out(args.out)
        if args.command == "sweep":
            return _sweep(args)
        if args.command == "reproduce":
            from .reproduce import reproduce

            path = reproduce(Path(args.out), seeds=args.seeds, quiet=args.quiet)
            if not args.quiet:
                print(f"wrote {path}")
            return 0
        from . import scene as scenes
        from .runner import run

        sc = scenes.load(args.scene, args.set) if args.scene else scenes.default(args.set)
        run(sc, Path(args.out), quiet=args.quiet)
    except (ValueError, ImportError) as e:
        print(f"granpack: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:  # a full disk, a read-only folder: the path and the system's reason
        print(f"granpack: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        from ._dask import quiet_logs

        quiet_logs()
        print("\ngranpack: interrupted; no partial files were left", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
