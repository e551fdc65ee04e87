"""Packing: the arrays of a deposited packing, and the two ways to make one.

``deposit`` replays explicit radii and drop abscissae through the C++ engine; ``pack`` draws them
from a gradation with one seeded generator. Both validate first, so bad input is a ValueError
naming the parameter and its value.
"""
from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np

from . import _core, _validate
from .gradation import resolve

STOP_REASONS = ("floor", "wall", "perched", "cradled")
FLOOR, LEFT_WALL, RIGHT_WALL, NO_SUPPORT = _core.FLOOR, _core.LEFT_WALL, _core.RIGHT_WALL, _core.NO_SUPPORT
SUPPORT_NAMES = {FLOOR: "floor", LEFT_WALL: "left wall", RIGHT_WALL: "right wall", NO_SUPPORT: ""}


class Packing:
    """A packing of N disks in a box of the given width (floor at y = 0).

    Attributes
    ----------
    centers : (N, 2) float64
    radii : (N,) float64
    stop : (N,) str -- how each disk stopped: "floor", "wall", "perched" or "cradled"
    supports : (N, 2) int64 -- what holds each disk: disk indices, or FLOOR (-1), LEFT_WALL (-2),
        RIGHT_WALL (-3); NO_SUPPORT (-4) fills the unused slot. floor: (FLOOR, -4) after a straight
        fall, (disk, FLOOR) after a slide; wall: (disk, wall); perched: (disk, -4); cradled: (disk, disk).
    width, walls, theta, cohesion, gs : the scene; ``params`` holds these and how the packing was
        made (gradation, r_max, seed, drop_window, n) where known.
    draws : (N, 2) float64 or None -- for ``pack``, the uniform draws (size, drop) of each disk.
    """

    def __init__(self, centers, radii, stop_code, supports, params: dict, draws=None):
        self.centers = np.asarray(centers, dtype=np.float64).reshape(-1, 2)
        self.radii = np.asarray(radii, dtype=np.float64)
        self.stop_code = np.asarray(stop_code, dtype=np.int8)
        self.supports = np.asarray(supports, dtype=np.int64).reshape(-1, 2)
        self.params = dict(params)
        self.draws = None if draws is None else np.asarray(draws, dtype=np.float64).reshape(-1, 2)
        for a in (self.centers, self.radii, self.stop_code, self.supports):
            a.setflags(write=False)

    # -- scene -------------------------------------------------------------------------------
    width = property(lambda self: float(self.params["width"]))
    walls = property(lambda self: bool(self.params["walls"]))
    theta = property(lambda self: float(self.params["theta"]))
    cohesion = property(lambda self: float(self.params["cohesion"]))
    gs = property(lambda self: float(self.params["gs"]))

    @property
    def stop(self) -> np.ndarray:
        return np.asarray(STOP_REASONS)[self.stop_code]

    def __len__(self) -> int:
        return self.radii.size

    @property
    def n(self) -> int:
        return self.radii.size

    @property
    def height(self) -> float:
        """Packed height: the highest disk top (0 for an empty packing)."""
        return float((self.centers[:, 1] + self.radii).max()) if self.n else 0.0

    def first(self, k: int) -> "Packing":
        """The packing as it was after its first k disks (supports only point backwards)."""
        k = _validate.integer("k", k, lo=0)
        if k > self.n:
            raise ValueError(f"k must be <= n = {self.n}, got {k}")
        draws = None if self.draws is None else self.draws[:k]
        return Packing(self.centers[:k], self.radii[:k], self.stop_code[:k], self.supports[:k],
                       dict(self.params, n=k), draws)

    def contacts(self, rel_tol: float = 1e-9):
        """All contacts of the finished packing (see granpack.contacts.Contacts)."""
        from . import contacts

        return contacts.find(self, rel_tol)

    def stop_counts(self) -> dict:
        counts = np.bincount(self.stop_code, minlength=len(STOP_REASONS))
        return {name: int(c) for name, c in zip(STOP_REASONS, counts)}

    def summary(self) -> dict:
        return {"n": self.n, "params": _jsonable(self.params), "stop_counts": self.stop_counts(),
                "height": self.height}

    def __repr__(self) -> str:
        return (f"Packing(n={self.n}, width={self.width:g}, theta={self.theta:g}, "
                f"cohesion={self.cohesion:g}, height={self.height:.4g}, stops={self.stop_counts()})")

    def __eq__(self, other) -> bool:
        return (isinstance(other, Packing) and np.array_equal(self.centers, other.centers)
                and np.array_equal(self.radii, other.radii)
                and np.array_equal(self.stop_code, other.stop_code)
                and np.array_equal(self.supports, other.supports))

    __hash__ = None

    # -- files -------------------------------------------------------------------------------
    def save(self, path) -> Path:
        """Write to ``.npz`` (exact, reloadable) or ``.csv`` (for people; also reloadable).

        The file appears complete or not at all (written to a temporary name, then renamed)."""
        path = Path(path)
        if path.suffix not in (".npz", ".csv"):
            raise ValueError(f"path must end in .npz or .csv, got {str(path)!r}")
        with _atomic(path) as tmp:
            if path.suffix == ".npz":
                extra = {} if self.draws is None else {"draws": self.draws}
                with open(tmp, "wb") as fh:
                    np.savez_compressed(fh, centers=self.centers, radii=self.radii,
                                        stop_code=self.stop_code, supports=self.supports,
                                        params=json.dumps(_jsonable(self.params)), **extra)
            else:
                with open(tmp, "w") as fh:
                    fh.write(f"# granpack packing; params = {json.dumps(_jsonable(self.params))}\n")
                    fh.write("# supports: disk index, or -1 floor, -2 left wall, -3 right wall, -4 none\n")
                    fh.write("x,y,r,stop,support_0,support_1\n")
                    # repr of Python floats round-trips exactly
                    cols = zip(self.centers[:, 0].tolist(), self.centers[:, 1].tolist(),
                               self.radii.tolist(), self.stop.tolist(),
                               self.supports[:, 0].tolist(), self.supports[:, 1].tolist())
                    fh.writelines(f"{x!r},{y!r},{r!r},{s},{a},{b}\n" for x, y, r, s, a, b in cols)
        return path

    @classmethod
    def load(cls, path) -> "Packing":
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"path {str(path)!r} is not a file")
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                draws = z["draws"] if "draws" in z.files else None
                return cls(z["centers"], z["radii"], z["stop_code"], z["supports"],
                           json.loads(str(z["params"])), draws)
        if path.suffix == ".csv":
            with open(path) as fh:
                first = fh.readline()
            params = json.loads(first.split("params = ", 1)[1])
            with open(path) as fh:
                lines = [ln for ln in fh.read().splitlines()[3:] if ln.strip()]
            rows = np.array([ln.split(",") for ln in lines], dtype=str).reshape(-1, 6)
            code = np.array([STOP_REASONS.index(s) for s in rows[:, 3]], dtype=np.int8)
            return cls(rows[:, 0:2].astype(np.float64), rows[:, 2].astype(np.float64), code,
                       rows[:, 4:6].astype(np.int64), params)
        raise ValueError(f"path must end in .npz or .csv, got {str(path)!r}")


