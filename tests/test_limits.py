"""The engine's numerical limits (docs/limits.md): what double precision can do is
done exactly, the rest is refused with a ValueError naming the parameter; no input crashes the
C++ entry points (each hazardous call runs in a subprocess, so a crash is a failure, not the
end of the run); deposition and contacts share one touching rule."""
import ast
import inspect
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import granpack
from granpack import _core
from granpack.packing import Packing
from helpers import ULP, check_invariants, missing_supports, random_scene, scene_scale


def run_isolated(cases: dict) -> dict:
    """Runs each snippet (which must raise) in one child process; returns name -> (exception
    type, message). A crash (signal) or hang fails the test and names the case it was in."""
    code = r"""
import json, math, sys
import numpy as np
import granpack
from granpack import _core
from granpack.packing import Packing
cases = json.loads(sys.argv[1])
for name, src in cases.items():
    print("START", name, flush=True)
    try:
        exec(src)
        out = ["none", ""]
    except Exception as e:
        out = [type(e).__name__, str(e)]
    print("RESULT", json.dumps([name] + out), flush=True)
"""
    res = subprocess.run([sys.executable, "-c", code, json.dumps(cases)], capture_output=True,
                         text=True, timeout=120)
    got = {}
    last = None
    for line in res.stdout.splitlines():
        if line.startswith("START "):
            last = line[6:]
        elif line.startswith("RESULT "):
            name, kind, msg = json.loads(line[7:])
            got[name] = (kind, msg)
    assert res.returncode == 0, f"child died (rc {res.returncode}) in case {last!r}: {res.stderr[-800:]}"
    return got


def expect(cases: dict):
    """cases: name -> (snippet, regex the ValueError message must match)."""
    got = run_isolated({k: v[0] for k, v in cases.items()})
    for name, (_, pattern) in cases.items():
        kind, msg = got[name]
        assert kind == "ValueError", f"{name}: expected ValueError, got {kind}: {msg}"
        assert re.search(pattern, msg), f"{name}: message {msg!r} does not match {pattern!r}"


# -- magnitudes ------------------------------------------------------------------------------
def test_subnormal_tiny_and_huge_lengths_are_refused():
    expect({
        "subnormal radius": ("granpack.deposit([1e-310], [0.5])", r"radii\[0\] = 1e-310 is outside \[1e-100, 1e100\]"),
        "subnormal r_max": ("granpack.pack(10, 'S', r_max=1e-310)", r"r_max = 1e-310 is outside"),
        "tiny r_max": ("granpack.pack(10, 'S', r_max=1e-160, width=1e-150)", r"r_max = 1e-160 is outside"),
        "squares underflow": ("granpack.deposit([1e-160] * 3, [0.5] * 3)", r"radii\[0\] = 1e-160 is outside"),
        "squares overflow": ("granpack.deposit([1e160] * 3, [1e160] * 3, width=1e170)", r"width = 1e\+170 is outside"),
        "huge drop": ("granpack.deposit([1.0], [1e120], walls=False)", r"x_drop\[0\] = 1e\+120 must be finite with magnitude at most 1e100"),
        "inf drop": ("granpack.deposit([1.0], [math.inf], walls=False)", r"x_drop\[0\]"),
        "oracle subnormal": ("granpack.oracle.deposit([1e-310], [0.5])", r"radii\[0\] = 1e-310 is outside"),
    })


@pytest.mark.parametrize("exponent", [-300, -100, 100, 300])
def test_power_of_two_scaling_is_exact_near_the_magnitude_limits(exponent):
    """Everything the engine computes is homogeneous in length: scaling a scene by 2^k (here up
    to 1e+-90, near the accepted 1e+-100) scales the packing bit for bit."""
    r, x, kw = random_scene(np.random.default_rng(exponent % 7), n_max=120)
    kw["cohesion"] = 0.0  # C is a force: it would have to scale as length^2
    s = 2.0 ** exponent
    a = granpack.deposit(r, x, **kw)
    b = granpack.deposit(r * s, x * s, **dict(kw, width=kw["width"] * s))
    np.testing.assert_array_equal(b.centers, a.centers * s)
    np.testing.assert_array_equal(b.supports, a.supports)
    np.testing.assert_array_equal(b.stop_code, a.stop_code)


