"""The frame's stiffness solved by Intel MKL PARDISO (``frame.analyze(solver="pardiso")``).

An optional backend (``pip install 'granpack[pardiso]'``: pypardiso and MKL from PyPI): a
supernodal, multithreaded Cholesky where Eigen's SimplicialLDLT, the default and the reference,
is column by column and serial. It pays on dense frames (frictionless one-size packings: 20
entries of the factor per unknown); see bench/results/frame-solvers.md. The core assembles the
matrix (``_core.Frame(..., factor=False)``) and computes the member forces; this module only
factors, solves and refines.
"""
from __future__ import annotations

import threading
import time

import numpy as np

_SPD = 2  # PARDISO's matrix type: real symmetric positive definite
_local = threading.local()  # one solver per thread: making one looks for MKL (ctypes'
                            # find_library, 0.33 s a time, measured) and its state is per solve


def _solver():
    import pypardiso

    if getattr(_local, "solver", None) is None:
        _local.solver = pypardiso.PyPardisoSolver(mtype=_SPD)
    return _local.solver


def available() -> bool:
    import importlib.util

    return importlib.util.find_spec("pypardiso") is not None


def solve(frame, F: np.ndarray, refine: int):
    """Displacements for each column of F (dofs x cases) and the reports and timings that
    ``_core.Frame.solve`` gives: the residual and backward error before and after ``refine``
    steps of iterative refinement (residuals in double precision here, long double in the
    core). Raises ValueError for a matrix PARDISO finds not positive definite (a mechanism)."""
    import pypardiso
    import scipy.sparse as sp

    indptr, indices, data = frame.upper_csr()
    n = indptr.size - 1
    U = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    d = U.diagonal()

    def apply(x):  # K x from its upper triangle
        return U @ x + U.T @ x - d[:, None] * x

    s = _solver()
    s.iparm[:] = 0  # PARDISO's defaults (METIS ordering), re-read every call
    try:
        t0 = time.perf_counter()
        try:
            s.factorize(U)
        except pypardiso.pardiso_wrapper.PyPardisoError as e:
            raise ValueError(f"the stiffness matrix is not positive definite (PARDISO: {e}): "
                             "the frame is singular, likely a mechanism") from None
        t_factor = time.perf_counter() - t0
        return _solved(s, U, F, refine, apply, frame.norm_inf, t_factor)
    finally:
        s.free_memory(everything=True)  # the factor and PARDISO's copy of the matrix


def _solved(s, U, F, refine, apply, norm_k, t_factor):
    X = np.asarray(s.solve(U, F)).reshape(F.shape)
    fn = np.abs(F).max(axis=0)

    def measure(X):
        rn = np.abs(apply(X) - F).max(axis=0)
        res = np.where(fn > 0, rn / np.where(fn > 0, fn, 1.0), rn)
        den = norm_k * np.abs(X).max(axis=0) + fn
        bwd = np.where(den > 0, rn / np.where(den > 0, den, 1.0), 0.0)
        bad = ~np.all(np.isfinite(X), axis=0)
        return np.where(bad, np.nan, res), np.where(bad, np.nan, bwd)

    res0, bwd0 = measure(X)
    for _ in range(refine):
        X = X + np.asarray(s.solve(U, F - apply(X))).reshape(F.shape)
    res, bwd = measure(X)
    nnz = int(s.get_iparm(18))  # nonzeros of the factor (PARDISO reports it on request, -1 in)
    report = {"residual": res.tolist(), "backward_error": bwd.tolist(),
              "residual_unrefined": res0.tolist(), "backward_error_unrefined": bwd0.tolist()}
    return X, report, {"factorise": t_factor, "factor_nonzeros": nnz}
