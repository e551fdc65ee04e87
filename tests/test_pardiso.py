"""frame.analyze(solver="pardiso"), the optional Intel MKL PARDISO backend: the same frames as
the dense NumPy oracle and as SimplicialLDLT (the default), the same errors, and clear errors
where it does not apply. pypardiso is part of the test extra, so CI runs every one of these; the
test that needs it absent fakes its absence."""
import importlib.util
import platform

import numpy as np
import pytest

import granpack
from granpack import _pardiso, frame, loads, oracle
from frame_helpers import assert_same

KW = dict(G=1e6, nu=0.3, P=0.01)

needs_pardiso = pytest.mark.skipif(not _pardiso.available(),
                                   reason="pypardiso is not installed (pip install '.[test]')")


def test_the_test_extra_brings_pardiso():
    # [test] includes [pardiso] on x86-64 (hypothesis comes only with [test]): a run installed
    # from it, as CI's is, must not skip the tests below
    if platform.machine() in ("x86_64", "AMD64") and importlib.util.find_spec("hypothesis"):
        assert _pardiso.available()


@needs_pardiso
@pytest.mark.parametrize("seed", range(8))
def test_pardiso_matches_the_dense_oracle(seed):
    rng = np.random.default_rng(500 + seed)
    p = granpack.pack(int(rng.integers(5, 200)), str(rng.choice(["S", "M", "G"])),
                      theta=float(rng.choice([0.0, 0.4, 1.0])),
                      cohesion=float(rng.choice([0.0, 0.003])), seed=seed)
    load = [None, loads.fig12()][seed % 2]
    kw = dict(G=float(rng.choice([1e3, 1e6, 1e9])), nu=float(rng.choice([0.0, 0.25, 0.5])),
              P=0.01, loads=load, supports=str(rng.choice(["fixed", "slide"])))
    ref = oracle.frame.analyze(p, **kw)
    res = frame.analyze(p, solver="pardiso", **kw)
    assert_same(res, ref)
    np.testing.assert_allclose(res.u, ref.u, rtol=0, atol=1e-8 * np.nanmax(np.abs(ref.u)))
    assert res.backward_error <= 1e-14 and res.residual <= 1e-8
    assert res.equilibrium_error <= 1e-9
    assert np.isnan(res.pivot_ratio) and res.factor_nonzeros > 0


@needs_pardiso
@pytest.mark.parametrize("kind,theta,model", [("S", 0.0, "frame"), ("G", 0.4, "frame"),
                                              ("S", 0.0, "truss")])
def test_pardiso_matches_ldlt_on_larger_frames(kind, theta, model):
    n = 3000
    p = granpack.pack(n, kind, r_max=0.4 / np.sqrt(n), theta=theta, seed=4)
    cases = {"weight": None, "fig12": loads.fig12()}
    try:
        ref = frame.analyze_cases(p, cases, model=model, **KW)
    except ValueError as e:  # a truss that is a mechanism: PARDISO must refuse it too
        with pytest.raises(ValueError, match="singular"):
            frame.analyze_cases(p, cases, model=model, solver="pardiso", **KW)
        assert "singular" in str(e)
        return
    res = frame.analyze_cases(p, cases, model=model, solver="pardiso", **KW)
    for name in cases:
        a, b = ref[name], res[name]
        assert np.array_equal(a.i, b.i) and np.array_equal(a.excluded, b.excluded)
        scale = np.abs(a.N).max()
        for key in ("N", "V", "M_i", "M_j"):
            np.testing.assert_allclose(getattr(b, key), getattr(a, key), rtol=0, atol=1e-9 * scale)
        assert b.backward_error <= 1e-14 and b.equilibrium_error <= 1e-9
        assert b.residual_unrefined >= 0 and b.timings["factorise"] > 0


