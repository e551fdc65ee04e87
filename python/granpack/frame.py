"""Frame analysis of the contact network (SPEC section 5).

Every contact becomes a beam member between disk centres (to a floor or wall contact: a member of
length r from the centre to a fixed support at the contact point), with Hertz (normal) and
Mindlin (tangential) stiffness for an assumed contact force P:

    a = [3 (1 - nu) P R* / (4 G)]^(1/3),   K = 2 G a / (1 - nu),   L_t = 4 G a / (2 - nu)

and a section that makes EA/l = K and 12 EI/l^3 = L_t (E = 2 G (1 + nu), so A = K l / E and
I = L_t l^3 / (12 E)). The C++ core assembles the sparse symmetric stiffness (3 DOF per disk: u,
v, rotation; 2 for a truss), factors it once with Eigen's SimplicialLDLT after a fill-reducing
ordering, solves every load case and recovers the member end forces.

Sign conventions: x right, y up, rotations and moments counter-clockwise positive. Member axes
run from disk i towards j (or the support). ``N`` is the axial force, tension positive; ``V`` the
shear force at end j along the member's local y; ``M_i``, ``M_j`` the end moments the nodes exert
on the member. ``reactions`` are the forces (Fx, Fy, M) the supports exert on the packing, one
row per support member; with the applied loads they balance (``equilibrium_error``).
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import _core, _pardiso, _validate
from ._extras import need
from .contacts import REL_TOL, refuse_overlaps, tolerance
from .loads import (Load, PointLoad, SelfWeight, SideLoad, Surcharge, exposed, fig12,  # noqa: F401
                    nodal)

#: The fill-reducing orderings ``analyze`` takes (with ``METIS_ORDERINGS`` where the build found METIS).
ORDERINGS = ("auto", "disk-amd", "nd", "amd", "natural")
METIS_ORDERINGS = ("metis", "metis-dof")  # only where the build found METIS (cmeel-metis)
if _core.HAVE_METIS:
    ORDERINGS += METIS_ORDERINGS
#: The solvers ``analyze`` takes: Eigen's SimplicialLDLT (the default) and, where pypardiso is
#: installed, Intel MKL PARDISO.
SOLVERS = ("ldlt", "pardiso")
#: A pivot ratio max K_kk/D_kk above this is a FrameWarning (above 1e12: a ValueError).
PIVOT_WARN = 1e7
MAX_REFINE = 10  # = kMaxRefine in the core: a second step already adds nothing (measured)
MAX_CASE_ENTRIES = 2**27  # load cases x degrees of freedom solved at once: 2 GiB for f and u
#: The accuracy goals every solve is checked against (docs: "Numerical limits", Frames): above
#: any of them a FrameWarning names the likely cause.
RESIDUAL_GOAL, BACKWARD_GOAL, EQUILIBRIUM_GOAL = 1e-8, 1e-14, 1e-9
_TINY = np.finfo(np.float64).tiny


class FrameWarning(UserWarning):
    """The analysis finished but may be inaccurate.

    Raised as a warning for a pivot ratio above 1e7, or a residual, backward error or
    equilibrium error above its goal (the message names the likely cause).
    """


@dataclass
class FrameResult:
    """The result of ``analyze``: member forces, displacements, reactions and the solve's checks.

    Attributes
    ----------
    model : str
        "frame" or "truss".
    i, j : (M,) ndarray of int
        The member's disks; j < 0 is a support (``granpack.FLOOR``, ``LEFT_WALL``,
        ``RIGHT_WALL``).
    length, R_eff, a, K, L_t, E, A, I : (M,) ndarray of float
        Member properties (see ``members``).
    N, V, M_i, M_j : (M,) ndarray of float
        Axial force (tension positive), shear at end j along the member's local y, end moments.
    u : ndarray of float
        Per disk: (N, 3) u, v, rotation; (N, 2) for a truss; NaN for disks left out of a truss.
    loads : (N, 3) ndarray of float
        The applied nodal loads (Fx, Fy, M).
    reactions : ndarray of float
        One row per support member: Fx, Fy[, M], the forces the supports exert on the packing.
    support_member : ndarray of int
        The member index of each row of ``reactions``.
    residual, backward_error, equilibrium_error : float
        ``||Ku - f|| / ||f||``, ``||Ku - f|| / (||K|| ||u|| + ||f||)`` (inf-norms) and the
        imbalance of loads and reactions (``equilibrium_error``).
    residual_unrefined, backward_error_unrefined : float
        The same before iterative refinement.
    pivot_ratio : float
        max K_kk / D_kk of the factorisation (NaN with ``solver="pardiso"``).
    factor_nonzeros : int
        Entries of the factor L.
    excluded : ndarray of int
        Disks left out of a truss.
    lost_load : float
        The load on excluded disks.
    timings : dict
        Seconds per phase.
    """

    model: str
    i: np.ndarray
    j: np.ndarray
    length: np.ndarray
    R_eff: np.ndarray
    a: np.ndarray
    K: np.ndarray
    L_t: np.ndarray
    E: np.ndarray
    A: np.ndarray
    I: np.ndarray
    N: np.ndarray
    V: np.ndarray
    M_i: np.ndarray
    M_j: np.ndarray
    u: np.ndarray
    loads: np.ndarray
    reactions: np.ndarray
    support_member: np.ndarray
    residual: float
    backward_error: float
    equilibrium_error: float
    residual_unrefined: float
    backward_error_unrefined: float
    pivot_ratio: float
    factor_nonzeros: int
    excluded: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    lost_load: float = 0.0
    timings: dict = field(default_factory=dict)

    @property
    def n_members(self) -> int:
        """The number of members.
        """
        return int(self.i.size)

    def __repr__(self) -> str:
        return (f"FrameResult({self.model}, {self.u.shape[0]} disks, {self.n_members} members, "
                f"max compression {-self.N.min(initial=0):.4g}, max tension {self.N.max(initial=0):.4g}, "
                f"max |u| {np.nanmax(np.abs(self.u[:, :2]), initial=0):.3g}, "
                f"backward error {self.backward_error:.1e}, equilibrium error {self.equilibrium_error:.1e})")

    def summary(self) -> dict:
        """The result's scalars, for results files.

        Returns
        -------
        dict
            ``model``, ``members``, ``residual``, ``backward_error``, ``equilibrium_error``,
            ``pivot_ratio``, ``factor_nonzeros``, ``excluded`` (a count), ``max_compression``,
            ``max_tension`` and ``timings``.
        """
        return {"model": self.model, "members": self.n_members, "residual": self.residual,
                "backward_error": self.backward_error, "equilibrium_error": self.equilibrium_error,
                "pivot_ratio": self.pivot_ratio, "factor_nonzeros": self.factor_nonzeros,
                "excluded": int(self.excluded.size), "max_compression": float(-self.N.min(initial=0)),
                "max_tension": float(self.N.max(initial=0)), "timings": dict(self.timings)}


def _check(G, nu, P, supports, model, ordering, n_contacts):
    G = _validate.real("G", G, lo=0, lo_open=True)
    nu = _validate.real("nu", nu, lo=-1, hi=0.5, lo_open=True)
    try:
        P = np.asarray(P, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"P must be a positive number or an array of one force per contact, "
                         f"got {P!r:.80}") from None
    if P.ndim == 0:
        P = np.full(n_contacts, float(P))
    if P.shape != (n_contacts,):
        raise ValueError(f"P must be a number or an array of one force per contact "
                         f"({n_contacts}), got shape {P.shape}")
    bad = _validate.first_bad(~(P > 0) | ~np.isfinite(P))
    if bad is not None:
        raise ValueError(f"P must be positive and finite, got P[{bad}] = {float(P[bad])!r}")
    if supports not in ("fixed", "slide"):
        raise ValueError(f"supports must be 'fixed' or 'slide', got {supports!r}")
    if model not in ("frame", "truss"):
        raise ValueError(f"model must be 'frame' or 'truss', got {model!r}")
    if ordering in METIS_ORDERINGS and not _core.HAVE_METIS:
        raise ValueError(f"ordering={ordering!r} needs METIS, and this build of granpack was made "
                         "without it (cmeel-metis was not available at build time)")
    if ordering not in ORDERINGS:
        raise ValueError(f"ordering must be one of {ORDERINGS}, got {ordering!r}")
    return G, nu, P


def _check_packing(packing):
    """The frame does not trust its caller: a packing built by hand or loaded from a file could
    hold what the contact search and the core cannot handle."""
    c, r = np.asarray(packing.centers), np.asarray(packing.radii)
    if c.shape != (r.size, 2):
        raise ValueError(f"packing: centers must have shape ({r.size}, 2), got {c.shape}")
    bad = _validate.first_bad(~np.isfinite(c).all(1))
    if bad is not None:
        raise ValueError(f"packing: disk {bad} has a non-finite centre {tuple(c[bad].tolist())}")
    bad = _validate.first_bad(~(r > 0) | ~np.isfinite(r))
    if bad is not None:
        raise ValueError(f"packing: disk {bad} has radius {float(r[bad])!r} (must be positive and "
                         f"finite)")


def _frame_contacts(packing, contact_tol):
    tol = tolerance(packing, contact_tol)
    c = packing.contacts(tol)
    refuse_overlaps(packing, c, tol, "frame: packing")
    return c


def members(packing, *, G, nu, P, contact_tol=None, contacts=None):
    """Member properties of every contact, before any analysis.

    Parameters
    ----------
    packing : Packing
    G : float
        Shear modulus of the disks' material (force per length), > 0.
    nu : float
        Poisson's ratio, in (-1, 0.5].
    P : float or (M,) array_like
        The assumed contact force of the Hertz-Mindlin stiffness (the paper's one P for all
        contacts), or one per contact in the order of ``packing.contacts()``; > 0.
    contact_tol : float, optional
        As for ``analyze``.
    contacts : Contacts, optional
        ``packing.contacts(contact_tol)`` when not given (then overlaps deeper than it are
        refused).

    Returns
    -------
    dict of ndarray
        Per contact: ``i``, ``j``, ``kind``, ``length`` (r_i + r_j, or r_i to a support; centre
        to centre, or to the contact point, where the gap exceeds 1e-9 of it),
        ``R_eff`` (R*), ``a`` (contact radius), ``K``, ``L_t``, ``E``, ``A``, ``I``.

    Raises
    ------
    ValueError
        Bad parameters, or a stiffness product outside double precision (naming the product,
        the contact and the inputs).

    Examples
    --------
    >>> import granpack
    >>> from granpack import frame, loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> props = frame.members(m, G=1e6, nu=0.3, P=0.01)
    >>> bool((props["K"] > 0).all())
    True
    """
    c = contacts
    if c is None:
        _check_packing(packing)
        c = _frame_contacts(packing, contact_tol)
    G, nu, P = _check(G, nu, P, "fixed", "frame", "nd", len(c))
    r = packing.radii
    disk = c.j >= 0
    ri, rj = r[c.i], r[np.where(disk, c.j, 0)]
    with np.errstate(all="ignore"):  # every step is checked below, naming what left the range
        r_eff = np.where(disk, ri * (rj / (ri + rj)), ri)  # R* = r against a wall or the floor
        # SPEC 5: r_i + r_j (r_i to a support) for disks that touch; a soft packing read with a
        # larger contact_tol has its members from centre to centre (to the support's contact
        # point): shorter by the overlap, longer by the gap, so the frame keeps its geometry
        length = np.where(disk, ri + rj, ri)
        length = np.where(np.abs(c.gap) > REL_TOL * length, length + c.gap, length)
        pr = P * r_eff  # constants applied last, so only a real overflow of a product fails
        x = 0.75 * (1 - nu) * pr / G
        a = np.cbrt(x)
        Ga = G * a
        K = 2 / (1 - nu) * Ga
        L_t = 4 / (2 - nu) * Ga
        E = 2 * G * (1 + nu)
        entry = L_t * length**2  # the largest entry of a member's stiffness (rotation)
        A, I = K * length / E, L_t * length**3 / (12 * E)
    for name, v in (("R* = r_i r_j / (r_i + r_j)", r_eff), ("length", length), ("P * R*", pr), ("3 (1 - nu) P R* / (4 G)", x), ("G * a", Ga),
                    ("K = 2 G a / (1 - nu)", K),
                    ("L_t = 4 G a / (2 - nu)", L_t), ("L_t * length^2", entry), ("E", E),
                    ("A = K length / E", A), ("I = L_t length^3 / (12 E)", I)):
        _in_range(name, v, c, G, nu, P)
    return {"contacts": c, "i": c.i, "j": c.j, "normal": c.normal, "length": length,
            "R_eff": r_eff, "a": a, "K": K, "L_t": L_t, "E": np.full(K.size, E),
            "A": A, "I": I}


def _in_range(name, v, c, G, nu, P):
    """A ValueError naming the product that over- or underflowed, its contact and its inputs."""
    v = np.atleast_1d(v)
    bad = _validate.first_bad(~np.isfinite(v) | (np.abs(v) < _TINY))
    if bad is None:
        return
    what = "overflows" if not np.isfinite(v[bad]) or abs(v[bad]) >= 1 else "underflows"
    k = bad if v.size == P.size else 0
    where, p_k = "", ""
    if len(c):
        other = f"disk {int(c.j[k])}" if c.j[k] >= 0 else f"the {c.kind[k]}"
        where, p_k = f" at contact {k} (disk {int(c.i[k])} and {other})", f", P = {float(P[k]):.3g}"
    raise ValueError(f"{name} {what} double precision{where}: {float(v[bad]):.3g} with G = {G:.3g}, "
                     f"nu = {nu}{p_k}; choose units that bring G and P closer to the disk sizes")


def analyze(packing, *, G, nu, P, loads=None, supports="fixed", model="frame", ordering="auto",
            scaling=False, refine=1, contact_tol=None, solver="ldlt") -> FrameResult:
    """Analyse the packing's contact network as a beam frame under one load case.

    See the module docstring for the member properties and sign conventions.

    Parameters
    ----------
    packing : Packing
    G : float
        Shear modulus of the disks' material (force per length), > 0.
    nu : float
        Poisson's ratio, in (-1, 0.5].
    P : float or (M,) array_like
        The assumed contact force of the Hertz-Mindlin stiffness (the paper's one P for all
        contacts), or one per contact in the order of ``packing.contacts()``; > 0.
    loads : Load, list of Load or (N, 3) array_like, optional
        None: self-weight.
    supports : {"fixed", "slide"}, default "fixed"
        "fixed": every floor and wall contact clamped; "slide": wall contacts carry only the
        normal force (the floor stays fixed).
    model : {"frame", "truss"}, default "frame"
        "frame": 3 DOF per disk; "truss": axial members only, 2 DOF per disk; disks without two
        non-collinear members are left out, recursively, and reported in ``excluded``.
    ordering : str, default "auto"
        The fill-reducing order given to SimplicialLDLT: "disk-amd" (AMD on the disk graph, a
        disk's DOFs kept together), "nd" (geometric nested dissection on the disk centres, AMD
        inside small subdomains), "auto" (disk-amd on tree-like frictional packings; on dense
        ones, where its symbolic factor of the disk graph holds more than 10 entries per disk,
        METIS too, and whichever a symbolic analysis predicts fewer flops for; without METIS,
        the less fill of disk-amd and nd), "amd" (Eigen's AMD on the DOF graph), "natural"
        (the disks' own order, for an order computed elsewhere: renumber the packing's disks by
        it), "metis" (METIS nested dissection of the disk graph) or "metis-dof" (METIS on the
        DOF graph, through Eigen's MetisOrdering); the two METIS orders exist where the build
        found the cmeel-metis wheel (``granpack._core.HAVE_METIS``).
    scaling : bool, default False
        Factor D^-1/2 K D^-1/2 (D = diag K) instead of K (off by default: measured, it does not
        improve the residual here).
    refine : int, default 1
        Steps of iterative refinement with long-double residuals, 0 to 10 (one by default:
        measured, it lowers the backward error up to tenfold on the stiff cases; a second step
        adds nothing).
    contact_tol : float, optional
        The contact tolerance (see ``granpack.contacts.find``): gaps within it are contacts,
        deeper overlaps are refused. Default: the packing's own (``Packing.contact_tol``).
    solver : {"ldlt", "pardiso"}, default "ldlt"
        "ldlt": Eigen's SimplicialLDLT in the core, the reference. "pardiso": Intel MKL
        PARDISO (supernodal, multithreaded; ``pip install 'granpack[pardiso]'``), which orders
        the matrix itself (``ordering`` must stay "auto", ``scaling`` False) and reports no
        pivot ratio (``pivot_ratio`` is NaN; the accuracy goals are checked as always). It pays
        on dense frames: bench/results/frame-solvers.md. Ctrl-C takes effect when its
        factorisation returns.

    Returns
    -------
    FrameResult

    Raises
    ------
    ValueError
        Bad parameters; a singular frame (a disk not connected to a support, named; a zero or
        negative pivot, a mechanism; or a pivot ratio max K_kk/D_kk above 1e12); stiffness
        products or displacements outside double precision, or non-finite results (the message
        says which).

    Warns
    -----
    FrameWarning
        A pivot ratio above 1e7, or a solve that misses an accuracy goal (``BACKWARD_GOAL``,
        ``RESIDUAL_GOAL``, ``EQUILIBRIUM_GOAL``), naming the likely cause; also a displacement
        beyond the small displacements of a linear analysis.

    Notes
    -----
    The GIL is released during assembly, factorisation and solves; Ctrl-C stops the C++ work
    at its next safe point (see the docs, "Numerical limits").

    Examples
    --------
    >>> import granpack
    >>> from granpack import frame, loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> res = frame.analyze(m, G=1e6, nu=0.3, P=0.01)
    >>> res.n_members == len(m.contacts()), bool(res.equilibrium_error < frame.EQUILIBRIUM_GOAL)
    (True, True)
    """
    return analyze_cases(packing, {"case": loads}, G=G, nu=nu, P=P, supports=supports,
                         model=model, ordering=ordering, scaling=scaling, refine=refine,
                         contact_tol=contact_tol, solver=solver)["case"]


def analyze_cases(packing, cases: dict, *, G, nu, P, supports="fixed", model="frame",
                  ordering="auto", scaling=False, refine=1, contact_tol=None,
                  solver="ldlt") -> dict:
    """Several load cases on one factorisation.

    Parameters
    ----------
    packing : Packing
    cases : dict
        Name -> loads (as ``loads`` of ``analyze``; None is self-weight).
    G : float
        Shear modulus of the disks' material (force per length), > 0.
    nu : float
        Poisson's ratio, in (-1, 0.5].
    P : float or (M,) array_like
        The assumed contact force of the Hertz-Mindlin stiffness (the paper's one P for all
        contacts), or one per contact in the order of ``packing.contacts()``; > 0.
    supports : {"fixed", "slide"}, default "fixed"
        "fixed": every floor and wall contact clamped; "slide": wall contacts carry only the
        normal force (the floor stays fixed).
    model : {"frame", "truss"}, default "frame"
        "frame": 3 DOF per disk; "truss": axial members only, 2 DOF per disk; disks without two
        non-collinear members are left out, recursively, and reported in ``excluded``.
    ordering : str, default "auto"
        The fill-reducing order given to SimplicialLDLT: "disk-amd" (AMD on the disk graph, a
        disk's DOFs kept together), "nd" (geometric nested dissection on the disk centres, AMD
        inside small subdomains), "auto" (disk-amd on tree-like frictional packings; on dense
        ones, where its symbolic factor of the disk graph holds more than 10 entries per disk,
        METIS too, and whichever a symbolic analysis predicts fewer flops for; without METIS,
        the less fill of disk-amd and nd), "amd" (Eigen's AMD on the DOF graph), "natural"
        (the disks' own order, for an order computed elsewhere: renumber the packing's disks by
        it), "metis" (METIS nested dissection of the disk graph) or "metis-dof" (METIS on the
        DOF graph, through Eigen's MetisOrdering); the two METIS orders exist where the build
        found the cmeel-metis wheel (``granpack._core.HAVE_METIS``).
    scaling : bool, default False
        Factor D^-1/2 K D^-1/2 (D = diag K) instead of K (off by default: measured, it does not
        improve the residual here).
    refine : int, default 1
        Steps of iterative refinement with long-double residuals, 0 to 10 (one by default:
        measured, it lowers the backward error up to tenfold on the stiff cases; a second step
        adds nothing).
    contact_tol : float, optional
        The contact tolerance (see ``granpack.contacts.find``): gaps within it are contacts,
        deeper overlaps are refused. Default: the packing's own (``Packing.contact_tol``).
    solver : {"ldlt", "pardiso"}, default "ldlt"
        "ldlt": Eigen's SimplicialLDLT in the core, the reference. "pardiso": Intel MKL
        PARDISO (supernodal, multithreaded; ``pip install 'granpack[pardiso]'``), which orders
        the matrix itself (``ordering`` must stay "auto", ``scaling`` False) and reports no
        pivot ratio (``pivot_ratio`` is NaN; the accuracy goals are checked as always). It pays
        on dense frames: bench/results/frame-solvers.md. Ctrl-C takes effect when its
        factorisation returns.

    Returns
    -------
    dict of FrameResult
        One per case, by name.

    Raises
    ------
    ValueError
        Bad parameters; a singular frame (a disk not connected to a support, named; a zero or
        negative pivot, a mechanism; or a pivot ratio max K_kk/D_kk above 1e12); stiffness
        products or displacements outside double precision, or non-finite results (the message
        says which).

    Warns
    -----
    FrameWarning
        A pivot ratio above 1e7, or a solve that misses an accuracy goal (``BACKWARD_GOAL``,
        ``RESIDUAL_GOAL``, ``EQUILIBRIUM_GOAL``), naming the likely cause; also a displacement
        beyond the small displacements of a linear analysis.

    Examples
    --------
    >>> import granpack
    >>> from granpack import frame, loads
    >>> m = granpack.pack(100, "M", theta=0.4, seed=0)
    >>> cases = frame.analyze_cases(m, {"weight": None, "fig12": loads.fig12()}, G=1e6, nu=0.3, P=0.01)
    >>> sorted(cases)
    ['fig12', 'weight']
    """
    if not isinstance(cases, dict) or not cases:
        raise ValueError(f"cases must be a non-empty dict of name -> loads, got {cases!r:.80}")
    refine = _validate.integer("refine", refine, lo=0)
    if refine > MAX_REFINE:
        raise ValueError(f"refine must be <= {MAX_REFINE} (a second step already adds nothing), "
                         f"got {refine!r}")
    if not isinstance(scaling, bool):
        raise ValueError(f"scaling must be True or False, got {scaling!r}")
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if solver == "pardiso":
        if ordering != "auto" or scaling:
            raise ValueError(f"solver='pardiso' orders and scales the matrix itself: leave "
                             f"ordering='auto' and scaling=False (got ordering={ordering!r}, "
                             f"scaling={scaling!r})")
        need("pypardiso")
    if packing.n == 0:
        raise ValueError("the packing has no disks: nothing to analyse")
    _check_packing(packing)
    if len(cases) * packing.n * 3 > MAX_CASE_ENTRIES:  # loads and displacements, all at once
        raise ValueError(f"cases: {len(cases)} load cases on {packing.n} disks need about "
                         f"{2 * 8 * len(cases) * packing.n * 3 / 2**30:.3g} GiB at once (at most "
                         f"{MAX_CASE_ENTRIES} values); analyse them in batches")
    t0 = time.perf_counter()
    contacts = _frame_contacts(packing, contact_tol)
    t_contacts = time.perf_counter() - t0
    G, nu, P = _check(G, nu, P, supports, model, ordering, len(contacts))
    mem = members(packing, G=G, nu=nu, P=P, contacts=contacts)
    f_all = {name: nodal(packing, loads) for name, loads in cases.items()}
    truss = model == "truss"
    i, j, n = mem["i"], mem["j"], mem["normal"]
    axial = np.full(i.size, truss) | ((supports == "slide") & (j <= _core.LEFT_WALL))
    nodes = np.arange(packing.n)
    keep = np.ones(i.size, bool)
    excluded = np.zeros(0, np.int64)
    if truss:
        excluded, keep = _core.prune_truss(packing.n, packing.centers[:, 0], packing.centers[:, 1],
                                           i, j, n[:, 0], n[:, 1])
        excluded, keep = np.asarray(excluded, np.int64), np.asarray(keep, bool)
        nodes = np.setdiff1d(nodes, excluded)
    if nodes.size == 0:
        raise ValueError("no disk can carry load in this truss: every disk was left out")
    new_id = np.full(packing.n, -1, np.int64)
    new_id[nodes] = np.arange(nodes.size)
    ik = new_id[i[keep]]
    jk = np.where(j[keep] >= 0, new_id[np.where(j[keep] >= 0, j[keep], 0)], j[keep])
    t1 = time.perf_counter()
    try:
        frame = _core.Frame(nodes.size, packing.centers[nodes, 0], packing.centers[nodes, 1], ik, jk,
                            n[keep, 0], n[keep, 1], mem["length"][keep], mem["K"][keep],
                            mem["L_t"][keep], axial[keep].astype(np.uint8), truss,
                            "natural" if solver == "pardiso" else ordering, scaling, refine,
                            factor=solver == "ldlt")
    except ValueError as e:  # std::domain_error: a singular frame; speak in original disk ids
        raise ValueError(_renumber(str(e), nodes)) from None
    if frame.pivot_ratio > PIVOT_WARN:
        warnings.warn(f"frame is ill-conditioned: pivot ratio {frame.pivot_ratio:.3g} at disk "
                      f"{int(nodes[frame.worst_pivot_disk])} (results may be inaccurate)",
                      FrameWarning, stacklevel=2)
    d = 2 if truss else 3
    names = list(f_all)

    F = np.column_stack([f_all[k][nodes, :d].reshape(-1) for k in names])
    timings, factor_nonzeros = dict(frame.timings), frame.factor_nonzeros
    if solver == "pardiso":
        U, rep, outside = _pardiso.solve(frame, F, refine)
        timings["factorise"] = outside["factorise"]  # PARDISO's analysis included
        factor_nonzeros = outside["factor_nonzeros"]
    else:
        U, rep = frame.solve(F)
    t_solve = time.perf_counter()
    out = {}
    for col, name in enumerate(names):
        u = U[:, col]
        _check_displacements(name, u, F[:, col], mem["K"][keep])
        force = frame.forces(u)
        for key in ("N", "V", "M_i", "M_j", "reactions"):
            if not np.all(np.isfinite(force[key])):
                raise ValueError(f"load case {name!r}: member forces ({key}) overflow double "
                                 f"precision: the loads (max |f| = {np.abs(F[:, col]).max():.3g}) "
                                 f"are too large; choose smaller load units")
        sup = np.flatnonzero(jk < 0)
        reactions = force["reactions"][sup][:, :d]
        u_all = np.full((packing.n, d), np.nan)
        u_all[nodes] = u.reshape(-1, d)
        f = f_all[name]
        res = FrameResult(
            model=model, i=i[keep], j=j[keep], length=mem["length"][keep], R_eff=mem["R_eff"][keep],
            a=mem["a"][keep], K=mem["K"][keep], L_t=mem["L_t"][keep] * ~axial[keep],
            E=mem["E"][keep], A=mem["A"][keep], I=mem["I"][keep] * ~axial[keep],
            N=force["N"], V=force["V"], M_i=force["M_i"], M_j=force["M_j"], u=u_all, loads=f,
            reactions=reactions, support_member=sup, residual=rep["residual"][col],
            backward_error=rep["backward_error"][col],
            equilibrium_error=0.0, residual_unrefined=rep["residual_unrefined"][col],
            backward_error_unrefined=rep["backward_error_unrefined"][col],
            pivot_ratio=frame.pivot_ratio, factor_nonzeros=factor_nonzeros,
            excluded=excluded,
            lost_load=_lost_load(name, f[excluded]),
            timings={"contacts": t_contacts, **timings,
                     "solve": (t_solve - t1) - sum(timings.values())})
        res.equilibrium_error = equilibrium_error(packing, res)
        _warn_inaccurate(name, res, frame, nodes, d, stacklevel=3)
        _warn_large_displacement(packing, res, name if len(names) > 1 else None)
        out[name] = res
    return out


def _lost_load(name, f):
    """The loads on disks a truss left out (sum of magnitudes); it must be a number too."""
    with np.errstate(over="ignore"):
        lost = float(np.abs(f).sum())
    if not math.isfinite(lost):
        raise ValueError(f"load case {name!r}: the load on the disks left out of the truss "
                         f"overflows double precision when added up; choose smaller load units")
    return lost


def _check_displacements(name, u, f, K):
    """Non-finite or underflowed displacements are errors that say why."""
    f_max = float(np.abs(f).max(initial=0.0))
    if not np.all(np.isfinite(u)):
        raise ValueError(f"load case {name!r}: displacements overflow double precision: loads up to "
                         f"{f_max:.3g} against member stiffnesses down to {K.min():.3g} "
                         f"(u ~ f / K); choose units with smaller loads or a larger G")
    u_max = float(np.abs(u).max(initial=0.0))
    if f_max > 0 and u_max < _TINY / np.finfo(np.float64).eps:  # their rounding is subnormal
        raise ValueError(f"load case {name!r}: displacements underflow double precision (max |u| = "
                         f"{u_max:.3g}, below {_TINY / np.finfo(np.float64).eps:.3g}): loads up to {f_max:.3g} against member stiffnesses up to "
                         f"{K.max():.3g} (u ~ f / K); choose units with larger loads or a smaller G")


def _warn_inaccurate(name, res, frame, nodes, d, stacklevel):
    """A FrameWarning for each accuracy goal the solve missed, with the likely cause."""
    missed = [f"{label} {value:.2g} (goal {goal:g})" for label, value, goal in (
        ("backward error", res.backward_error, BACKWARD_GOAL),
        ("relative residual", res.residual, RESIDUAL_GOAL),
        ("equilibrium error", res.equilibrium_error, EQUILIBRIUM_GOAL)) if not value <= goal]
    if not missed:
        return
    if not res.backward_error <= BACKWARD_GOAL:
        where = (f"pivot ratio {frame.pivot_ratio:.3g} at disk {int(nodes[frame.worst_pivot_disk])}"
                 if frame.worst_pivot_disk >= 0 else "PARDISO reports no pivot ratio")
        cause = (f"the factorisation lost accuracy: the stiffness is ill-conditioned ({where}), "
                 f"likely a near-mechanism or a near-tangent contact chain")
    else:
        amp = res.residual / max(res.backward_error, 1e-300)
        far = int(np.nanargmax(np.abs(res.u[:, :2]).max(1)))
        cause = (f"the solve is backward stable but the displacements are large against the loads "
                 f"over the stiffness ((||K|| ||u|| + ||f||) / ||f|| ~ {amp:.2g}, largest at disk "
                 f"{far}): a slender, cantilever-like part of the frame (e.g. a tall column or "
                 f"chain of perched disks), where rounding u to double alone leaves this error")
    warnings.warn(f"load case {name!r}: {', '.join(missed)}: {cause}", FrameWarning,
                  stacklevel=stacklevel + 1)


def _warn_large_displacement(packing, res: FrameResult, case) -> None:
    """The analysis is linear (small displacements): a disk that moves by more than its own
    radius is outside its range, and the forces then mean little."""
    u = np.hypot(res.u[:, 0], res.u[:, 1])
    ratio = np.where(np.isfinite(u), u / packing.radii, 0.0)
    k = int(np.argmax(ratio)) if ratio.size else 0
    if ratio.size and ratio[k] > 1.0:
        where = f" (case {case!r})" if case else ""
        warnings.warn(f"frame displacement{where} of disk {k} is {u[k]:.3g}, {ratio[k]:.3g} times "
                      "its radius: beyond the small displacements of this linear analysis (with "
                      "one P for all contacts the forces do not depend on G or P, and displacements "
                      "scale as G^-2/3 P^-1/3)", FrameWarning, stacklevel=3)


def equilibrium_error(packing, res: FrameResult) -> float:
    """Relative imbalance of the applied loads and the reactions.

    The resultant force over the sum of the forces' magnitudes, and the resultant moment (about
    the packing's mean centre) over the sum of the magnitudes of its terms (x Fy, y Fx, M); the
    larger of the two. Forces are scaled by a power of two first, so that loads near the top of
    double precision cannot overflow the sums.

    Parameters
    ----------
    packing : Packing
    res : FrameResult

    Returns
    -------
    float
    """
    keep = np.ones(packing.n, bool)
    keep[res.excluded] = False
    origin = packing.centers.mean(0)
    c, f = packing.centers[keep] - origin, res.loads[keep]
    d = res.reactions.shape[1]
    sup_i = res.i[res.support_member]
    point = (packing.centers[sup_i] - origin
             + res.length[res.support_member, None] * _support_normal(res.j[res.support_member]))
    R = res.reactions
    big = max(float(np.abs(f).max(initial=0.0)), float(np.abs(R).max(initial=0.0)))
    if not math.isfinite(big):
        return math.nan
    s = math.ldexp(1.0, -math.frexp(big)[1]) if big > 0 else 1.0  # exact: a power of two
    f, R = f * s, R * s
    fx, fy = f[:, 0].sum() + R[:, 0].sum(), f[:, 1].sum() + R[:, 1].sum()
    terms = [c[:, 0] * f[:, 1], -c[:, 1] * f[:, 0], point[:, 0] * R[:, 1], -point[:, 1] * R[:, 0]]
    if getattr(packing, "periodic", False):
        terms.append(_seam_moments(packing, res) * s)
    if d == 3:
        terms += [f[:, 2], R[:, 2]]
    moment = sum(float(t.sum()) for t in terms)
    scale_f = np.abs(f[:, :2]).sum() + np.abs(R[:, :2]).sum()
    scale_m = sum(float(np.abs(t).sum()) for t in terms)
    if scale_f == 0 and scale_m == 0:
        return 0.0
    return float(max(math.hypot(fx, fy) / scale_f if scale_f > 0 else 0.0,
                     abs(moment) / scale_m if scale_m > 0 else 0.0))


def _seam_moments(packing, res) -> np.ndarray:
    """Periodic: the moment, about any point, of the members that cross the seam. A member
    from disk i to the image of j s periods over (x_j + s W) puts its end force F on j at x_j,
    not at the image: the loads' moment is then balanced by s W F_y, not by zero."""
    i, j = res.i, res.j
    disk = j >= 0
    jj = np.where(disk, j, 0)
    dx = packing.centers[jj, 0] - packing.centers[i, 0]
    s = np.where(disk, -np.round(dx / packing.width), 0.0)  # x_j + s W: the image j touches
    d = np.column_stack([dx + s * packing.width, packing.centers[jj, 1] - packing.centers[i, 1]])
    n = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), np.finfo(float).tiny)[:, None]
    fy = n[:, 1] * res.N + n[:, 0] * res.V  # the member end force at j, y component
    return np.where(s != 0, s * packing.width * fy, 0.0)


def _support_normal(j):
    out = np.zeros((j.size, 2))
    out[j == _core.FLOOR] = (0.0, -1.0)
    out[j == _core.LEFT_WALL] = (-1.0, 0.0)
    out[j == _core.RIGHT_WALL] = (1.0, 0.0)
    return out


def _renumber(message: str, nodes: np.ndarray) -> str:
    """Frame errors name node indices; give the packing's disk ids instead."""
    import re

    def sub(m):
        return f"{m.group(1)}{int(nodes[int(m.group(2))])}"

    message = re.sub(r"(disks? )(\d+)", sub, message)
    return re.sub(r"(, )(\d+)(?=[,) ])", sub, message) if "connected" in message else message
