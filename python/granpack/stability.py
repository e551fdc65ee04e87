"""Static stability of a whole packing (SPEC section 7.1): can rigid disks with Coulomb contacts
(friction angle theta, cohesion C, no tension) hold the packing in equilibrium under its weight?

With method "auto" (the default; with ``warm``, only when the warm start does not apply) a
fast route runs first: a point of the
same feasibility problem (cone-edge forces within their bounds that balance every disk) by
Douglas-Rachford splitting between the equilibrium's affine set, projected onto exactly through
one sparse LDLT factorisation of A A^T, and the bounds (clipping), with Anderson acceleration
(C++, ``_core.find_feasible``, granpack/feasibility.hpp). Its point, converted to N and T, is
polished onto exact equilibrium (``_core.project_forces``) and verified (certificate.verify);
if the run converges and the forces verify, the packing is stable and no LP runs. Unstable
packings make the run stall (the two sets do not meet) and the LP below decides them, so an
"unstable" verdict and its ``unbalanced`` are always the LP's. Method "lp" skips the fast route.

The check proper is a linear program solved with HiGHS. Its formulation, chosen for speed (see
bench/results/stability.md for the alternatives measured):

- Each contact's force is a combination of the two edges of its friction cone plus a bounded
  cohesive shear: ``N = a + b``, ``T = mu (a - b) + tau`` with ``a, b >= 0``, ``|tau| <= C``,
  ``mu = tan(theta)``. Every (N, T) with ``N >= 0, |T| <= mu N + C`` has this form and every
  such form satisfies it, so the Coulomb rows disappear: the LP has only the equilibrium rows
  (2 per disk, 3 with rotation "free") and bounded columns. With mu = 0 the column b is dropped,
  with C = 0 the column tau.
- A feasibility LP first (no objective; HiGHS's presolve proves infeasibility in well under a
  second at 10^4 disks). With method "auto" it is solved by the interior point without
  crossover (a vertex is not needed: 2.4-3.8x faster than the simplex on a settled 10^4
  packing), and the point is kept only if, clipped to its bounds, it solves every equation to
  1e-9 of the disk's weight; else HiGHS's simplex solves it again. Only when it is infeasible
  is the L1 slack LP ``min sum(s+ + s-)`` with ``A x + s+ - s- = b`` solved; its optimum over
  the total weight is ``unbalanced``. With rotation "locked" by the interior point with
  crossover (a vertex). With rotation "free" through its dual, a collapse mechanism (each
  disk's virtual velocity, bounded by its weight), by HiGHS's dual simplex: the forces are the
  dual's multipliers (a vertex), kept only when their cost closes the duality gap, else the
  interior point decides. Measured on ``pack(N, "S", theta=0.4, seed=1)`` (bench/results/
  stability-lp.md): free, 1.3-2.3 s against 7.7-8.7 s at 10^4 and 70 s against 792 s at 10^5; with
  rotation locked both routes take the same time (6 s at 10^4, 386 s and 389 s at 10^5). On
  nearly stable free packings the dual is ~1.7x slower and on stable ones ~8x (262 s against
  32 s at 10^4), so it is not used in settling's rounds (``warm``) or without the feasibility
  LP.
- The slack LP's costs are each slack's force over the mean weight (O(1), so that HiGHS's
  absolute dual tolerance is a relative one; with costs over the total weight, ~1/N, the
  optimum came out 5.8e-9 above the oracle's on a 10^3-disk packing).
- ``warm=`` (settling passes the previous round's result): the slack LP by HiGHS's primal
  simplex from the previous optimal basis, mapped by contact (i, j), without the feasibility
  LP, when at most 20 % of the contacts are new or moved; else as without ``warm`` (the
  interior point is faster when much changed, measured; and the feasibility LP first: the
  slack LP alone took 416 s against 54 s on a stable, settled 10^4-disk free packing).
- The unstable disks are those whose equations carry slack (> 1e-9 of the disk's weight) in
  the optimal vertex HiGHS returns. The optimum is unique, that set is not: it is the one
  HiGHS's simplex finds, a deterministic function of the packing (and of ``warm``).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from . import _validate
from .contacts import refuse_overlaps, tolerance, validate_for
from .packing import Packing

ROTATIONS = ("locked", "free")
_SLACK_TOL = 1e-9    # relative to a disk's weight: its rows need slack
_FEAS_TOL = 1e-9     # HiGHS's primal feasibility tolerance, in units of each disk's weight


class StabilityError(RuntimeError):
    """HiGHS could not decide the LP (time limit, numerical trouble): the packing is not known
    to be stable or unstable.

    Also raised by ``granpack.settle`` when no stable packing is reached within its time
    limit; its ``packing`` and ``record`` attributes are then what settling reached.
    """


@dataclass(frozen=True, repr=False)
class StabilityResult:
    """The outcome of ``check``. Per contact (in the order of ``Packing.contacts()``): ``i``,
    ``j``, ``normal``, ``N`` (compression >= 0), ``T`` (tangential, along t = (-n_y, n_x)) and
    ``margin = N tan(theta) + C - |T|`` (>= 0 up to the LP tolerance). ``unstable`` lists the
    disks whose equilibrium rows needed slack; ``slack`` is each disk's total slack (a force).
    ``imbalance`` (n, 3) is, with sign, the force (Fx, Fy) and moment over the radius (a force
    at the rim; 0 with rotation "locked") that each disk's contacts could not balance: the net
    load left acting on it, the direction a collapse starts in (minus the slack the LP added).
    ``residual`` is the L1 norm of (applied loads + contact forces) over all disks and all
    equations, divided by the total weight: the LP's own accuracy (for a stable packing it is
    what the forces fail equilibrium by; for an unstable one it includes ``unbalanced``).

    Attributes
    ----------
    stable : bool
    unbalanced : float
        SPEC 7.1: the least L1 force that must be added to the equilibrium equations (moment
        equations over the radius), divided by the total weight; 0 when stable.
    unstable : ndarray of int
        The disks whose equilibrium rows needed slack.
    slack : (n,) ndarray of float
        Each disk's total slack (a force).
    imbalance : (n, 3) ndarray of float
        What each disk's contacts could not balance (see above).
    i, j : (M,) ndarray of int
        The contacts, in the order of ``Packing.contacts()``.
    normal : (M, 2) ndarray of float
    N, T, margin : (M,) ndarray of float
        Normal force (>= 0), tangential force and Coulomb margin per contact.
    rotation : str
    status : str
        HiGHS's model status.
    residual : float
    total_weight : float
    timings : dict
        Seconds per phase.
    exact : bool
        False when ``unbalanced`` (and ``unstable``) come from the slack LP solved without a
        vertex (``check(exact=False)``): then ``unbalanced`` is an upper bound, that of the
        force network returned, which is consistent (one force per contact); the verdict is
        exact. With ``status`` "local" (the disks' own LPs proved it unstable, see ``check``'s
        ``exact``) it is a lower bound; with "regional" (a round of ``settle`` checked over the
        region it re-placed, ``granpack._regional``) an upper bound, and the verdict is not
        proved: settling re-checks globally before it ends on one.
    certificate : certificate.Verification or None
        For a stable verdict, the independent check of its forces.
    """

    stable: bool
    unbalanced: float
    unstable: np.ndarray
    slack: np.ndarray
    imbalance: np.ndarray
    i: np.ndarray
    j: np.ndarray
    normal: np.ndarray
    N: np.ndarray
    T: np.ndarray
    margin: np.ndarray
    rotation: str
    status: str
    residual: float
    total_weight: float
    timings: dict = field(default_factory=dict)
    # False when ``unbalanced`` is an upper bound (check(exact=False): the slack LP without a
    # vertex); the verdict itself is exact either way.
    exact: bool = True
    # For a stable verdict, the independent check of its forces (certificate.Verification).
    certificate: object = field(default=None, compare=False)
    # The slack LP's optimal basis, keyed by contact, for check(..., warm=this result); None
    # when no slack LP was solved. Private: not part of summary() or the comparison.
    _basis: object = field(default=None, compare=False)

    def __repr__(self) -> str:
        t = self.timings.get("total", float("nan"))
        return (f"StabilityResult(stable={self.stable}, unbalanced={self.unbalanced:.3g}, "
                f"unstable={self.unstable.size} disks, contacts={self.N.size}, "
                f"rotation={self.rotation!r}, status={self.status!r}, residual={self.residual:.1e}, "
                f"time={t:.3g} s)")

    def summary(self) -> dict:
        return {"stable": self.stable, "unbalanced": self.unbalanced,
                "unstable": int(self.unstable.size), "contacts": int(self.N.size),
                "rotation": self.rotation, "status": self.status, "residual": self.residual,
                "exact": self.exact, "timings": dict(self.timings)}


def _weights_and_loads(packing, loads):
    """Applied (N, 3) loads (Fx, Fy, M): self-weight by default, else the given loads."""
    from . import loads as L

    if loads is None:
        f = np.zeros((packing.n, 3))
        f[:, 1] = -packing.gs * np.pi * packing.radii**2
        return f
    try:
        return L.nodal(packing, loads)
    except ValueError as e:
        raise ValueError(f"loads: {e}") from None


_LOAD_RANGE = (1e-150, 1e150)  # largest load (moment / r) check accepts: squares stay normal
# The widest friction cone check accepts (tan theta): beyond it the cone edges' coefficients
# span more than double precision can certify to 1e-9 of a load. Measured on a 3-disk pile and
# pack(60, "S"): verdicts certified up to tan theta = 1e6; from 1e7-1e8 the LP's stable
# verdicts failed the certificate, and at 1e12 HiGHS's interior point stalled until the time
# limit (3600 s by default).
_TAN_MAX = 1e6


def _load_scale(f, radii, dof, what="loads"):
    """Each disk's load scale: the norm of its applied load (Fx, Fy[, M / r]); for a disk with
    no load of its own, the mean over the loaded ones."""
    g = f[:, :dof].copy()
    if dof == 3:
        g[:, 2] /= radii
    big = float(np.abs(g).max())
    if big > _LOAD_RANGE[1] or 0 < big < _LOAD_RANGE[0]:
        raise ValueError(f"{what}: the largest component (a force, or a moment over the disk's "
                         f"radius) is {big:.3g}; check takes loads of {_LOAD_RANGE[0]:g} to "
                         f"{_LOAD_RANGE[1]:g} (their squares must stay within double precision): "
                         "scale them")
    s = np.sqrt((g * g).sum(axis=1))
    mean = float(s[s > 0].mean()) if np.any(s > 0) else 0.0
    if mean == 0.0:
        raise ValueError("loads: every disk's load is zero; there is nothing to check")
    return np.where(s > 0, s, mean)


class _TooSlow(Exception):
    """The polish's first Newton step took longer than it was allowed (``_polished``)."""


