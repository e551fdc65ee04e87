"""Which of settling's special moves still pay, now that the descent ends what the rounds
cannot? Each scene of bench/settle_descent.py (both rotations) is settled with every move, and
with one of them switched off: the floor slides, the pivots inside a pile, and the deeper
releases of a disk found stuck (``_MAX_DEPTH`` 0: the descent takes over at once). Writes
bench/results/settle-moves.md (appends a run to it with --append).

    python bench/settle_moves.py [--append]
"""
from __future__ import annotations

import platform
import sys
import time
import types
from datetime import datetime, timezone
from pathlib import Path

import granpack
from granpack import _core, measure
from granpack.oracle import stability as oracle

sys.path.insert(0, str(Path(__file__).parent))
from settle_descent import SCENES  # noqa: E402

S = sys.modules["granpack.settle"]
VARIANTS = ["every move", "no slides", "no pivots", "no deeper releases"]


def run(variant):
    shim = types.SimpleNamespace(**{k: getattr(_core, k) for k in dir(_core)
                                    if not k.startswith("__")})

    def refall(*a, slide=None, pivot=None, **k):
        return _core.refall(*a, slide=None if variant == "no slides" else slide,
                            pivot=None if variant == "no pivots" else pivot, **k)

    shim.refall = refall
    S._core, depth = shim, S._MAX_DEPTH
    if variant == "no deeper releases":
        S._MAX_DEPTH = 0
    rows = []
    try:
        for name, kw in SCENES:
            for rot in ("free", "locked"):
                t = time.perf_counter()
                try:
                    q, rec = granpack.settle(granpack.pack(**kw), rotation=rot, time_limit=120)
                    ok = oracle.check(q, rotation=rot)[0]
                    rows.append((name, rot, rec.stop_reason, rec.rounds, int(rec.steps.sum()),
                                 time.perf_counter() - t, measure.void_ratio(q)["e"], ok))
                except Exception as err:  # noqa: BLE001 (a variant may fail: that is the finding)
                    rows.append((name, rot, type(err).__name__, "-", "-",
                                 time.perf_counter() - t, float("nan"), False))
                print(variant, rows[-1], flush=True)
    finally:
        S._core, S._MAX_DEPTH = _core, depth
    return rows


def main(argv):
    stamp = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [f"## {stamp}, {platform.machine()}, 2 shared cores, `python bench/settle_moves.py`",
             "", "| scene | rotation | " + " | ".join(VARIANTS) + " |",
             "|---|---|" + "---|" * len(VARIANTS)]
    results = {v: run(v) for v in VARIANTS}
    totals = {v: sum(r[5] for r in rows) for v, rows in results.items()}
    for k, (name, rot, *_) in enumerate(results[VARIANTS[0]]):
        cells = []
        for v in VARIANTS:
            _, _, stop, rounds, steps, t, e, ok = results[v][k]
            cells.append(f"{stop}, {rounds} + {steps} steps, {t:.2f} s, e {e:.3f}"
                         + ("" if ok else ", oracle: not stable"))
        lines.append(f"| {name} | {rot} | " + " | ".join(cells) + " |")
    lines.append("| all scenes | | " + " | ".join(f"{totals[v]:.1f} s" for v in VARIANTS) + " |")
    out = Path(__file__).parent / "results" / "settle-moves.md"
    head = "# Settling's special moves, one switched off at a time\n\n"
    old = out.read_text() if "--append" in argv and out.exists() else head
    out.write_text(old + "\n".join(lines) + "\n\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1:])
