"""granpack: two-dimensional random packings of disks by sequential deposition (Hakuno & Hirao,
1973), with an exact event-driven C++ engine and a pure-Python oracle."""
import importlib

from . import frame, gradation, loads, oracle, stability
from .gradation import Gradation
from .packing import (EXTERNAL, FLOOR, LEFT_WALL, NO_SUPPORT, RIGHT_WALL, STOP_REASONS, Packing,
                      deposit, pack)
from .settle import settle  # the function; the module stays importable as granpack.settle

__version__ = "0.1.0"
# Loaded on first use (PEP 562), so that ``import granpack`` stays light: plot brings matplotlib,
# sweep brings dask only when asked for.
_LAZY = ("contacts", "export", "io", "measure", "plot", "reproduce", "scene", "sweep")
__all__ = ["Gradation", "Packing", "deposit", "pack", "gradation", "oracle", "frame", "loads",
           "STOP_REASONS", "EXTERNAL", "FLOOR", "LEFT_WALL", "RIGHT_WALL", "NO_SUPPORT",
           "__version__", "stability", "settle", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        module = importlib.import_module(f".{name}", __name__)
        globals()[name] = module
        return module
    raise AttributeError(f"module 'granpack' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
