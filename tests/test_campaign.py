"""The hardening campaign: bad, extreme and corrupt inputs to the public API, each in its own
forked process (tests/sandbox.py), so that a crash (a signal) or a hang (our alarm) is seen as
such. Every case must end in a correct result (checked in the child) or a clear ValueError
(that names what is wrong); the counts are printed (pytest -s) and must show no crash, no hang,
no unclear error and no silent wrong result.

Hand-written cases cover each public entry point; hypothesis adds random scenes, random
arrays for Packing, random gradation curves and random damage to saved files. Numeric ranges
are those the engine is specified for (sizes within 1e-6 of the scene, ratios to 1:100); the
engine's own limits are its tests' business.
"""
from __future__ import annotations

import collections
import json
import math

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from sandbox import Sandbox, classify

COUNTS = collections.Counter()
BAD = []


@pytest.fixture(scope="module")
def box():
    sb = Sandbox()
    yield sb
    sb.close()
    total = sum(COUNTS.values())
    print(f"\ncampaign: {total} cases: " + ", ".join(f"{k} {COUNTS[k]}" for k in
          ("ok", "clear", "crash", "hang", "unclear", "wrong")))


def judge(box, code, mode="either", error=None, timeout=30):
    """mode 'ok': must finish with its check true; 'error': must be a ValueError matching
    ``error``; 'either': one or the other."""
    out = box.run(code, timeout)
    kind = classify(out, error)
    COUNTS[kind] += 1
    good = {"ok": kind == "ok", "error": kind == "clear", "either": kind in ("ok", "clear")}[mode]
    if not good:
        BAD.append((kind, code, out))
    assert good, f"{kind}: {code!r} -> {out}"
    return out


# -- hand-written: every public entry point, bad and extreme arguments --------------------------
PACK_BAD = [
    ("n=-1", "n must be >= 0"), ("n=2.5", "n must be an integer"), ("n='10'", "n must be an integer"),
    ("n=None", "n must be an integer"), ("n=True", "n must be an integer"),
    ("n=10**9", "n = 1000000000 disks needs about"), ("n=2**31", "more than the engine can index"),
    ("n=10**30", "more than the engine can index"),
    ("n=10, r_max=0", "r_max must be > 0"), ("n=10, r_max=-1", "r_max must be > 0"),
    ("n=10, r_max=math.nan", "r_max must be a finite"), ("n=10, r_max=math.inf", "r_max must be a finite"),
    ("n=10, r_max='a'", "r_max must be a real number"), ("n=10, r_max=0.6", "r_max = 0.6 is more than half"),
    ("n=10, width=0", "width must be > 0"), ("n=10, width=-1", "width must be > 0"),
    ("n=10, width=math.nan", "width must be a finite"), ("n=10, width=math.inf", "width must be a finite"),
    ("n=10, theta=-0.1", "theta must be >= 0"), ("n=10, theta=math.pi/2", "theta must be <"),
    ("n=10, theta=math.nan", "theta must be a finite"), ("n=10, theta='x'", "theta must be a real"),
    ("n=10, cohesion=-1", "cohesion must be >= 0"), ("n=10, cohesion=math.inf", "cohesion must be a finite"),
    ("n=10, gs=0", "gs must be > 0"), ("n=10, gs=math.nan", "gs must be a finite"),
    ("n=10, seed=-1", "seed must be a non-negative integer"), ("n=10, seed=1.5", "seed must be"),
    ("n=10, seed='a'", "seed must be"), ("n=10, seed=[1]", "seed must be"), ("n=10, seed=True", "seed must be"),
    ("n=10, drop_window=5", "drop_window must be a pair"), ("n=10, drop_window=(1, 0)", "drop_window must be finite with lo <= hi"),
    ("n=10, drop_window=(math.nan, 1)", "drop_window must be finite"), ("n=10, drop_window=(0, math.inf)", "drop_window must be finite"),
    ("n=10, drop_window='ab'", "drop_window must be a pair"), ("n=10, drop_window=(0.0, 0.01)", "leaves no room"),
    ("n=10, drop_window=(0, 1, 2)", "drop_window must be a pair"),
    ("n=10, walls='yes'", "walls must be True or False"), ("n=10, walls=1", "walls must be True or False"),
    ("n=10, walls=True, periodic=True", "walls=True with periodic=True"),
    ("n=10, periodic=None", "periodic must be True or False"),
    ("n=10, progress=42", "progress must be a callable"), ("n=10, progress='x'", "progress must be a callable"),
]


