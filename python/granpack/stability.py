"""Static stability of a whole packing (SPEC section 7.1): can rigid disks with Coulomb contacts
(friction angle theta, cohesion C, no tension) hold the packing in equilibrium under its weight?

The check is a linear program solved with HiGHS. Its formulation, chosen for speed (see
bench/results/stability.md for the alternatives measured):

- Each contact's force is a combination of the two edges of its friction cone plus a bounded
  cohesive shear: ``N = a + b``, ``T = mu (a - b) + tau`` with ``a, b >= 0``, ``|tau| <= C``,
  ``mu = tan(theta)``. Every (N, T) with ``N >= 0, |T| <= mu N + C`` has this form and every
  such form satisfies it, so the Coulomb rows disappear: the LP has only the equilibrium rows
  (2 per disk, 3 with rotation "free") and bounded columns. With mu = 0 the column b is dropped,
  with C = 0 the column tau.
- A feasibility LP first (no objective). Only when it is infeasible is the L1 slack LP solved:
  ``min sum(s+ + s-)`` with ``A x + s+ - s- = b``; its optimum over the total weight is
  ``unbalanced``.
- The unstable disks are those whose equations carry slack (> 1e-9 of the disk's weight) in
  the optimal vertex HiGHS returns. The optimum is unique, that set is not: it is the one
  HiGHS's simplex finds, a deterministic function of the packing.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from . import _validate

ROTATIONS = ("locked", "free")
_OVERLAP_TOL = 1e-9  # relative to r_i + r_j (or r_i against a wall): beyond it, refuse
_SLACK_TOL = 1e-9    # relative to a disk's weight: its rows need slack
_FEAS_TOL = 1e-9     # HiGHS's primal feasibility tolerance, in units of each disk's weight


class StabilityError(RuntimeError):
    """HiGHS could not decide the LP (time limit, numerical trouble): the packing is not known
    to be stable or unstable."""


@dataclass(frozen=True, repr=False)
class StabilityResult:
    """The outcome of ``check``. Per contact (in the order of ``Packing.contacts()``): ``i``,
    ``j``, ``normal``, ``N`` (compression >= 0), ``T`` (tangential, along t = (-n_y, n_x)) and
    ``margin = N tan(theta) + C - |T|`` (>= 0 up to the LP tolerance). ``unstable`` lists the
    disks whose equilibrium rows needed slack; ``slack`` is each disk's total slack (a force).
    ``residual`` is the L1 norm of (applied loads + contact forces) over all disks and all
    equations, divided by the total weight: the LP's own accuracy (for a stable packing it is
    what the forces fail equilibrium by; for an unstable one it includes ``unbalanced``)."""

    stable: bool
    unbalanced: float
    unstable: np.ndarray
    slack: np.ndarray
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
                "timings": dict(self.timings)}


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


def _refuse_overlaps(packing, c) -> None:
    scale = np.where(c.j >= 0, packing.radii[c.i] + packing.radii[np.maximum(c.j, 0)],
                     packing.radii[c.i])
    over = -c.gap / scale
    if over.size and over.max() > _OVERLAP_TOL:
        k = int(np.argmax(over))
        what = f"disk {int(c.j[k])}" if c.j[k] >= 0 else {-1: "the floor", -2: "the left wall",
                                                           -3: "the right wall"}[int(c.j[k])]
        raise ValueError(f"packing: disk {int(c.i[k])} overlaps {what} by {float(-c.gap[k]):.3g} "
                         f"({float(over[k]):.3g} of the radii), the largest overlap; check needs "
                         "disks that touch but do not overlap")


def assemble(packing, contacts, rotation: str):
    """The equilibrium matrix (CSC, rows: fx, fy[, m/r] per disk; columns a, [b], [tau] per
    contact) in vectorised NumPy, and the column layout."""
    import scipy.sparse as sp

    n, m = packing.n, len(contacts)
    mu, C = float(np.tan(packing.theta)), packing.cohesion
    dof = 2 if rotation == "locked" else 3
    i, j = contacts.i, contacts.j
    nx, ny = contacts.normal[:, 0], contacts.normal[:, 1]
    # Force on disk i of unit N and unit T (on j: the opposite); moment/r of unit T: +1 on both.
    # Column "a" is N = 1, T = mu; "b" is N = 1, T = -mu; "tau" is T = 1.
    cols = [(1.0, mu), (1.0, -mu)] if mu > 0 else [(1.0, 0.0)]
    if C > 0:
        cols.append((0.0, 1.0))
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
        lower[-m:], upper[-m:] = -C, C
    return A, lower, upper, cols


_quiet = []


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


def _highs_solve(A, b, lower, upper, cost, time_limit, method):
    """Solve min cost x, A x = b, lower <= x <= upper with HiGHS; returns (status, x)."""
    import highspy

    h = _new_highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", float(time_limit))
    h.setOptionValue("primal_feasibility_tolerance", _FEAS_TOL)
    if method != "auto":
        h.setOptionValue("solver", method)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = A.shape[1], A.shape[0]
    lp.col_cost_ = np.asarray(cost, dtype=np.float64)
    lp.col_lower_, lp.col_upper_ = lower, upper
    lp.row_lower_ = lp.row_upper_ = b
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data
    h.passModel(lp)
    # HiGHS runs in its own thread (it releases the GIL) so that Ctrl-C can cancel it.
    thread = h.startSolve()
    try:
        while not h.wait(0.05)[0]:
            pass
    except KeyboardInterrupt:
        h.cancelSolve()
        h.wait()
        raise
    finally:
        thread.join()
    status = h.modelStatusToString(h.getModelStatus())
    x = np.asarray(h.getSolution().col_value) if status == "Optimal" else None
    return status, x


def check(packing, *, rotation: str = "locked", loads=None, time_limit: float = 3600.0,
          method: str = "auto", feasibility_first: bool = True, contacts=None) -> StabilityResult:
    """Is the packing statically stable (SPEC section 7.1)?

    rotation: "locked" (disks slide but never roll: the paper's assumption) or "free" (disks
    also roll: a moment equation per disk). loads: None (self-weight) or what
    ``granpack.loads.nodal`` takes (Loads or an (N, 3) array of Fx, Fy, M). theta, C and Gs come
    from the packing; the contacts are ``packing.contacts()`` (floor and walls included).
    method: HiGHS's "simplex", "ipm" or "auto" (its choice). feasibility_first=False solves the
    slack LP at once (the alternative measured in the benchmark). Raises StabilityError when
    HiGHS cannot decide the LP, ValueError on bad input or overlapping disks.
    """
    t0 = time.perf_counter()
    if rotation not in ROTATIONS:
        raise ValueError(f"rotation must be one of {ROTATIONS}, got {rotation!r}")
    if method not in ("auto", "simplex", "ipm"):
        raise ValueError(f"method must be 'auto', 'simplex' or 'ipm', got {method!r}")
    time_limit = _validate.real("time_limit", time_limit, lo=0, lo_open=True)
    if packing.n == 0:
        raise ValueError("packing has no disks: there is nothing to check")
    f = _weights_and_loads(packing, loads)
    c = packing.contacts() if contacts is None else contacts
    _refuse_overlaps(packing, c)
    A, lower, upper, cols = assemble(packing, c, rotation)
    n, m, dof = packing.n, len(c), A.shape[0] // packing.n
    weight = packing.gs * np.pi * packing.radii**2
    total = float(weight.sum())
    wbar = total / n  # forces in units of the mean weight ...
    row_w = np.repeat(weight, dof)  # ... and each disk's rows over its own weight, so that
    # HiGHS's tolerances are the same fraction of every disk's weight, small or large
    import scipy.sparse as sp

    As = (sp.diags(wbar / row_w) @ A).tocsc()
    rhs = -f[:, :dof].copy()
    if dof == 3:
        rhs[:, 2] /= packing.radii  # a moment equation over the radius: a force at the rim
    b = rhs.ravel() / row_w
    lo_s, up_s = lower / wbar, upper / wbar
    t1 = time.perf_counter()
    timings = {"assemble": t1 - t0}

    x = None
    if feasibility_first:
        status, x = _highs_solve(As, b, lo_s, up_s, np.zeros(A.shape[1]), time_limit, method)
        timings["feasibility"] = time.perf_counter() - t1
        if status not in ("Optimal", "Infeasible", "Primal infeasible or unbounded"):
            raise StabilityError(f"HiGHS could not decide the stability LP: status {status!r} "
                                 f"(time_limit={time_limit} s); the packing is not known to be stable")
    slack = signed = np.zeros(dof * n)
    if x is None:
        t2 = time.perf_counter()
        rows = A.shape[0]
        S = sp.hstack([As, sp.identity(rows, format="csc"), -sp.identity(rows, format="csc")],
                      format="csc")
        lo2 = np.concatenate([lo_s, np.zeros(2 * rows)])
        up2 = np.concatenate([up_s, np.full(2 * rows, np.inf)])
        cost = np.concatenate([np.zeros(A.shape[1]), row_w / total, row_w / total])
        status, y = _highs_solve(S, b, lo2, up2, cost, time_limit, method)
        timings["slack"] = time.perf_counter() - t2
        if status != "Optimal":
            raise StabilityError(f"HiGHS could not solve the slack LP: status {status!r} "
                                 f"(time_limit={time_limit} s); the packing is not known to be stable")
        x = y[:A.shape[1]]
        sp_, sm_ = y[A.shape[1]:A.shape[1] + rows] * row_w, y[A.shape[1] + rows:] * row_w
        slack, signed = sp_ + sm_, sp_ - sm_
    # Recover N and T from the cone-edge columns.
    parts = x.reshape(len(cols), m) * wbar
    N = sum(cn * p for (cn, _), p in zip(cols, parts))
    T = sum(ct * p for (_, ct), p in zip(cols, parts))
    N = np.maximum(N, 0.0)
    mu = float(np.tan(packing.theta))
    margin = N * mu + packing.cohesion - np.abs(T)
    resid = A @ x * wbar + signed - rhs.ravel()
    per_disk = slack.reshape(n, dof).sum(axis=1)
    unbalanced = float(slack.sum() / total)
    unstable = np.flatnonzero(per_disk > _SLACK_TOL * weight)
    stable = unstable.size == 0
    timings["total"] = time.perf_counter() - t0
    return StabilityResult(stable=bool(stable), unbalanced=unbalanced, unstable=unstable,
                           slack=per_disk, i=c.i, j=c.j, normal=c.normal, N=N, T=T, margin=margin,
                           rotation=rotation, status="feasible" if stable else "infeasible",
                           residual=float(np.abs(resid).sum() / total), total_weight=total,
                           timings=timings)
