"""Small statistics without SciPy: Student-t quantiles and 95 % intervals of a mean."""
from __future__ import annotations

import functools
import math

SERIES_MAX_DOF = 10_000  # above: the Cornish-Fisher expansion is exact to double precision


def _t_two_sided(theta: float, dof: int) -> float:
    """P(|T| <= t) for t = sqrt(dof) tan(theta), by the finite series of Abramowitz & Stegun
    26.7.3-4 (exact for integer dof)."""
    c2, s = math.cos(theta) ** 2, math.sin(theta)
    if dof % 2 == 0:
        term = total = 1.0
        for k in range(1, dof // 2):
            term *= c2 * (2 * k - 1) / (2 * k)
            total += term
        return s * total
    if dof == 1:
        return 2 * theta / math.pi
    term = total = math.cos(theta)
    for k in range(1, (dof - 1) // 2):
        term *= c2 * (2 * k) / (2 * k + 1)
        total += term
    return 2 / math.pi * (theta + s * total)


@functools.lru_cache(maxsize=1024, typed=True)
def t_quantile(p: float, dof: int) -> float:
    """The p-quantile of Student's t with ``dof`` degrees of freedom (dof a positive integer)."""
    if isinstance(dof, bool) or not isinstance(dof, int) or dof < 1:
        raise ValueError(f"dof must be a positive integer, got {dof!r}")
    p = float(p)
    if not 0 < p < 1:
        raise ValueError(f"p must be in (0, 1), got {p!r}")
    if p < 0.5:
        return -t_quantile(1 - p, dof)
    if p == 0.5:
        return 0.0
    from statistics import NormalDist

    z = NormalDist().inv_cdf(p)
    if dof > SERIES_MAX_DOF:
        v = float(dof)
        return z + (z**3 + z) / (4 * v) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2) + \
            (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)
    # Solve P(|T| <= t) = 2p - 1 for theta = atan(t / sqrt(dof)) in (0, pi/2): Newton steps
    # kept inside a shrinking bracket; dA/dtheta = 2 G((v+1)/2) / (sqrt(pi) G(v/2)) cos^(v-1).
    target = 2 * p - 1
    lo, hi = 0.0, math.pi / 2
    c = 2 * math.exp(math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2)) / math.sqrt(math.pi)
    theta = min(max(math.atan(z / math.sqrt(dof)), 1e-300), math.pi / 2 * (1 - 1e-16))
    for _ in range(200):
        f = _t_two_sided(theta, dof) - target
        if f > 0:
            hi = theta
        else:
            lo = theta
        slope = c * math.cos(theta) ** (dof - 1)
        step = theta - f / slope if slope > 0 else math.nan
        nxt = step if lo < step < hi else 0.5 * (lo + hi)
        if nxt == theta or hi - lo <= 4 * math.ulp(theta):
            break
        theta = nxt
    return math.sqrt(dof) * math.tan(theta)


def interval(values) -> dict:
    """Mean, sample standard deviation and the 95 % t interval of the mean of the finite values."""
    v = [float(x) for x in values if math.isfinite(x)]
    k = len(v)
    mean = math.fsum(v) / k if k else math.nan
    sd = math.sqrt(math.fsum((x - mean) ** 2 for x in v) / (k - 1)) if k > 1 else math.nan
    half = t_quantile(0.975, k - 1) * sd / math.sqrt(k) if k > 1 else math.nan
    return {"mean": mean, "sd": sd, "lo": mean - half, "hi": mean + half, "k": k}
