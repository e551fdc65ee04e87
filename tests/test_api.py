"""The public API: results, files, and every bad input of the issue (a ValueError that names
the parameter and the value)."""
import json
import math

import numpy as np
import pytest

import granpack


def test_packing_attributes():
    p = granpack.pack(200, "G", theta=0.4, seed=1)
    assert p.centers.shape == (200, 2) and p.centers.dtype == np.float64
    assert p.radii.shape == (200,) and p.supports.shape == (200, 2)
    assert p.supports.dtype == np.int64
    assert set(p.stop) <= set(granpack.STOP_REASONS)
    assert p.width == 1.0 and p.theta == 0.4 and p.params["seed"] == 1
    assert p.params["gradation"] == "G" and p.params["r_max"] == 0.08
    assert sum(p.stop_counts().values()) == 200
    assert "Packing(n=200" in repr(p)


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_save_and_load(tmp_path, suffix):
    p = granpack.pack(150, "M", theta=0.4, cohesion=0.003, seed=3)
    path = p.save(tmp_path / f"p{suffix}")
    q = granpack.Packing.load(path)
    assert q == p and q.params == json.loads(json.dumps(p.params))
    assert list(tmp_path.iterdir()) == [path]  # no temporary left behind


def test_empty_and_zero(tmp_path):
    p = granpack.pack(0, "S", seed=0)
    assert p.n == 0 and p.height == 0.0
    assert granpack.deposit([], []).n == 0
    for suffix in (".csv", ".npz"):
        assert granpack.Packing.load(p.save(tmp_path / f"e{suffix}")) == p
    assert len(p.contacts()) == 0
    with pytest.raises(ValueError, match="no disks"):
        granpack.frame.analyze(p, G=1.0, nu=0.3, P=1.0)


@pytest.mark.parametrize("walls", [True, False])
def test_drops_land_in_the_drop_window(walls):
    lo, hi = 0.45, 0.55
    p = granpack.pack(500, "G", r_max=0.02, seed=0, drop_window=(lo, hi), theta=0.4, walls=walls)
    assert p.params["drop_window"] == [lo, hi]
    radii, x, draws, *_ = granpack.packing.draw(500, "G", r_max=0.02, seed=0, drop_window=(lo, hi),
                                                walls=walls)
    np.testing.assert_array_equal(radii, p.radii)
    np.testing.assert_array_equal(draws, p.draws)
    # every drop is the drawn uniform mapped onto [max(lo, r), min(hi, width - r)] (SPEC 2)
    x_lo, x_hi = (np.maximum(lo, radii), np.minimum(hi, 1 - radii)) if walls else (lo, hi)
    np.testing.assert_array_equal(x, x_lo + draws[:, 1] * (x_hi - x_lo))
    assert np.all((x >= lo) & (x <= hi))
    # the packing is the deposit of exactly these drops; the first disk falls straight down
    assert granpack.deposit(radii, x, theta=0.4, walls=walls) == p
    assert p.centers[0, 0] == x[0] and p.centers[0, 1] == p.radii[0]
    # and the draws themselves are the generator's: sizes first, then drops
    u = np.random.default_rng(0).random(1000)
    np.testing.assert_array_equal(draws[:, 0], u[:500])
    np.testing.assert_array_equal(draws[:, 1], u[500:])


def test_open_floor_takes_any_abscissa():
    q = granpack.deposit([0.1], [-5.0], walls=False)
    np.testing.assert_array_equal(q.centers, [[-5.0, 0.1]])


def test_progress_callback():
    seen = []
    granpack.pack(20_000, "S", r_max=0.002, seed=0, progress=seen.append)
    assert seen and seen == sorted(seen) and seen[-1] < 20_000


OK = dict(radii=[0.1, 0.1], x_drop=[0.3, 0.6])