def _polished(packing, c, f, rotation, N, T, scale, newton=20, first_step=None, far=False):
    """(N, T, first verification, final verification): the forces checked by
    certificate.verify; if they fail, first corrected onto exact equilibrium inside their cones
    (``_core.project_forces``, at most ``newton`` steps) and checked again. ``first_step``
    (seconds): the first Newton step runs alone, and _TooSlow is raised if it took longer.
    ``far``: the forces may be far off (the splitting's point): the polish takes larger steps,
    which also change forces away from the disks that are out of balance."""
    from . import _core, certificate

    v = certificate.verify(packing, c.i, c.j, N, T, rotation=rotation, loads=f)
    if v.ok:
        return N, T, v, v

    def steps(N, T, k):
        return _core.project_forces(
            packing.radii, scale, np.ascontiguousarray(f), rotation == "free",
            float(np.tan(packing.theta)), packing.cohesion, c.i, c.j,
            np.ascontiguousarray(c.normal[:, 0]), np.ascontiguousarray(c.normal[:, 1]), N, T, k,
            0.1 * certificate.TOLERANCE, far)

    if first_step is not None:
        t = time.perf_counter()
        N, T, worst, _ = steps(N, T, 1)
        if time.perf_counter() - t > first_step:
            raise _TooSlow
        newton -= 1
        if worst <= 0.1 * certificate.TOLERANCE:
            newton = 0
    N2, T2, _, _ = steps(N, T, newton) if newton > 0 else (N, T, None, None)
    return N2, T2, v, certificate.verify(packing, c.i, c.j, N2, T2, rotation=rotation, loads=f)


def _certified(packing, c, f, rotation, N, T, scale):
    """The forces of a stable verdict, verified (and polished if the LP's tolerances were loose,
    at extreme theta or loads; see _polished). Raises StabilityError when they still fail: the
    LP said stable but its forces do not prove it."""
    N2, T2, v, v2 = _polished(packing, c, f, rotation, N, T, scale)
    if v2.ok:
        return N2, T2, v2
    raise StabilityError(f"the LP found the packing stable, but its forces fail the independent "
                         f"check ({v.reason}; corrected: {v2.reason}): the packing is not known "
                         "to be stable")


def assemble(packing, contacts, rotation: str):
    """The equilibrium matrix of the stability LP, in vectorised NumPy.

    Parameters
    ----------
    packing : Packing
    contacts : granpack.contacts.Contacts
    rotation : {"locked", "free"}

    Returns
    -------
    A : scipy.sparse.csc_matrix
        Rows: fx, fy[, m/r] per disk; columns a, [b], [tau] per contact.
    lower, upper : ndarray of float
        The columns' bounds (0 and inf; C for the cohesive shear columns).
    cols : list of (float, float)
        The column layout: (N, T) of a unit value of each block of M columns.
    """
    import scipy.sparse as sp

    n, m = packing.n, len(contacts)
    mu, C = float(np.tan(packing.theta)), packing.cohesion
    dof = 2 if rotation == "locked" else 3
    i, j = contacts.i, contacts.j
    nx, ny = contacts.normal[:, 0], contacts.normal[:, 1]
    # Force on disk i of unit N and unit T (on j: the opposite); moment/r of unit T: +1 on both.
    # Column "a" is N = 1, T = mu; "b" is N = 1, T = -mu; the cohesive shear tau = t+ - t-
    # (each in [0, C], so that a column at its bound 0 carries no force) T = +1 and T = -1.
    cols = [(1.0, mu), (1.0, -mu)] if mu > 0 else [(1.0, 0.0)]
    if C > 0:
        cols += [(0.0, 1.0), (0.0, -1.0)]
    disk_j = j >= 0
    rows, colidx, vals = [], [], []
    for k, (cn, ct) in enumerate(cols):
        col = k * m + np.arange(m)
        fx = -cn * nx - ct * ny
        fy = -cn * ny + ct * nx
        rows += [dof * i, dof * i + 1, dof * j[disk_j], dof * j[disk_j] + 1]
        colidx += [col, col, col[disk_j], col[disk_j]]
        vals += [fx, fy, -fx[disk_j], -fy[disk_j]]
        if dof == 3 and ct != 0.0:
            rows += [dof * i + 2, dof * j[disk_j] + 2]
            colidx += [col, col[disk_j]]
            vals += [np.full(m, ct), np.full(int(disk_j.sum()), ct)]
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(colidx))),
                      shape=(dof * n, len(cols) * m))
    lower = np.zeros(A.shape[1])
    upper = np.full(A.shape[1], np.inf)
    if C > 0:
        upper[-2 * m:] = C
    return A, lower, upper, cols