def test_pack_bad_arguments(box):
    for args, err in PACK_BAD:
        g = "" if "gradation" in args else ", gradation='S'"
        judge(box, f"granpack.pack({args}{g})", "error", err)
    for g, err in (("'Q'", "gradation must be"), ("5", "gradation must be"), ("None", "gradation must be")):
        judge(box, f"granpack.pack(10, {g})", "error", err)


DEPOSIT_BAD = [
    ("[0.1, 0.1], [0.3]", "same length"), ("[0.1, math.nan], [0.3, 0.6]", r"radii\[1\] must be positive"),
    ("[0.1, -0.1], [0.3, 0.6]", r"radii\[1\] must be positive"), ("[0.1, 0.0], [0.3, 0.6]", r"radii\[1\]"),
    ("[0.1, math.inf], [0.3, 0.6]", r"radii\[1\]"), ("[0.1, 0.1], [0.3, math.nan]", r"x_drop\[1\] must be finite"),
    ("[0.1, 0.1], [0.3, math.inf]", r"x_drop\[1\] must be finite"), ("[[0.1]], [0.3]", "radii must be a 1-D array"),
    ("'abc', [0.3]", "radii must be a 1-D array of numbers"), ("[0.1], 'x'", "x_drop must be a 1-D array of numbers"),
    ("[0.1], [[0.3]]", "x_drop must be a 1-D array"), ("[0.6], [0.5]", "more than half the width"),
    ("[0.1], [0.05]", r"x_drop\[0\] = 0.05 is outside"), ("[None], [0.5]", r"radii\[0\] must be positive"),
    ("[0.1], [0.5], onto='p'", "onto must be a Packing"), ("[0.1], [0.5], onto=5", "onto must be a Packing"),
    ("[0.1], [0.5], progress=3", "progress must be a callable"),
    ("[0.1], [1.5], width=2.0, onto=granpack.pack(5, 'S', seed=0)", "onto has width=1.0"),
]


def test_deposit_bad_arguments(box):
    for args, err in DEPOSIT_BAD:
        judge(box, f"granpack.deposit({args})", "error", err)


PACKING_OK = ("c = [[0.3, 0.1], [0.3, 0.3], [0.1, 0.5]]; r = [0.1, 0.1, 0.1]; s = [0, 2, 1]; "
              "u = [[-1, -4], [0, -4], [1, -2]]; par = dict(width=1.0, walls=True, theta=0.0, cohesion=0.0, gs=1.0)\n")
PACKING_BAD = [
    ("c[1][1] = math.nan", r"centers\[1\] must be finite"), ("c[2][0] = -math.inf", r"centers\[2\] must be finite"),
    ("r[0] = -1", r"radii\[0\] must be positive"), ("r[2] = 0.0", r"radii\[2\]"), ("r[1] = math.nan", r"radii\[1\]"),
    ("s[1] = 258", r"stop_code\[1\] = 258 is outside"), ("s[1] = 5", r"stop_code\[1\] = 5 is not a stop code"),
    ("s[0] = -1", r"stop_code\[0\] = -1"), ("s = np.array(s, np.uint64) + 2**63", r"stop_code\[0\]"),
    ("u[1][0] = 1", r"supports\[1, 0\] = 1 points at nothing"), ("u[2][1] = 99", r"supports\[2, 1\] = 99"),
    ("u[0][1] = -5", r"supports\[0, 1\] = -5"), ("u[2][1] = 2**62", r"supports\[2, 1\]"),
    ("par['walls'] = False", r"supports\[2, 1\] = -2 points at nothing.*walls are off"),
    ("c = c[:2]", "centers has 2 rows but radii has 3"), ("c = [1, 2, 3]", "centers must have shape"),
    ("u = [[0]] * 3", "supports must have shape"), ("r = [[0.1, 0.1, 0.1]]", "radii must have shape"),
    ("r = ['a', 'b', 'c']", "radii must hold numbers"), ("s = [0.5, 0, 0]", "stop_code must hold integers"),
    ("s = [math.nan, 0, 0]", "stop_code must hold integers"), ("par = 5", "params must be a dict"),
    ("par = {}", "params lacks"), ("par['gs'] = -1", "params: gs must be > 0"),
    ("par['width'] = math.inf", "params: width must be a finite"), ("par['walls'] = 'no'", "params: walls must be True or False"),
]


