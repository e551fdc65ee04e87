"""granpack.stability.check: the closed cases of SPEC 7.1, agreement with the independent oracle
on random packings, and bad input."""
import math

import numpy as np
import pytest

import granpack
from granpack import stability
from granpack.oracle import stability as oracle
from helpers import random_scene


def make(centers, radii, *, width=1.0, theta=0.0, cohesion=0.0, walls=True, gs=1.0):
    n = len(radii)
    params = dict(width=width, theta=theta, cohesion=cohesion, gs=gs, walls=walls, n=n)
    return granpack.Packing(np.asarray(centers, float), np.asarray(radii, float),
                            np.zeros(n, np.int8), np.full((n, 2), granpack.NO_SUPPORT), params)


def perched(a, *, theta=0.0, cohesion=0.0):
    """A small disk resting on a big one at angle a from its top; the big one sits on the floor
    clamped between the walls of a box of its own width, so only the small disk's contact is
    in question."""
    R, r = 0.5, 0.02
    top = (R + (R + r) * math.sin(a), R + (R + r) * math.cos(a))
    return make([(R, R), top], [R, r], width=2 * R, theta=theta, cohesion=cohesion)


@pytest.mark.parametrize("theta", [0.0, 0.2, 0.4, 1.0])
def test_one_disk_on_one_disk_locked_is_the_papers_rule(theta):
    eps = 1e-6
    for a in (max(theta - eps, 0.0), theta + eps):
        res = stability.check(perched(a, theta=theta))
        assert res.stable == (math.tan(a) <= math.tan(theta)), (theta, a, res)
        if res.stable:
            assert res.unbalanced == 0.0
        else:
            assert res.unbalanced > 0 and 1 in res.unstable.tolist()


def test_one_disk_on_one_disk_with_cohesion():
    W = math.pi * 0.02 ** 2
    for theta in (0.0, 0.3):
        C = 0.2 * W
        # stable iff tan a <= tan theta + C / (W cos a): find a* by bisection, test either side
        f = lambda a: math.tan(a) - math.tan(theta) - C / (W * math.cos(a))  # noqa: E731
        lo, hi = 0.0, 1.4
        for _ in range(100):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if f(mid) <= 0 else (lo, mid)
        assert stability.check(perched(lo - 1e-6, theta=theta, cohesion=C)).stable
        assert not stability.check(perched(lo + 1e-6, theta=theta, cohesion=C)).stable
        assert not stability.check(perched(lo + 1e-6, theta=theta, cohesion=0.0)).stable


@pytest.mark.parametrize("theta", [0.0, 0.4, 1.0])
def test_one_disk_on_one_disk_free_rolls_unless_on_top(theta):
    assert stability.check(perched(0.0, theta=theta), rotation="free").stable
    for a in (1e-4, 0.1, 0.3):
        assert not stability.check(perched(a, theta=theta), rotation="free").stable
        if a < theta:
            assert stability.check(perched(a, theta=theta), rotation="locked").stable


def hexagonal(k=6, rows=5, r=0.05):
    centers = []
    for row in range(rows):
        y = r + row * math.sqrt(3) * r
        xs = [r + 2 * r * i for i in range(k)] if row % 2 == 0 else [2 * r * (i + 1) for i in range(k - 1)]
        centers += [(x, y) for x in xs]
    return centers, [r] * len(centers), 2 * r * k


@pytest.mark.parametrize("theta", [0.0, 0.2, 0.6, 1.2])
@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_hexagonal_lattice_in_its_box_is_stable(theta, rotation):
    c, r, w = hexagonal()
    res = stability.check(make(c, r, width=w, theta=theta), rotation=rotation)
    assert res.stable and res.unbalanced == 0.0
    assert res.residual <= 1e-9
    assert np.all(res.N >= 0) and np.all(res.margin >= -1e-9 * res.N.max())


