"""Settling (SPEC section 7.2): turn a deposited packing into one that stands.

Two phases. The rounds (below) move the disks by the rule of SPEC section 3 and settle most
frictional packings in a few checks, but on their own they can end short of a stable packing
("stalled", "cycle", or ``max_rounds``): every frictionless box did, and some frictional ones.
From where they end, the descent (``granpack._descent``) takes over: quasi-static steps, each a
linear program that lowers the potential energy by what the load can do against the contacts'
friction and cohesion, never overlapping, until ``stability.check`` proves the packing stable.
It ends on every box scene we tried (see the README's settling section for the figures); the
one case with no stable end short of a single layer, a frictionless cohesionless heap on an
open floor, ends after the rounds with ``stop_reason`` "no_stable_heap".

Each round: ``stability.check``; release the unstable disks and, transitively, every disk whose
recorded supports include a released disk; re-place the released disks, each falling from where
it is by the rule of SPEC section 3 with every other disk fixed (in the C++ engine). The rule of
section 3 never moves a disk along the floor, so a floor disk pushed sideways would come back
where it was; here it first slides. Nor does it lift a disk out of a cradle, so a disk inside a
pile pushed sideways would come back too; here it first pivots over its support on the side it
is pushed to. Our choices where the SPEC is silent:

- A disk the check found unstable is re-placed with a frictionless one-contact test (theta = 0,
  C = 0): the check has just shown that it cannot hold where it is under the load it carries, and
  the scene's own one-contact rule would put it back exactly there. A disk released only because
  it rests on one uses the scene's rule. With rotation "free" every released disk uses theta = 0
  (a round disk rolls off a single contact unless exactly on top).
- "Rests on" follows the recorded supports, so every disk that stays keeps its supports.
- Floor disks slide: a released disk on the floor moves along it before it falls, in the
  direction of its drive, the horizontal part of the load its contacts could not balance
  (``StabilityResult.imbalance``; with rotation "free" the virtual work of rolling, see
  ``slide_drive``; below 1e-9 of its weight: none). It goes until it touches a disk (one held
  where it is, or a released floor disk not re-placed yet) or a wall; one it already touches on
  that side holds it where it is. Without walls nothing ends the floor: it slides at most one
  diameter per round (the next check pushes it on if it must), so a heap's toes creep out
  instead of shooting off.
- Disks inside a pile pivot: a released disk off the floor that the check found unstable, with
  a horizontal drive (as for floor disks), and one disk support on that side or straight below
  it (held where it is) turns about that support's centre, in contact, to just past its top
  (``kPivotPast`` = 1e-3 rad) and falls from there, down the far side; a held disk in the way
  of the turn or a wall beyond its end blocks it (then it falls from where it is, as before).
  A pivot that leaves the disk higher than it was is undone (the round's re-fall is run again
  without it): the load of its own weight cannot raise it unless others go down, which a
  re-fall with every other disk fixed does not model (in a frictionless box such pivots
  loosened the packing and never settled it). Why pivot: a load that
  its two supports cannot balance points outside the cone of their normals, past the normal
  of the support on the drive side; the disk then loses its other contact and turns about
  that one, and (for a load of fixed direction) the load does positive work all the way to
  the top, since the tangent of the turn only comes nearer to the load's direction. The
  section 3 fall from where it sits would put it straight back into the cradle.
- Order: released floor disks first (nothing released lies below them): those that do not
  slide, then those sliding to -x left-most first, then those sliding to +x right-most first
  (a row pushed apart opens from its outer ends: each disk slides up to the one moved before
  it); then the others lowest centre first; ties by index. (Lowest centre first for all would
  order floor disks of different radii by size, not along the row.)
- Ties during a re-fall rank disks by the order the engine holds them (fixed disks by index,
  then the re-placed ones in placement order), not by their index in the packing.
- A disk found unstable again at the same place (its re-fall brought it back: a cradle, the
  floor) also releases its supports, one level deeper each time it is found stuck, with the
  frictionless test: the failure lies below it. The same unstable set at the same places as
  in an earlier round is a cycle (the rounds between would repeat forever): each of those
  disks goes one level deeper than it went then; exact centres are compared (a re-fall from
  the same state is deterministic). A disk that moved starts again from level 0 (a toe that
  creeps out every other round is not stuck). A floor support released so whose own drive is
  0 (the check may put the imbalance on the disk above, e.g. a wide cradle) is wedged away
  from the disk that released it. A floor disk so released or stuck, with a drive, also
  releases the row of floor disks it touches on that side, each driven the same way (the check
  may put the imbalance on the first of a row, not on the one free to move).
- A round that re-placed at most a fifth of a packing of more than 5000 disks is checked over
  the region around the re-placed disks, the forces elsewhere held from the check before
  (``granpack._regional``): a stable verdict there is proved on the whole packing by the
  certificate; an unstable one is not a proof, so rounds that end on one are checked globally
  before the descent or the end. A first check that proved the packing unstable by the disks'
  own LPs (``stability.check``'s ``exact``, status "local") knows only some of the unstable
  disks: every disk re-falls.
- The rounds stop when the packing is stable, after ``max_rounds`` rounds, or when a disk stays
  stuck through more than _MAX_DEPTH levels (a repeated state counts as stuck: the rounds
  between would repeat forever); the descent then runs, at most ``max_steps`` steps.
  On an open floor at theta 0 (C = 0) no stable state exists short of a monolayer (every disk
  resting on two others is pushed apart, and nothing ends the floor): there the descent does
  not run and settling ends "no_stable_heap".
- After the descent, stop codes and supports are read off the final check's forces
  (``_descent.rest_supports``): floor, cradled on the hardest-pushing disk below on each side,
  wall, or perched.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import _core, _descent, _regional, _validate, contacts, stability
from .packing import EXTERNAL, FLOOR, Packing

_MAX_DEPTH = 6  # support levels a stuck disk may release below it before settling gives up
_DRIVE_TOL = 1e-9  # a horizontal drive below this fraction of a disk's weight does not slide it
_RISE_TOL = 1e-9  # a pivot may not leave a disk higher than this fraction of its radius
# A frictionless, cohesionless packing with rotation locked keeps the exact rounds (vertex) up to
# this many disks: its rounds never end stable (the descent does), and the interior point's
# wider unstable sets churn it looser meanwhile (pack(400, "S", theta=0, seed=1) with HiGHS's
# IPX: potential energy 0.7888 after settling, 0.7531 with the vertex, 0.7798 as deposited).
_EXACT_FRICTIONLESS_UP_TO = 5000
# A round that re-placed at most this share of the disks of a packing of more than this many is
# checked over the region around them (granpack._regional), the global check deciding only
# where that cannot
_REGIONAL_ABOVE = 5000
_REGIONAL_SHARE = 0.2


@dataclass(frozen=True, repr=False)
class SettleRecord:
    """One row per check (row 0 is the packing as given): disks released (a round) or moved (a
    descent row) since the row before, ``unbalanced`` and ``stable`` of the packing then, the
    run time so far (s) and ``steps``, the descent steps taken since the row before (0 for a
    round; a descent row is a check every ``_descent.CHECK_EVERY`` steps or when a step gains
    nothing). ``final`` is the check of the returned packing. ``stop_reason``: "stable",
    "max_steps" (the descent's budget ran out), or "no_stable_heap" (theta = 0, C = 0 on an
    open floor: only a single layer stands, and the rounds' last state is returned).

    Attributes
    ----------
    round, released, unbalanced, stable, time, steps : ndarray
        One entry per row of the record, as above.
    exact : ndarray of bool
        False where that row's ``unbalanced`` is an upper bound: settling checks with
        ``check(exact=False)``, which on a packing proved unstable (rotation free: of more than
        5000 disks) may solve the slack LP without crossover (the verdict stays exact); a
        frictionless, cohesionless packing of at most 5000 disks with rotation locked is
        checked exactly.
    converged : bool
        Whether the returned packing is stable.
    stop_reason : str
    rotation : str
    final : stability.StabilityResult
        The check of the returned packing (with its certificate when stable).
    """

    round: np.ndarray
    released: np.ndarray
    unbalanced: np.ndarray
    stable: np.ndarray
    time: np.ndarray
    steps: np.ndarray
    exact: np.ndarray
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
                "unbalanced": self.unbalanced.tolist(), "time_s": self.time.tolist(),
                "steps": self.steps.tolist(), "steps_total": int(self.steps.sum()),
                "unbalanced_exact": self.exact.tolist()}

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


def slide_drive(packing: Packing, res: stability.StabilityResult, rotation: str) -> np.ndarray:
    """Per disk, the sign (-1, 0, +1) of the horizontal drive of its imbalance: where a disk on
    the floor would go. Locked: the net force Fx. Free: the virtual work of a rolling step.
    The moment row is the counter-clockwise moment over the radius (a contact's T, along
    t = (-n_y, n_x) at r n from the centre, gives r (n x T t) = +r T); rolling by dx on the
    floor turns the disk by -dx / r, so the net load does (Fx - M / r) dx of work."""
    imb = res.imbalance
    drive = imb[:, 0] - imb[:, 2] if rotation == "free" else imb[:, 0].copy()
    weight = packing.gs * np.pi * packing.radii**2
    return np.where(np.abs(drive) > _DRIVE_TOL * weight, np.sign(drive), 0).astype(np.int8)


def _pushed_rows(res: stability.StabilityResult, floor: np.ndarray, x: np.ndarray,
                 start: np.ndarray, direction: np.ndarray):
    """The floor disks that touch, in a row, one of ``start`` on the side it is driven to
    (``direction``): a push passes along a row of touching floor disks. Returns a direction
    per disk (0: not pushed; pushed from both sides: 0 too)."""
    pair = (res.j >= 0) & floor[res.i] & floor[np.maximum(res.j, 0)]
    nbr: dict = {}
    for u, v in zip(res.i[pair].tolist(), res.j[pair].tolist()):
        nbr.setdefault(u, []).append(v)
        nbr.setdefault(v, []).append(u)
    push = np.zeros(x.size, np.int8)
    seen = set()
    for s0 in start.tolist():
        s = int(direction[s0])
        stack = [s0]
        while stack:
            u = stack.pop()
            for v in nbr.get(u, ()):
                if s * (x[v] - x[u]) > 0 and (v, s) not in seen:
                    seen.add((v, s))
                    push[v] = s if push[v] in (0, s) and (v, -s) not in seen else 0
                    stack.append(v)
    return push


def _order(current: Packing, released: np.ndarray, floor: np.ndarray, direction: np.ndarray):
    """The released disks in the order they are re-placed, and each one's slide direction.
    Floor disks first: the non-sliding ones, then those sliding to -x left-most first, then
    those sliding to +x right-most first; then the rest lowest centre first; ties by index."""
    d, x, y = direction[released], current.centers[released, 0], current.centers[released, 1]
    group = np.where(floor[released], np.select([d == 0, d < 0], [0, 1], 2), 3)
    along = np.select([group == 1, group == 2, group == 3], [x, -x, y], 0.0)
    order = released[np.lexsort((released, along, group))]
    return order, np.where(floor[order], direction[order], 0).astype(np.int8)


def _stuck_depth(depth: np.ndarray, unstable: np.ndarray, centers: np.ndarray,
                 before: np.ndarray, seen: dict, cycled: np.ndarray) -> None:
    """Updates in place how many support levels each disk releases below it (``depth``).
    A disk found unstable again without having moved goes one level deeper each time: the
    failure lies below it. A disk that moved starts again from 0 (unstable or not: a toe that
    creeps out every other round is not stuck). The same unstable set at the same places as in
    an earlier round (``seen``) is a cycle, the rounds between would repeat forever: each of
    them goes one level deeper than it went then (and is marked in ``cycled``)."""
    depth[~np.all(centers == before, axis=1)] = 0
    same = np.all(centers[unstable] == before[unstable], axis=1)
    depth[unstable] = np.where(same, depth[unstable] + 1, 0)
    key = (unstable.tobytes(), centers[unstable].tobytes())
    if key in seen and not same.all():  # (all unmoved: plainly stuck)
        depth[unstable] = np.maximum(depth[unstable], seen[key] + 1)
        cycled[unstable] = True
    seen[key] = depth[unstable].copy()


def _rigid(packing: Packing) -> Packing:
    """The packing with the engine's contact tolerance: a disk re-placed by the rule of SPEC 3
    touches exactly, so a packing read with a larger ``contact_tol`` (soft DEM overlaps) is
    refused if it overlaps beyond the engine's, and settles with the engine's otherwise."""
    if packing.contact_tol == contacts.REL_TOL:
        return packing
    contacts.refuse_overlaps(packing, packing.contacts(), contacts.REL_TOL,
                             "settle needs disks that do not overlap; packing")
    params = {k: v for k, v in packing.params.items() if k != "contact_tol"}
    return Packing._from_engine(packing.centers, packing.radii, packing.stop_code,
                                packing.supports, params)


def settle(packing: Packing, *, rotation: str = "free", max_rounds: int = 100,
           max_steps: int = 10000, progress=None, time_limit: float = 3600.0):
    """Settle a packing (SPEC 7.2): rounds of check, release and re-fall, then the descent.

    The disks keep their indices; stop reasons and supports describe the final positions. The
    final packing is checked by ``stability.check`` (``record.final``, with its certificate when
    stable), and ``record.converged`` says whether it is stable.

    Parameters
    ----------
    packing : Packing
    rotation : {"free", "locked"}, default "free"
        "free": round disks roll, the physical case of SPEC 7.2; "locked": the paper's blocks,
        which slide but never turn.
    max_rounds : int, default 100
        Rounds of the SPEC 3 rule before the descent takes over.
    max_steps : int, default 10000
        The descent's steps at most.
    progress : callable, optional
        ``progress(row, record_row)`` is called after each row of the record with a dict
        (round, released, unbalanced, stable, time, steps).
    time_limit : float, default 3600.0
        Seconds.

    Returns
    -------
    packing : Packing
        The settled packing.
    record : SettleRecord

    Raises
    ------
    StabilityError
        The packing is not stable within ``time_limit`` seconds; the error's ``packing`` and
        ``record`` are what settling had reached (as last checked; ``record`` is None when
        not even the first check finished).
    ValueError
        Bad parameters (checked before any work); disks that overlap by more than the
        engine's 1e-9 of the radii (a packing read with a larger ``contact_tol``; one that
        overlaps less settles with the engine's tolerance); theta so near pi/2 that
        ``stability.check`` refuses it (tan theta above 1e6).
    KeyboardInterrupt
        Ctrl-C interrupts.

    Examples
    --------
    >>> import granpack
    >>> p = granpack.pack(150, "S", r_max=0.04, theta=0.4, seed=2)
    >>> settled, record = granpack.settle(p)
    >>> record.converged, settled.n
    (True, 150)
    """
    if not isinstance(rotation, str) or rotation not in stability.ROTATIONS:
        raise ValueError(f"rotation must be one of {stability.ROTATIONS}, got {rotation!r}")
    max_rounds = _validate.integer("max_rounds", max_rounds, lo=1)
    max_steps = _validate.integer("max_steps", max_steps, lo=1)
    time_limit = _validate.real("time_limit", time_limit, lo=0, lo_open=True)
    if progress is not None and not callable(progress):
        raise ValueError(f"progress must be callable or None, got {type(progress).__name__}")
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a Packing, got {type(packing).__name__}")
    if packing.n == 0:
        raise ValueError("packing has no disks: there is nothing to settle")
    packing = _rigid(packing)
    bound = not (rotation == "locked" and packing.theta == 0 and packing.cohesion == 0
                 and packing.n <= _EXACT_FRICTIONLESS_UP_TO)
    t0 = time.perf_counter()
    try:
        # The rounds need the unstable disks and their imbalances, not the optimum: a bound
        # will do (the slack LP by the interior point without crossover: locked, or above 5000 disks)
        res = stability.check(packing, rotation=rotation, time_limit=time_limit, exact=not bound)
    except stability.StabilityError as e:
        e.packing, e.record = packing, None  # not even the first check finished
        raise
    if (packing.stop_code == EXTERNAL).any():  # made elsewhere: what rests on what, from forces
        packing = Packing(packing.centers, packing.radii, *_descent.rest_supports(packing, res),
                          packing.params, packing.draws)
    rows = [(0, 0, res.unbalanced, res.stable, time.perf_counter() - t0, 0, res.exact)]
    current, reason = packing, "stable"
    before = np.full_like(packing.centers, np.nan)
    depth = np.zeros(packing.n, np.int64)
    cycled = np.zeros(packing.n, bool)  # unstable in a repeated state (_stuck_depth marks it)
    seen: dict = {}  # (unstable set, their centres) -> their depths then
    for k in range(1, max_rounds + 1):
        if res.stable:
            break
        unst = res.unstable
        _stuck_depth(depth, unst, current.centers, before, seen, cycled)
        seeds, frontier = res.unstable, res.unstable
        # A support released so is wedged away from the disk that released it (the check may
        # leave the imbalance on the stuck disk, e.g. a wide cradle: then its own drive is 0).
        wedge = np.zeros(current.n)
        x = current.centers[:, 0]
        for level in range(1, int(depth[res.unstable].max(initial=0)) + 1):
            frontier = frontier[depth[frontier] >= level] if level == 1 else frontier
            child = np.repeat(frontier, 2)
            parent = current.supports[frontier].ravel()
            child, parent = child[parent >= 0], parent[parent >= 0]
            np.add.at(wedge, parent, np.sign(x[parent] - x[child]))
            frontier = np.unique(parent)
            seeds = np.union1d(seeds, frontier)
        over = depth[unst] > _MAX_DEPTH
        if over.any() or time.perf_counter() - t0 > time_limit:
            break  # stuck, or cycling: the descent takes over
        # Where a floor disk slides: its own drive, else its wedge.
        floor = np.zeros(current.n, bool)
        floor[res.i[res.j == FLOOR]] = True
        drive = slide_drive(current, res, rotation)
        direction = np.where(floor, np.where(drive != 0, drive, np.sign(wedge)), 0).astype(np.int8)
        # A floor disk driven but stuck (or released for a stuck disk) pushes the row of floor
        # disks it touches on that side: the check may leave the imbalance on the first of them.
        stuck = np.union1d(res.unstable[depth[res.unstable] >= 1], np.setdiff1d(seeds, res.unstable))
        push = _pushed_rows(res, floor, x, stuck[direction[stuck] != 0], direction)
        direction = np.where(direction != 0, direction, push).astype(np.int8)
        seeds = np.union1d(seeds, np.flatnonzero(push))
        # A check that found its disks by their own LPs (status "local") knows only some of
        # the unstable ones: every disk re-falls
        released = np.arange(current.n) if res.status == "local" else resting_on(current, seeds)
        order, slide = _order(current, released, floor, direction)
        frictionless = np.ones(order.size, np.uint8) if rotation == "free" else \
            np.isin(order, seeds).astype(np.uint8)
        # An unstable disk off the floor driven sideways pivots over its support on that side,
        # unless it would end higher than it was (then the round is re-run without its pivot).
        turn = np.where(~floor[order] & np.isin(order, unst), drive[order], 0).astype(np.int8)
        before = current.centers
        y0 = current.centers[order, 1]
        while True:
            centers, stop, supports = _core.refall(
                current.centers, current.radii, current.stop_code, current.supports, current.width,
                current.theta, current.cohesion, current.gs, current.walls, order, frictionless,
                slide=slide, pivot=turn, periodic=current.periodic)
            up = (turn != 0) & (centers[order, 1] > y0 + _RISE_TOL * current.radii[order])
            if not up.any():
                break
            turn[up] = 0
        trial = Packing(centers, current.radii, stop, supports, current.params, current.draws)
        left = time_limit - (time.perf_counter() - t0)
        try:
            if left <= 0:
                raise stability.StabilityError("out of time")
            new = None
            if current.n > _REGIONAL_ABOVE and order.size <= _REGIONAL_SHARE * current.n:
                new = _regional.check(trial, res, order, current.centers, rotation, left)
            res = new if new is not None else stability.check(
                trial, rotation=rotation, time_limit=left, warm=res, exact=not bound)
        except stability.StabilityError as e:
            if time.perf_counter() - t0 < time_limit:
                e.packing, e.record = current, _record(rows, res, "error", rotation)
                raise
            reason = "time_limit"  # the round's check was cut short: as last checked
            break
        current = trial
        rows.append((k, order.size, res.unbalanced, res.stable, time.perf_counter() - t0, 0,
                     res.exact))
        if progress is not None:
            progress(k, dict(zip(_ROW_KEYS, rows[-1])))
    if reason != "time_limit" and not res.stable and res.status == "regional":
        # A regional "unstable" is not a proof (the forces outside the region were held): the
        # global check decides before the descent or the end
        left = time_limit - (time.perf_counter() - t0)
        try:
            if left <= 0:
                raise stability.StabilityError("out of time")
            # (warm: the rounds' interior point, not the cold route's dual simplex, which on
            # a nearly stable 10^4-disk packing ran for over 10 minutes)
            res = stability.check(current, rotation=rotation, time_limit=left, warm=res,
                                  exact=not bound)
        except stability.StabilityError as e:
            if time.perf_counter() - t0 < time_limit:
                e.packing, e.record = current, _record(rows, res, "error", rotation)
                raise
            reason = "time_limit"
        else:
            rows.append((rows[-1][0] + 1, 0, res.unbalanced, res.stable,
                         time.perf_counter() - t0, 0, res.exact))
            if progress is not None:
                progress(rows[-1][0], dict(zip(_ROW_KEYS, rows[-1])))
    if reason == "time_limit":
        pass
    elif (not res.stable and not current.walls and not current.periodic and current.theta == 0
          and current.cohesion == 0):
        reason = "no_stable_heap"  # only a single layer stands: the rounds' state is returned
    elif not res.stable:
        def record(check, moved, taken):
            rows.append((rows[-1][0] + 1, moved, check.unbalanced, check.stable,
                         time.perf_counter() - t0, taken, check.exact))
            if progress is not None:
                progress(rows[-1][0], dict(zip(_ROW_KEYS, rows[-1])))

        try:
            current, res, reason = _descent.descend(current, res, rotation, max_steps=max_steps,
                                                    deadline=t0 + time_limit, record=record)
        except stability.StabilityError as e:  # HiGHS failed a step or a check
            e.packing, e.record = current, _record(rows, res, "error", rotation)
            raise
    record = _record(rows, res, reason, rotation)
    if reason == "time_limit":
        err = stability.StabilityError(
            f"settle: not stable within time_limit={time_limit} s: {record.rounds} checks "
            f"({int(record.steps.sum())} descent steps), unbalanced {record.unbalanced[0]:.3g} -> "
            f"{record.unbalanced[-1]:.3g}; the packing and record so far are the error's "
            "packing and record attributes")
        err.packing, err.record = current, record
        raise err
    return current, record


_ROW_KEYS = ("round", "released", "unbalanced", "stable", "time", "steps", "exact")


def _record(rows, res, reason, rotation):
    cols = list(zip(*rows))
    return SettleRecord(round=np.array(cols[0]), released=np.array(cols[1]),
                        unbalanced=np.array(cols[2]), stable=np.array(cols[3]),
                        time=np.array(cols[4]), steps=np.array(cols[5]),
                        exact=np.array(cols[6], bool),
                        converged=bool(res.stable), stop_reason=reason, rotation=rotation,
                        final=res)
