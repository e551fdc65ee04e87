"""A scene is one TOML file: the stages it wants and their parameters. Only the stages named
run: [pack] (always), [settle], [measure], [frame] and [figures]. Scenes are checked key by key before
anything runs: an unknown key or a wrong type is a ValueError naming the key and the file.

    name = "fig12"
    title = "Fig. 12: type M, theta 0.4, under vertical and horizontal loads"
    [pack]                      # every parameter of granpack.pack
    n = 100
    gradation = "M"             # a preset, {sizes = [...], fractions = [...], basis = "mass"},
                                # or {diameters = [...], ratio = [...]}
    r_max = 0.15
    theta = 0.4
    seed = 0
    [measure]                   # void ratio, coordination, fabric, surface (measure.json)
    window = [0.0, 1.0, 0.0, 2.0]   # optional; default: measure.WINDOW_RULE
    bins = 18
    repose = false              # fit the angle of repose (for heaps)
    [frame]                     # frame analysis (members.csv, frame.json)
    G = 1e6
    nu = 0.3
    P = 0.01
    loads = ["fig12"]           # any of "self-weight", "fig12", "surcharge", "side"
    vertical = 1.0              # fig12: total surcharge; surcharge: q = vertical / width
    horizontal = 0.5            # fig12 and side: total horizontal push on the upper third
    supports = "fixed"          # or "slide"
    model = "frame"             # or "truss"
    [settle]                    # settle the deposit (SPEC 7.2) before measuring; settle.json
    rotation = "locked"         # or "free"
    max_rounds = 100
    [figures]                   # PNG figures; without this table only packing.png is drawn
    draw = ["packing", "axial", "shear"]   # also "size", "gradation", "rose", "random",
                                           # "settle" (needs [settle]), "rigid"
    dpi = 150
"""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

from .gradation import Gradation, resolve

_TOP = {"name": str, "title": str, "pack": dict, "measure": dict, "frame": dict, "figures": dict,
        "settle": dict}
_SETTLE = {"rotation": str, "max_rounds": int}
_PACK = {"n": int, "gradation": (str, dict), "r_max": float, "width": float, "theta": float,
         "cohesion": float, "gs": float, "seed": int, "walls": bool, "drop_window": list}
_MEASURE = {"window": list, "bins": int, "repose": bool}
_FRAME = {"G": float, "nu": float, "P": float, "loads": (str, list), "vertical": float,
          "horizontal": float, "supports": str, "model": str, "ordering": str}
_FIGURES = {"draw": list, "dpi": int}
FIGURES = ("packing", "size", "gradation", "rose", "axial", "shear", "random", "settle", "rigid")
LOADS = ("self-weight", "fig12", "surcharge", "side")
_GRAD_TABLE = {"sizes": list, "fractions": list, "basis": str, "name": str, "r_max": float,
               "diameters": list, "ratio": list}

DEFAULT = {"name": "fig9a", "title": "Fig. 9(a): 100 disks of type S, theta 0, C 0",
           "pack": {"n": 100, "gradation": "S", "r_max": 0.04, "theta": 0.0, "cohesion": 0.0,
                    "width": 1.0, "gs": 1.0, "seed": 0}}


@dataclass
class Scene:
    name: str
    title: str
    pack: dict = field(default_factory=dict)  # keyword arguments of granpack.pack
    source: str = "<built-in default>"
    measure: dict | None = None   # None: the stage does not run
    frame: dict | None = None
    figures: list = field(default_factory=lambda: ["packing"])
    settle: dict | None = None    # granpack.settle's keywords; None: the stage does not run
    dpi: int = 150


def _check(table: dict, allowed: dict, where: str, source: str) -> None:
    for key, value in table.items():
        if key not in allowed:
            raise ValueError(f"scene {source}: unknown key '{where}{key}' "
                             f"(allowed: {', '.join(sorted(allowed))})")
        want = allowed[key]
        ok = isinstance(value, want) and not (want in (int, float) and isinstance(value, bool))
        if want is float and isinstance(value, int) and not isinstance(value, bool):
            ok = True
        if not ok:
            names = "/".join(t.__name__ for t in (want if isinstance(want, tuple) else (want,)))
            raise ValueError(f"scene {source}: key '{where}{key}' must be {names}, got {value!r}")


