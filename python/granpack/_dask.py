"""What a local Dask cluster needs to behave for a user: workers that leave Ctrl-C to the parent
(which cancels and shuts them down, so one line is printed rather than a traceback per
worker), quiet logs once interrupted, and a script without ``if __name__ == "__main__":``."""
from __future__ import annotations

import ast
import contextlib
import logging
import signal
import sys
import threading


@contextlib.contextmanager
def sigint_ignored_in_children():
    """Start processes inside this block: they inherit SIGINT ignored (it survives exec, and
    neither Python nor asyncio then installs a handler), so a terminal's Ctrl-C, sent to the
    whole process group, reaches only the parent."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


_NOISY = ("distributed", "tornado", "asyncio")


def quiet_logs() -> dict:
    """After Ctrl-C the scheduler and nannies log warnings for every cancelled task. Returns
    the levels they had."""
    old = {}
    for name in _NOISY:
        old[name] = logging.getLogger(name).level
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    return old


@contextlib.contextmanager
def quiet_shutdown():
    """Closing our own cluster: its in-process scheduler and thread workers may log the comms
    they drop on the way down, which the user can do nothing about; the levels come back after."""
    old = quiet_logs()
    try:
        yield
    finally:
        for name, level in old.items():
            logging.getLogger(name).setLevel(level)


def _guarded(tree: ast.AST, line: int) -> bool:
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and node.lineno <= line <= (node.end_lineno or node.lineno):
            t = node.test
            if isinstance(t, ast.Compare) and len(t.ops) == 1 and isinstance(t.ops[0], ast.Eq):
                sides = [t.left, *t.comparators]
                if any(isinstance(x, ast.Name) and x.id == "__name__" for x in sides) and \
                        any(isinstance(x, ast.Constant) and x.value == "__main__" for x in sides):
                    return True
    return False


def unguarded_script_call() -> bool:
    """True when we were called from the top level of a script run as __main__ outside an
    ``if __name__ == "__main__":`` block: worker processes (spawned) would run that call again
    when they import the script."""
    frame = sys._getframe(1)
    while frame is not None:
        g = frame.f_globals
        if frame.f_code.co_name == "<module>" and g.get("__name__") in ("__main__", "__mp_main__"):
            path, spec = g.get("__file__"), g.get("__spec__")
            # no file (REPL, -c, notebooks) or a package's __main__: spawn does not rerun it
            if not path or (spec is not None and str(getattr(spec, "name", "")).endswith("__main__")):
                return False
            try:
                with open(path, encoding="utf-8") as fh:
                    tree = ast.parse(fh.read())
            except (OSError, SyntaxError, ValueError):
                return False
            return not _guarded(tree, frame.f_lineno)
        frame = frame.f_back
    return False
