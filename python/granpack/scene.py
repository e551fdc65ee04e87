"""A scene is one TOML file: which packing to build (every parameter of ``pack``). Scenes are
checked key by key: an unknown key or a wrong type is a ValueError naming the key and the file.

    name = "fig9a"
    title = "Fig. 9(a): one size, no friction, no cohesion"
    [pack]
    n = 100
    gradation = "S"            # a preset, or {sizes = [...], fractions = [...], basis = "number"}
                               # or {diameters = [...], ratio = [...]}
    r_max = 0.04               # default: the gradation's own
    width = 1.0
    theta = 0.0
    cohesion = 0.0
    gs = 1.0
    seed = 0
    walls = true
    drop_window = [0.4, 0.6]   # optional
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

_TOP = {"name": str, "title": str, "pack": dict}
_PACK = {"n": int, "gradation": (str, dict), "r_max": float, "width": float, "theta": float,
         "cohesion": float, "gs": float, "seed": int, "walls": bool, "drop_window": list}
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
    name = data.get("name", Path(source).stem if source[:1] != "<" else "scene")
    return Scene(name=name, title=data.get("title", name), pack=pack, source=source)


def load(path) -> Scene:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"scene file {str(path)!r} does not exist")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"scene {path}: not valid TOML: {e}") from None
    return from_dict(data, str(path))


def default() -> Scene:
    return from_dict(DEFAULT, "<built-in default: Fig. 9(a)>")