def _warm_basis(packing, c, cols, dof, target):
    """A starting basis for the slack LP from the deposition's own structure: top down, each
    disk passes what it carries (its load and what the disks above pass to it) to its recorded
    supports, through dof columns of its support contacts when a non-negative solution exists,
    else it keeps it as slack on its own rows. The basis matrix is then block triangular and
    non-singular; HiGHS's simplex starts from it. ``target`` (n, dof): each disk's load in the
    LP's units. Returns the basic column of the slack LP for every row."""
    from itertools import combinations

    n, m, nt = packing.n, len(c), len(cols)
    nx, ny = c.normal[:, 0], c.normal[:, 1]
    # Each column's force (and moment/r) on disk i; on disk j the force is opposite, the moment equal.
    on_i = np.zeros((m, nt, dof))
    for t, (cn, ct) in enumerate(cols):
        on_i[:, t, 0] = -cn * nx - ct * ny
        on_i[:, t, 1] = -cn * ny + ct * nx
        if dof == 3:
            on_i[:, t, 2] = ct
    on_j = on_i.copy()
    on_j[:, :, :2] *= -1.0
    # The contact of each recorded support.
    key = c.i * (n + 4) + (c.j + 4)
    by_key = np.argsort(key)
    skey = key[by_key]
    k = np.repeat(np.arange(n), 2)
    s = packing.supports.ravel()
    lo, hi = np.where(s >= 0, np.minimum(k, s), k), np.where(s >= 0, np.maximum(k, s), s)
    want = lo * (n + 4) + (hi + 4)
    pos = np.minimum(np.searchsorted(skey, want), max(m - 1, 0))
    found = (s != -4) & (s != k) & (m > 0) & (skey[pos] == want if m else False)
    contact = np.where(found, by_key[pos], -1).reshape(n, 2).tolist()
    ci, cj = c.i.tolist(), c.j.tolist()
    F = target.copy()
    basic = np.empty(n * dof, np.int64)
    ncol, rows = nt * m, n * dof
    for d in np.argsort(-packing.centers[:, 1], kind="stable").tolist():
        cand = []  # (column, vector on d, other disk, vector on it)
        for q in contact[d]:
            if q < 0:
                continue
            mine, other = (on_i, cj[q]) if ci[q] == d else (on_j, ci[q])
            theirs = on_j if ci[q] == d else on_i
            for t in range(nt):
                cand.append((t * m + q, mine[q, t], other, theirs[q, t]))
        chosen = None
        for combo in combinations(cand, dof):
            B = np.column_stack([v for _, v, _, _ in combo])
            if abs(np.linalg.det(B)) < 1e-12:
                continue
            z = np.linalg.solve(B, F[d])
            if np.all(z >= -1e-12):
                chosen = combo, z
                break
        if chosen is None:  # slack on its own rows: it passes nothing on
            basic[d * dof:(d + 1) * dof] = ncol + np.arange(d * dof, (d + 1) * dof) + \
                np.where(F[d] >= 0, 0, rows)
            continue
        combo, z = chosen
        for (col, _, other, vec), zz in zip(combo, z):
            if other >= 0:
                F[other] -= vec * zz
        basic[d * dof:(d + 1) * dof] = [col for col, _, _, _ in combo]
    return basic


_quiet = []
_WARM_STRATEGY = [4]  # HiGHS's primal simplex from a warm basis (1: dual)
_AUTO_DUAL = {"locked": False, "free": True}  # method "auto": the slack LP through its dual
_ROUND_STRATEGY = [4]  # the simplex from a previous check's basis (check(warm=...)): primal
_WARM_MAX_CHANGED = 0.2  # ... used only when at most this fraction of the contacts changed
# The slack LP's simplex routes (its dual, or a warm start) get at most this budget before the
# interior point decides instead: on nearly stable heaps the simplex crawls (2000-disk heaps,
# unbalanced 0.005-0.007: standalone checks by the dual 49-170 s, 3.9-5.6 s with the budget; a
# warm start 7-55 s a round), while where it is good it takes a fraction of this
# (bench/results/simplex-budget.md)
_SIMPLEX_BUDGET = (1.0, 5e-4)  # s: max(first, second * disks)
# The cold dual simplex of a standalone check gets about what the interior point with crossover
# that replaces it would take (2.1 ms a disk on those heaps, 1.5-1.65 ms on the 10^5-disk column,
# where the dual itself takes 40-57 s: with the warm simplex's budget, 50 s there, it was cut
# short and the first check of that settle took 204-218 s instead)
_DUAL_BUDGET = (1.0, 1.5e-3)
_LAST_INFO = {}


def _new_highs():
    """A silent Highs. The first one made in a process prints HiGHS's banner on the C stdout
    before any option can be set: that one is made with fd 1 pointed at /dev/null."""
    import os
    import sys

    import highspy

    if _quiet:
        return highspy.Highs()
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    _quiet.append(True)
    return h


class _sigint_held:
    """Defers Ctrl-C in a block: a SIGINT that arrives meanwhile (to whichever thread) is
    recorded by a Python handler, which always runs in the main thread, and the previous
    handler (KeyboardInterrupt) is called when the block ends. Outside the main thread, or with
    SIGINT ignored or at its default, nothing changes."""

    def __enter__(self):
        import signal
        import threading

        self._previous, self._hit = None, False
        if threading.current_thread() is threading.main_thread():
            previous = signal.getsignal(signal.SIGINT)
            if callable(previous):
                self._previous = signal.signal(signal.SIGINT, self._record)
        return self

    def _record(self, signum, frame):
        self._hit = True

    def __exit__(self, *exc):
        if self._previous is not None:
            import signal

            signal.signal(signal.SIGINT, self._previous)
            if self._hit:
                self._previous(signal.SIGINT, None)
        return False


_STATUS_MEANING = {
    "Empty": "the LP has no rows or no columns",
    "Not Set": "HiGHS did not start the solve",
    "Load error": "HiGHS could not load the LP (coefficients not finite?)",
    "Model error": "HiGHS refused the LP's coefficients (theta or the loads out of range?)",
    "Presolve error": "HiGHS's presolve failed",
    "Solve error": "HiGHS's solver failed",
    "Postsolve error": "HiGHS's postsolve failed",
    "Unknown": "HiGHS stopped without a verdict (numerical trouble)",
    "Time limit reached": "HiGHS ran out of time",
    "Iteration limit reached": "HiGHS ran out of iterations",
    "Interrupt": "the solve was interrupted",
}


def status_text(status: str) -> str:
    """A HiGHS model status with what it means for the user.

    Parameters
    ----------
    status : str
        HiGHS's model status.

    Returns
    -------
    str
    """
    meaning = _STATUS_MEANING.get(status)
    return f"status {status!r}" + (f" ({meaning})" if meaning else "")


def _highs_solve(A, b, lower, upper, cost, time_limit, method, basic=None, crossover=True, *,
                 start=None, out=None, row_upper=None, options=()):
    """_highs_once, and for method "ipm" once more by IPX alone if that stalls ("Unknown").
    With highspy[extras] "ipm" is HiPO, which on stalling hands IPX its own stalled point, from
    which IPX makes no progress either; IPX from its own start solves the same LP. Measured on
    the slack LP of round 1 of a locked settle of a wide 10^4-disk box (20000 rows, 75452
    columns): "ipm" stalled in 5.8 s, "ipx" solved it in 25.6 s (obj 538.49)."""
    t0 = time.perf_counter()
    status, x = _highs_once(A, b, lower, upper, cost, time_limit, method, basic, crossover,
                            start=start, out=out, row_upper=row_upper, options=options)
    left = time_limit - (time.perf_counter() - t0)
    if status == "Unknown" and method == "ipm" and left > 0 and _hipo_installed():
        status, x = _highs_once(A, b, lower, upper, cost, left, "ipx", basic, crossover,
                                start=start, out=out, row_upper=row_upper, options=options)
    return status, x


def _hipo_installed() -> bool:
    import importlib.util

    return importlib.util.find_spec("highspy_extras") is not None