def test_weight_that_underflows_does_not_make_a_frictionless_disk_perch():
    """gs = 5e-324: W = gs pi r^2 underflows to 0; a frictionless disk must still slide off."""
    ref = granpack.deposit([0.1, 0.1], [0.5, 0.55])
    for gs in (5e-324, 1e-300, 1e300):
        p = granpack.deposit([0.1, 0.1], [0.5, 0.55], gs=gs)
        assert p == ref, gs
        assert granpack.oracle.deposit([0.1, 0.1], [0.5, 0.55], gs=gs) == ref
    # with cohesion, a vanishing weight is held (C / W is infinite), a huge one is not
    assert granpack.deposit([0.1, 0.1], [0.5, 0.55], gs=5e-324, cohesion=1e-3).stop[1] == "perched"
    assert granpack.deposit([0.1, 0.1], [0.5, 0.55], gs=1e300, cohesion=1e-3).stop[1] == "floor"


# -- resolution: a disk's size against the scene ---------------------------------------------
def test_scenes_double_precision_cannot_resolve_are_refused():
    expect({
        "far from the origin": ("granpack.deposit([1e-3] * 3, [1e9, 1e9 + 5e-4, 1e9 + 1e-3], walls=False)",
                                r"radii\[0\] = 0.001 is below 5e-09 of the scene scale 1000000000"),
        "wide box, tiny disks": ("granpack.pack(200, 'S', r_max=1e-6, width=1e7, seed=0, drop_window=(5e6, 5e6 + 1e-3))",
                                 r"radii\[\d+\] = .* is below 5e-09 of the scene scale 10000000"),
        "tiny disks, unit box": ("granpack.pack(200, 'S', r_max=1e-13, seed=0, drop_window=(0.5, 0.5 + 1e-11))",
                                 r"is below 5e-09 of the scene scale 1"),
        "oracle too": ("granpack.oracle.deposit([1e-3], [1e9], walls=False)", r"radii\[0\] = 0.001 is below 5e-09"),
        # the scene grows beyond the small disk's reach only once the big one is placed
        "pile grows": ("granpack.deposit([1.0, 6e-9], [0.0, 0.0], walls=False)",
                       r"radii\[1\] = 6e-09 is below 5e-09 of the scene scale 2.* grown"),
        "contacts": ("_core.find_contacts(np.array([[1e9, 1e-3], [0.0, 1e-3]]), np.array([1e-3, 1e-3]), 1.0, False, 1e-9)",
                     r"radii\[0\] = 0.001 is below 5e-09 of the scene scale"),
    })


@pytest.mark.parametrize("x0,r,walls", [(0.0, 1e-8, True), (0.5, 2e-8, True), (1e5, 1e-3, False),
                                        (-3e6, 0.04, False), (1e9, 10.0, False)])
def test_scenes_near_the_resolution_limit_are_exact(x0, r, walls):
    """Within the limit, a scene far from the origin or of tiny disks in a big box is placed to
    the touching rule, tied to the disks' own sizes: no disks landing on each other, every
    support a contact. The same scene near the origin, at ample precision, gives the same stops
    and supports. (The old 1e-12 * scale tie tolerance was ~1e-4 of r here.)"""
    rng = np.random.default_rng(int(abs(x0)) % 1000)
    n = 300
    radii = r * rng.uniform(0.5, 1.0, n)
    dx = rng.uniform(-15 * r, 15 * r, n)
    width = 1.0
    centre = 0.5 if walls else x0
    p = granpack.deposit(radii, centre + dx, theta=0.3, walls=walls, width=width)
    assert scene_scale(p) * 5e-9 <= radii.min() * 1.0001
    check_invariants(p)
    assert p.stop_counts()["floor"] < n / 2, "disks did not pile up"
    ref = granpack.deposit(radii, dx, theta=0.3, walls=False)  # same heap, near the origin
    np.testing.assert_array_equal(p.stop_code, ref.stop_code)
    np.testing.assert_array_equal(p.supports, ref.supports)
    err = np.abs(p.centers - ref.centers - [centre, 0.0]).max()
    assert err <= 64 * ULP * scene_scale(p), err


