"""Shared by the frame tests: comparison with the oracle, packings built by hand."""
import numpy as np

from helpers import hand_packing  # noqa: F401  (the frame tests import it from here)


def rel_err(a, b):
    scale = max(np.abs(b).max(initial=0.0), 1e-300)
    return np.abs(np.asarray(a) - np.asarray(b)).max(initial=0.0) / scale


def assert_same(res, ref, tol=1e-8):
    np.testing.assert_array_equal(res.i, ref.i)
    np.testing.assert_array_equal(res.j, ref.j)
    for key in ("length", "R_eff", "a", "K", "L_t", "A", "I"):
        assert rel_err(getattr(res, key), getattr(ref, key)) < 1e-12, key
    force = max(np.abs(ref.N).max(), np.abs(ref.V).max())
    moment = max(np.abs(ref.M_i).max(), np.abs(ref.M_j).max(), 1e-300)
    assert np.abs(res.N - ref.N).max() <= tol * force
    assert np.abs(res.V - ref.V).max() <= tol * force
    assert np.abs(res.M_i - ref.M_i).max() <= tol * moment
    assert np.abs(res.M_j - ref.M_j).max() <= tol * moment
    np.testing.assert_allclose(res.reactions, ref.reactions, rtol=0, atol=tol * force)
    np.testing.assert_array_equal(res.excluded, ref.excluded)
    # the oracle computes its loads itself (SPEC 5): they agree to rounding
    np.testing.assert_allclose(res.loads, ref.loads, rtol=0, atol=1e-13 * np.abs(ref.loads).max())