def test_packing_constructor_and_the_engine_behind_it(box):
    """A bad Packing never reaches contacts(), the frame or deposit(onto=): it is refused when
    built (these crashed the engine before)."""
    for edit, err in PACKING_BAD:
        code = PACKING_OK + edit + "\np = granpack.Packing(c, r, s, u, par)\np.contacts()\n"
        judge(box, code, "error", err)
    # the good one works all the way through
    judge(box, PACKING_OK + "p = granpack.Packing(c, r, s, u, par)\nq = granpack.deposit([0.05], [0.7], onto=p)\n"
          "res = granpack.frame.analyze(q, G=1e6, nu=0.3, P=0.01)\n"
          "result = q.n == 4 and len(q.contacts()) >= 3 and bool(np.isfinite(res.u).all())", "ok")


MEASURE_BAD = [
    ("granpack.measure.void_ratio(p, (0, 1, 0.5, 0.2))", "window must have"),
    ("granpack.measure.void_ratio(p, (0, 1, math.nan, 1))", "window must be finite"),
    ("granpack.measure.void_ratio(p, (0, 1))", "window must be"),
    ("granpack.measure.void_ratio(p, 'abcd')", "window must be"),
    ("granpack.measure.void_ratio(p, (-1e308, 1e308, 0, 1e308))", "area beyond double precision"),
    ("granpack.measure.void_ratio(p, (5, 6, 5, 6))", "holds no solid"),
    ("granpack.measure.summary(p, (1, 0, 0, 1))", "window must have"),
    ("granpack.measure.summary(granpack.pack(3, 'S', seed=0))", "too thin"),
    ("granpack.measure.random_check([])", "draws is empty"),
    ("granpack.measure.random_check([0.5, math.nan])", r"draws\[1\]"),
    ("granpack.measure.random_check([0.5, 2.0])", r"draws\[1\] = 2.0"),
    ("granpack.measure.random_check([[0.5, 0.1]], bins=1)", "bins must be >= 2"),
    ("granpack.measure.random_check('abc')", "draws must be an array of numbers"),
    ("granpack.measure.fabric(p, bins=0)", "bins must be >= 1"),
    ("granpack.measure.surface_profile(p, spacing=0)", "spacing must be > 0"),
    ("granpack.measure.surface_profile(p, spacing=1e-12)", "rays"),
    ("granpack.measure.surface_profile(p, spacing=math.nan)", "spacing must be a finite"),
    ("granpack.measure.surface_profile(granpack.pack(0, 'S'))", "empty"),
    ("granpack.gradation.stats_of_radii([0.1, -0.4])", r"radii\[1\] must be positive"),
    ("granpack.gradation.stats_of_radii([math.nan])", r"radii\[0\]"),
    ("granpack.gradation.stats_of_radii([])", "radii is empty"),
    ("granpack.gradation.stats_of_radii([0.1], basis='volume')", "basis must be"),
    ("granpack._stats.t_quantile(0.975, 0)", "dof must be a positive integer"),
    ("granpack._stats.t_quantile(1.5, 3)", "p must be in"),
]