@needs_pardiso
def test_pardiso_refuses_a_mechanism():
    p = granpack.pack(2000, "S", theta=0.0, seed=2, r_max=0.4 / np.sqrt(2000))
    with pytest.raises(ValueError, match="not positive definite.*singular"):
        frame.analyze(p, model="truss", solver="pardiso", **KW)
    # disks that reach no support are named before any factorisation, as with SimplicialLDLT
    c = np.array([[0.5, 0.05], [0.5, 0.5]])
    lone = granpack.Packing(c, np.array([0.05, 0.05]), np.zeros(2, np.int8),
                            np.full((2, 2), granpack.NO_SUPPORT),
                            dict(width=1.0, theta=0.4, cohesion=0.0, gs=1.0, walls=True, n=2))
    with pytest.raises(ValueError, match="not connected to any support through contacts: 1 "):
        frame.analyze(lone, solver="pardiso", **KW)


@needs_pardiso
def test_pardiso_reuses_one_solver_per_thread():
    p = granpack.pack(300, "G", theta=0.4, seed=1)
    a = frame.analyze(p, solver="pardiso", **KW)
    b = frame.analyze(p, solver="pardiso", **KW)  # the kept solver, its memory freed between
    assert np.array_equal(a.u, b.u, equal_nan=True)


@pytest.mark.parametrize("kwargs,match", [
    (dict(solver="cholmod"), "solver must be one of"),
    (dict(solver="pardiso", ordering="nd"), "leave ordering='auto'"),
    (dict(solver="pardiso", scaling=True), "leave ordering='auto' and scaling=False"),
])
def test_bad_solver_input(kwargs, match):
    p = granpack.pack(50, "S", seed=0)
    with pytest.raises(ValueError, match=match):
        frame.analyze(p, **KW, **kwargs)


def test_pardiso_absent_is_a_clear_error(monkeypatch, tmp_path, capsys):
    import sys

    from granpack import cli

    monkeypatch.setitem(sys.modules, "pypardiso", None)  # import pypardiso: ImportError
    p = granpack.pack(50, "S", seed=0)
    with pytest.raises(ImportError, match=r"pypardiso is needed for the frame's PARDISO solver.*"
                                          r"pip install 'granpack\[pardiso\]'"):
        frame.analyze(p, solver="pardiso", **KW)
    (tmp_path / "s.toml").write_text(SCENE + "solver = 'pardiso'\n")
    assert cli.main(["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "granpack[pardiso]" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


SCENE = "[pack]\nn = 120\ngradation = 'M'\ntheta = 0.4\nseed = 0\n" \
        "[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nloads = ['self-weight', 'fig12']\n"


@needs_pardiso
def test_a_scene_asks_for_pardiso(tmp_path):
    import json

    from granpack import cli

    for name, extra in (("ldlt", ""), ("pardiso", "solver = 'pardiso'\n")):
        (tmp_path / f"{name}.toml").write_text(SCENE + extra)
        assert cli.main(["run", str(tmp_path / f"{name}.toml"), "--out", str(tmp_path / name),
                         "--quiet"]) == 0
    a, b = (json.loads((tmp_path / k / "frame.json").read_text()) for k in ("ldlt", "pardiso"))
    assert a.keys() == b.keys()
    ra, rb = (np.loadtxt(tmp_path / k / "members.csv", delimiter=",", skiprows=1,
                         usecols=range(11, 15)) for k in ("ldlt", "pardiso"))  # N, V, M_i, M_j
    np.testing.assert_allclose(rb, ra, rtol=0, atol=1e-9 * np.abs(ra).max())


@pytest.mark.parametrize("extra,match", [
    ("solver = 'cholmod'\n", "key 'frame.solver' must be one of ('ldlt', 'pardiso')"),
    ("solver = 'pardiso'\nordering = 'nd'\n", "leave 'frame.ordering' at 'auto'"),
])
def test_bad_scene_solver(tmp_path, capsys, extra, match):
    from granpack import cli

    (tmp_path / "bad.toml").write_text(SCENE + extra)
    assert cli.main(["run", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert match in err and not (tmp_path / "out").exists()