def cradle(gap, theta):
    r = 0.05
    dx = r + gap
    centers = [(0.5 - dx, r), (0.5 + dx, r), (0.5, r + math.sqrt(4 * r * r - dx * dx))]
    return make(centers, [r] * 3, theta=theta)


def test_cradled_between_two_floor_disks_with_a_gap():
    gap = 0.02
    res = stability.check(cradle(gap, 0.0))
    assert not res.stable
    # Frictionless: the top disk pushes each floor disk outwards by (W/2) tan(alpha), which
    # nothing balances: that is the imbalance, with its sign, and the top disk has none.
    W = math.pi * 0.05**2
    push = W / 2 * math.tan(math.asin((0.05 + gap) / 0.1))
    assert res.imbalance.ravel() == pytest.approx([-push, 0, 0, push, 0, 0, 0, 0, 0], abs=1e-12)
    assert res.unbalanced == pytest.approx(2 * push / (3 * W), abs=1e-12)
    # Locked, equal disks: the contact force on a floor disk leans at most theta from the line
    # of centres (at alpha from the vertical), so it pushes (W/2) tan(alpha - theta) sideways
    # against a floor friction of tan(theta) 3W/2: stable iff tan(alpha - theta) <= 3 tan(theta).
    alpha = math.asin((0.05 + gap) / 0.1)
    lo, hi = 0.0, alpha
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if math.tan(alpha - mid) > 3 * math.tan(mid) else (lo, mid)
    need = hi
    assert not stability.check(cradle(gap, need - 1e-6)).stable
    assert stability.check(cradle(gap, need + 1e-6)).stable
    assert stability.check(cradle(gap, 1.2), rotation="free").stable
    assert not stability.check(cradle(gap, 0.0), rotation="free").stable


def test_forces_of_a_stable_packing_are_admissible():
    p = granpack.pack(200, "G", theta=0.6, seed=3)
    res = stability.check(p)
    for rot in ("locked",):
        res = stability.check(p, rotation=rot, feasibility_first=False)
        assert res.N.size == len(p.contacts())
        assert np.all(res.N >= 0)
        assert np.all(res.margin >= -1e-9 * (res.N.max() + 1))
        assert res.residual <= 1e-9


def test_agrees_with_the_oracle_on_random_packings():
    rng = np.random.default_rng(2024)
    seen = {True: 0, False: 0}
    for _ in range(120):
        r, x, kw = random_scene(rng, 40)
        p = granpack.deposit(r, x, **kw)
        for rot in ("locked", "free"):
            stable, unbalanced = oracle.check(p, rot)
            for method in ("auto", "dual"):  # the slack LP directly and through its dual
                res = stability.check(p, rotation=rot, method=method)
                assert res.stable == stable, (kw, rot, method, res, unbalanced)
                assert abs(res.unbalanced - unbalanced) <= 1e-9, (kw, rot, method, res, unbalanced)
                assert res.unstable.size == 0 if stable else res.unstable.size > 0
                assert res.residual <= res.unbalanced + 1e-9
            seen[stable] += 1
    assert seen[True] > 20 and seen[False] > 20, seen


def test_feasibility_first_and_slack_only_agree():
    p = granpack.pack(300, "S", theta=0.4, seed=5)
    for rot in ("locked", "free"):
        a = stability.check(p, rotation=rot)
        b = stability.check(p, rotation=rot, feasibility_first=False, method="ipm")
        assert a.stable == b.stable and abs(a.unbalanced - b.unbalanced) <= 1e-9
        for warm in (True, False):  # the simplex from the supports' basis, and from HiGHS's own
            c = stability.check(p, rotation=rot, method="simplex", warm_start=warm)
            assert c.stable == a.stable and abs(c.unbalanced - a.unbalanced) <= 1e-9
            assert c.residual <= 1e-9