@pytest.mark.parametrize("kwargs,match", [
    (dict(radii=[0.1, 0.0], x_drop=[0.3, 0.6]), r"radii\[1\] must be positive.*0\.0"),
    (dict(radii=[-0.1, 0.1], x_drop=[0.3, 0.6]), r"radii\[0\] must be positive.*-0\.1"),
    (dict(radii=[0.1, math.nan], x_drop=[0.3, 0.6]), r"radii\[1\] must be positive.*nan"),
    (dict(radii=[0.6, 0.1], x_drop=[0.5, 0.6]), r"radii\[0\] = 0\.6 is more than half the width"),
    (dict(radii=[0.1, 0.1], x_drop=[0.05, 0.6]), r"x_drop\[0\] = 0\.05 is outside"),
    (dict(radii=[0.1, 0.1], x_drop=[0.3, 0.95]), r"x_drop\[1\] = 0\.95 is outside"),
    (dict(radii=[0.1, 0.1], x_drop=[0.3, math.nan]), r"x_drop\[1\] must be finite.*nan"),
    (dict(radii=[0.1, 0.1], x_drop=[0.3]), "same length, got 2 and 1"),
    (dict(OK, theta=-0.1), r"theta must be >= 0.*-0\.1"),
    (dict(OK, theta=math.pi / 2), "theta must be <"),
    (dict(OK, theta=math.nan), "theta must be a finite"),
    (dict(OK, cohesion=-1e-3), r"cohesion must be >= 0.*-0\.001"),
    (dict(OK, gs=0.0), r"gs must be > 0.*0\.0"),
    (dict(OK, gs=-2), "gs must be > 0.*-2"),
    (dict(OK, width=0), "width must be > 0"),
    (dict(OK, walls="yes"), "walls must be True or False"),
    (dict(radii=[[0.1]], x_drop=[0.3]), "radii must be a 1-D array"),
    (dict(radii="abc", x_drop=[0.3]), "radii must be a 1-D array of numbers"),
])
@pytest.mark.parametrize("deposit", [granpack.deposit, granpack.oracle.deposit])
def test_bad_deposit_input(deposit, kwargs, match):
    kw = dict(kwargs)
    with pytest.raises(ValueError, match=match):
        deposit(kw.pop("radii"), kw.pop("x_drop"), **kw)


@pytest.mark.parametrize("args,kwargs,match", [
    ((-1, "S"), {}, "n must be >= 0, got -1"),
    ((2.5, "S"), {}, "n must be an integer, got 2.5"),
    ((10, "S"), dict(r_max=0.0), "r_max must be > 0"),
    ((10, "S"), dict(r_max=0.6), "r_max = 0.6 is more than half the width"),
    ((10, granpack.Gradation([0, 0.5, 1], [0, 0, 1])), {}, "r_max must be given"),
    ((10, "S"), dict(drop_window=(0.6, 0.4)), "drop_window must be finite with lo <= hi"),
    ((10, "S"), dict(drop_window=(0.0, 0.01)), "drop_window .* leaves no room"),
    ((10, "S"), dict(drop_window=5), r"drop_window must be a pair"),
    ((10, "S"), dict(theta=2.0), "theta must be <"),
    ((10, "S"), dict(cohesion=-1.0), "cohesion must be >= 0"),
    ((10**9, "S"), dict(r_max=1e-6), r"n = 1000000000 disks needs about 16\d.\d GiB of memory"),
    ((2**31, "S"), dict(r_max=1e-6), "n: 2147483648 disks is more than the engine can index"),
    ((10, "S"), dict(seed=-1), "seed must be a non-negative integer, None or a numpy.random.Generator, got -1"),
    ((10, "S"), dict(seed=1.5), "seed must be a non-negative integer.*got 1.5"),
    ((10, "S"), dict(seed="abc"), "seed must be a non-negative integer.*got 'abc'"),
    ((10, "S"), dict(seed=True), "seed must be a non-negative integer.*got True"),
    ((10, "S"), dict(seed=[1, 2]), r"seed must be .*got \[1, 2\]"),
    ((10, "S"), dict(progress=42), "progress must be a callable .* or None, got 42"),
])
def test_bad_pack_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        granpack.pack(*args, **kwargs)