def from_dict(data: dict, source: str = "<dict>") -> Scene:
    _check(data, _TOP, "", source)
    pack = dict(data.get("pack", {}))
    _check(pack, _PACK, "pack.", source)
    if "n" not in pack:
        raise ValueError(f"scene {source}: missing key 'pack.n'")
    g = pack.get("gradation", "S")
    if isinstance(g, dict):
        _check(g, _GRAD_TABLE, "pack.gradation.", source)
        try:
            if "diameters" in g or "ratio" in g:
                g = Gradation.mixture(g.get("diameters", []), g.get("ratio", []), name=g.get("name"))
            else:
                g = Gradation(g.get("sizes", []), g.get("fractions", []),
                              basis=g.get("basis", "number"), name=g.get("name"),
                              r_max=g.get("r_max"))
        except ValueError as e:
            raise ValueError(f"scene {source}: pack.gradation: {e}") from None
    else:
        try:
            g = resolve(g)
        except ValueError as e:
            raise ValueError(f"scene {source}: pack.gradation: {e}") from None
    pack["gradation"] = g
    measure = None
    if "measure" in data:
        measure = dict(data["measure"])
        _check(measure, _MEASURE, "measure.", source)
        if "window" in measure and (len(measure["window"]) != 4 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in measure["window"])):
            raise ValueError(f"scene {source}: key 'measure.window' must be 4 numbers "
                             f"[x0, x1, y0, y1], got {measure['window']!r}")
    frame = None
    if "frame" in data:
        frame = dict(data["frame"])
        _check(frame, _FRAME, "frame.", source)
        for key in ("G", "nu", "P"):
            if key not in frame:
                raise ValueError(f"scene {source}: missing key 'frame.{key}'")
        loads = frame.get("loads", ["self-weight"])
        loads = [loads] if isinstance(loads, str) else loads
        for item in loads:
            if item not in LOADS:
                raise ValueError(f"scene {source}: key 'frame.loads' has {item!r}; allowed: "
                                 f"{', '.join(LOADS)}")
        frame["loads"] = loads
        for key, allowed in (("supports", ("fixed", "slide")), ("model", ("frame", "truss"))):
            if key in frame and frame[key] not in allowed:
                raise ValueError(f"scene {source}: key 'frame.{key}' must be one of {allowed}, "
                                 f"got {frame[key]!r}")
    settle = None
    if "settle" in data:
        settle = dict(data["settle"])
        _check(settle, _SETTLE, "settle.", source)
        if settle.get("rotation", "locked") not in ("locked", "free"):
            raise ValueError(f"scene {source}: key 'settle.rotation' must be 'locked' or 'free', "
                             f"got {settle['rotation']!r}")
        if settle.get("max_rounds", 1) < 1:
            raise ValueError(f"scene {source}: key 'settle.max_rounds' must be >= 1, "
                             f"got {settle['max_rounds']!r}")
    figures, dpi = ["packing"], 150
    if "figures" in data:
        _check(data["figures"], _FIGURES, "figures.", source)
        figures = list(data["figures"].get("draw", []))
        dpi = data["figures"].get("dpi", 150)
        for item in figures:
            if item not in FIGURES:
                raise ValueError(f"scene {source}: key 'figures.draw' has {item!r}; allowed: "
                                 f"{', '.join(FIGURES)}")
            if item == "settle" and settle is None:
                raise ValueError(f"scene {source}: key 'figures.draw' asks for 'settle', which "
                                 "needs a [settle] table")
            if item in ("axial", "shear") and frame is None:
                raise ValueError(f"scene {source}: key 'figures.draw' asks for {item!r}, which "
                                 "needs a [frame] table")
        if not (isinstance(dpi, int) and 20 <= dpi <= 1200):
            raise ValueError(f"scene {source}: key 'figures.dpi' must be in [20, 1200], got {dpi!r}")
    name = data.get("name", Path(source).stem if source[:1] != "<" else "scene")
    return Scene(name=name, title=data.get("title", name), pack=pack, source=source,
                 measure=measure, frame=frame, figures=figures, dpi=dpi, settle=settle)


def read_toml(path, what: str = "scene") -> dict:
    """A TOML file as a dict; a missing file or bad TOML is a ValueError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} file {str(path)!r} does not exist")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{what} {path}: not valid TOML: {e}") from None


def load(path) -> Scene:
    return from_dict(read_toml(path, "scene"), str(path))


def default() -> Scene:
    return from_dict(DEFAULT, "<built-in default: Fig. 9(a)>")
