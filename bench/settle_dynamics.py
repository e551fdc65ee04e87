"""The contact-dynamics route to settling (issue 15, route c), stage by stage, on
pack(N, "S", theta, seed=1, r_max=0.5/sqrt(N)*1.6), rotation free:

1. Moreau-Jean steps with projected Gauss-Seidel (_core.run_dynamics, 50 or 200 sweeps per
   step, at most 1500 steps) from the deposit towards rest: time, steps, speed, imbalance;
2. is that rest stable? The LP of stability.check on the dynamics' own geometry, with contacts
   taken as pairs closer than 1e-4 of the radii (it overlaps up to ~4e-4, so the exact check
   refuses it);
3. exact geometry, two routes: (a) place every disk exactly on its two largest-force supports,
   lowest first (_core.place_on_supports); (b) close the gaps of every contact with a force by
   minimum-norm Gauss-Newton (_core.close_gaps), adding pairs that come to overlap; then the
   exact LP on the result, and the forces of step 1 projected onto it (_core.project_forces)
   and verified (granpack.certificate.verify); e of the exact packing (measure.void_ratio).

    python bench/settle_dynamics.py [N ...]      # default 1000; writes
                                                 # bench/results/settle-dynamics.md
"""
from __future__ import annotations

import platform
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

import granpack
from granpack import _core, certificate, measure, stability
from granpack.contacts import Contacts


def run(n: int, sweeps: int, theta: float = 0.4, steps: int = 1500) -> dict:
    p = granpack.pack(n, "S", theta=theta, seed=1, r_max=0.5 / np.sqrt(n) * 1.6)
    W, r = p.width, p.radii
    e, z = np.zeros(0, np.int64), np.zeros(0)
    t0 = time.perf_counter()
    c, v, ci, cj, pn, pt, rep = _core.run_dynamics(
        p.centers, np.zeros((n, 3)), r, e, e, z, z, W, theta, 0.0, p.gs, True, True, 0.0, sweeps,
        1e-6, 0.25, steps, 1e-4)
    out = {"n": n, "sweeps": sweeps, "theta": theta, "dynamics_s": time.perf_counter() - t0, "steps": rep["steps"],
           "vmax": rep["vmax"], "imbalance": rep["imbalance"]}
    dt = 0.2 * np.sqrt(r.mean())
    N = pn / dt
    forces = {}
    for a, b, x, y in zip(ci.tolist(), cj.tolist(), N.tolist(), (pt / dt).tolist()):
        forces[a, b] = forces[b, a] = (x, y)

    def exact_lp(q):
        t = time.perf_counter()
        res = stability.check(q, rotation="free")
        return res, time.perf_counter() - t

    # 2. the dynamics' rest, contacts within 1e-4 of the radii, overlaps allowed
    i, j, nx, ny, gap = _core.find_contacts(c, r, W, True, 1e-4)
    q = granpack.Packing(c, r, p.stop_code, p.supports, p.params)
    refuse = stability._refuse_overlaps
    stability._refuse_overlaps = lambda *a: None
    try:
        res = stability.check(q, rotation="free", contacts=Contacts(i, j, np.column_stack([nx, ny]), gap))
        out["rest_lp_unbalanced"] = res.unbalanced
    except stability.StabilityError as err:  # stable by the LP; its certificate sees overlaps
        out["rest_lp_unbalanced"] = 0.0 if "overlap" in str(err) else float("nan")
    finally:
        stability._refuse_overlaps = refuse
    scale = np.where(j >= 0, r[i] + r[np.maximum(j, 0)], r[i])
    out["rest_overlap"] = float(max(0.0, -(gap / scale).min()))

    def finish(tag, cc, t_exact):
        qq = granpack.Packing(cc, r, p.stop_code, p.supports, p.params)
        move = np.hypot(*(cc - c).T) / r
        try:
            cs = qq.contacts()
        except ValueError as err:  # a diverged run can put two disks at one point
            out[tag] = {"exact_s": t_exact, "move_median": float(np.median(move)),
                        "move_max": float(move.max()), "lp_unbalanced": str(err)[:60],
                        "lp_s": float("nan"), "projected_verified": False,
                        "projected_equilibrium": float("nan"), "e": float("nan")}
            return
        N0 = np.array([forces.get((a, b), (0.0, 0.0))[0] for a, b in zip(cs.i.tolist(), cs.j.tolist())])
        T0 = np.array([forces.get((a, b), (0.0, 0.0))[1] for a, b in zip(cs.i.tolist(), cs.j.tolist())])
        w = p.gs * np.pi * r**2
        f = np.zeros((n, 3))
        f[:, 1] = -w
        Np, Tp, _, _ = _core.project_forces(r, w, f, True, np.tan(theta), 0.0, cs.i, cs.j,
                                            np.ascontiguousarray(cs.normal[:, 0]),
                                            np.ascontiguousarray(cs.normal[:, 1]), N0, T0, 30, 1e-12)
        ver = certificate.verify(qq, cs.i, cs.j, Np, Tp, rotation="free")
        try:
            res, t_lp = exact_lp(qq)
            unb = res.unbalanced
        except (ValueError, stability.StabilityError) as err:
            unb, t_lp = str(err)[:60], float("nan")
        out[tag] = {"exact_s": t_exact, "move_median": float(np.median(move)),
                    "move_max": float(move.max()), "lp_unbalanced": unb, "lp_s": t_lp,
                    "projected_verified": ver.ok, "projected_equilibrium": ver.equilibrium,
                    "e": measure.void_ratio(qq)["e"]}

    t = time.perf_counter()
    cc, _ = _core.place_on_supports(c, r, W, True, ci, cj, N, 0.05)
    finish("place", cc, time.perf_counter() - t)
    t = time.perf_counter()
    si, sj = ci[pn > 0], cj[pn > 0]
    for _ in range(6):
        cc, worst, _, _ = _core.close_gaps(c, r, W, si, sj, 10, 1e-10)
        i2, j2, _, _, g2 = _core.find_contacts(cc, r, W, True, 1e-9)
        over = g2 / np.where(j2 >= 0, r[i2] + r[np.maximum(j2, 0)], r[i2]) < -1e-9
        if not over.any():
            break
        si, sj = np.concatenate([si, i2[over]]), np.concatenate([sj, j2[over]])
    finish("close", cc, time.perf_counter() - t)
    return out