def test_measurements_bad_arguments(box):
    for expr, err in MEASURE_BAD:
        judge(box, f"p = granpack.pack(300, 'S', r_max=0.02, seed=0)\n{expr}", "error", err)


GRADATION_BAD = [
    ("Gradation([], [])", "empty"), ("Gradation([0, 1], [0, 1, 1])", "differ in length"),
    ("Gradation([0, 0.5, 1], [0, 0.7, 0.6])", "monotone"), ("Gradation([0, math.nan, 1], [0, 0.5, 1])", "NaN"),
    ("Gradation([0, 0.5, 1], [0, 0.5, 1], basis='volume')", "basis"), ("Gradation([0, 1], [0, 1])", "positive smallest size"),
    ("Gradation([0, 1, 1], [0, 0, 1], r_max=-1)", "r_max must be > 0"), ("Gradation('ab', [0, 1])", "sizes must be a 1-D array"),
    ("Gradation.mixture([0.04, 0.08], [0, 0])", "ratio must be non-negative with a positive sum"),
    ("Gradation.mixture([0.04, 0.08], [1, math.inf])", "ratio"), ("Gradation.mixture([0.04, -0.08], [1, 1])", "diameters"),
    ("Gradation.mixture([], [])", "non-empty"), ("Gradation.mixture([0.04], [1, 2])", "equal length"),
]


def test_gradations(box):
    for expr, err in GRADATION_BAD:
        judge(box, f"from granpack.gradation import Gradation\n{expr}", "error", err)
    for ratio in ("[1e308, 1e308]", "[5e-324, 5e-324]", "[1e308, 5e-324]", "[0, 1e300]"):
        judge(box, "from granpack.gradation import Gradation\n"
              f"g = Gradation.mixture([0.04, 0.08], {ratio})\n"
              "p = granpack.pack(50, g, seed=0)\n"
              "result = bool(np.all(np.isin(p.radii, [0.02, 0.04])) and abs(g.fractions[-1] - 1) < 1e-15)", "ok")


SCENE_BAD = [
    ("5", "must be a table"), ("{'base': 5}", "key 'base' must be a table"), ("{'base': {}, 'axes': [1]}", "key 'axes' must be a table"),
    ("{'base': {'pack': {'n': 10}}, 'axes': {'pack.theta': 0.1}}", "empty or not a list"),
    ("{'base': {'pack': {'n': 10}}, 'seeds': [-1]}", "non-negative"), ("{'base': {'pack': {'n': 10}}, 'seeds': 0}", "seeds"),
    ("{'scene': 3}", "key 'scene' must be a file name"), ("{'base': {'pack': {'n': 10}}, 'axes': {'frame.ordering': ['x']}}", "frame"),
    ("{'base': {'pack': {'n': 10}, 'frame': {'G': 1, 'nu': 0.3, 'P': 1}}, 'axes': {'frame.ordering': ['sideways']}}",
     "frame.ordering' must be one of"),
    ("{'base': {'pack': {'n': 10}, 'measure': {'window': [0, 1, 1, 0]}}}", "measure.window"),
]


def test_sweep_and_scene_tables(box):
    for data, err in SCENE_BAD:
        judge(box, f"granpack.sweep.from_dict({data})", "error", err)
    judge(box, "granpack.sweep.run({'base': {'pack': {'n': 10}}}, chunk=0)", "error", "chunk must be")
    for text, err in (("b'\\xff\\xfe[pack]'", "not a UTF-8"), ("b'[pack\\n'", "not valid TOML"),
                      ("b'[pack]\\nn = 1000000000000\\n'", "needs about|more than the engine can index")):
        judge(box, f"import os\npath = os.path.join(tmp, 's.toml')\nopen(path, 'wb').write({text})\n"
              "from granpack import runner, scene\n"
              "sc = scene.load(path)\nrunner.run(sc, os.path.join(tmp, 'o'), quiet=True)", "error", err)


