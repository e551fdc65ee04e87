"""Descent steps started cold or from the previous step's basis (``_descent.WARM``): the scenes
of bench/settle_descent.py with both rotations, plus the README's settle of
pack(300, "G", r_max=0.04, theta=0.4, seed=0), each settled once per mode in the same run; time,
descent steps, and whether the result is stable. Writes bench/results/descent-warm.md.

    python bench/descent_warm.py
"""
import datetime
import os
import platform
import sys
import time
from pathlib import Path

import granpack
from granpack import _descent, stability

sys.path.insert(0, str(Path(__file__).parent))
from settle_descent import SCENES  # noqa: E402

SCENES = SCENES + [("G, r_max 0.04, theta 0.4 (README)",
                    dict(n=300, gradation="G", r_max=0.04, theta=0.4, seed=0))]


def main():
    lines = [f"Measured {datetime.date.today()} on {platform.machine()}, {os.cpu_count()} cores, "
             f"Python {platform.python_version()}; `python bench/descent_warm.py`; load average "
             f"at the start {' '.join(f'{v:.1f}' for v in os.getloadavg())}. One settle per mode "
             "and scene, cold first. Ratio = warm time / cold time (only rows with descent steps "
             "measure the change; the others show the noise).", "",
             "| scene | rotation | cold | steps | warm | steps | ratio | both stable |",
             "|---|---|---:|---:|---:|---:|---:|---|"]
    for label, kw in SCENES:
        kw = dict(kw)
        p = granpack.pack(kw.pop("n"), kw.pop("gradation"), **kw)
        for rot in ("locked", "free"):
            out = {}
            for warm in (False, True):
                _descent.WARM = warm
                t = time.perf_counter()
                s, rec = granpack.settle(p, rotation=rot, time_limit=600)
                out[warm] = (time.perf_counter() - t, rec.summary()["steps_total"],
                             rec.converged and stability.check(s, rotation=rot).stable)
            (tc, sc, ok_c), (tw, sw, ok_w) = out[False], out[True]
            lines.append(f"| {label} | {rot} | {tc:.2f} s | {sc} | {tw:.2f} s | {sw} | "
                         f"{tw / tc:.2f} | {ok_c and ok_w} |")
            print(lines[-1], flush=True)
    _descent.WARM = True
    path = Path(__file__).parent / "results" / "descent-warm.md"
    path.write_text("# Descent steps, cold or warm-started\n\n" + "\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
