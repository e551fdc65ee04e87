"""Gradation curves (SPEC section 2): cumulative size distributions, by number or by mass.

A curve is tabulated as points (d, F) with normalised size d in [0, 1] (the disk radius is
``r_max * d``), linear between points; a vertical step (two points with the same d) is a
discrete size. Internally a curve becomes pieces of the *number* distribution -- discrete
sizes, and intervals on which either the number density or the mass density is constant -- so
that sampling is an exact inverse transform ``R = r_max * F_number^-1(A)`` for A uniform on
[0, 1), whichever basis the curve was given in. In two dimensions the mass of a disk is
proportional to d**2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _validate

_ATOM, _UNIFORM, _INV2 = 0, 1, 2  # number density: point mass, constant, or ~ 1/d^2 (mass constant)
PERCENTS = (10, 30, 50, 60)


@dataclass(frozen=True)
class Gradation:
    """A cumulative gradation curve F(d) over the normalised size d in [0, 1].

    Parameters
    ----------
    sizes, fractions : array_like
        Tabulated points of F(d): ``sizes`` non-decreasing in [0, 1], ``fractions`` non-decreasing
        from 0 to 1. Equal consecutive sizes make a step (a discrete size).
    basis : {"number", "mass"}
        What F counts: the fraction of particles (the paper's choice) or of mass (sieve analysis).
    name : str, optional
    r_max : float, optional
        The natural maximum radius of this curve (the presets carry the paper's); ``pack`` uses it
        when called with ``r_max=None``.

    Raises
    ------
    ValueError
        A bad curve: empty, not monotone, not starting at 0 or ending at 1, NaN, no positive
        smallest size.

    Examples
    --------
    >>> from granpack import Gradation
    >>> sand = Gradation([0, 0.2, 0.5, 1.0], [0, 0, 0.6, 1.0], basis="mass")
    >>> float(sand.cdf(0.5, basis="mass"))
    0.6
    """

    sizes: np.ndarray
    fractions: np.ndarray
    basis: str = "number"
    name: str | None = None
    r_max: float | None = None

    def __post_init__(self):
        d = _validate.vector("gradation sizes", self.sizes)
        f = _validate.vector("gradation fractions", self.fractions)
        if d.size == 0 or f.size == 0:
            raise ValueError("gradation curve is empty: give at least two points (d, F)")
        if d.size != f.size:
            raise ValueError(f"gradation sizes and fractions differ in length: {d.size} and {f.size}")
        if d.size < 2:
            raise ValueError(f"gradation curve needs at least two points, got {d.size}")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(f))):
            raise ValueError(f"gradation curve has NaN or infinite values: sizes={d}, fractions={f}")
        if np.any(np.diff(d) < 0):
            raise ValueError(f"gradation sizes must be non-decreasing, got {d}")
        if np.any(np.diff(f) < 0):
            raise ValueError(f"gradation fractions must be non-decreasing (monotone), got {f}")
        if d[0] < 0 or d[-1] > 1:
            raise ValueError(f"gradation sizes must lie in [0, 1], got {d}")
        if f[0] != 0:
            raise ValueError(f"gradation curve must start at F = 0, got F[0] = {f[0]}")
        if abs(f[-1] - 1.0) > 1e-9:
            raise ValueError(f"gradation curve must end at F = 1, got F[-1] = {f[-1]}")
        if self.basis not in ("number", "mass"):
            raise ValueError(f"gradation basis must be 'number' or 'mass', got {self.basis!r}")
        f = f / f[-1]
        d_min = d[np.flatnonzero(f > 0)[0] - 1] if f[0] == 0 else d[0]
        if not d_min > 0:
            raise ValueError("gradation curve must have a positive smallest size: F must stay 0 "
                             f"up to some d > 0, got sizes={d}, fractions={f}")
        if self.r_max is not None:
            _validate.real("r_max", self.r_max, lo=0, lo_open=True)
        object.__setattr__(self, "sizes", d)
        object.__setattr__(self, "fractions", f)
        object.__setattr__(self, "_pieces", self._build_pieces(d, f))

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def mixture(cls, diameters, ratio, *, name=None) -> "Gradation":
        """Discrete sizes mixed by number ratio (Table 1 of the paper: diameters 0.04/0.08/0.16).

        Sizes are normalised by the largest listed diameter, so ``r_max`` is half of it.

        Parameters
        ----------
        diameters : sequence of float
            Positive diameters.
        ratio : sequence of float
            Number ratio of each diameter (any positive scale, e.g. percent).
        name : str, optional

        Returns
        -------
        Gradation

        Raises
        ------
        ValueError
            Lengths that differ, a non-positive diameter, or a bad ratio.

        Examples
        --------
        >>> from granpack import Gradation
        >>> mix = Gradation.mixture([0.04, 0.08, 0.16], ratio=[40, 40, 20])
        >>> mix.r_max
        0.08
        """
        dia = _validate.vector("diameters", diameters)
        w = _validate.vector("ratio", ratio)
        if dia.size == 0 or dia.size != w.size:
            raise ValueError(f"diameters and ratio must be non-empty and of equal length, got "
                             f"{dia.size} and {w.size}")
        if not (np.all(np.isfinite(dia)) and np.all(dia > 0)):
            raise ValueError(f"diameters must be positive, got {dia}")
        if not (np.all(np.isfinite(w)) and np.all(w >= 0) and w.max() > 0):
            raise ValueError(f"ratio must be non-negative with a positive sum, got {w}")
        order = np.argsort(dia)
        w = w / w.max()  # first: a sum of ratios near 1e308 would overflow
        dia, w = dia[order], w[order] / w.sum()
        d = dia / dia.max()
        sizes, fracs, acc = [0.0], [0.0], 0.0
        for di, wi in zip(d, w):
            if wi == 0:
                continue
            sizes += [di, di]
            fracs += [acc, acc + wi]
            acc += wi
        fracs[-1] = 1.0
        label = name or "mix " + "/".join(f"{x:g}" for x in np.asarray(ratio, float))
        return cls(np.array(sizes), np.array(fracs), basis="number", name=label,
                   r_max=float(dia.max()) / 2)

    @staticmethod
    def _build_pieces(d, f):
        kind, d0, d1, w = [], [], [], []
        for k in range(d.size - 1):
            wk = f[k + 1] - f[k]
            if wk <= 0:
                continue
            kind.append(_ATOM if d[k] == d[k + 1] else -1)
            d0.append(d[k])
            d1.append(d[k + 1])
            w.append(wk)
        kind, d0, d1, w = map(np.asarray, (kind, d0, d1, w))
        return kind, d0, d1, w

    # -- the number distribution --------------------------------------------------------------
    def _number_pieces(self):
        """(kind, d0, d1, number weight) with weights summing to 1."""
        kind, d0, d1, w = self._pieces
        if self.basis == "number":
            kind = np.where(kind == _ATOM, _ATOM, _UNIFORM)
            return kind, d0, d1, w
        # mass basis: an atom of mass w holds w/d^2 disks; a segment of constant mass density
        # rho = w/(d1-d0) holds rho*(1/d0 - 1/d1) disks.
        kind = np.where(kind == _ATOM, _ATOM, _INV2)
        with np.errstate(divide="ignore", invalid="ignore"):
            wn = np.where(kind == _ATOM, w / d0**2, w / (d1 - d0) * (1 / d0 - 1 / d1))
        return kind, d0, d1, wn / wn.sum()

    def _piece_mass(self, kind, d0, d1, wn):
        with np.errstate(divide="ignore", invalid="ignore"):
            c = wn / (1 / d0 - 1 / d1)
            m = np.select([kind == _ATOM, kind == _UNIFORM],
                          [wn * d0**2, wn * (d1**3 - d0**3) / (3 * (d1 - d0))], c * (d1 - d0))
        return m / m.sum()

    def quantile(self, p, basis: str = "number") -> np.ndarray:
        """Normalised size d at cumulative fraction p: the smallest d with F(d) >= p.

        Parameters
        ----------
        p : float or array_like
            In [0, 1].
        basis : {"number", "mass"}, default "number"

        Returns
        -------
        float or ndarray
        """
        if basis not in ("number", "mass"):
            raise ValueError(f"basis must be 'number' or 'mass', got {basis!r}")
        p = np.asarray(p, dtype=np.float64)
        kind, d0, d1, wn = self._number_pieces()
        w = wn if basis == "number" else self._piece_mass(kind, d0, d1, wn)
        cum = np.concatenate([[0.0], np.cumsum(w)])
        cum[-1] = 1.0
        k = np.clip(np.searchsorted(cum, p, side="left") - 1, 0, w.size - 1)  # F(d) >= p
        t = np.clip((p - cum[k]) / w[k], 0.0, 1.0)
        a, b, kk = d0[k], d1[k], kind[k]
        with np.errstate(divide="ignore", invalid="ignore"):
            if basis == "number":
                inv2 = 1.0 / (1.0 / a - t * (1.0 / a - 1.0 / b))
                return np.select([kk == _ATOM, kk == _UNIFORM], [a, a + t * (b - a)], inv2)
            cubic = np.cbrt(a**3 + t * (b**3 - a**3))
            return np.select([kk == _ATOM, kk == _UNIFORM], [a, cubic], a + t * (b - a))

    def cdf(self, d, basis: str = "number") -> np.ndarray:
        """F(d): the fraction (by number or by mass) of disks with normalised size <= d.

        Parameters
        ----------
        d : float or array_like
        basis : {"number", "mass"}, default "number"

        Returns
        -------
        float or ndarray
        """
        if basis not in ("number", "mass"):
            raise ValueError(f"basis must be 'number' or 'mass', got {basis!r}")
        x = np.asarray(d, dtype=np.float64)[..., None]
        kind, d0, d1, wn = self._number_pieces()
        w = wn if basis == "number" else self._piece_mass(kind, d0, d1, wn)
        s = np.clip(x, d0, d1)
        with np.errstate(divide="ignore", invalid="ignore"):
            if basis == "number":
                part = np.select([kind == _ATOM, kind == _UNIFORM],
                                 [np.ones_like(s), (s - d0) / (d1 - d0)],
                                 (1 / d0 - 1 / s) / (1 / d0 - 1 / d1))
            else:
                part = np.select([kind == _ATOM, kind == _UNIFORM],
                                 [np.ones_like(s), (s**3 - d0**3) / (d1**3 - d0**3)],
                                 (s - d0) / (d1 - d0))
        part = np.where(x < d0, 0.0, np.where(x >= d1, 1.0, part))
        return np.clip((w * part).sum(axis=-1), 0.0, 1.0)

    def sample(self, n: int, rng: np.random.Generator, r_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Radii of n disks, ``r_max * F_number^-1(A)``.

        Parameters
        ----------
        n : int
        rng : numpy.random.Generator
            Draws the n uniforms A.
        r_max : float

        Returns
        -------
        radii, draws : ndarray of float
            The radii and the uniform draws A.
        """
        a = rng.random(n)
        return r_max * self.quantile(a, "number"), a

    def stats(self, r_max: float | None = None, basis: str = "mass") -> dict:
        """D10, D30, D50, D60 (diameters, 2 r_max d), Cu = D60/D10 and Cc = D30^2/(D10 D60).

        Parameters
        ----------
        r_max : float, optional
            Default: the curve's own.
        basis : {"mass", "number"}, default "mass"
            "mass" is the geotechnical convention (percent finer by mass).

        Returns
        -------
        dict
            ``D10``, ``D30``, ``D50``, ``D60``, ``Cu``, ``Cc``.

        Examples
        --------
        >>> from granpack import Gradation
        >>> sorted(Gradation.mixture([0.04, 0.08, 0.16], ratio=[40, 40, 20]).stats())
        ['Cc', 'Cu', 'D10', 'D30', 'D50', 'D60']
        """
        r_max = self.r_max if r_max is None else r_max
        scale = 2.0 * (1.0 if r_max is None else r_max)
        return _d_values({p: scale * float(self.quantile(p / 100.0, basis)) for p in PERCENTS})


def _d_values(dp: dict) -> dict:
    out = {f"D{p}": v for p, v in dp.items()}
    out["Cu"] = dp[60] / dp[10]
    out["Cc"] = (dp[30] / dp[10]) * (dp[30] / dp[60])  # D30^2 / (D10 D60), without overflow
    return out


def stats_of_radii(radii, basis: str = "mass") -> dict:
    """D10 ... D60, Cu and Cc of sampled disks.

    Parameters
    ----------
    radii : array_like of float
    basis : {"mass", "number"}, default "mass"
        By mass (weights ~ r^2 in 2-D) or by number.

    Returns
    -------
    dict
        ``D10``, ``D30``, ``D50``, ``D60`` (diameters), ``Cu``, ``Cc``.

    Examples
    --------
    >>> import granpack
    >>> s = granpack.gradation.stats_of_radii(granpack.pack(500, "G", r_max=0.02, seed=0).radii)
    >>> bool(s["D10"] <= s["D60"])
    True
    """
    if basis not in ("number", "mass"):
        raise ValueError(f"basis must be 'number' or 'mass', got {basis!r}")
    r = _validate.vector("radii", radii)
    if r.size == 0:
        raise ValueError("radii is empty: no disks to grade")
    k = _validate.first_bad(~(r > 0) | ~np.isfinite(r))
    if k is not None:
        raise ValueError(f"radii[{k}] must be positive and finite, got {float(r[k])!r}")
    dia = np.sort(2.0 * r)
    w = (dia / dia[-1]) ** 2 if basis == "mass" else np.ones_like(dia)  # scaled: no overflow
    cum = np.cumsum(w) / w.sum()
    return _d_values({p: float(dia[min(np.searchsorted(cum, p / 100.0 - 1e-12), dia.size - 1)])
                      for p in PERCENTS})


# The paper's three types (its Fig. 8). Where the paper's figures give no numbers, our choices:
# S: one size. M: three discrete sizes d = 1/4, 1/2, 1 by number 50/30/20 (like Murayama's mix of
# small, medium and large). G: sizes uniformly distributed by number on d in [0.1, 1].
S = Gradation(np.array([0.0, 1.0, 1.0]), np.array([0.0, 0.0, 1.0]), name="S", r_max=0.04)
M = Gradation(np.array([0.0, 0.25, 0.25, 0.5, 0.5, 1.0, 1.0]),
              np.array([0.0, 0.0, 0.5, 0.5, 0.8, 0.8, 1.0]), name="M", r_max=0.15)
G = Gradation(np.array([0.0, 0.1, 1.0]), np.array([0.0, 0.0, 1.0]), name="G", r_max=0.08)
PRESETS = {"S": S, "M": M, "G": G}


def resolve(gradation) -> Gradation:
    """A Gradation, given one or a preset's name.

    Parameters
    ----------
    gradation : Gradation or {"S", "M", "G"}

    Returns
    -------
    Gradation

    Raises
    ------
    ValueError
        Neither a Gradation nor a preset's name.
    """
    if isinstance(gradation, Gradation):
        return gradation
    if isinstance(gradation, str) and gradation.upper() in PRESETS:
        return PRESETS[gradation.upper()]
    raise ValueError(f"gradation must be a Gradation or one of {sorted(PRESETS)}, got {gradation!r}")