def test_bad_input():
    p = granpack.pack(20, "S", seed=0)
    with pytest.raises(ValueError, match="rotation"):
        stability.check(p, rotation="rolling")
    loads = np.zeros((p.n, 3))
    loads[3, 1] = np.nan
    with pytest.raises(ValueError, match="loads"):
        stability.check(p, loads=loads)
    with pytest.raises(ValueError, match="no disks"):
        stability.check(p.first(0))
    with pytest.raises(ValueError, match="method"):
        stability.check(p, method="barrier")
    bad = make([(0.3, 0.05), (0.37, 0.05)], [0.05, 0.05])
    with pytest.raises(ValueError, match="overlaps disk 1 by 0.03"):
        stability.check(bad)
    with pytest.raises(ValueError, match="time_limit must be a real number, got '1'"):
        stability.check(p, time_limit="1")
    with pytest.raises(ValueError, match=r"method must be one of .* got array"):
        stability.check(p, method=np.array(["auto"]))
    for flag in ("feasibility_first", "warm_start"):
        with pytest.raises(ValueError, match=f"{flag} must be True or False, got 'no'"):
            stability.check(p, **{flag: "no"})
    # a wrong shape is named by its shape, not by its values cut off mid-row
    with pytest.raises(ValueError, match=r"N = 20, got an array of shape \(5, 3\)$"):
        stability.check(p, loads=np.zeros((5, 3)))
    with pytest.raises(ValueError, match="loads must be real numbers, got a complex array"):
        stability.check(p, loads=np.zeros((p.n, 3)) + 1j)  # (float64 would drop the 1j)


@pytest.mark.parametrize("scale", [1e151, 1e300, 1e-160, 1e-300, 5e-324])
def test_loads_beyond_double_precision_are_refused(scale):
    """Squares of loads near 1e300 overflow and of 1e-300 underflow. Before: 1e160 failed with
    "lo must be <= hi", 1e-160 gave unbalanced 1.414221 for 1.414214, 1e-165 "every disk's
    load is zero". Within the range the verdict is the same as at 1."""
    p = granpack.pack(20, "S", r_max=0.08, theta=0.3, seed=3)
    ref = stability.check(p, loads=np.full((p.n, 3), 1.0))
    assert not ref.stable
    for rot in ("locked", "free"):
        with pytest.raises(ValueError, match=r"loads: the largest component .* 1e-150 to 1e\+150"):
            stability.check(p, rotation=rot, loads=np.full((p.n, 3), scale))
    for edge in (1e150 / 20, 1e-150):  # (rotation locked: the forces alone count)
        r = stability.check(p, loads=np.full((p.n, 3), edge))
        assert not r.stable and abs(r.unbalanced - ref.unbalanced) <= 1e-9
    heavy = granpack.deposit([0.1, 0.1], [0.5, 0.55], gs=1e300)
    with pytest.raises(ValueError, match=r"self-weight \(gs = 1e\+300\)"):
        stability.check(heavy)


def test_contacts_given_must_be_the_packings_own():
    from granpack.contacts import Contacts

    p = granpack.pack(60, "S", theta=0.4, seed=1)
    c = p.contacts()
    ref = stability.check(p, contacts=c)
    assert ref.unbalanced == stability.check(p).unbalanced
    normal = c.normal.copy()
    normal[0] = np.nan  # gave residual nan and a wrong unbalanced, silently
    with pytest.raises(ValueError, match=r"contacts\[0\]"):
        stability.check(p, contacts=Contacts(c.i, c.j, normal, c.gap))
    with pytest.raises(ValueError, match="contacts"):  # another packing's: answered for it
        stability.check(p, contacts=granpack.pack(60, "S", theta=0.4, seed=2).contacts())
    with pytest.raises(ValueError, match="contacts"):  # was an IndexError
        stability.check(p, contacts=granpack.pack(80, "S", seed=2).contacts())
    with pytest.raises(ValueError, match="contacts"):  # was an AttributeError
        stability.check(p, contacts="x")


