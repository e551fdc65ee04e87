"""Student-t quantiles (95 % intervals of --seeds and sweeps) against SciPy."""
import math

import numpy as np
import pytest
from scipy import stats

from granpack import reproduce
from granpack._stats import interval, t_quantile

DOFS = list(range(1, 121)) + [150, 199, 200, 500, 999, 1000, 4999, 9999, 10_000, 10_001, 10**5, 10**6]
PS = [1e-4, 0.001, 0.01, 0.025, 0.05, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 0.9, 0.95, 0.975, 0.99, 0.999, 0.9999]


def test_against_scipy_over_many_dof_and_p():
    got = np.array([[t_quantile(p, v) for p in PS] for v in DOFS])
    want = stats.t.ppf(np.array(PS)[None, :], np.array(DOFS)[:, None])
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-15)


def test_exact_small_dof():
    assert t_quantile(0.975, 1) == pytest.approx(math.tan(math.pi * 0.475), rel=1e-14)  # 12.706...
    assert t_quantile(0.975, 2) == pytest.approx(0.95 / math.sqrt(2 * 0.975 * 0.025), rel=1e-14)
    assert reproduce.t_quantile is t_quantile  # the name reproduce and sweeps use


def test_interval_against_scipy():
    v = [0.31, 0.29, 0.35, math.nan, 0.30]
    iv = interval(v)
    x = np.array([0.31, 0.29, 0.35, 0.30])
    lo, hi = stats.t.interval(0.95, 3, loc=x.mean(), scale=stats.sem(x))
    assert iv["k"] == 4 and iv["lo"] == pytest.approx(lo, rel=1e-12) and iv["hi"] == pytest.approx(hi, rel=1e-12)
    two = interval([1.0, 2.0])  # --seeds 2: one degree of freedom
    assert two["hi"] - two["mean"] == pytest.approx(12.706204736174707 * math.sqrt(0.5) / math.sqrt(2), rel=1e-12)


@pytest.mark.parametrize("p,dof,match", [(0.975, 0, "dof must be a positive integer"),
                                         (0.975, 1.5, "dof must be"), (0.975, True, "dof must be"),
                                         (1.0, 3, r"p must be in \(0, 1\)"), (math.nan, 3, "p must be in")])
def test_bad_arguments(p, dof, match):
    with pytest.raises(ValueError, match=match):
        t_quantile(p, dof)
