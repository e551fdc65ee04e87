"""A scene is one TOML file: the stages it wants and their parameters. Only the stages named
run: [pack] (always), [settle], [measure], [frame], [figures] and [export]. Scenes are checked key
by key before anything runs: an unknown key, a wrong type or a value out of range is a ValueError
naming the file, the key, the value and its unit. ``EXAMPLE`` (``granpack scene --example``) is a
scene with every key, commented; in short::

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
    rotation = "free"           # (the default: round disks roll) or "locked" (the paper's blocks)
    max_rounds = 100
    [figures]                   # PNG figures; without this table only packing.png is drawn
    draw = ["packing", "axial", "shear"]   # also "size", "gradation", "rose", "random", "heap",
                                           # "settle" (needs [settle]), "rigid"
    dpi = 150
    [export]                    # files for other codes (granpack.export)
    to = ["lammps", "vtk"]      # also "xyz" (OVITO), "yade" (x y z r)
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

EXPORTS = {"lammps": "packing.data", "vtk": "packing.vtu", "xyz": "packing.xyz", "yade": "packing.txt"}

_TOP = {"name": str, "title": str, "pack": dict, "measure": dict, "frame": dict, "figures": dict,
        "export": dict, "settle": dict}
_SETTLE = {"rotation": str, "max_rounds": int, "max_steps": int}
_PACK = {"n": int, "gradation": (str, dict), "r_max": float, "width": float, "theta": float,
         "cohesion": float, "gs": float, "seed": int, "walls": bool, "drop_window": list,
         "periodic": bool}
_MEASURE = {"window": list, "bins": int, "repose": bool}
_FRAME = {"G": float, "nu": float, "P": float, "loads": (str, list), "vertical": float,
          "horizontal": float, "supports": str, "model": str, "ordering": str,
          "solver": str}
_FIGURES = {"draw": list, "dpi": int, "window": bool}
_EXPORT = {"to": (str, list), "types": (str, int, list), "mass": str}
FIGURES = ("packing", "size", "gradation", "rose", "axial", "shear", "random", "heap", "settle",
           "rigid")
LOADS = ("self-weight", "fig12", "surcharge", "side")
_GRAD_TABLE = {"sizes": list, "fractions": list, "basis": str, "name": str, "r_max": float,
               "diameters": list, "ratio": list}

# value ranges, with the text and unit an error states (SPEC section 1: lengths in one unit)
_HALF_PI = 1.5707963267948966
_RANGES = {
    "pack.n": ("must be >= 0", lambda v: v >= 0, "disks"),
    "pack.r_max": ("must be > 0", lambda v: v > 0, "length units"),
    "pack.width": ("must be > 0", lambda v: v > 0, "length units"),
    "pack.theta": ("must be in [0, pi/2)", lambda v: 0 <= v < _HALF_PI, "radians"),
    "pack.cohesion": ("must be >= 0", lambda v: v >= 0, "force per contact, in disk-weight units"),
    "pack.gs": ("must be > 0", lambda v: v > 0, "specific gravity"),
    "measure.bins": ("must be >= 2", lambda v: v >= 2, "orientation bins over 180 degrees"),
    "frame.G": ("must be > 0", lambda v: v > 0, "shear modulus, force per length"),
    "frame.nu": ("must be in (-1, 0.5]", lambda v: -1 < v <= 0.5, "Poisson's ratio"),
    "frame.P": ("must be > 0", lambda v: v > 0, "assumed contact force"),
    "frame.vertical": ("must be finite", lambda v: abs(v) < float("inf"), "total force"),
    "frame.horizontal": ("must be finite", lambda v: abs(v) < float("inf"), "total force"),
    "figures.dpi": ("must be in [20, 1200]", lambda v: 20 <= v <= 1200, "dots per inch"),
}


def _ranges(table: dict, section: str, source: str) -> None:
    for key, value in table.items():
        spec = _RANGES.get(f"{section}.{key}")
        if spec is not None and not spec[1](value):
            raise ValueError(f"scene {source}: {section}.{key} = {value!r} {spec[0]} {spec[2]}")


DEFAULT = {"name": "fig9a", "title": "Fig. 9(a): 100 disks of type S, theta 0, C 0",
           "pack": {"n": 100, "gradation": "S", "r_max": 0.04, "theta": 0.0, "cohesion": 0.0,
                    "width": 1.0, "gs": 1.0, "seed": 0}}


@dataclass
class Scene:
    """A checked scene: the stages to run and their parameters (see the module docstring).

    Attributes
    ----------
    name, title : str
    pack : dict
        Keyword arguments of ``granpack.pack``.
    source : str
        Where it came from, for messages.
    measure, frame, settle, export : dict or None
        Each stage's parameters; None: the stage does not run.
    figures : list of str
        The figures to draw.
    dpi : int
    window : bool
        Draw the measuring window on packing figures.
    figures_asked : bool
        A [figures] table: without one, packing.png is optional.
    """
    name: str
    title: str
    pack: dict = field(default_factory=dict)  # keyword arguments of granpack.pack
    source: str = "<built-in default>"
    measure: dict | None = None   # None: the stage does not run
    frame: dict | None = None
    figures: list = field(default_factory=lambda: ["packing"])
    settle: dict | None = None    # granpack.settle's keywords; None: the stage does not run
    dpi: int = 150
    window: bool = False          # draw the measuring window on packing figures
    figures_asked: bool = False   # a [figures] table: without one, packing.png is optional
    export: dict | None = None    # {"to": [...], "types": ..., "mass": ...}


# what a scene's author wrote, in TOML's words rather than Python's
_TOML_TYPES = {int: "an integer", float: "a number", str: "a string", bool: "true or false",
               dict: "a table", list: "an array"}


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
            names = " or ".join(_TOML_TYPES.get(t, t.__name__)
                                for t in (want if isinstance(want, tuple) else (want,)))
            raise ValueError(f"scene {source}: key '{where}{key}' must be {names}, got {value!r}")


def from_dict(data: dict, source: str = "<dict>") -> Scene:
    """A Scene from data in the scene-file format, checked key by key.

    Parameters
    ----------
    data : dict
    source : str, default "<dict>"
        For messages.

    Returns
    -------
    Scene

    Raises
    ------
    ValueError
        An unknown key, a wrong type or a value out of range, in one line naming the source,
        the key, the value and its unit.

    Examples
    --------
    >>> from granpack import scene
    >>> s = scene.from_dict({"pack": {"n": 100, "gradation": "M", "theta": 0.4}, "measure": {}})
    >>> s.pack["n"], s.measure is not None, s.frame
    (100, True, None)
    """
    _check(data, _TOP, "", source)
    pack = dict(data.get("pack", {}))
    _check(pack, _PACK, "pack.", source)
    if "n" not in pack:
        raise ValueError(f"scene {source}: missing key 'pack.n'")
    _ranges(pack, "pack", source)
    if "drop_window" in pack:
        dw = pack["drop_window"]
        if not (len(dw) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in dw)
                and dw[0] <= dw[1]):
            raise ValueError(f"scene {source}: pack.drop_window = {dw!r} must be 2 numbers "
                             "[lo, hi] with lo <= hi, length units")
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
    _fits(pack, g, source)
    measure = None
    if "measure" in data:
        measure = dict(data["measure"])
        _check(measure, _MEASURE, "measure.", source)
        _ranges(measure, "measure", source)
        if "window" in measure and (len(measure["window"]) != 4 or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in measure["window"])):
            raise ValueError(f"scene {source}: key 'measure.window' must be 4 numbers "
                             f"[x0, x1, y0, y1], got {measure['window']!r}")
    frame = None
    if "frame" in data:
        frame = dict(data["frame"])
        _check(frame, _FRAME, "frame.", source)
        _ranges(frame, "frame", source)
        for key in ("G", "nu", "P"):
            if key not in frame:
                raise ValueError(f"scene {source}: missing key 'frame.{key}'")
        frame["loads"] = _names(frame.get("loads", ["self-weight"]), LOADS, "frame.loads", source)
        for key, allowed in (("supports", ("fixed", "slide")), ("model", ("frame", "truss")),
                             ("solver", ("ldlt", "pardiso"))):
            if key in frame and frame[key] not in allowed:
                raise ValueError(f"scene {source}: key 'frame.{key}' must be one of {allowed}, "
                                 f"got {frame[key]!r}")
    settle = None
    if "settle" in data:
        settle = dict(data["settle"])
        _check(settle, _SETTLE, "settle.", source)
        if settle.get("rotation", "free") not in ("locked", "free"):
            raise ValueError(f"scene {source}: key 'settle.rotation' must be 'locked' or 'free', "
                             f"got {settle['rotation']!r}")
        for key in ("max_rounds", "max_steps"):
            if settle.get(key, 1) < 1:
                raise ValueError(f"scene {source}: key 'settle.{key}' must be >= 1, "
                                 f"got {settle[key]!r}")
    figures, dpi = ["packing"], 150
    if "figures" in data:
        _check(data["figures"], _FIGURES, "figures.", source)
        _ranges(data["figures"], "figures", source)
        figures = _names(data["figures"].get("draw", []), FIGURES, "figures.draw", source)
        dpi = data["figures"].get("dpi", 150)
        for item in figures:
            if item == "settle" and settle is None:
                raise ValueError(f"scene {source}: key 'figures.draw' asks for 'settle', which "
                                 "needs a [settle] table")
            if item in ("axial", "shear") and frame is None:
                raise ValueError(f"scene {source}: key 'figures.draw' asks for {item!r}, which "
                                 "needs a [frame] table")
    export = _export(data["export"], source) if "export" in data else None
    name = data.get("name", Path(source).stem if source[:1] != "<" else "scene")
    return Scene(name=name, title=data.get("title", name), pack=pack, source=source,
                 measure=measure, frame=frame, figures=figures, dpi=dpi,
                 window=data.get("figures", {}).get("window", False), export=export,
                 figures_asked="figures" in data, settle=settle)


def _names(value, allowed, key: str, source: str) -> list:
    """A name or an array of names, each one of ``allowed``, as a list."""
    items = [value] if isinstance(value, str) else list(value)
    for item in items:
        if not isinstance(item, str) or item not in allowed:  # a list item is not hashable
            raise ValueError(f"scene {source}: key '{key}' has {item!r}; allowed: "
                             f"{', '.join(allowed)}")
    return items


def _fits(pack: dict, g: Gradation, source: str) -> None:
    """The largest disk must fit in the box; say where r_max came from when it is the preset's."""
    periodic = pack.get("periodic", False)
    for key in ("walls", "drop_window"):
        if periodic and key in pack and (key != "walls" or pack[key]):
            raise ValueError(f"scene {source}: pack.periodic = true with pack.{key}: a periodic "
                             f"box has no side walls and is dropped into over its whole period "
                             f"(leave pack.{key} out)")
    if not periodic and not pack.get("walls", True):
        return
    width = pack.get("width", 1.0)
    r_max = pack.get("r_max", g.r_max)
    if r_max is None:
        raise ValueError(f"scene {source}: pack.r_max must be given for gradation {g.name!r} "
                         "(it has no r_max of its own)")
    biggest = float(r_max * g.quantile(1.0))
    if periodic and not 4 * biggest < width:
        raise ValueError(f"scene {source}: pack.r_max = {r_max!r} makes disks of radius "
                         f"{biggest!r}, not below a quarter of the period pack.width = {width!r}")
    if not periodic and 2 * biggest > width:
        origin = "" if "r_max" in pack else f" (from preset {g.name!r}: pack.r_max is not set)"
        raise ValueError(f"scene {source}: pack.r_max = {r_max!r}{origin} makes disks of radius "
                         f"{biggest!r}, more than half of pack.width = {width!r} length units")