def test_cli_exit_codes(box):
    """The command line turns every ValueError into one line and exit 2, and leaves no file."""
    for setup, args, err in (
            ("open(os.path.join(tmp, 'f'), 'w').close()", "['run', '--out', os.path.join(tmp, 'f')]", "is a file, not a folder"),
            ("", "['run', os.path.join(tmp, 'missing.toml')]", "does not exist"),
            ("open(os.path.join(tmp, 'big.toml'), 'w').write('[pack]\\nn = 10000000000\\n')",
             "['run', os.path.join(tmp, 'big.toml'), '--out', os.path.join(tmp, 'o')]", "needs about|engine can index"),
            ("open(os.path.join(tmp, 'w.toml'), 'w').write('[pack]\\nn = 20\\n[measure]\\nwindow = [0, 1, 0, nan]\\n')",
             "['run', os.path.join(tmp, 'w.toml'), '--out', os.path.join(tmp, 'o')]", "window must be finite")):
        code = (f"import os, io, contextlib\n{setup}\nfrom granpack import cli\nerr = io.StringIO()\n"
                f"with contextlib.redirect_stderr(err):\n    rc = cli.main({args})\n"
                f"msg = err.getvalue()\nimport re\n"
                f"result = rc == 2 and len(msg.strip().splitlines()) == 1 and bool(re.search({err!r}, msg)) "
                f"and not os.path.exists(os.path.join(tmp, 'o'))")
        judge(box, code, "ok")


# -- the newer paths: stability, settling, import and export (issue 20) --------------------------
NEW_SETUP = ("from granpack import stability, export, io\n"
             "p = granpack.pack(30, 'S', r_max=0.08, theta=0.4, seed=0)\n")