class _atomic:
    """Context manager yielding a temporary path that is renamed onto ``path`` on success."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def __enter__(self) -> str:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, self.tmp = tempfile.mkstemp(prefix=f".{self.path.name}.", suffix=".tmp", dir=self.path.parent)
        os.close(fd)
        return self.tmp

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            os.replace(self.tmp, self.path)
        else:
            try:
                os.unlink(self.tmp)
            except FileNotFoundError:
                pass
        return False


def atomic_path(path) -> _atomic:
    return _atomic(Path(path))


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# -- validation shared by deposit, pack and the oracle --------------------------------------
def check_scene(width, theta, cohesion, gs, walls) -> dict:
    if not isinstance(walls, (bool, np.bool_)):
        raise ValueError(f"walls must be True or False, got {walls!r}")
    return {
        "width": _validate.real("width", width, lo=0, lo_open=True),
        "theta": _validate.real("theta", theta, lo=0, hi=math.pi / 2, hi_open=True),
        "cohesion": _validate.real("cohesion", cohesion, lo=0),
        "gs": _validate.real("gs", gs, lo=0, lo_open=True),
        "walls": bool(walls),
    }


def check_drops(radii, x_drop, scene: dict, onto) -> tuple[np.ndarray, np.ndarray]:
    r = _validate.vector("radii", radii)
    x = _validate.vector("x_drop", x_drop)
    if r.size != x.size:
        raise ValueError(f"radii and x_drop must have the same length, got {r.size} and {x.size}")
    k = _validate.first_bad(~(r > 0) | ~np.isfinite(r))
    if k is not None:
        raise ValueError(f"radii[{k}] must be positive and finite, got {float(r[k])!r}")
    k = _validate.first_bad(~np.isfinite(x))
    if k is not None:
        raise ValueError(f"x_drop[{k}] must be finite, got {float(x[k])!r}")
    w = scene["width"]
    if scene["walls"]:
        k = _validate.first_bad(2 * r > w)
        if k is not None:
            raise ValueError(f"radii[{k}] = {float(r[k])!r} is more than half the width {w!r}")
        k = _validate.first_bad((x < r) | (x > w - r))
        if k is not None:
            raise ValueError(f"x_drop[{k}] = {float(x[k])!r} is outside [r, width - r] = "
                             f"[{float(r[k])!r}, {float(w - r[k])!r}]")
    if onto is not None:
        if not isinstance(onto, Packing):
            raise ValueError(f"onto must be a Packing or None, got {type(onto).__name__}")
        if onto.width != w or onto.walls != scene["walls"]:
            raise ValueError(f"onto has width={onto.width!r}, walls={onto.walls!r}; the new "
                             f"deposit has width={w!r}, walls={scene['walls']!r}: they must match")
    return r, x


def deposit(radii, x_drop, *, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, walls=True, onto=None,
            progress=None) -> Packing:
    """Deposit disks of the given radii, dropped in order at abscissae ``x_drop`` (SPEC section 3).

    The result is a pure function of the inputs (bit for bit). ``onto`` continues on an existing
    Packing of the same width and walls (layered deposits): its disks come first in the result
    and keep their indices. With ``walls=False`` the floor is unbounded and ``x_drop`` may be any
    finite number. ``progress``, if given, is called with the number of disks placed so far every
    few thousand disks. Ctrl-C interrupts a long run (KeyboardInterrupt).
    """
    scene = check_scene(width, theta, cohesion, gs, walls)
    r, x = check_drops(radii, x_drop, scene, onto)
    base = onto if onto is not None else _empty(scene)
    centers, radii_all, code, supports, _ = _core.deposit(
        r, x, scene["width"], scene["theta"], scene["cohesion"], scene["gs"], scene["walls"],
        base.radii, base.centers, base.stop_code, base.supports, progress)
    return Packing(centers, radii_all, code, supports, dict(scene, n=int(radii_all.size)))


def _empty(scene) -> Packing:
    return Packing(np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int8), np.zeros((0, 2), np.int64),
                   scene)


def draw(n, gradation, *, r_max=None, width=1.0, seed=None, drop_window=None, walls=True):
    """The random inputs of ``pack``: (radii, x_drop, draws, gradation, r_max, window).

    One generator, ``numpy.random.default_rng(seed)``: first n uniforms for the sizes, then n for
    the drops. Disk k drops uniformly in ``[max(lo, r_k), min(hi, width - r_k)]`` where
    ``(lo, hi)`` is ``drop_window`` (default the whole box); with walls off, in ``[lo, hi]``.
    """
    n = _validate.integer("n", n, lo=0)
    g = resolve(gradation)
    if r_max is None:
        if g.r_max is None:
            raise ValueError(f"r_max must be given for gradation {g.name!r}, got None")
        r_max = g.r_max
    r_max = _validate.real("r_max", r_max, lo=0, lo_open=True)
    if not _core.LENGTH_MIN <= r_max <= _core.LENGTH_MAX:  # the engine's limits (README)
        raise ValueError(f"r_max = {r_max!r} is outside [1e-100, 1e100], the lengths granpack accepts")
    width = _validate.real("width", width, lo=0, lo_open=True)
    if drop_window is None:
        lo, hi = 0.0, width
    else:
        try:
            lo, hi = (float(v) for v in drop_window)
        except (TypeError, ValueError):
            raise ValueError(f"drop_window must be a pair (lo, hi), got {drop_window!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ValueError(f"drop_window must be finite with lo <= hi, got {drop_window!r}")
    rng = np.random.default_rng(seed)
    radii, a_size = g.sample(n, rng, r_max)
    a_drop = rng.random(n)
    if walls:
        if 2 * r_max * g.quantile(1.0) > width:
            raise ValueError(f"r_max = {r_max!r} is more than half the width {width!r}")
        x_lo, x_hi = np.maximum(lo, radii), np.minimum(hi, width - radii)
        k = _validate.first_bad(x_lo > x_hi)
        if k is not None:
            raise ValueError(f"drop_window {drop_window!r} leaves no room inside the box for a "
                             f"disk of radius {float(radii[k])!r}")
    else:
        if drop_window is None:
            x_lo, x_hi = radii, width - radii
        else:
            x_lo, x_hi = np.full(n, lo), np.full(n, hi)
    x = x_lo + a_drop * (x_hi - x_lo)
    return radii, x, np.column_stack([a_size, a_drop]), g, r_max, (lo, hi)


def pack(n, gradation, *, r_max=None, width=1.0, theta=0.0, cohesion=0.0, gs=1.0, seed=None,
         drop_window=None, walls=True, progress=None, settle=None) -> Packing:
    """Pack n disks drawn from ``gradation`` (a Gradation or a preset name "S", "M", "G").

    Radii are ``r_max * F^-1(A)``; ``r_max=None`` takes the gradation's own (the presets carry
    the paper's 0.04, 0.15, 0.08). The same seed gives the same packing, bit for bit.
    ``settle`` ("locked" or "free"; default None: the paper's packing) settles the deposit
    (granpack.settle, SPEC 7.2); its record is ``packing.settle_record`` and its summary
    ``packing.params["settle"]``.
    """
    if settle not in (None, "locked", "free"):
        raise ValueError(f"settle must be None, 'locked' or 'free', got {settle!r}")
    radii, x, draws, g, r_max, window = draw(n, gradation, r_max=r_max, width=width, seed=seed,
                                             drop_window=drop_window, walls=walls)
    p = deposit(radii, x, width=width, theta=theta, cohesion=cohesion, gs=gs, walls=walls,
                progress=progress)
    p.params.update(gradation=g.name, r_max=r_max, seed=seed,
                    drop_window=None if drop_window is None else list(window))
    p.draws = draws
    if settle is not None:
        from .settle import settle as settle_packing

        p, record = settle_packing(p, rotation=settle)
        p.params["settle"] = {k: v for k, v in record.summary().items()
                              if k not in ("unbalanced", "time_s", "released")}
        p.settle_record = record
    return p
