"""METIS orderings of the frame (ordering='metis' / 'metis-dof') and the 'auto' choice."""
import importlib.metadata
import math
import os
import sys

import numpy as np
import pytest

import granpack
from granpack import _core, frame

KW = dict(G=1e6, nu=0.3, P=0.01)


def _cmeel_metis_installed():
    try:
        importlib.metadata.distribution("cmeel-metis")
        return True
    except importlib.metadata.PackageNotFoundError:
        return False


def test_build_found_metis():
    # cmeel-metis is a build requirement on Linux and macOS: an isolated build (CI's) must find
    # it, and so must a --no-build-isolation build in an environment that has it
    if sys.platform.startswith(("linux", "darwin")) and (os.environ.get("CI") or _cmeel_metis_installed()):
        assert _core.HAVE_METIS
    assert ({"metis", "metis-dof"} <= set(frame.ORDERINGS)) == _core.HAVE_METIS


needs_metis = pytest.mark.skipif(not _core.HAVE_METIS, reason="this build has no METIS")


@needs_metis
@pytest.mark.parametrize("kind", ["S", "G"])
def test_metis_orders_solve_the_same_frame(kind):
    n = 600
    p = granpack.pack(n, kind, r_max=0.4 / math.sqrt(n), theta=0.0 if kind == "S" else 0.4, seed=3)
    ref = frame.analyze(p, ordering="disk-amd", **KW)
    for ordering in ("metis", "metis-dof"):
        res = frame.analyze(p, ordering=ordering, **KW)
        np.testing.assert_allclose(res.u, ref.u, rtol=0, atol=1e-10 * np.abs(ref.u).max())
        np.testing.assert_allclose(res.N, ref.N, rtol=0, atol=1e-9 * np.abs(ref.N).max())
        assert res.backward_error <= 1e-15
        # a different order of the same matrix: a different factor
        assert res.factor_nonzeros != ref.factor_nonzeros


@needs_metis
def test_auto_takes_metis_on_dense_frames_and_disk_amd_on_tree_like_ones():
    # dense: one size, frictionless (measured: METIS fills less there); tree-like: G, theta 0.4
    n = 3000
    dense = granpack.pack(n, "S", r_max=0.4 / math.sqrt(n), theta=0.0, seed=1)
    tree = granpack.pack(n, "G", r_max=0.4 / math.sqrt(n), theta=0.4, seed=1)
    nnz = {o: frame.analyze(dense, ordering=o, **KW).factor_nonzeros for o in ("auto", "metis", "disk-amd")}
    assert nnz["metis"] < nnz["disk-amd"]
    assert nnz["auto"] == nnz["metis"]
    nnz = {o: frame.analyze(tree, ordering=o, **KW).factor_nonzeros for o in ("auto", "disk-amd")}
    assert nnz["auto"] == nnz["disk-amd"]


def test_factor_flops_from_column_counts():
    # A row of touching disks on the floor, in their own order: block-tridiagonal, so the
    # columns of L below the diagonal hold 5, 4, 3 entries per disk (2, 1, 0 for the last).
    # Flops per column c (c + 1) + c: 35 + 24 + 15 = 74 per disk, 8 + 3 + 0 for the last.
    n = 30
    p = granpack.deposit(np.full(n, 0.01), 0.01 + 0.02 * np.arange(n), width=1.0)
    m = frame.members(p, **KW)
    c = m["contacts"]
    assert (c.j >= 0).sum() == n - 1
    f = _core.Frame(p.n, p.centers[:, 0], p.centers[:, 1], c.i, c.j, c.normal[:, 0], c.normal[:, 1],
                    m["length"], m["K"], m["L_t"], np.zeros(len(c), np.uint8), False, "natural", False, 1)
    assert f.factor_nonzeros == 12 * (n - 1) + 3
    assert f.factor_flops == 74 * (n - 1) + 11
    assert f.order_time >= 0.0


def test_metis_refused_clearly_where_the_build_has_none(monkeypatch):
    monkeypatch.setattr(_core, "HAVE_METIS", False)
    p = granpack.pack(30, "S", seed=0)
    with pytest.raises(ValueError, match="ordering='metis' needs METIS"):
        frame.analyze(p, ordering="metis", **KW)