NEW_BAD = [
    ("stability.check(p, loads=np.zeros((3, 3)))", "loads must be .* N = 30"),
    ("stability.check(p, rotation=np.array(['free']))", "rotation must be one of"),
    ("stability.check(os.path.join(tmp, 'p.npz'))", "packing must be a Packing"),
    ("stability.check(p, time_limit=0)", "time_limit must be > 0"),
    ("stability.check(p, time_limit=math.nan)", "time_limit must be a finite"),
    ("stability.check(p, method='admm')", "method must be one of"),
    ("stability.check(p, warm=5)", "warm must be a StabilityResult"),
    ("stability.check(granpack.pack(0, 'S'))", "no disks"),
    ("granpack.settle(p, max_rounds=0)", "max_rounds must be >= 1"),
    ("granpack.settle(p, max_steps=-1)", "max_steps must be >= 1"),
    ("granpack.settle(p, rotation='sideways')", "rotation must be one of"),
    ("granpack.settle(p, time_limit=math.inf)", "time_limit must be a finite"),
    ("granpack.settle(p, progress=3)", "progress must be callable"),
    ("granpack.settle('p.npz')", "packing must be a Packing"),
    ("granpack.Packing.from_arrays([[0.5, 0.1], [0.5, 0.1]], [0.1, 0.1], width=1.0)", "identical centres"),
    ("granpack.Packing.from_arrays([[0.5, 0.1], [0.55, 0.1]], [0.1, 0.1], width=1.0)", "overlaps disk 1 by 0.15"),
    ("granpack.Packing.from_arrays([[0.5, math.nan]], [0.1], width=1.0)", r"centers\[0\] must be finite"),
    ("granpack.Packing.from_arrays([[0.5, 0.1]], [-0.1], width=1.0)", r"radii\[0\] must be positive"),
    ("granpack.Packing.from_arrays([[1.5, 0.1]], [0.1], width=1.0)", "overlaps the right wall"),
    ("granpack.Packing.from_arrays([[0.5, 0.1]], [0.1], width=1.0, contact_tol=-1)", "contact_tol must be >= 0"),
    ("io.read_lammps_data(os.path.join(tmp, 'missing.data'))", "is not a file"),
    ("open(os.path.join(tmp, 'e.data'), 'w').close(); io.read_lammps_data(os.path.join(tmp, 'e.data'))",
     "e.data: no 'atoms' count"),
    ("open(os.path.join(tmp, 'g.xyz'), 'wb').write(bytes(range(256))); io.read_xyz(os.path.join(tmp, 'g.xyz'))",
     "g.xyz, line 2: not UTF-8"),
    ("open(os.path.join(tmp, 't.txt'), 'w').write('0.5 0.1 0.1\\n0.5 0.1 0.1\\n'); "
     "io.read_text(os.path.join(tmp, 't.txt'), width=1.0)", "t.txt: disks 0 and 1 have identical centres"),
    ("export.lammps(p, tmp)", "is a directory, not a file name"),
    ("export.lammps(p, os.path.join(tmp, 'x.data'), types='colour')", "types must be"),
    ("export.lammps(p, os.path.join(tmp, 'x.data'), mass='heavy')", "mass must be"),
    ("export.xyz(p, os.path.join(tmp, 'x.xyz'), types=0)", "types must be between 1 and"),
    ("export.vtk(p, os.path.join(tmp, 'x.vtu'), forces={'N': np.zeros(3)})", "forces: give the contact pairs"),
    ("export.write(p, os.path.join(tmp, 'x.q'), 'q')", "to must be one of"),
]
# Right answers, each checked by an invariant: the force verifier, no overlap, a round trip, the
# same verdict under a scaled load; and interrupted runs that leave no file behind.
NEW_OK = [
    "from granpack import certificate\n"
    "q = granpack.pack(40, 'S', r_max=0.08, theta=1.5, seed=1)\n"
    "r = stability.check(q, rotation='locked')\n"
    "result = (not r.stable) or certificate.verify(q, r.i, r.j, r.N, r.T, rotation='locked').ok",
    "w = granpack.loads.nodal(p, None)\n"
    "a, b = stability.check(p, rotation='free'), stability.check(p, rotation='free', loads=w * 1e-12)\n"
    "result = a.stable == b.stable and abs(a.unbalanced - b.unbalanced) <= 1e-6",
    "q, rec = granpack.settle(p, time_limit=120)\nc = q.contacts()\n"
    "result = rec.converged and stability.check(q, rotation='free').stable and bool((c.gap >= -1e-9).all())",
    "f = os.path.join(tmp, 'p.data'); export.lammps(p, f); q = io.read_lammps_data(f, theta=0.4)\n"
    "result = bool(np.array_equal(q.centers, p.centers) and np.array_equal(q.radii, p.radii))",
    "f = os.path.join(tmp, 'p.xyz'); export.xyz(p, f); q = io.read_xyz(f)\n"
    "result = bool(np.allclose(q.centers, p.centers, rtol=0, atol=1e-12))",
    "def stop(row, rec):\n    raise KeyboardInterrupt\n"
    "try:\n    granpack.settle(granpack.pack(60, 'S', r_max=0.06, theta=0.2, seed=2), progress=stop)\n"
    "    result = False\nexcept KeyboardInterrupt:\n    result = os.listdir(tmp) == []",
]


def test_new_paths_bad_arguments(box):
    for expr, err in NEW_BAD:
        judge(box, f"import os\n{NEW_SETUP}{expr}", "error", err)


def test_new_paths_right_answers_and_interruptions(box):
    for code in NEW_OK:
        judge(box, f"import os\n{NEW_SETUP}{code}", "ok", timeout=180)


# -- corrupt files --------------------------------------------------------------------------------
SAVE = ("import os\np = granpack.pack(60, 'M', theta=0.4, seed=3)\n"
        "csv = str(p.save(os.path.join(tmp, 'p.csv'))); npz = str(p.save(os.path.join(tmp, 'p.npz')))\n")


def load_check(path_var):
    # either a clear ValueError naming the file, or the very same packing (never another one)
    return (f"try:\n    q = granpack.Packing.load({path_var})\n    result = q == p\n"
            f"except ValueError as e:\n    assert {path_var} in str(e), str(e)\n    raise\n")


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
          database=None)