# -- extreme size ratios ---------------------------------------------------------------------
def cusp_scene(ratio, n, theta, seed=0, spread=0.3):
    big = granpack.deposit([0.1] * 4, [0.1, 0.3, 0.5, 0.7])
    rng = np.random.default_rng(seed)
    x = rng.choice([0.2, 0.4, 0.6], n) + rng.uniform(-spread, spread, n) * 0.1
    r = np.full(n, 0.1 / ratio)
    return big, r, x


@pytest.mark.parametrize("ratio", [1e3, 1e4, 1e5, 1e6, 1e7])
@pytest.mark.parametrize("theta", [0.0, 0.4])
def test_small_disks_on_big_ones_touch_exactly(ratio, theta):
    """Small disks poured onto big ones slide, perch and are cradled: no overlap and every
    support touching to 1e-9 (r_i + r_j) + 64 ulps of the scene, at ratios up to 1:10^7. (With
    the law-of-cosines acos, 1:10^4 overlapped by 7e-9 and 1:10^6 by 8e-5 of r_i + r_j.)"""
    big, r, x = cusp_scene(ratio, 400, theta, spread=1.0)
    p = granpack.deposit(r, x, theta=theta, onto=big)
    check_invariants(p)
    assert p.stop_counts()["cradled"] > 100
    if theta > 0:
        assert p.stop_counts()["perched"] > 0


@pytest.mark.parametrize("ratio", [1e2, 1e4, 1e6, 1e7])
@pytest.mark.parametrize("theta", [0.0, 0.4])
def test_extreme_ratios_agree_with_oracle(ratio, theta):
    big, r, x = cusp_scene(ratio, 80, theta, seed=1, spread=1.0)
    p = granpack.deposit(r, x, theta=theta, onto=big)
    q = granpack.oracle.deposit(r, x, theta=theta, onto=big)
    np.testing.assert_array_equal(p.stop_code, q.stop_code)
    np.testing.assert_array_equal(p.supports, q.supports)
    np.testing.assert_allclose(p.centers, q.centers, rtol=0, atol=64 * ULP * scene_scale(p))
    check_invariants(q)


# -- one touching rule for deposition and contacts -------------------------------------------
def test_contacts_default_is_the_engine_rule():
    assert _core.CONTACT_TOLERANCE == 1e-9 and _core.CONTACT_ULPS == 64
    assert inspect.signature(Packing.contacts).parameters["rel_tol"].default in (None, _core.CONTACT_TOLERANCE)
    assert granpack.contacts.REL_TOL == _core.CONTACT_TOLERANCE


@pytest.mark.parametrize("seed", range(40))
def test_every_support_is_a_contact(seed):
    r, x, kw = random_scene(np.random.default_rng(1000 + seed), n_max=300)
    p = granpack.deposit(r, x, **kw)
    assert missing_supports(p) == []


@pytest.mark.parametrize("kw", [
    dict(n=3000, r_max=0.001, width=1e5, drop_window=(5e4, 5e4 + 0.2)),  # issue 8: 206 missing
    dict(n=3000, r_max=0.001, width=1e5, theta=0.4, drop_window=(1e5 - 0.3, 1e5)),  # at a far wall
    dict(n=2000, r_max=0.01, width=1e3, walls=False, drop_window=(-2e5, -2e5 + 1)),
    dict(n=2000, r_max=1e-6, width=1.0, drop_window=(0.3, 0.3 + 1e-4)),
])
def test_wide_and_far_scenes_supports_are_contacts(kw):
    kw = dict(kw)
    p = granpack.pack(kw.pop("n"), "S", seed=0, **kw)
    check_invariants(p)  # includes: every support is among p.contacts()
    assert p.stop_counts()["floor"] < p.n / 5  # a heap, not a layer


def test_contacts_tolerance_is_tied_to_sizes_not_position():
    """Two disks 1e-6 of their radius apart are not touching, wherever they are (the old
    deposition tie of 1e-12 * scale would have called them touching at x = 1e7)."""
    for x0 in (0.0, 1e3, 1e6):
        r = 1.0
        c = np.array([[x0, 1.0], [x0 + 2 * r + 1e-6, 1.0]])
        got = _core.find_contacts(c, np.array([r, r]), 1.0, False, 1e-9)
        assert list(zip(got[0], got[1])) == [(0, granpack.FLOOR), (1, granpack.FLOOR)], x0