def _export(table: dict, source: str) -> dict:
    _check(table, _EXPORT, "export.", source)
    to = _names(table.get("to", []), EXPORTS, "export.to", source)
    types = table.get("types", "auto")
    ok = (types in ("auto", "size", "stop") if isinstance(types, str) else
          types >= 1 if isinstance(types, int) else
          len(types) >= 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in types)
          and all(a < b for a, b in zip(types, types[1:])))
    if not ok:
        raise ValueError(f"scene {source}: export.types = {types!r} must be 'auto', 'size', "
                         "'stop', a number of size classes >= 1 or increasing diameter edges "
                         "(length units)")
    mass = table.get("mass", "disk")
    if mass not in ("disk", "sphere"):
        raise ValueError(f"scene {source}: export.mass = {mass!r} must be 'disk' or 'sphere'")
    return {"to": to, "types": types, "mass": mass}


def read_toml(path, what: str = "scene") -> dict:
    """A TOML file as a dict.

    Parameters
    ----------
    path : str or os.PathLike
    what : str, default "scene"
        What the file is, for messages.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        A missing file or bad TOML, naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{what} file {str(path)!r} does not exist")
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{what} {path}: not valid TOML: {e}") from None
    except UnicodeDecodeError as e:  # TOML is UTF-8
        raise ValueError(f"{what} {path}: not a UTF-8 text file ({e})") from None


def override(data: dict, sets, source: str = "<dict>") -> dict:
    """``data`` with ``--set`` overrides applied, checked like the file afterwards.

    Parameters
    ----------
    data : dict
    sets : sequence of str
        Each "section.key=VALUE" (VALUE in TOML syntax; a bare word is a string, so
        pack.gradation=M works).
    source : str, default "<dict>"

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        A malformed override.
    """
    import copy

    data = copy.deepcopy(data)
    for item in sets or ():
        path, eq, text = str(item).partition("=")
        keys = path.strip().split(".")
        if not eq or not all(keys) or not text.strip():
            raise ValueError(f"--set {item!r}: expected section.key=VALUE, e.g. pack.theta=0.3")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        node = data
        for k in keys[:-1]:
            node = node.setdefault(k, {})
            if not isinstance(node, dict):
                raise ValueError(f"--set {item!r}: {k!r} in scene {source} is not a table")
        node[keys[-1]] = value
    return data


def load(path, sets=()) -> Scene:
    """A scene file, with optional ``--set`` overrides (see ``override``).

    Parameters
    ----------
    path : str or os.PathLike
    sets : sequence of str, default ()

    Returns
    -------
    Scene

    Raises
    ------
    ValueError
        A missing file, bad TOML, or a scene that does not check.
    """
    source = str(path)
    data = read_toml(path, "scene")
    if sets:
        data = override(data, sets, source)
        source = _with_sets(source, sets)
    return from_dict(data, source)


def default(sets=()) -> Scene:
    """The built-in default scene, Fig. 9(a) (``granpack run`` without a file).

    Parameters
    ----------
    sets : sequence of str, default ()
        ``--set`` overrides.

    Returns
    -------
    Scene
    """
    source = "<built-in default: Fig. 9(a)>"
    if sets:
        return from_dict(override(DEFAULT, sets, source), _with_sets(source, sets))
    return from_dict(DEFAULT, source)


def _with_sets(source: str, sets) -> str:
    """How a message names a scene changed on the command line: as the user typed it."""
    return f"{source} (with {' '.join(f'--set {item}' for item in sets)})"


EXAMPLE = """\
# A granpack scene with every key (granpack scene --example). Only [pack] is required; each
# further table turns on a stage. Lengths are in one unit of your choice (the box is
# pack.width wide, floor at y = 0); angles in radians; forces in units of disk weight
# (a disk of radius r weighs Gs pi r^2). Run it: granpack run THIS.toml --out DIR
name = "example"               # used in messages; default: the file name
title = "An example scene"     # figure titles

