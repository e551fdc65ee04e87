"""Settling (SPEC section 7.2): turn a deposited packing into one that stands.

Each round: ``stability.check``; release the unstable disks and, transitively, every disk whose
recorded supports include a released disk; re-place the released disks lowest centre first,
each falling from where it is by the rule of SPEC section 3 with every other disk fixed (in the
C++ engine). Our choices where the SPEC is silent:

- A disk the check found unstable is re-placed with a frictionless one-contact test (theta = 0,
  C = 0): the check has just shown that it cannot hold where it is under the load it carries, and
  the scene's own one-contact rule would put it back exactly there. A disk released only because
  it rests on one uses the scene's rule. With rotation "free" every released disk uses theta = 0
  (a round disk rolls off a single contact unless exactly on top).
- "Rests on" follows the recorded supports, so every disk that stays keeps its supports.
- Ties during a re-fall rank disks by the order the engine holds them (fixed disks by index,
  then the re-placed ones in placement order), not by their index in the packing.
- A disk found unstable again at the same place (its re-fall brought it back: a cradle, the
  floor) also releases its supports, one level deeper each time it is found stuck, with the
  frictionless test: the failure lies below it.
- Settling stops when the packing is stable, after ``max_rounds`` rounds, or when a disk stays
  stuck through more than _MAX_DEPTH levels (``stop_reason`` "stable", "max_rounds",
  "stalled"; e.g. a row pushed apart on a frictionless floor).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import _core, _validate, stability
from .packing import Packing

_MAX_DEPTH = 6  # support levels a stuck disk may release below it before settling gives up


@dataclass(frozen=True, repr=False)
class SettleRecord:
    """One row per round (round 0 is the packing as given): disks released in that round,
    ``unbalanced`` and ``stable`` of the packing after it, and the run time so far (s).
    ``final`` is the check of the returned packing."""

    round: np.ndarray
    released: np.ndarray
    unbalanced: np.ndarray
    stable: np.ndarray
    time: np.ndarray
    converged: bool
    stop_reason: str
    rotation: str
    final: stability.StabilityResult = field(compare=False)

    @property
    def rounds(self) -> int:
        return int(self.round.size - 1)

    def summary(self) -> dict:
        return {"rotation": self.rotation, "rounds": self.rounds, "converged": self.converged,
                "stop_reason": self.stop_reason,
                "released": self.released[1:].tolist(), "released_total": int(self.released.sum()),
                "unbalanced_before": float(self.unbalanced[0]),
                "unbalanced_after": float(self.unbalanced[-1]),
                "unbalanced": self.unbalanced.tolist(), "time_s": self.time.tolist()}

    def __repr__(self) -> str:
        return (f"SettleRecord(rounds={self.rounds}, converged={self.converged}, "
                f"stop_reason={self.stop_reason!r}, released={int(self.released.sum())}, "
                f"unbalanced {self.unbalanced[0]:.3g} -> {self.unbalanced[-1]:.3g}, "
                f"time={self.time[-1]:.3g} s)")


def resting_on(packing: Packing, seeds: np.ndarray) -> np.ndarray:
    """The seeds and every disk whose recorded supports include one of them, transitively."""
    n = packing.n
    sup = packing.supports
    child = np.repeat(np.arange(n), 2)
    parent = sup.ravel()
    keep = parent >= 0
    child, parent = child[keep], parent[keep]
    order = np.argsort(parent, kind="stable")
    child, parent = child[order], parent[order]
    start = np.searchsorted(parent, np.arange(n + 1))
    released = np.zeros(n, bool)
    frontier = np.unique(np.asarray(seeds, dtype=np.int64))
    released[frontier] = True
    while frontier.size:
        lo, counts = start[frontier], start[frontier + 1] - start[frontier]
        idx = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts - lo, counts)
        nxt = np.unique(child[idx])
        nxt = nxt[~released[nxt]]
        released[nxt] = True
        frontier = nxt
    return np.flatnonzero(released)


def settle(packing: Packing, *, rotation: str = "locked", max_rounds: int = 100, progress=None,
           time_limit: float = 3600.0):
    """Settle a packing (SPEC 7.2); returns ``(Packing, SettleRecord)``.

    The disks keep their indices; stop reasons and supports describe the final positions. The
    final packing is checked by ``stability.check`` (``record.final``), and ``record.converged``
    says whether it is stable. ``progress(round, record_row)`` is called after each round with a
    dict (round, released, unbalanced, stable, time). Ctrl-C interrupts (KeyboardInterrupt).
    """
    if rotation not in stability.ROTATIONS:
        raise ValueError(f"rotation must be one of {stability.ROTATIONS}, got {rotation!r}")
    max_rounds = _validate.integer("max_rounds", max_rounds, lo=1)
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a Packing, got {type(packing).__name__}")
    if packing.n == 0:
        raise ValueError("packing has no disks: there is nothing to settle")
    t0 = time.perf_counter()
    res = stability.check(packing, rotation=rotation, time_limit=time_limit)
    rows = [(0, 0, res.unbalanced, res.stable, time.perf_counter() - t0)]
    current, reason = packing, "stable"
    before = np.full_like(packing.centers, np.nan)
    depth = np.zeros(packing.n, np.int64)
    for k in range(1, max_rounds + 1):
        if res.stable:
            break
        # A disk found unstable again without having moved releases its supports too, one
        # level deeper each time: the failure lies below it.
        same = res.unstable[np.all(current.centers[res.unstable] == before[res.unstable], axis=1)]
        depth[same] += 1
        depth[np.setdiff1d(res.unstable, same)] = 0
        seeds, frontier = res.unstable, res.unstable
        for level in range(1, int(depth[res.unstable].max(initial=0)) + 1):
            frontier = frontier[depth[frontier] >= level] if level == 1 else frontier
            frontier = np.unique(current.supports[frontier].ravel())
            frontier = frontier[frontier >= 0]
            seeds = np.union1d(seeds, frontier)
        if depth[res.unstable].max(initial=0) > _MAX_DEPTH:
            reason = "stalled"
            break
        released = resting_on(current, seeds)
        # Lowest centre first, ties by index.
        order = released[np.lexsort((released, current.centers[released, 1]))]
        frictionless = np.ones(order.size, np.uint8) if rotation == "free" else \
            np.isin(order, seeds).astype(np.uint8)
        before = current.centers
        centers, stop, supports = _core.refall(
            current.centers, current.radii, current.stop_code, current.supports, current.width,
            current.theta, current.cohesion, current.gs, current.walls, order, frictionless)
        current = Packing(centers, current.radii, stop, supports, current.params, current.draws)
        res = stability.check(current, rotation=rotation, time_limit=time_limit, warm=res,
                              feasibility_first=False)  # measured faster (bench_stability)
        rows.append((k, order.size, res.unbalanced, res.stable, time.perf_counter() - t0))
        if progress is not None:
            progress(k, dict(zip(("round", "released", "unbalanced", "stable", "time"), rows[-1])))
    else:
        reason = "stable" if res.stable else "max_rounds"
    cols = list(zip(*rows))
    record = SettleRecord(round=np.array(cols[0]), released=np.array(cols[1]),
                          unbalanced=np.array(cols[2]), stable=np.array(cols[3]),
                          time=np.array(cols[4]), converged=bool(res.stable), stop_reason=reason,
                          rotation=rotation, final=res)
    return current, record