@pytest.mark.parametrize("eps", [1e-7, 1e-12])
def test_friction_cones_too_wide_to_certify_are_refused_at_once(eps):
    # tan theta = 1e12 (eps 1e-12) made HiGHS's interior point stall until the time limit on
    # these three disks; tan theta = 1e7 gave stable verdicts the certificate refused
    p = granpack.deposit([0.1] * 3, [0.3, 0.5, 0.4], width=1.0, theta=math.pi / 2 - eps)
    for rotation in ("locked", "free"):
        with pytest.raises(ValueError, match=r"packing.theta = .* tan theta <= 1e\+06"):
            stability.check(p, rotation=rotation)
    with pytest.raises(ValueError, match="packing.theta"):
        granpack.settle(p)
    wide = granpack.deposit([0.1] * 3, [0.3, 0.5, 0.4], width=1.0, theta=math.pi / 2 - 1e-5)
    assert stability.check(wide).stable  # tan theta = 1e5: still certified


def test_an_lp_highs_cannot_finish_is_an_error():
    p = granpack.pack(2000, "S", theta=0.4, seed=1)
    with pytest.raises(stability.StabilityError, match="not known to be stable"):
        stability.check(p, time_limit=1e-6)


def test_a_point_load_can_unsettle_a_stable_packing():
    c, r, w = hexagonal()
    p = make(c, r, width=w, theta=0.0)
    top = int(np.argmax(p.centers[:, 1]))
    push = np.zeros((p.n, 3))
    push[:, 1] = -np.pi * p.radii ** 2
    push[top, 1] = 1.0  # lifted: only tension could hold it
    res = stability.check(p, loads=push)
    assert not res.stable and top in res.unstable.tolist()


def test_an_unverified_interior_point_is_not_trusted(monkeypatch):
    """The default feasibility step takes HiGHS's interior point (no crossover) only after an
    explicit check of every equation; a wrong point must send the LP to the simplex, never
    come back as 'stable' with forces that do not balance."""
    c, r, w = hexagonal()
    p = make(c, r, width=w, theta=0.4)
    real = stability._highs_solve
    calls = []

    def corrupt(A, b, lower, upper, cost, time_limit, method, basic=None, crossover=True):
        status, x = real(A, b, lower, upper, cost, time_limit, method, basic, crossover)
        calls.append((method, crossover))
        if not crossover and x is not None:
            x = x / 2  # still within the bounds, but the equilibrium no longer holds
        return status, x

    monkeypatch.setattr(stability, "_highs_solve", corrupt)
    res = stability.check(p, method="lp")  # "auto" proves this one without an LP (splitting)
    assert calls[0] == ("ipm", False) and len(calls) >= 2, calls  # the fallback ran
    assert res.stable and res.residual <= 1e-9
    assert "feasibility_ipm_unverified" in res.timings


