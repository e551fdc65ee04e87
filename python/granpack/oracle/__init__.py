"""Pure-Python references used by the tests: slow, simple, written from SPEC.md."""
from . import frame
from .deposition import deposit

__all__ = ["deposit", "frame"]