def _highs_once(A, b, lower, upper, cost, time_limit, method, basic=None, crossover=True, *,
                start=None, out=None, row_upper=None, options=()):
    """Solve min cost x, A x = b, lower <= x <= upper with HiGHS; returns (status, x).
    ``basic``: the basic column of every row, to start the simplex from. crossover=False (with
    method "ipm"): the interior point's own solution, not a vertex; the caller verifies it.
    ``start``: (column statuses, row statuses) as HighsBasisStatus codes, a possibly incomplete
    or singular basis that HiGHS repairs (an "alien" basis) and starts the simplex from.
    ``out``: a dict that receives the final basis (same codes) under "col" and "row", and the
    row duals under "row_dual". ``row_upper``: rows b <= A x <= row_upper instead of A x = b.
    ``options``: further (name, value) HiGHS options."""
    import highspy

    h = _new_highs()
    h.HandleUserInterrupt = True  # without it cancelSolve() is a no-op: HiGHS polls this flag
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("primal_feasibility_tolerance", _FEAS_TOL)
    if method != "auto":
        h.setOptionValue("solver", method)
    if not crossover:
        h.setOptionValue("run_crossover", "off")
    for name, value in options:
        h.setOptionValue(name, value)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_cost_ = np.asarray(cost, dtype=np.float64)
    lp.col_lower_, lp.col_upper_ = lower, upper
    lp.row_lower_, lp.row_upper_ = b, b if row_upper is None else row_upper
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data
    h.passModel(lp)
    if basic is not None:
        st = np.full(A.shape[1], highspy.HighsBasisStatus.kLower, dtype=object)
        st[basic] = highspy.HighsBasisStatus.kBasic
        basis = highspy.HighsBasis()
        basis.col_status = st.tolist()
        basis.row_status = [highspy.HighsBasisStatus.kLower] * A.shape[0]
        basis.valid = True
        h.setBasis(basis)
        if method != "ipm":
            h.setOptionValue("simplex_strategy", _WARM_STRATEGY[0])
    if start is not None:
        code = list(highspy.HighsBasisStatus.__members__.values())
        code = {int(v): v for v in code}
        table = [code.get(k) for k in range(max(code) + 1)]
        basis = highspy.HighsBasis()
        basis.col_status = [table[k] for k in start[0].tolist()]
        basis.row_status = [table[k] for k in start[1].tolist()]
        basis.valid = True
        basis.alien = True  # HiGHS completes it with logicals and repairs a singular one
        if h.setBasis(basis) != highspy.HighsStatus.kOk:
            raise StabilityError("HiGHS refused the warm-start basis")
        h.setOptionValue("simplex_strategy", _ROUND_STRATEGY[0])
    # HiGHS runs in its own thread (it releases the GIL) so that Ctrl-C can cancel it. Its
    # thread must be joined on every path (a std::thread destroyed unjoined aborts the
    # process): Ctrl-C is deferred while it starts, and delivered inside the try below.
    thread = None
    try:
        with _sigint_held():
            thread = h.startSolve()
        while not h.wait(0.05)[0]:
            pass
    except KeyboardInterrupt:
        if thread is not None:
            h.cancelSolve()
            h.wait()
        raise
    finally:
        if thread is not None:
            thread.join()
    status = h.modelStatusToString(h.getModelStatus())
    _LAST_INFO.update(iterations=h.getInfo().simplex_iteration_count)
    x = np.asarray(h.getSolution().col_value) if status == "Optimal" else None
    if out is not None and status == "Optimal":
        basis = h.getBasis()
        if basis.valid:
            out["col"] = np.array([int(v) for v in basis.col_status], np.int8)
            out["row"] = np.array([int(v) for v in basis.row_status], np.int8)
        out["row_dual"] = np.asarray(h.getSolution().row_dual)
    return status, x


def _slack_by_dual(A, b, upper, weight, time_limit, out):
    """The slack LP ``min weight (s+ + s-)``, ``A x + s+ - s- = b``, ``0 <= x <= upper``, solved
    through its dual ``max b y - upper z``, ``A^T y - z <= 0``, ``-weight <= y <= weight``,
    ``z >= 0`` (a z only for the bounded columns, the cohesive shears) by HiGHS's dual simplex.
    y is a virtual velocity of every disk (a collapse mechanism). The forces x are the
    multipliers of its rows (a vertex of the slack LP) and the slacks what x leaves unbalanced,
    so the point returned balances every equation by construction; it is kept only if its cost
    equals the dual optimum (the duality gap) to 1e-10 of the total cost bound, else
    (status "Unknown", None). Returns (status, (x, s+, s-) or None)."""
    import scipy.sparse as sp

    bounded = np.flatnonzero(np.isfinite(upper))
    D = A.T.tocsc()
    if bounded.size:
        pick = sp.csc_matrix((np.ones(bounded.size), (bounded, np.arange(bounded.size))),
                             shape=(A.shape[1], bounded.size))
        D = sp.hstack([D, -pick], format="csc")
    cost = np.concatenate([-b, upper[bounded]])
    lower = np.concatenate([-weight, np.zeros(bounded.size)])
    top = np.concatenate([weight, np.full(bounded.size, np.inf)])
    # Tighter than the primal LP's tolerances: a dual row violated by e is a force error e in x.
    status, yz = _highs_solve(D, np.full(D.shape[0], -np.inf), lower, top, cost, time_limit,
                              "simplex", row_upper=np.zeros(D.shape[0]), out=out,
                              options=(("primal_feasibility_tolerance", 1e-10),
                                       ("dual_feasibility_tolerance", 1e-10)))
    if status != "Optimal":
        return status, None
    x = np.clip(-out["row_dual"], 0.0, upper)
    r = b - A @ x
    primal, dual = float(weight @ np.abs(r)), -float(cost @ yz)
    if abs(primal - dual) > 1e-10 * max(1.0, float(weight @ np.abs(b))):
        return "Unknown", None
    return status, (x, np.maximum(r, 0.0), np.maximum(-r, 0.0))


def _primal_basis(dual_out, upper):
    """The slack LP's basis that a basis of its dual stands for (HighsBasisStatus codes, as
    _highs_solve's ``out``): a force column is basic where its dual row is not (the row is
    tight), at its upper bound where the cohesive shear's z is basic; a slack is basic where
    its disk's velocity y sits at the bound of its sign. For check(warm=...): a basis HiGHS
    completes and repairs if degenerate."""
    lower, basic, at_upper = 0, 1, 2
    rows_d, cols_d = dual_out["row"], dual_out["col"]
    bounded = np.flatnonzero(np.isfinite(upper))
    nrow = cols_d.size - bounded.size
    col = np.where(rows_d == basic, lower, basic).astype(np.int8)
    col[bounded[cols_d[nrow:] == basic]] = at_upper
    y = cols_d[:nrow]
    plus = np.where(y == at_upper, basic, lower).astype(np.int8)
    minus = np.where(y == lower, basic, lower).astype(np.int8)
    return {"col": np.concatenate([col, plus, minus]), "row": np.zeros(nrow, np.int8)}


def _contact_key(n, c):
    """One integer per contact, the same for the same (i, j) pair in any packing of n disks."""
    return _pair_key(n, c.i, c.j)


def _pair_key(n, i, j):
    """_contact_key of the pairs (i, j) given as arrays."""
    return np.asarray(i, np.int64) * (n + 4) + (np.asarray(j, np.int64) + 4)


def _mapped_basis(prev, n, c, types):
    """A previous slack LP's basis on this packing's contacts: a contact kept (the same (i, j))
    keeps its columns' statuses, a new one starts nonbasic at 0; slack columns and rows keep
    theirs (the same disks). Lost basic columns leave it incomplete: HiGHS completes it.
    Returns ((column statuses, row statuses), the fraction of contacts new or moved)."""
    key = _contact_key(n, c)
    order = np.argsort(prev["key"], kind="stable")
    sk = prev["key"][order]
    pos = np.minimum(np.searchsorted(sk, key), max(sk.size - 1, 0))
    found = (sk[pos] == key) if sk.size else np.zeros(key.size, bool)
    col = np.zeros((types, key.size), np.int8)  # 0: kLower
    col[:, found] = prev["col"][:, order[pos[found]]]
    same = found.copy()
    same[found] = np.all(prev["normal"][order[pos[found]]] == c.normal[found], axis=1)
    changed = 1.0 - same.mean() if key.size else 0.0
    return (np.concatenate([col.ravel(), prev["slack"]]), prev["row"]), changed


def _verified(A, b, lower, upper, x):
    """x clipped to its bounds if it then solves A x = b to _FEAS_TOL in every row (rows are in
    units of each disk's weight), else None."""
    x = np.clip(x, lower, upper)
    return x if np.abs(A @ x - b).max(initial=0.0) <= _FEAS_TOL else None