def test_a_stalled_interior_point_is_retried_by_ipx(monkeypatch):
    """With highspy[extras], method "ipm" is HiPO, which on a stall hands IPX its own stalled
    point (both then report "Unknown"); the same LP solved by IPX from its own start must decide,
    with the verdict an unpatched check gives."""
    c, r, w = hexagonal()
    c[-1] = (c[-1][0], c[-1][1] + 0.3 * r[-1])  # lifted off its supports: the slack LP runs
    p = make(c, r, width=w, theta=0.4)
    expected = stability.check(p, method="lp")
    assert not expected.stable
    real = stability._highs_once
    calls = []

    def stalling(A, b, lower, upper, cost, time_limit, method, *args, **kwargs):
        calls.append(method)
        if method == "ipm":
            return "Unknown", None
        return real(A, b, lower, upper, cost, time_limit, method, *args, **kwargs)

    monkeypatch.setattr(stability, "_highs_once", stalling)
    monkeypatch.setattr(stability, "_hipo_installed", lambda: True)
    res = stability.check(p, method="lp")
    assert "ipx" in calls and calls[calls.index("ipx") - 1] == "ipm", calls
    assert res.stable == expected.stable
    assert res.unstable.tolist() == expected.unstable.tolist()
    assert res.unbalanced == pytest.approx(expected.unbalanced, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("rotation", ["locked", "free"])
def test_settle_with_warm_starts_gets_the_same_answers(rotation, monkeypatch):
    """Each round's check in settle (warm-started from the round before) reaches the same
    optimum as a cold check and as the oracle; on late rounds (few contacts changed) it does
    start from the previous basis."""
    real = stability.check
    seen = []

    def spy(q, **kw):
        r = real(q, **kw)
        seen.append((q, kw, r))
        return r

    monkeypatch.setattr(stability, "check", spy)
    # Locked rounds check by the interior point at any size (no basis to carry): the vertex
    # route, which the warm start belongs to, is what is tested here.
    monkeypatch.setattr(stability, "_RELAX_ABOVE", {"locked": 5000, "free": 5000})
    # Seeds whose settling has late rounds with few changes (free seed 7: 7 of 8 rounds).
    for seed in (3, 5) if rotation == "locked" else (3, 7):
        granpack.settle(granpack.pack(250, "S", theta=0.4, seed=seed), rotation=rotation,
                        max_rounds=8, max_steps=1)  # the rounds' checks (one descent check)
    assert sum(kw.get("warm") is not None for _, kw, _ in seen) >= 2
    for q, kw, w in seen:
        cold = real(q, rotation=rotation)
        stable, unbalanced = oracle.check(q, rotation)
        assert w.stable == cold.stable == stable, (w, cold, stable)
        assert abs(w.unbalanced - unbalanced) <= 1e-9 and abs(cold.unbalanced - unbalanced) <= 1e-9
        assert w.residual <= 1e-9 + w.unbalanced and np.all(w.N >= 0)
        assert w.unstable.size == 0 if w.stable else w.unstable.size > 0
    assert sum("warm_mapped" in w.timings for _, _, w in seen) >= 1, "the warm basis was never used"


@pytest.mark.parametrize("method", ["ipm", "dual"])
def test_a_warm_start_from_its_own_result_needs_no_pivots(method):
    """The mapped basis of the same packing is its optimal basis: the simplex starts optimal.
    (Fails if the mapping of contacts to columns is scrambled; with "auto" the basis is the one
    that the dual LP's basis stands for.)"""
    p = granpack.pack(300, "S", theta=0.4, seed=1)
    for rot in ("locked", "free"):
        cold = stability.check(p, rotation=rot, method=method)
        assert not cold.stable
        w = stability.check(p, rotation=rot, warm=cold)
        assert "warm_mapped" in w.timings
        assert stability._LAST_INFO["iterations"] == 0
        assert w.unbalanced == pytest.approx(cold.unbalanced, abs=1e-12)


def test_warm_bad_input():
    p = granpack.pack(30, "S", theta=0.4, seed=0)
    r = stability.check(p)
    with pytest.raises(ValueError, match="warm"):
        stability.check(p, warm="previous")
    with pytest.raises(ValueError, match="warm"):
        stability.check(p, rotation="free", warm=r)
    with pytest.raises(ValueError, match="warm"):
        stability.check(p.first(20), warm=r)


def test_the_slack_lp_through_its_dual_is_checked(monkeypatch):
    """The dual route's forces are the dual LP's multipliers; they are kept only when their
    cost equals the dual optimum. Corrupted multipliers must send the LP to the interior point
    (and give the oracle's answer), never come back as the optimum."""
    p = granpack.pack(300, "S", theta=0.4, seed=1)
    real = stability._highs_solve
    corrupted = []

    def corrupt(*args, **kw):
        status, x = real(*args, **kw)
        if kw.get("row_upper") is not None and "row_dual" in kw["out"]:
            kw["out"]["row_dual"] = kw["out"]["row_dual"] * 0.9
            corrupted.append(True)
        return status, x

    monkeypatch.setattr(stability, "_highs_solve", corrupt)
    for rot, method in (("free", "auto"), ("locked", "dual")):
        corrupted.clear()
        res = stability.check(p, rotation=rot, method=method)
        stable, unbalanced = oracle.check(p, rot)
        assert corrupted and "slack_dual_rejected" in res.timings
        assert not res.stable and abs(res.unbalanced - unbalanced) <= 1e-9
    monkeypatch.setattr(stability, "_highs_solve", real)
    for rot, method in (("free", "auto"), ("locked", "dual")):  # undisturbed: kept
        res = stability.check(p, rotation=rot, method=method)
        assert "slack_dual" in res.timings and "slack_dual_rejected" not in res.timings


def test_a_simplex_past_its_budget_hands_the_slack_lp_to_the_interior_point(monkeypatch):
    """The slack LP's dual simplex (a standalone check, rotation free) and its warm-started
    simplex (check(warm=...)) run at most _DUAL_BUDGET and _SIMPLEX_BUDGET seconds; past them
    the interior point decides, with the same optimum. The budgets are set to nothing here
    (the warm simplex's alone first: the dual keeps its own), so every simplex runs out at
    once."""
    p = granpack.pack(300, "S", theta=0.4, seed=1)
    rots = ("free", "locked")
    cold = {rot: stability.check(p, rotation=rot) for rot in rots}
    # Other loads on the same contacts: the warm basis maps but is no longer optimal
    f = np.zeros((p.n, 3))
    f[:, 1] = -p.gs * np.pi * p.radii**2
    f[::7, 0] = 0.3 * f[::7, 1]
    other = {rot: stability.check(p, rotation=rot, loads=f, method="ipm") for rot in rots}
    monkeypatch.setattr(stability, "_SIMPLEX_BUDGET", (1e-9, 0.0))
    own = stability.check(p, rotation="free")
    assert "slack_dual" in own.timings and "slack_dual_rejected" not in own.timings
    monkeypatch.setattr(stability, "_DUAL_BUDGET", (1e-9, 0.0))
    res = stability.check(p, rotation="free")
    assert "slack_dual_rejected" in res.timings
    stable, unbalanced = oracle.check(p, "free")
    assert not res.stable and abs(res.unbalanced - unbalanced) <= 1e-9
    for rot in rots:
        w = stability.check(p, rotation=rot, warm=cold[rot], loads=f)
        assert "warm_mapped" in w.timings and "slack_warm_failed" in w.timings
        assert abs(w.unbalanced - other[rot].unbalanced) <= 1e-9
        # exact=False (settling's rounds): the interior point's bound, without crossover, and
        # with no basis left the next warm check goes on by the interior point alone
        b = stability.check(p, rotation=rot, warm=cold[rot], loads=f, exact=False)
        assert "slack_warm_failed" in b.timings and b._basis is None and not b.exact
        assert 0 <= b.unbalanced - other[rot].unbalanced <= 1e-6 * other[rot].unbalanced
        nxt = stability.check(p, rotation=rot, warm=b, loads=f, exact=False)
        assert "slack_interior" in nxt.timings and "feasibility" not in nxt.timings
    # method="dual" or "simplex" is the user's choice: no budget
    d = stability.check(p, rotation="locked", method="dual")
    assert "slack_dual" in d.timings and "slack_dual_rejected" not in d.timings


def test_a_warm_start_skips_the_feasibility_lp_only_when_it_applies():
    """With a usable warm start (few contacts changed) the slack LP's simplex decides at once;
    without one the feasibility LP runs first (alone, the slack LP of a large stable packing
    was 8x slower, measured)."""
    p = granpack.pack(300, "S", theta=0.4, seed=1)
    cold = stability.check(p)
    same = stability.check(p, warm=cold)
    assert "warm_mapped" in same.timings and "feasibility" not in same.timings
    other = granpack.pack(300, "S", theta=0.4, seed=2)  # the same disks count, other contacts
    moved = stability.check(other, warm=cold)
    assert "warm_mapped" not in moved.timings and "feasibility" in moved.timings
    assert abs(moved.unbalanced - stability.check(other).unbalanced) <= 1e-12