# -- the C++ entry points check their own inputs ---------------------------------------------
ONTO = ("r = np.array([0.1, 0.1]); c = np.array([[0.3, 0.1], [0.5, 0.1]]); "
        "st = np.array([0, 0], np.int8); sp = np.array([[-1, -4], [-1, -4]], np.int64); ")
CALL = "_core.deposit(np.array([0.1]), np.array([0.4]), 1.0, 0.0, 0.0, 1.0, True, r, c, st, sp)"


def test_core_deposit_checks_onto():
    expect({
        "nan centre": (ONTO + "c[1, 0] = np.nan; " + CALL, r"onto.centers\[1\]\[0\] = nan must be finite"),
        "inf centre": (ONTO + "c[0, 1] = np.inf; " + CALL, r"onto.centers\[0\]\[1\] = inf"),
        "zero radius": (ONTO + "r[1] = 0.0; " + CALL, r"onto.radii\[1\] = 0 is outside"),
        "negative radius": (ONTO + "r[0] = -0.1; " + CALL, r"onto.radii\[0\] = -0.1 is outside"),
        "nan radius": (ONTO + "r[0] = np.nan; " + CALL, r"onto.radii\[0\] = nan"),
        "stop 4": (ONTO + "st[1] = 4; " + CALL, r"onto.stop_code\[1\] = 4 is not a stop code"),
        "stop -1": (ONTO + "st[0] = -1; " + CALL, r"onto.stop_code\[0\] = -1"),
        "support beyond": (ONTO + "sp[0, 0] = 3; " + CALL, r"onto.supports\[0\]\[0\] = 3 points to no other disk"),
        "support self": (ONTO + "sp[1, 1] = 1; " + CALL, r"onto.supports\[1\]\[1\] = 1"),
        "support far": (ONTO + "sp[1, 0] = 10**12; " + CALL, r"onto.supports\[1\]\[0\] = 1000000000000"),
        "support -5": (ONTO + "sp[1, 0] = -5; " + CALL, r"onto.supports\[1\]\[0\] = -5"),
        "short centres": (ONTO + "c = c[:1]; " + CALL, r"onto arrays have inconsistent lengths"),
        "short stops": (ONTO + "st = st[:1]; " + CALL, r"onto arrays have inconsistent lengths"),
        "huge centre": (ONTO + "c[0, 0] = 1e200; " + CALL, r"onto.centers\[0\]\[0\] = 1e\+200"),
        "far centre": (ONTO + "c[0, 0] = 1e9; " + CALL.replace("True", "False"), r"onto.radii\[0\] = 0.1 is below 5e-09"),
        "nan width": (ONTO + CALL.replace("1.0, 0.0, 0.0, 1.0", "math.nan, 0.0, 0.0, 1.0"), r"width = nan"),
        "nan theta": (ONTO + CALL.replace("1.0, 0.0, 0.0, 1.0", "1.0, math.nan, 0.0, 1.0"), r"theta must be in"),
        "zero gs": (ONTO + CALL.replace("1.0, 0.0, 0.0, 1.0", "1.0, 0.0, 0.0, 0.0"), r"gs must be positive"),
        "nan drop": (ONTO + CALL.replace("np.array([0.4])", "np.array([math.nan])"), r"x_drop\[0\] = nan"),
        "mismatch": (ONTO + CALL.replace("np.array([0.4])", "np.array([0.4, 0.5])"), r"same length"),
    })


def test_public_deposit_onto_bad_packings_is_a_value_error():
    """Through granpack.deposit(onto=...): the Packing may refuse on construction, or the engine."""
    p = granpack.deposit([0.1, 0.1], [0.3, 0.5])
    bad = [
        (np.array([[np.nan, 0.1], [0.5, 0.1]]), p.radii, p.stop_code, p.supports),
        (p.centers, np.array([0.1, -0.1]), p.stop_code, p.supports),
        (p.centers, p.radii, np.array([0, 7], np.int8), p.supports),
        (p.centers, p.radii, p.stop_code, np.array([[-1, -4], [5, -4]])),
    ]
    for c, r, st, sp in bad:
        with pytest.raises(ValueError):
            q = Packing(c, r, st, sp, p.params)
            granpack.deposit([0.1], [0.7], onto=q)
        with pytest.raises(ValueError):
            q = Packing(c, r, st, sp, p.params)
            granpack.oracle.deposit([0.1], [0.7], onto=q)