@given(kind=st.sampled_from(["truncate", "flip", "delete_line", "duplicate_line", "swap_lines", "insert"]),
       ext=st.sampled_from(["csv", "npz"]), where=st.floats(0, 1), byte=st.integers(0, 255))
def test_damaged_files(box, kind, ext, where, byte):
    if ext == "csv" and kind == "flip":
        kind = "edit_field"  # a flipped digit in a text file is a different valid number
    code = SAVE + f"path = {ext}\ndata = open(path, 'rb').read()\nk = int({where} * (len(data) - 1))\n"
    code += {
        "truncate": "data = data[:k]\n",
        "flip": f"data = data[:k] + bytes([data[k] ^ ({byte} or 1)]) + data[k + 1:]\n",
        "delete_line": "L = data.split(b'\\n'); del L[k % len(L)]; data = b'\\n'.join(L)\n",
        "duplicate_line": "L = data.split(b'\\n'); m = k % len(L); L.insert(m, L[m]); data = b'\\n'.join(L)\n",
        "swap_lines": "L = data.split(b'\\n'); m = k % (len(L) - 1); L[m], L[m + 1] = L[m + 1], L[m]; data = b'\\n'.join(L)\n",
        "insert": f"data = data[:k] + bytes([{byte}]) * 3 + data[k:]\n",
        "edit_field": ("L = data.split(b'\\n'); m = 3 + k % 60; F = L[m].split(b','); "
                       f"F[{byte} % 6] = [b'nan', b'-1', b'inf', b'', b'258', b'1e999', b'x', b'99'][{byte} % 8]; "
                       "L[m] = b','.join(F); data = b'\\n'.join(L)\n"),
    }[kind]
    code += "open(path, 'wb').write(data)\n" + load_check("path")
    out = judge(box, code, "either")
    if out["status"] == "ok" and kind in ("truncate", "delete_line", "duplicate_line", "edit_field"):
        # the same packing back from a damaged file is only possible where the damage hit
        # nothing that matters (a trailing newline, a comment line, an equal swap)
        assert out["result"] is True


# -- hypothesis: random scenes, arrays and curves ---------------------------------------------------
scene_strategy = st.fixed_dictionaries({
    "n": st.integers(0, 250), "gradation": st.sampled_from(["S", "M", "G"]),
    "r_frac": st.sampled_from([0.01, 0.03, 0.1, 0.25, 0.5]), "width": st.sampled_from([1e-3, 0.3, 1.0, 7.0, 1e3]),
    "theta": st.sampled_from([0.0, 0.2, 0.7, 1.5]), "cohesion": st.sampled_from([0.0, 1e-3, 1.0]),
    "walls": st.booleans(), "window": st.one_of(st.none(), st.tuples(st.floats(-0.5, 1.2), st.floats(0, 0.6))),
    "seed": st.integers(0, 2**32),
})


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
          database=None)
@given(sc=scene_strategy)
def test_random_scenes(box, sc):
    """pack, its invariants, both file round trips and the measurements: correct or a clear
    ValueError (a window with no room, a packing too thin to measure)."""
    w = sc["width"]
    r_max = sc["r_frac"] * w
    window = None if sc["window"] is None else (sc["window"][0] * w, (sc["window"][0] + sc["window"][1]) * w)
    code = (f"import os\np = granpack.pack({sc['n']}, {sc['gradation']!r}, r_max={r_max!r}, width={w!r}, "
            f"theta={sc['theta']!r}, cohesion={sc['cohesion'] * w!r}, walls={sc['walls']!r}, "
            f"drop_window={window!r}, seed={sc['seed']})\n"
            "if p.n:\n    helpers.check_invariants(p)\n"
            "for ext in ('csv', 'npz'):\n"
            "    q = granpack.Packing.load(p.save(os.path.join(tmp, 'p.' + ext)))\n"
            "    assert q == p and q.params == __import__('json').loads(__import__('json').dumps(p.params))\n"
            "try:\n    s = granpack.measure.summary(p)\n"
            "    assert all(math.isfinite(s[k]) for k in ('e', 'porosity', 'z', 'height')), s\n"
            "    assert s['e'] > 0 and 0 < s['porosity'] < 1\n"
            "except ValueError as e:\n    assert 'too thin' in str(e) or 'empty' in str(e), str(e)\n"
            "result = True\n")
    judge(box, code, "either", r"drop_window|more than half|r_max")


