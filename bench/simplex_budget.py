"""The slack LP's simplex with and without its budget (``stability._SIMPLEX_BUDGET``), in the
same run: past the budget the interior point decides instead. Writes
bench/results/simplex-budget.md.

    python bench/simplex_budget.py [--limit S]     # ~25 minutes with the default 300 s

1. Standalone checks (rotation free) of nearly stable heaps: 2000 equal disks (d = 1/40) from a
   2 d source on an open floor, theta 0.4, as granpack's own settling leaves them (rounds 2-4
   of a settle with every round checked by the interior point).
2. Settling that heap (rotation free) within S seconds.
3. The box scenes of bench/settle_descent.py (both rotations), where the simplex is fast: the
   budget should change nothing there.
"""
from __future__ import annotations

import datetime
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import granpack
from granpack import stability
from granpack.settle import settle

sys.path.insert(0, str(Path(__file__).parent))
from settle_descent import SCENES  # noqa: E402

OFF = (float("inf"), 0.0)


def heap(n=2000, seed=0):
    d = 1 / 40
    rng = np.random.default_rng(seed)
    return granpack.deposit(np.full(n, d / 2), rng.uniform(0.5 - d, 0.5 + d, n), width=1.0,
                            theta=0.4, walls=False)


def heap_states(p, k=3):
    """The packings checked in rounds 2.. of a settle whose every check is the interior point."""
    got, real, relax = [], stability.check, dict(stability._RELAX_ABOVE)

    def spy(q, *a, **kw):
        got.append(q)
        if len(got) > k + 1:
            raise KeyboardInterrupt
        return real(q, *a, **kw)

    stability.check, stability._RELAX_ABOVE["free"] = spy, 0
    try:
        settle(p, rotation="free", time_limit=120)
    except KeyboardInterrupt:
        pass
    finally:
        stability.check = real
        stability._RELAX_ABOVE.update(relax)
    return got[2:k + 2]


def timed(budget, fn):
    keep = stability._SIMPLEX_BUDGET
    stability._SIMPLEX_BUDGET = budget
    try:
        t = time.perf_counter()
        out = fn()
        return time.perf_counter() - t, out
    finally:
        stability._SIMPLEX_BUDGET = keep


def settled(p, rot, limit):
    try:
        q, rec = settle(p, rotation=rot, time_limit=limit)
        return rec, "stable" if rec.converged else rec.stop_reason
    except stability.StabilityError as e:
        return e.record, f"not stable in {limit:g} s"


def main(argv):
    limit = float(argv[argv.index("--limit") + 1]) if "--limit" in argv else 300.0
    on = stability._SIMPLEX_BUDGET
    lines = [f"{datetime.date.today()}, {platform.machine()}, {os.cpu_count()} cores (shared), "
             f"`python bench/simplex_budget.py{' --limit %g' % limit if '--limit' in argv else ''}`;"
             f" budget max({on[0]:g} s, {on[1]:g} s x disks)", ""]
    lines += ["## Standalone checks of nearly stable 2000-disk heaps (rotation free)", "",
              "| state | unbalanced | budget off: s | budget on: s | ratio on/off | same |",
              "|---|---:|---:|---:|---:|---|"]
    p = heap()
    for k, q in enumerate(heap_states(p), start=2):
        t_off, r_off = timed(OFF, lambda: stability.check(q, rotation="free"))
        t_on, r_on = timed(on, lambda: stability.check(q, rotation="free"))
        same = abs(r_on.unbalanced - r_off.unbalanced) <= 1e-9 and r_on.stable == r_off.stable
        lines.append(f"| round {k} | {r_off.unbalanced:.4g} | {t_off:.2f} | {t_on:.2f} | "
                     f"{t_on / t_off:.2f} | {same} |")
        print(lines[-1], flush=True)
    lines += ["", f"## Settling that heap (rotation free, at most {limit:g} s)", "",
              "| budget | checks | descent steps | unbalanced at the end | how it ended | s |",
              "|---|---:|---:|---:|---|---:|"]
    for name, budget in (("off", OFF), ("on", on)):
        t, (rec, end) = timed(budget, lambda: settled(p, "free", limit))
        lines.append(f"| {name} | {rec.rounds} | {int(rec.steps.sum())} | "
                     f"{rec.unbalanced[-1]:.3g} | {end} | {t:.1f} |")
        print(lines[-1], flush=True)
    lines += ["", "## The box scenes of bench/settle_descent.py (median of 3)", "",
              "| scene | rotation | off: s | on: s | ratio on/off | same end |",
              "|---|---|---:|---:|---:|---|"]
    for name, kw in SCENES:
        p = granpack.pack(**kw)
        for rot in ("free", "locked"):
            res = {}
            for label, budget in (("off", OFF), ("on", on)):
                runs = [timed(budget, lambda: settle(p, rotation=rot)) for _ in range(3)]
                res[label] = (statistics.median(t for t, _ in runs), runs[0][1][0])
            same = np.array_equal(res["off"][1].centers, res["on"][1].centers)
            lines.append(f"| {name} | {rot} | {res['off'][0]:.2f} | {res['on'][0]:.2f} | "
                         f"{res['on'][0] / res['off'][0]:.2f} | {same} |")
            print(lines[-1], flush=True)
    out = Path(__file__).parent / "results" / "simplex-budget.md"
    out.write_text("# The slack LP's simplex budget\n\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main(sys.argv[1:])