def test_core_contacts_checks_inputs():
    C = "_core.find_contacts(c, r, 1.0, True, 1e-9)"
    base = "c = np.array([[0.3, 0.1], [0.5, 0.1]]); r = np.array([0.1, 0.1]); "
    expect({
        "nan centre": (base + "c[0, 0] = np.nan; " + C, r"centers\[0\]\[0\] = nan must be finite"),
        "inf centre": (base + "c[1, 1] = -np.inf; " + C, r"centers\[1\]\[1\] = -inf"),
        "huge centre": (base + "c[0, 0] = 1e300; " + C, r"centers\[0\]\[0\] = 1e\+300"),
        "zero radius": (base + "r[0] = 0.0; " + C, r"radii\[0\] = 0 is outside"),
        "negative radius": (base + "r[1] = -1.0; " + C, r"radii\[1\] = -1 is outside"),
        "subnormal radius": (base + "r[1] = 1e-310; " + C, r"radii\[1\] = 1e-310 is outside"),
        "shape": (base + "c = c[:1]; " + C, r"centres must be \(N, 2\)"),
        "nan rel_tol": (base + C.replace("1e-9", "math.nan"), r"rel_tol must be in \[0, 1\]"),
        "negative rel_tol": (base + C.replace("1e-9", "-1.0"), r"rel_tol must be in \[0, 1\]"),
        "huge rel_tol": (base + C.replace("1e-9", "1e300"), r"rel_tol must be in \[0, 1\]"),
        "nan width": (base + C.replace("1.0, True", "math.nan, True"), r"width = nan"),
        "python rel_tol": ("granpack.deposit([0.1], [0.5]).contacts(rel_tol=5.0)", r"rel_tol must be <= 1"),
    })


@pytest.mark.parametrize("width,walls", [(1e8, False), (100.0, True)])
def test_scattered_disks_do_not_exhaust_memory(width, walls):
    """A hand-made packing of disks scattered over a height of 10^8 radii (within the resolution
    limit) filled a grid row per cell of height from the floor up and was killed for memory.
    Contacts now find the planted touching pairs (checked against the plan); deposition onto it
    places the new disk or, where even the index would not fit, refuses."""
    code = rf"""
rng = np.random.default_rng(0)
n, width, walls = 3000, {width!r}, {walls!r}
c = np.column_stack([rng.uniform(1.0, width - 3.0, n), rng.uniform(1e7, 1e8, n)]); r = np.ones(n)
c[1::2] = c[0::2] + [2.0, 0.0]           # every even disk touches the next one
c[4, 1] = c[5, 1] = 1.0                  # and one pair touches the floor
got = _core.find_contacts(c, r, width, walls, 1e-9)
pairs = sorted(zip(got[0].tolist(), got[1].tolist()))
want = sorted([(k, k + 1) for k in range(0, n, 2)] + [(4, -1), (5, -1)])
assert pairs == want, (len(pairs), pairs[:5])
p = Packing(c, r, np.zeros(n, np.int8), np.tile([-1, -4], (n, 1)),
            dict(width=width, walls=walls, theta=0.0, cohesion=0.0, gs=1.0))
q = granpack.deposit([1.0], [width / 2], walls=walls, width=width, onto=p)
gap = np.hypot(*(q.centers[:-1] - q.centers[-1]).T) - 2.0
assert gap.min() >= -1e-6 and q.centers[-1, 1] >= 1.0 - 1e-9, gap.min()
raise ValueError("placed")
"""
    expect({"scattered": (code, r"placed" if not walls else r"onto: its disks are scattered over far more height")})


