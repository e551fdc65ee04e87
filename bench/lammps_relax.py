"""A DEM relaxation of granpack packings, run as a user would (issue 16, part 3): the script of
``export.lammps_input`` run unedited by the LAMMPS of the `lammps` wheel, the result read back
with ``io.read_lammps_dump`` and checked with ``stability.check(rotation="free", contact_tol=TOL)``.

Scene: 2000 equal disks, box 40 d, theta THETA (fidelity.py's scene 2), seed 0, from the raw
deposit and from granpack's free settle. Columns: steps and wall time of the LAMMPS run,
whether it came to rest, atoms lost, the largest overlap (of r), the check's verdict, e in the
bulk window x in [2 d, W - 2 d], y in [2 d, surface - 4 d] before and after, and how far the
disks moved (mean, in d).

    python bench/lammps_relax.py [G] [THETA ...]   # default G = 1e6, theta 0.4 0;
                                                    # writes bench/results/lammps-relax.md
"""
from __future__ import annotations

import os
import platform
import sys
import tempfile
import time
from datetime import date
from pathlib import Path

import numpy as np

import granpack
from granpack import export, io, measure, stability
from granpack.settle import settle

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from helpers import lammps_instance  # noqa: E402  (the wheel's libmpi, as the tests load it)

TOL = 0.02
N, DIAMETERS = 2000, 40


def relax(p, G, work):
    script = export.lammps_input(p, Path(work) / "relax.in", G=G, nu=0.3)
    here = os.getcwd()
    os.chdir(work)
    L = lammps_instance()
    try:
        t = time.perf_counter()
        L.command("log log.lammps")
        L.file("relax.in")
        wall = time.perf_counter() - t
        steps, atoms = int(L.get_thermo("step")), int(L.get_natoms())
    finally:
        L.close()
        os.chdir(here)
    rest = "granpack: at rest" in (Path(work) / "log.lammps").read_text()
    q = io.read_lammps_dump(Path(work) / script.with_suffix(".dump").name, theta=p.theta,
                            contact_tol=TOL)
    return q, steps, wall, rest, p.n - atoms


def overlap(q):
    c = q.contacts()
    r = q.radii
    s = np.where(c.j >= 0, r[c.i] + r[np.maximum(c.j, 0)], r[c.i])
    return float(np.max(-c.gap / s * np.where(c.j >= 0, 2.0, 1.0), initial=0.0))  # of r


def bulk(q, d):
    return measure.void_ratio(q, (2 * d, 1 - 2 * d, 2 * d, q.height - 4 * d))["e"]


def main(argv):
    G = float(argv[0]) if argv else 1e6
    thetas = [float(a) for a in argv[1:]] or [0.4, 0.0]
    d = 1.0 / DIAMETERS
    rows = []
    for theta in thetas:
        rng = np.random.default_rng(0)
        raw = granpack.deposit(np.full(N, d / 2), rng.uniform(d / 2, 1 - d / 2, N), width=1.0,
                               theta=theta)
        free, rec = settle(raw, rotation="free")
        for name, p in (("deposit", raw), (f"free settle ({rec.stop_reason})", free)):
            with tempfile.TemporaryDirectory() as work:
                q, steps, wall, rest, lost = relax(p, G, work)
            res = stability.check(q, rotation="free")
            moved = float(np.mean(np.hypot(*(q.centers - p.centers).T)) / d)
            rows.append((f"theta {theta}, {name}", f"{steps}", f"{wall:.0f}", "yes" if rest else "NO",
                         f"{lost}", f"{overlap(q):.2g}",
                         "stable" if res.stable else f"unstable ({res.unbalanced:.2g})",
                         f"{bulk(p, d):.3f} -> {bulk(q, d):.3f}", f"{moved:.2f}"))
            print(rows[-1], flush=True)
    lines = ["# LAMMPS relaxation of granpack packings (export.lammps_input, run unedited)", "",
             f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/lammps_relax.py {' '.join(argv)}`; {N} equal disks, box "
             f"{DIAMETERS} d, G = {G:g}, nu = 0.3, e = 0.5, Gs = 1; read with contact_tol = {TOL}", "",
             "| packing | LAMMPS steps | s | at rest | lost | largest overlap (of r) | "
             "check (free) | e bulk, before -> after | moved (mean, d) |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    out = Path(__file__).parent / "results" / "lammps-relax.md"
    out.write_text("\n".join(lines) + "\n")
    print(out.read_text())


if __name__ == "__main__":
    main(sys.argv[1:])