finite = st.floats(-2, 2, allow_nan=False)
weird = st.one_of(finite, st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -0.0, 1e308, 5e-324, -1.0]))


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
          database=None)
@given(n=st.integers(0, 6), data=st.data())
def test_random_packing_arrays(box, n, data):
    """Random arrays for Packing: refused clearly, or accepted and then safe to use everywhere
    (contacts, measurements, save and load, a deposit on top)."""
    c = data.draw(st.lists(st.tuples(weird, weird), min_size=n, max_size=n))
    r = data.draw(st.lists(st.one_of(st.floats(0.01, 0.2), weird), min_size=n, max_size=n))
    s = data.draw(st.lists(st.integers(-2, 300), min_size=n, max_size=n))
    u = data.draw(st.lists(st.tuples(st.integers(-6, 8), st.integers(-6, 8)), min_size=n, max_size=n))
    walls = data.draw(st.booleans())
    code = (f"p = granpack.Packing({c!r}, {r!r}, {s!r}, {u!r}, dict(width=1.0, walls={walls}, theta=0.0, "
            "cohesion=0.0, gs=1.0))\n".replace("nan", "math.nan").replace("inf", "math.inf")
            + "import os\nc = p.contacts()\nassert len(c) >= 0 and np.isfinite(c.gap).all()\n"
            "assert granpack.Packing.load(p.save(os.path.join(tmp, 'h.npz'))) == p\n"
            "granpack.measure.coordination(p, c)\n"
            "result = True\n")
    judge(box, code, "either", r"Packing: ")


@settings(max_examples=50, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
          database=None)
@given(d=st.lists(st.floats(-0.2, 1.2), min_size=0, max_size=6), f=st.lists(st.floats(-0.2, 1.2), min_size=0, max_size=6),
       basis=st.sampled_from(["number", "mass", "volume"]))
def test_random_gradation_curves(box, d, f, basis):
    """Random curves: refused clearly, or a curve whose quantiles are monotone, in [d_min, 1],
    inverse to its CDF, and whose samples pack."""
    code = (f"from granpack.gradation import Gradation\ng = Gradation(sorted({d!r}), sorted({f!r}), basis={basis!r})\n"
            "p = np.linspace(0, 1, 101)\n"
            "for b in ('number', 'mass'):\n"
            "    q = g.quantile(p, b)\n"
            "    assert np.all(np.diff(q) >= 0) and q[0] > 0 and q[-1] <= 1, q\n"
            "    assert np.all(g.cdf(q, b) >= p - 1e-9)\n"
            "pk = granpack.pack(40, g, r_max=0.05, seed=1)\n"
            "result = bool(np.all(pk.radii <= 0.05) and np.all(pk.radii > 0))\n")
    judge(box, code, "either", r"gradation|basis")


@settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True,
          database=None)
@given(p=st.floats(1e-6, 1 - 1e-6), dof=st.integers(1, 5000))
def test_random_t_quantiles(box, p, dof):
    from scipy import stats

    out = judge(box, f"result = granpack._stats.t_quantile({p!r}, {dof})", "ok")
    assert out["result"] == pytest.approx(stats.t.ppf(p, dof), rel=1e-9, abs=1e-12)


def test_summary_of_the_campaign(box):
    """Runs last in this module: nothing crashed, hung, failed unclearly or silently."""
    assert COUNTS["crash"] == COUNTS["hang"] == COUNTS["unclear"] == COUNTS["wrong"] == 0, BAD
    print(f"\ncampaign so far: {dict(COUNTS)}")
    with open(__import__("os").path.join(__import__("tempfile").gettempdir(), "granpack-campaign.json"), "w") as fh:
        json.dump(dict(COUNTS), fh)