# -- the oracle shares nothing with the engine ------------------------------------------------
def test_oracle_imports_only_the_result_container():
    src = Path(granpack.oracle.deposition.__file__).read_text()
    imports = [n for n in ast.walk(ast.parse(src)) if isinstance(n, (ast.Import, ast.ImportFrom))]
    package_imports = [(n.module, [a.name for a in n.names]) for n in imports
                       if isinstance(n, ast.ImportFrom) and n.level > 0]
    assert package_imports == [("packing", ["Packing"])]
    plain = sorted(a.name for n in imports if isinstance(n, ast.Import) for a in n.names)
    assert plain == ["math", "numpy"]


# -- any scale, any ratio: refused with a ValueError, or placed exactly ----------------------
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402


@settings(max_examples=120, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(exp_scale=st.integers(-130, 130), exp_ratio=st.floats(0, 10), exp_far=st.floats(0, 12),
       n=st.integers(1, 25), walls=st.booleans(), theta=st.sampled_from([0.0, 0.4]),
       seed=st.integers(0, 2**32 - 1))
def test_any_scale_and_ratio_is_refused_or_exact(exp_scale, exp_ratio, exp_far, n, walls, theta, seed):
    """Scenes of 10^-130..10^130 lengths, radius ratios to 10^10, drops up to 10^12 radii from
    the origin: each is a ValueError or a packing that the oracle reproduces (stops, supports)
    and that meets the touching rule everywhere."""
    rng = np.random.default_rng(seed)
    s = 10.0 ** exp_scale
    r = s * 10.0 ** (-exp_ratio * rng.random(n))
    if walls:
        width = s * 10.0 ** (exp_far * rng.random()) * 2.0
        if width > 1e300:
            width = 1e300
        x = r + rng.random(n) * np.maximum(width - 2 * r, 0.0)
        kw = dict(width=width, walls=True)
    else:
        x = s * (10.0 ** exp_far) * (1 + 0.1 * rng.random(n))
        kw = dict(walls=False)
    try:
        p = granpack.deposit(r, x, theta=theta, **kw)
    except ValueError as e:
        assert re.search(r"radii|x_drop|width|more than half|outside", str(e)), str(e)
        with pytest.raises(ValueError):
            granpack.oracle.deposit(r, x, theta=theta, **kw)
        return
    check_invariants(p)
    q = granpack.oracle.deposit(r, x, theta=theta, **kw)
    np.testing.assert_array_equal(p.stop_code, q.stop_code)
    np.testing.assert_array_equal(p.supports, q.supports)
    np.testing.assert_allclose(p.centers, q.centers, rtol=0, atol=64 * ULP * scene_scale(p))


REFALL = ("p = granpack.pack(50, 'S', theta=0.4, seed=1); c = p.centers.copy(); "
          "k = int(np.argmin(c[:, 0])); ")
REFALL_CALL = ("_core.refall(c, p.radii, p.stop_code, p.supports, p.width, p.theta, p.cohesion, "
               "p.gs, True, np.arange(p.n, dtype=np.int64), np.ones(p.n, np.int8))")


def test_core_refall_refuses_disks_outside_the_box():
    """A disk sunk into the floor crashed the re-fall (SIGSEGV); into a wall, or NaN, gave
    garbage or an unclear error."""
    expect({
        "into the floor": (REFALL + "c[0, 1] = p.radii[0] * (1 - 1e-3); " + REFALL_CALL,
                           r"disk 0 at .* overlaps the floor or a wall"),
        "into a wall": (REFALL + "c[k, 0] = p.radii[k] * (1 - 1e-3); " + REFALL_CALL,
                        r"overlaps the floor or a wall"),
        "outside": (REFALL + "c[k, 0] = -1.0; " + REFALL_CALL, r"overlaps the floor or a wall"),
        "nan": (REFALL + "c[k, 0] = np.nan; " + REFALL_CALL, r"must be finite"),
    })


def test_identical_centres_are_refused_wherever_contacts_are_found():
    """Two disks at one point have no normal: contacts skipped them without a word, and check
    and settle then called such a packing stable (issues 17, 20)."""
    from granpack import stability

    p = granpack.pack(30, "S", theta=0.4, seed=1)
    c = p.centers.copy()
    c[5] = c[4]
    q = Packing(c, p.radii, p.stop_code, p.supports, p.params)
    for call in (q.contacts, lambda: stability.check(q), lambda: granpack.settle(q)):
        with pytest.raises(ValueError, match="disks 4 and 5 have identical centres"):
            call()