[pack]                         # the packing (granpack.pack)
n = 500                        # number of disks, >= 0
gradation = "M"                # preset "S", "M" or "G"; or a table, e.g.
                               #   {sizes = [0, 0.5, 1], fractions = [0, 0.4, 1], basis = "mass"}
                               #   {diameters = [0.04, 0.08, 0.16], ratio = [40, 40, 20]}
r_max = 0.05                   # largest radius (length); default: the preset's (S 0.04, M 0.15, G 0.08)
width = 1.0                    # box width (length), > 0
theta = 0.4                    # inter-particle friction angle (radians), in [0, pi/2)
cohesion = 0.0                 # cohesion C per contact (force), >= 0
gs = 1.0                       # specific gravity Gs, > 0
seed = 0                       # random seed: the same seed gives the same packing, bit for bit
walls = true                   # false: an open floor (for heaps)
drop_window = [0.0, 1.0]       # drop abscissae range [lo, hi] (length); default: the whole box
periodic = false               # true: x has period width, no side walls (leave out walls and
                               #   drop_window), radii below width / 4

[measure]                      # measure.json: void ratio, coordination, fabric, surface
window = [0.0, 1.0, 0.0, 0.5]  # [x0, x1, y0, y1] (length); default: full width x
                               #   [0, median surface height - 4 r_max]
