"""granpack: two-dimensional random packings of disks by sequential deposition (Hakuno & Hirao,
1973), with an exact event-driven C++ engine and a pure-Python oracle."""
from . import frame, gradation, loads, oracle, stability
from .gradation import Gradation
from .packing import (FLOOR, LEFT_WALL, NO_SUPPORT, RIGHT_WALL, STOP_REASONS, Packing, deposit,
                      pack)
from .settle import settle  # the function; the module stays importable as granpack.settle

__version__ = "0.1.0"
__all__ = ["Gradation", "Packing", "deposit", "pack", "gradation", "oracle", "frame", "loads", "STOP_REASONS",
           "FLOOR", "LEFT_WALL", "RIGHT_WALL", "NO_SUPPORT", "__version__", "stability", "settle"]