def test_bad_deposit_progress_and_size():
    with pytest.raises(ValueError, match="progress must be a callable"):
        granpack.deposit([0.1], [0.5], progress="yes")
    big = np.zeros(0)
    with pytest.raises(ValueError, match="radii: 3000000000 disks is more than the engine can index"):
        granpack.packing.check_disk_count("radii", 3 * 10**9, granpack.packing.ENGINE_BYTES_PER_DISK)
    assert big.size == 0


def test_mixture_of_huge_ratios_is_an_even_split():
    g = granpack.Gradation.mixture([0.04, 0.08], [1e308, 1e308])
    np.testing.assert_array_equal(g.fractions, [0.0, 0.0, 0.5, 0.5, 1.0])
    tiny = granpack.Gradation.mixture([0.04, 0.08], [5e-324, 5e-324])
    np.testing.assert_array_equal(tiny.fractions, g.fractions)


def test_bad_onto_and_files(tmp_path):
    p = granpack.pack(10, "S", seed=0)
    with pytest.raises(ValueError, match="onto has width=1.0"):
        granpack.deposit([0.1], [1.0], width=2.0, onto=p)
    with pytest.raises(ValueError, match="onto must be a Packing"):
        granpack.deposit([0.1], [0.5], onto="p")
    with pytest.raises(ValueError, match=r"must end in \.npz or \.csv"):
        p.save(tmp_path / "p.txt")
    with pytest.raises(ValueError, match="is not a file"):
        granpack.Packing.load(tmp_path / "missing.npz")
    with pytest.raises(ValueError, match="k must be <= n"):
        p.first(11)


def test_ctrl_c_stops_a_long_deposit():
    """SIGINT during a multi-second C++ deposit raises KeyboardInterrupt promptly (the GIL is
    released and signals are checked every few thousand disks)."""
    import signal
    import subprocess
    import sys

    code = ("import numpy as np, granpack\n"
            "n = 5_000_000\nr = np.full(n, 2e-4)\n"
            "x = r + np.random.default_rng(0).random(n) * (1 - 2 * r)\n"
            "print('go', flush=True)\n"
            "try:\n    granpack.deposit(r, x, theta=0.4)\n    print('finished')\n"
            "except KeyboardInterrupt:\n    print('interrupted')\n")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert child.stdout.readline().strip() == "go"
    import time

    time.sleep(0.5)
    child.send_signal(signal.SIGINT)
    out, _ = child.communicate(timeout=120)
    assert out.strip() == "interrupted"


def test_submodules_are_one_attribute_away_and_load_on_first_use(tmp_path):
    """PEP 562: after a plain ``import granpack`` every public submodule is an attribute; the
    heavy ones (matplotlib, dask) load only when used."""
    import subprocess
    import sys

    code = (
        "import sys, granpack\n"
        "heavy = ('matplotlib', 'dask', 'granpack.plot', 'granpack.sweep', 'granpack.io', 'granpack.measure')\n"
        "assert not [m for m in heavy if m in sys.modules], [m for m in heavy if m in sys.modules]\n"
        "p = granpack.pack(60, 'S', seed=1)\n"
        "assert granpack.measure.void_ratio(p)['e'] > 0 and 'granpack.measure' in sys.modules\n"
        "for name in ('measure', 'frame', 'loads', 'stability', 'export', 'gradation', 'contacts',\n"
        "             'plot', 'sweep', 'io', 'scene', 'reproduce', 'oracle'):\n"
        "    assert getattr(granpack, name).__name__ == 'granpack.' + name, name\n"
        "    assert name in dir(granpack)\n"
        "assert 'matplotlib' not in sys.modules and 'dask' not in sys.modules\n"
        "granpack.plot.save(granpack.plot.packing_figure(p), sys.argv[1])\n"
        "assert 'matplotlib' in sys.modules\n"
        "try:\n    granpack.nonesuch\nexcept AttributeError as e:\n    assert 'nonesuch' in str(e)\n"
        "else:\n    raise SystemExit('no AttributeError')\n")
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "p.png")], check=True)