def _slack_problem(As, lo, up, w):
    """The L1 slack LP's columns [x, s+, s-], bounds and costs (each slack's force over the mean
    weight, ``w`` per row: O(1) costs, so that HiGHS's absolute dual tolerance is a relative
    one; with costs ~1/N the optimum was 5.8e-9 off at 10^3 disks)."""
    import scipy.sparse as sp

    rows = As.shape[0]
    S = sp.hstack([As, sp.identity(rows, format="csc"), -sp.identity(rows, format="csc")],
                  format="csc")
    lo2 = np.concatenate([lo, np.zeros(2 * rows)])
    up2 = np.concatenate([up, np.full(2 * rows, np.inf)])
    return S, lo2, up2, np.concatenate([np.zeros(As.shape[1]), w, w])


_LOCAL_TOL = 1e-6  # of a disk's load: a disk whose own LP needs more slack cannot balance
# check(exact=False), rotation free: the disks' own LPs first, up to this many disks. Settling
# from them (every disk re-falls) took 1.1 / 7.5 / 2.7 s against 2.6 / 24 / 11 s from the LP
# (10^4 column / 10^4 square box / 3*10^4 column, one run each); at 6*10^4 neither settled in
# 200 s, and on the 10^5 column the LP vertex's drives (a floor disk's roll) settle it in one
# round (50-60 s) where the round after the disks' own LPs leaves 4 unstable disks and every
# global check after it costs 80-90 s (bench/results/settle-scale.md)
_LOCAL_UP_TO = 50000


def _locally_unstable(packing, c, cols, As, b, up_s, row_w, wbar, weight, total, mu_c, f, dof):
    """The disks that cannot balance on their own (``_core.local_slack``: each disk's slack LP
    with every force on it free in its cone, a relaxation of the whole LP). If there are any,
    the packing is unstable: the result lists them, with their own least slack (its sum over
    the total weight is a lower bound on ``unbalanced``) and the forces of their own optima
    (each contact's two sides averaged: not one balanced network, and ``residual`` says by how
    much it is not). Else None."""
    from . import _core

    n, m = packing.n, len(c)
    opt, signed, x, _ = _core.local_slack(As.indptr.astype(np.int64), As.indices.astype(np.int64),
                                          As.data, As.shape[0], b, up_s, dof)
    bad = opt > _LOCAL_TOL  # (NaN, a disk the small simplex could not decide: not counted)
    if not bad.any():
        return None
    ncol = As.shape[1]
    both = np.concatenate([c.j >= 0] * len(cols))
    xa = np.where(both, (x[:ncol] + x[ncol:]) / 2, x[:ncol])
    xs = xa.reshape(len(cols), m) * wbar
    N = np.maximum(sum(cn * p for (cn, _), p in zip(cols, xs)), 0.0)
    T = sum(ct * p for (_, ct), p in zip(cols, xs))
    per_disk = np.where(bad, opt, 0.0) * weight
    imbalance = np.zeros((n, 3))
    imbalance[:, :dof] = -np.where(np.repeat(bad, dof), signed, 0.0).reshape(n, dof) * \
        weight[:, None]
    mu, C = mu_c
    return StabilityResult(stable=False, unbalanced=float(per_disk.sum() / total),
                           unstable=np.flatnonzero(bad), slack=per_disk, imbalance=imbalance,
                           i=c.i, j=c.j, normal=c.normal, N=N, T=T, margin=N * mu + C - np.abs(T),
                           rotation="free" if dof == 3 else "locked", status="local",
                           residual=float(np.abs((As @ xa - b) * row_w).sum() / total),
                           total_weight=total, exact=False)


# check(exact=False) may skip the vertex only above this many disks. Locked: at any size (the
# vertex's basis warm-starts the next round, but the interior point's wider unstable set settles
# in fewer rounds: 1.5-7x faster settles at 1000-3000 disks, bench/results/settle-relax.md);
# free: above 5000 (its rounds were as fast or slower with the interior point there).
_RELAX_ABOVE = {"locked": 0, "free": 5000}


def _slack_interior(A, b, lo, up, w, time_limit):
    """The slack LP by the interior point without crossover (check(exact=False)): its forces,
    clipped to their bounds, with the slack recomputed as what they leave unbalanced, so that
    network and slack balance every equation exactly and its cost is an upper bound on the
    optimum (within HiGHS's tolerance of it). On a nearly stable packing (settling's later
    rounds) the crossover to a vertex is what costs: a 2*10^4-disk packing with 2 unstable
    disks took 7.5 s without it, 154 s with it, the same optimum and the same 2 disks.
    Returns (status, (x, s+, s-) or None), scaled like the LP."""
    S, lo2, up2, cost = _slack_problem(A, lo, up, w)
    status, y = _highs_solve(S, b, lo2, up2, cost, time_limit, "ipm", crossover=False)
    if y is None:
        return status, None
    x = np.clip(y[:A.shape[1]], lo, up)
    r = b - A @ x
    return status, (x, np.maximum(r, 0.0), np.maximum(-r, 0.0))


def _split_bound(A, b, lo, up, x):
    """A point of the splitting as (x, s+, s-) like _slack_interior's: clipped to its bounds,
    the slack what it leaves unbalanced (an upper bound on the slack LP's optimum, and a loose
    one: the splitting stopped far from any equilibrium)."""
    x = np.clip(x, lo, up)
    r = b - A @ x
    return x, np.maximum(r, 0.0), np.maximum(-r, 0.0)


def _unscaled(parts, row_w):
    """(x, s+, s-) of _slack_interior as forces, slack and signed slack in load units."""
    x, sp_, sm_ = parts
    sp_, sm_ = sp_ * row_w, sm_ * row_w
    return x, sp_ + sm_, sp_ - sm_


METHODS = ("auto", "lp", "simplex", "ipm", "dual")
_SPLIT_MAX_ITER = 3000  # Douglas-Rachford iterations at most ...
_SPLIT_PATIENCE = 300   # ... stopping when the residual has not fallen tenfold over this many
_SPLIT_TOL = 1e-8       # its residual (of each disk's load) before the forces are polished
_SPLIT_MEMORY = 5       # Anderson acceleration over the last 5 steps (fewer iterations, measured:
                        # bench/results/check-splitting.md)
# A point is polished only when no disk's equations are off by more than _SPLIT_OFFER of its
# load. A Newton step of the polish costs about one factorisation and a splitting iteration
# one solve with the kept factor, so polishing early pays where a factorisation is cheap: a
# marginally stable settled 10^4 packing from 0.96 after 25 iterations, in 12 Newton steps,
# where the splitting alone needs ~1500 iterations; a stable 10^4 deposit from 69 in 23 steps;
# a free-settled 10^5 packing from 25 iterations in 26 steps of 0.6 s (20 s in all, against 100
# s when it waited for _SPLIT_NEAR). It does not on a 10^5-disk lattice, where a step takes
# 7-14 s (locked; 25 s free) and the residual falls slowly (5.6 to 3.1 in 7 steps). Above
# _SPLIT_SMALL disks the first Newton step of an early polish therefore runs alone, and if it
# took longer than half the splitting so far (measured: 13.6 s against 10 s on the lattice,
# 1.1 s against 4 s on the settled packing) the splitting goes on and polishes only within
# _SPLIT_NEAR. On unstable packings the equations stay off by more (230 on a 10^4 deposit): a
# point still off by more than _SPLIT_OFFER after 100 iterations ends the splitting, and the
# LP decides; one off by more than _SPLIT_HOPELESS ends it at once (after 25 iterations the
# deposits, unstable, were off by 310-530 at 10^4, 2900 at 3*10^4 and 4200 at 10^5, and
# hardly less after 100; the stable packings measured by at most 69).
_SPLIT_OFFER = 100.0
_SPLIT_HOPELESS = 1000.0
_SPLIT_NEAR = 1e-2
_SPLIT_FAR = 10.0       # check(exact=False): a packing proved unstable whose last splitting
                        # point is further off than this (of a disk's load) takes that point
                        # as its bound (raw deposits: ~50; nearly stable rounds: ~2)
_SPLIT_SMALL = 20000    # disks
_SPLIT_NEWTON = 30      # Newton steps of a polish at most (those that verified took 3-26)