def main(argv):
    sizes = [int(a) for a in argv] or [1000]
    rows = [run(n, sweeps) for n in sizes for sweeps in (50, 200)]
    lines = [f"# The contact-dynamics route to settling, stage by stage",
             "", f"{platform.node()}, {platform.processor() or platform.machine()}, {date.today()}; "
             f"`python bench/settle_dynamics.py {' '.join(argv)}`", "",
             "| N | sweeps per step | dynamics s | steps | v max | imbalance | LP of the rest (1e-4 contacts) | "
             "its overlap | route | exact s | move median / max (r) | exact LP unbalanced | "
             "projected forces verified | e (default window) |", "|" + "---|" * 14]
    for o in rows:
        for tag in ("place", "close"):
            x = o[tag]
            unb = x["lp_unbalanced"] if isinstance(x["lp_unbalanced"], str) else f"{x['lp_unbalanced']:.3g}"
            lines.append(f"| {o['n']} | {o['sweeps']} | {o['dynamics_s']:.2f} | {o['steps']} | {o['vmax']:.1e} | "
                         f"{o['imbalance']:.1e} | {o['rest_lp_unbalanced']:.3g} | "
                         f"{o['rest_overlap']:.1e} | {tag} | {x['exact_s']:.3f} | "
                         f"{x['move_median']:.1e} / {x['move_max']:.1e} | {unb} | "
                         f"{x['projected_verified']} ({x['projected_equilibrium']:.1e}) | "
                         f"{x['e']:.3f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    out = Path(__file__).parent / "results" / "settle-dynamics.md"
    out.write_text(text)


if __name__ == "__main__":
    main(sys.argv[1:])
