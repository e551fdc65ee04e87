"""Progress bars on stderr: tqdm when it is installed (the optional [progress] extra), else
nothing. tqdm switches itself off when stderr is not a terminal."""
from __future__ import annotations

import sys


class _Null:
    def update(self, n=1):
        pass

    def set_postfix_str(self, s="", refresh=True):
        pass

    def close(self):
        pass


def bar(total: int, desc: str, unit: str = "it", disable: bool = False, initial: int = 0):
    if disable:
        return _Null()
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return _Null()
    return tqdm(total=total, initial=initial, desc=desc, unit=unit, disable=None, file=sys.stderr,
                leave=False)