class _NoProof(Exception):
    """The splitting gives up (raised from its offer, through the C++ kernel)."""


def _proved_by_splitting(packing, c, f, rotation, As, b, lo, up, cols, wbar, weight, total,
                         timings, t0, last=None):
    """The fast route to a stable verdict: forces in their cones that balance every disk.
    Douglas-Rachford splitting (``_core.find_feasible``) offers its point after 25, 100, 400,
    1600 iterations; the first offer near enough (every disk's equations within _SPLIT_OFFER of
    its load) is polished onto exact equilibrium by affine-scaling Newton steps
    (``_core.project_forces``) and verified: if it verifies, that is the verdict; if not, the
    splitting gives up (as it does when still far off after 100 iterations). Returns the
    StabilityResult, or None when it proves nothing (unstable packings, and stable ones it does
    not resolve): then the LP decides. ``last`` (a dict), if given, receives the last point
    offered and its residual ("x", "residual")."""
    from . import _core

    t = time.perf_counter()
    m = len(c)
    found = {}

    def forces(x):
        parts = x.reshape(len(cols), m) * wbar
        N = np.maximum(sum(cn * q for (cn, _), q in zip(cols, parts)), 0.0)
        return N, sum(ct * q for (_, ct), q in zip(cols, parts))

    threshold = [_SPLIT_OFFER]
    offers = [0]

    def offer(x, residual):
        offers[0] += 1
        if last is not None:
            last.update(x=np.array(x, copy=True), residual=float(residual))
        if residual > (_SPLIT_OFFER if offers[0] >= 2 else _SPLIT_HOPELESS):
            raise _NoProof  # still far off (after 100 iterations): unstable, most likely
        if residual > threshold[0]:
            return False
        guard = packing.n > _SPLIT_SMALL and residual > _SPLIT_NEAR
        try:
            N, T, _, v = _polished(packing, c, f, rotation, *forces(x), weight, _SPLIT_NEWTON,
                                   first_step=0.5 * (time.perf_counter() - t) if guard else None,
                                   far=True)
        except _TooSlow:  # factorisations are dear here: polish only when nearly there
            timings["splitting_polish_slow"] = timings.get("splitting_polish_slow", 0) + 1
            threshold[0] = _SPLIT_NEAR
            return False
        timings["splitting_offers"] = timings.get("splitting_offers", 0) + 1
        if not v.ok:  # a polish that fails means an unstable (or marginal) packing, most likely:
            raise _NoProof  # one such costs up to 30 factorisations, so the LP decides now
        found.update(N=N, T=T, v=v)
        return True

    try:
        x, rep = _core.find_feasible(As.indptr.astype(np.int64), As.indices.astype(np.int64),
                                     As.data, As.shape[0], b, lo, up, _SPLIT_MAX_ITER, _SPLIT_TOL,
                                     1.0, _SPLIT_PATIENCE, _SPLIT_MEMORY, offer, 25,
                                     As.shape[0] // packing.n)
    except _NoProof:
        timings["splitting"] = timings["splitting_unverified"] = time.perf_counter() - t
        return None
    timings["splitting"] = time.perf_counter() - t
    timings["splitting_iterations"] = rep["iterations"]
    if rep["status"] == "converged" and not found:
        try:
            offer(x, 0.0)  # converged between offers: polish and verify it the same way
        except _NoProof:
            pass
    if not found:
        timings["splitting_unverified"] = time.perf_counter() - t
        return None
    N, T, v = found["N"], found["T"], found["v"]
    n, dof = packing.n, As.shape[0] // packing.n
    net = f[:, :dof].copy()
    if dof == 3:
        net[:, 2] /= packing.radii
    on_i = np.column_stack([-N * c.normal[:, 0] - T * c.normal[:, 1],
                            -N * c.normal[:, 1] + T * c.normal[:, 0], T][:dof])
    np.add.at(net, c.i, on_i)
    d = c.j >= 0
    on_j = on_i[d].copy()
    on_j[:, :2] *= -1
    np.add.at(net, c.j[d], on_j)
    timings["total"] = time.perf_counter() - t0
    z = np.zeros(n)
    return StabilityResult(stable=True, unbalanced=0.0, unstable=np.zeros(0, np.int64), slack=z,
                           imbalance=np.zeros((n, 3)), i=c.i, j=c.j, normal=c.normal, N=N, T=T,
                           margin=N * float(np.tan(packing.theta)) + packing.cohesion - np.abs(T),
                           rotation=rotation, status="feasible",
                           residual=float(np.abs(net).sum() / total), total_weight=total,
                           timings=timings, certificate=v)


def check(packing, *, rotation: str = "locked", loads=None, time_limit: float = 3600.0,
          method: str = "auto", feasibility_first: bool = True, warm_start: bool = True,
          contacts=None, warm=None, exact: bool = True, contact_tol=None) -> StabilityResult:
    """Is the packing statically stable (SPEC section 7.1)?

    theta, C and Gs come from the packing; the contacts are ``packing.contacts(contact_tol)``
    (floor and walls included).

    Parameters
    ----------
    packing : Packing
    rotation : {"locked", "free"}, default "locked"
        "locked": disks slide but never roll (the paper's assumption); "free": disks also
        roll (a moment equation per disk).
    loads : optional
        None (self-weight) or what ``granpack.loads.nodal`` takes (Loads or an (N, 3) array of
        Fx, Fy, M). The largest component (moments over the radius) must lie between 1e-150 and
        1e150, so that sums of squares stay in double precision (else a ValueError).
    time_limit : float, default 3600.0
        Seconds per LP.
    method : {"auto", "lp", "simplex", "ipm", "dual"}, default "auto"
        "auto": the splitting route first unless a ``warm`` start applies (see the module's
        docstring), then the LP as "lp"; "lp": the LP alone; HiGHS's "simplex", "ipm", "dual"
        (the slack LP through its dual by the dual simplex). "lp" uses the interior point for
        the feasibility LP; for the slack LP the interior point with crossover with rotation
        "locked"; with rotation "free" the dual when the feasibility LP ran and failed and no
        ``warm`` is given, else the interior point: the fastest measured, see the module's
        docstring.
    feasibility_first : bool, default True
        False solves the slack LP at once (the alternative measured in the benchmark).
    warm_start : bool, default True
        False starts the simplex (method="simplex") from HiGHS's own basis instead of one built
        from the recorded supports (measured: it helps with rotation "free", not "locked").
    contacts : granpack.contacts.Contacts, optional
        ``packing.contacts()`` when not given; given ones must be this packing's own
        (``granpack.contacts.validate_for``: ids, finite unit normals, gaps and normals
        recomputed from the centres), else a ValueError.
    warm : StabilityResult, optional
        Of an earlier check of a packing of the same disks (same rotation; e.g. the previous
        round of settling): the slack LP is solved by HiGHS's primal simplex from that result's
        optimal basis, mapped onto this LP (contact columns by their (i, j) pair, slack columns
        and rows by disk; new contacts start at 0), which HiGHS completes and repairs, without
        the feasibility LP, when at most 20 % of the contacts are new or have moved (else as
        without warm: the interior point is faster then); ignored when that result has no basis
        (it was stable). The answer means the same (the same optimum); the unstable set is the
        vertex the simplex reaches.
    exact : bool, default True
        False (what settling uses: it needs the unstable disks and their imbalances, not the
        optimum): on a packing proved unstable by the feasibility LP (with rotation "free":
        of more than 5000 disks), where the dual simplex would not solve the slack LP
        (rotation "locked", or a ``warm`` given), it
        is solved by the interior point without crossover (20x faster on a nearly stable
        2*10^4-disk packing); with a ``warm`` start that does not apply, that interior point
        decides without the feasibility LP, and if it leaves no slack its forces must pass the
        certificate, else the exact route decides. The verdict is exact either way;
        ``unbalanced`` is then the slack of the consistent force network returned, an upper
        bound on the optimum within HiGHS's tolerance of it, and ``result.exact`` is False.
        No basis is kept for a later ``warm`` start. Where the splitting (``method="auto"``)
        stopped far from any equilibrium (a raw deposit: its last point off by more than
        ``_SPLIT_FAR`` of some disk's load) and the dual simplex does not apply, that point,
        clipped to its cones with the slack recomputed, is the bound instead of the interior
        point's (``timings["slack_splitting"]``): a looser bound, naming more disks unstable.
        With rotation "free" from 5001 to 50000 disks,
        each disk's own slack LP runs first (``_core.local_slack``, C++, O(disks): its forces
        free in their cones, a relaxation): if some disk cannot balance on its own, that
        proves the packing unstable and is the answer (``status`` "local", ``unstable`` those
        disks, ``unbalanced`` the sum of their own least slacks over the total weight: a lower
        bound on the optimum; 0.1 s at 10^5 disks where the whole LP takes ~50 s).
    contact_tol : float, optional
        The contact tolerance (see ``granpack.contacts.find``): gaps within it are contacts,
        deeper overlaps are refused; the certificate checks gaps and overlaps to it. Default:
        the packing's own (``Packing.contact_tol``; 1e-9 from the engine). A DEM packing with
        soft overlaps is checked as rigid disks at its centres.

    Returns
    -------
    StabilityResult
        A stable verdict carries its ``certificate``.

    Raises
    ------
    StabilityError
        HiGHS cannot decide the LP.
    ValueError
        Bad input, or disks that overlap by more than ``contact_tol``, or theta so near pi/2
        that tan theta exceeds 1e6 (those cones cannot be certified in double precision).

    Examples
    --------
    >>> import granpack
    >>> from granpack import stability
    >>> p = granpack.deposit([0.05] * 3, [0.2, 0.3, 0.25], width=0.5, theta=0.4)
    >>> stability.check(p, rotation="locked").stable
    True
    >>> stability.check(p, rotation="free").stable
    True
    """
    from ._extras import need

    need("highspy")
    need("scipy.sparse")
    t0 = time.perf_counter()
    if not isinstance(rotation, str) or rotation not in ROTATIONS:
        raise ValueError(f"rotation must be one of {ROTATIONS}, got {rotation!r}")
    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a Packing (Packing.load reads a file), got "
                         f"{type(packing).__name__}")
    for name, flag in (("feasibility_first", feasibility_first), ("warm_start", warm_start)):
        if not isinstance(flag, (bool, np.bool_)):
            raise ValueError(f"{name} must be True or False, got {flag!r}")
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    asked = method
    method, fast = ("auto", False) if method == "lp" else (method, method == "auto")
    time_limit = _validate.real("time_limit", time_limit, lo=0, lo_open=True)
    if packing.n == 0:
        raise ValueError("packing has no disks: there is nothing to check")
    if not isinstance(exact, (bool, np.bool_)):
        raise ValueError(f"exact must be True or False, got {exact!r}")
    if warm is not None and not isinstance(warm, StabilityResult):
        raise ValueError(f"warm must be a StabilityResult or None, got {type(warm).__name__}")
    if warm is not None and (warm.rotation != rotation or warm.slack.size != packing.n):
        raise ValueError(f"warm: a result of rotation {warm.rotation!r} on {warm.slack.size} "
                         f"disks cannot start a check of rotation {rotation!r} on {packing.n}")
    if np.tan(packing.theta) > _TAN_MAX:
        raise ValueError(f"packing.theta = {packing.theta!r} is within "
                         f"{np.pi / 2 - packing.theta:.3g} of pi/2 (tan theta = "
                         f"{np.tan(packing.theta):.3g}): check needs tan theta <= {_TAN_MAX:g} "
                         "(wider friction cones cannot be certified in double precision)")
    tol = tolerance(packing, contact_tol)
    if tol != packing.contact_tol:  # the certificate reads it off the packing
        packing = Packing._from_engine(packing.centers, packing.radii, packing.stop_code,
                                       packing.supports, dict(packing.params, contact_tol=tol))
    f = _weights_and_loads(packing, loads)
    # given contacts must be this packing's own (another's, or a NaN normal, gave silent answers)
    c = packing.contacts() if contacts is None else validate_for(packing, contacts)
    refuse_overlaps(packing, c, tol, "check: packing")
    A, lower, upper, cols = assemble(packing, c, rotation)
    n, m, dof = packing.n, len(c), A.shape[0] // packing.n
    weight = _load_scale(f, packing.radii, dof, "loads" if loads is not None else
                         f"self-weight (gs = {packing.gs:g})")
    total = float(weight.sum())
    wbar = total / n  # forces in units of the mean load ...
    row_w = np.repeat(weight, dof)  # ... and each disk's rows over its own load, so that
    # HiGHS's tolerances are the same fraction of every disk's load, small or large, and of
    # the loads actually applied (self-weight scaled by 1e-12 scales them too)
    import scipy.sparse as sp

    As = (sp.diags(wbar / row_w) @ A).tocsc()
    rhs = -f[:, :dof].copy()
    if dof == 3:
        rhs[:, 2] /= packing.radii  # a moment equation over the radius: a force at the rim
    b = rhs.ravel() / row_w
    lo_s, up_s = lower / wbar, upper / wbar
    t1 = time.perf_counter()
    timings = {"assemble": t1 - t0}
    if not exact and rotation == "free" and _RELAX_ABOVE[rotation] < n <= _LOCAL_UP_TO:
        local = _locally_unstable(packing, c, cols, As, b, up_s, row_w, wbar, weight, total, mu_c=
                                  (float(np.tan(packing.theta)), packing.cohesion), f=f, dof=dof)
        timings["local"] = time.perf_counter() - t1
        if local is not None:
            timings["total"] = time.perf_counter() - t0
            return dataclasses.replace(local, timings=timings)

    x = None
    # A warm start that applies goes straight to the slack LP (its simplex from the previous
    # basis decides stable ones too, fast); without one the feasibility LP runs first: on a
    # stable 10^4 packing (settled, rotation free) the slack LP alone took 416 s (its interior
    # point failed after 63 s, then the simplex), the feasibility LP 54 s.
    start = None
    if warm is not None and warm._basis is not None and warm._basis["types"] == len(cols):
        mapped, changed = _mapped_basis(warm._basis, packing.n, c, len(cols))
        if changed <= _WARM_MAX_CHANGED:  # else the interior point is faster (measured)
            start = mapped
            timings["warm_mapped"] = time.perf_counter() - t1
    split = {}  # the splitting's last point, if it ran and proved nothing
    if fast and start is None:  # no warm start that applies: the splitting may prove it
        proved = _proved_by_splitting(packing, c, f, rotation, As, b, lo_s, up_s, cols, wbar,
                                      weight, total, timings, t0, last=split)
        if proved is not None:
            return proved
    # Up to _RELAX_ABOVE disks (rotation free) the exact route costs little and its vertex lets
    # the next round start warm (an interior point leaves no basis): exact=False changes nothing,
    # unless the warm start given has no basis (its own warm simplex ran past its budget, below:
    # the interior point's bound goes on from there).
    bound_ok = not exact
    exact = exact or (n <= _RELAX_ABOVE[rotation] and (warm is None or warm._basis is not None))
    # exact=False with a warm start that does not apply (settling's later rounds, nearly
    # stable): the interior point's slack LP decides alone (the feasibility LP first cost as
    # much again: 5.5 s + 6.5 s a round at 2*10^4 disks)
    interior_only = not exact and warm is not None and start is None
    status = None
    if feasibility_first and start is None and not interior_only:
        zero = np.zeros(A.shape[1])
        status = None
        if method in ("auto", "dual"):
            # The interior point without crossover: an interior feasible point, found much
            # faster than a vertex by the simplex (bench/results/stability.md), kept only if it
            # passes an explicit check (bounds and every equation to _FEAS_TOL of the disk's
            # weight); else the simplex decides.
            status, x = _highs_solve(As, b, lo_s, up_s, zero, time_limit, "ipm", crossover=False)
            if x is not None:
                x = _verified(As, b, lo_s, up_s, x)
            if x is None and status not in ("Infeasible", "Time limit reached"):
                timings["feasibility_ipm_unverified"] = time.perf_counter() - t1
                status, x = _highs_solve(As, b, lo_s, up_s, zero, time_limit, "auto")
        else:
            status, x = _highs_solve(As, b, lo_s, up_s, zero, time_limit, method)
        timings["feasibility"] = time.perf_counter() - t1
        if status == "Time limit reached":
            raise StabilityError(f"HiGHS could not decide the stability LP: {status_text(status)} "
                                 f"(time_limit={time_limit} s); the packing is not known to be stable")
        # Any other undecided status ("Unknown": numerical trouble): the slack LP, always
        # feasible and bounded, decides instead.
    slack = signed = np.zeros(dof * n)
    basis = None
    # exact=False on a packing proved unstable: no vertex is needed, only the unstable disks,
    # their imbalances and a bound (check's docstring)
    relaxed = not exact and start is None and (
        interior_only or (feasibility_first and status == "Infeasible"))
    # The slack LP through its dual by default only for a standalone check whose feasibility
    # LP failed: on nearly stable packings (settling's rounds) it is slower, on stable ones
    # far slower.
    by_dual = method == "dual" or (
        method == "auto" and _AUTO_DUAL[rotation] and warm is None and feasibility_first)
    far = relaxed and not by_dual and status == "Infeasible" and \
        split.get("residual", 0.0) > _SPLIT_FAR
    if far:
        # Proved unstable by the feasibility LP, and far from any equilibrium (a deposit): the
        # splitting's last point, with the slack it leaves, is the bound (the slack LP's
        # interior point took 4.5-5 s of a 5.3 s first check of a 10^4-disk locked box and
        # named 9601 unstable disks; this point names 9775 and costs nothing)
        t2 = time.perf_counter()
        x, slack, signed = _unscaled(_split_bound(As, b, lo_s, up_s, split["x"]), row_w)
        timings["slack_splitting"] = time.perf_counter() - t2
    elif relaxed and not by_dual:  # (else the dual simplex below: a vertex, and as fast)
        t2 = time.perf_counter()
        status, parts = _slack_interior(As, b, lo_s, up_s, row_w / wbar, time_limit)
        timings["slack_interior"] = time.perf_counter() - t2
        if status == "Time limit reached":
            raise StabilityError(f"HiGHS could not solve the slack LP: {status_text(status)} "
                                 f"(time_limit={time_limit} s); the packing is not known to "
                                 "be stable")
        if parts is not None:
            x, slack, signed = _unscaled(parts, row_w)
        relaxed = parts is not None  # else (HiGHS undecided) the exact route below decides
    else:
        relaxed = False
    if x is None:
        t2 = time.perf_counter()
        rows = A.shape[0]
        S, lo2, up2, cost = _slack_problem(As, lo_s, up_s, row_w / wbar)
        # "auto": interior point with crossover (a vertex) for the slack LP, the fastest measured
        cold_method = "ipm" if method in ("auto", "dual") else method
        slack_method = "simplex" if start is not None else cold_method
        basic = None
        if start is None and warm_start and slack_method != "ipm":
            basic = _warm_basis(packing, c, cols, dof, rhs / wbar)
            timings["warm_basis"] = time.perf_counter() - t2
        out, y, status = {}, None, None
        cap = _DUAL_BUDGET if start is None and by_dual else _SIMPLEX_BUDGET
        budget = min(time_limit, max(cap[0], cap[1] * n))
        # (a budget applies only where the interior point may decide instead: method "auto")
        capped = method == "auto" and budget < time_limit
        warm_capped = capped and start is not None
        if start is None and by_dual:
            dual_out = {}
            status, parts = _slack_by_dual(As, b, up_s, row_w / wbar,
                                           budget if capped else time_limit, dual_out)
            timings["slack_dual"] = time.perf_counter() - t2
            if parts is not None:
                y = np.concatenate(parts)
                out = _primal_basis(dual_out, up_s)
            elif status != "Time limit reached" or capped:  # undecided: the interior point
                timings["slack_dual_rejected"] = timings["slack_dual"]
                slack_method, status = "ipm", None
        if y is None and status != "Time limit reached":
            status, y = _highs_solve(S, b, lo2, up2, cost, budget if warm_capped else time_limit,
                                     slack_method, basic, start=start, out=out)
        if status != "Optimal" and start is not None and (
                status != "Time limit reached" or warm_capped):
            # The warm simplex failed to decide, or ran past its budget: the default interior
            # point decides instead, without crossover where a bound will do (on nearly stable
            # heaps the crossover cost 4-7 s of a 5-8 s check)
            timings["slack_warm_failed"] = time.perf_counter() - t2
            slack_method = cold_method
            if bound_ok and cold_method == "ipm":
                status, parts = _slack_interior(As, b, lo_s, up_s, row_w / wbar, time_limit)
                if parts is not None:
                    x, slack, signed = _unscaled(parts, row_w)
                    relaxed = True
            if not relaxed:
                status, y = _highs_solve(S, b, lo2, up2, cost, time_limit, slack_method, out=out)
    if x is None:
        if status not in ("Optimal", "Time limit reached") and slack_method == "ipm" and \
                method in ("auto", "dual"):
            # The interior point can stall ("Unknown") where the simplex does not: retry with it.
            timings["slack_ipm_failed"] = time.perf_counter() - t2
            status, y = _highs_solve(S, b, lo2, up2, cost, time_limit, "simplex", out=out)
        timings["slack"] = time.perf_counter() - t2
        if status != "Optimal":
            raise StabilityError(f"HiGHS could not solve the slack LP: {status_text(status)} "
                                 f"(time_limit={time_limit} s); the packing is not known to be stable")
        x = y[:A.shape[1]]
        sp_, sm_ = y[A.shape[1]:A.shape[1] + rows] * row_w, y[A.shape[1] + rows:] * row_w
        slack, signed = sp_ + sm_, sp_ - sm_
        if not np.any(slack.reshape(n, dof).sum(axis=1) > _SLACK_TOL * weight):
            # Stable by the slack LP: its forces alone, checked like the feasibility LP's point,
            # are the certificate (and unbalanced is then 0, as there).
            xv = _verified(As, b, lo_s, up_s, x)
            if xv is not None:
                x, slack, signed = xv, np.zeros(dof * n), np.zeros(dof * n)
        if "col" in out:
            ncol = A.shape[1]
            basis = dict(key=_contact_key(packing.n, c), normal=c.normal,
                         col=out["col"][:ncol].reshape(len(cols), m),
                         slack=out["col"][ncol:], row=out["row"], types=len(cols))
    # Recover N and T from the cone-edge columns.
    parts = x.reshape(len(cols), m) * wbar
    N = sum(cn * p for (cn, _), p in zip(cols, parts))
    T = sum(ct * p for (_, ct), p in zip(cols, parts))
    N = np.maximum(N, 0.0)
    mu = float(np.tan(packing.theta))
    resid = A @ x * wbar + signed - rhs.ravel()
    per_disk = slack.reshape(n, dof).sum(axis=1)
    imbalance = np.zeros((n, 3))
    imbalance[:, :dof] = -signed.reshape(n, dof)
    unbalanced = float(slack.sum() / total)
    unstable = np.flatnonzero(per_disk > _SLACK_TOL * weight)
    stable = unstable.size == 0
    cert = None
    if stable:
        try:
            N, T, cert = _certified(packing, c, f, rotation, N, T, weight)
        except StabilityError:
            if not relaxed:
                raise
            # the interior point's forces do not prove it: the exact route decides
            return check(packing, rotation=rotation, loads=loads, time_limit=time_limit,
                         method=asked, contacts=c, warm=warm, exact=True)
    margin = N * mu + packing.cohesion - np.abs(T)
    timings["total"] = time.perf_counter() - t0
    return StabilityResult(stable=bool(stable), unbalanced=unbalanced, unstable=unstable,
                           slack=per_disk, imbalance=imbalance, i=c.i, j=c.j, normal=c.normal,
                           N=N, T=T, margin=margin,
                           rotation=rotation, status="feasible" if stable else "infeasible",
                           residual=float(np.abs(resid).sum() / total), total_weight=total,
                           timings=timings, exact=stable or not relaxed, certificate=cert,
                           _basis=basis)