bins = 18                      # contact-orientation bins over 180 degrees, >= 2
repose = false                 # fit the angle of repose (for heaps)

[frame]                        # members.csv, frame.json: the contact network as a beam frame
G = 1e6                        # shear modulus (force per length), > 0
nu = 0.3                       # Poisson's ratio, in (-1, 0.5]
P = 0.01                       # assumed contact force for the Hertz-Mindlin stiffness, > 0
loads = ["self-weight", "fig12"]  # any of "self-weight", "fig12", "surcharge", "side"
vertical = 1.0                 # fig12: total top surcharge; surcharge: q = vertical / width
horizontal = 0.5               # fig12 and side: total push on the upper third of the right side
supports = "fixed"             # or "slide": walls carry only normal force
model = "frame"                # or "truss": axial members only
ordering = "auto"              # "auto", "disk-amd", "nd", "amd", "natural", or "metis" and
                               #   "metis-dof" where the build found METIS
solver = "ldlt"                # or "pardiso" (Intel MKL, pip install 'granpack[pardiso]')

[settle]                       # settle.json: re-place what cannot stand (SPEC 7.2) before measuring
rotation = "free"              # "locked" (disks slide, never roll: the paper's) or "free" (they roll)
max_rounds = 100               # rounds of check and re-fall, >= 1
max_steps = 10000              # then steps of the descent at most, >= 1

[figures]                      # PNG figures; without this table only packing.png is drawn
draw = ["packing", "size", "gradation", "rose", "axial", "shear", "random", "heap", "settle",
        "rigid"]               # heap: the surface with straight lines fitted to both flanks;
                               # settle: unbalanced against run time over the rounds (needs
                               # [settle]); rigid: the rigid compression network (stability.check)
dpi = 150                      # resolution, in [20, 1200]
window = true                  # draw the measuring window on packing figures

[export]                       # files for other codes (granpack.export)
to = ["lammps", "vtk", "xyz", "yade"]  # packing.data, packing.vtu, packing.xyz, packing.txt
types = "auto"                 # LAMMPS atom types: "auto" (one per diameter up to 10 diameters,
                               #   else 10 size classes), "size" (one per diameter), "stop", a
                               #   number of size classes, or a list of diameter edges
mass = "disk"                  # LAMMPS mass: "disk" (Gs pi r^2) or "sphere" (Gs 4/3 pi r^3)
"""
