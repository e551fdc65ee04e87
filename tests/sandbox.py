"""A sandbox for the hardening campaign: a worker process that imports granpack once, then runs
each case in a forked child, so that a crash (a signal) or a hang (an alarm) ends only that case.

The test talks to the worker over pipes, one JSON line per case: {"code": ..., "timeout": s}.
The child runs ``code`` with ``granpack``, ``np``, ``math``, ``tmp`` (a fresh folder) and the
helpers of tests/helpers.py in scope; if the code sets ``result``, that is reported. The reply:

    {"status": "ok", "result": ...}             finished (result: JSON-able, if any)
    {"status": "raised", "type": ..., "msg": ...}   an exception
    {"status": "signal", "signal": N}           killed by a signal (SIGALRM = our timeout)
    {"status": "exit", "code": N}               exited without a report
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import time

WORKER = r'''
import json, math, os, signal, sys, tempfile, traceback
sys.path.insert(0, sys.argv[1])
import numpy as np
import granpack
import granpack.measure, granpack.sweep, granpack.scene, granpack.frame, granpack._stats
import helpers

for line in sys.stdin:
    case = json.loads(line)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.alarm(int(case["timeout"]))
        try:
            ns = {"granpack": granpack, "np": np, "math": math, "helpers": helpers,
                  "tmp": tempfile.mkdtemp(prefix="granpack-campaign-")}
            exec(case["code"], ns)
            out = {"status": "ok", "result": ns.get("result")}
        except BaseException as e:
            # a subclass of ValueError (io.FileError) is a ValueError to the campaign
            name = "ValueError" if isinstance(e, ValueError) else type(e).__name__
            out = {"status": "raised", "type": name, "msg": str(e)[:2000]}
        try:
            data = json.dumps(out, default=repr)
        except Exception as e:
            data = json.dumps({"status": "raised", "type": "ReportError", "msg": repr(e)})
        os.write(w, data.encode())
        os._exit(0)
    os.close(w)
    chunks = []
    while True:
        b = os.read(r, 65536)
        if not b:
            break
        chunks.append(b)
    os.close(r)
    _, st = os.waitpid(pid, 0)
    if chunks and os.WIFEXITED(st) and os.WEXITSTATUS(st) == 0:
        reply = json.loads(b"".join(chunks))
    elif os.WIFSIGNALED(st):
        reply = {"status": "signal", "signal": os.WTERMSIG(st)}
    else:
        reply = {"status": "exit", "code": os.WEXITSTATUS(st) if os.WIFEXITED(st) else -1}
    sys.stdout.write(json.dumps(reply) + "\n")
    sys.stdout.flush()
'''


class Sandbox:
    def __init__(self):
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1",
                   PYTHONWARNINGS="ignore")
        here = os.path.dirname(os.path.abspath(__file__))
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER, here], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env)

    def run(self, code: str, timeout: float = 20) -> dict:
        t0 = time.perf_counter()
        self.proc.stdin.write(json.dumps({"code": code, "timeout": max(1, round(timeout))}) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError("the sandbox worker died")
        out = json.loads(line)
        out["seconds"] = time.perf_counter() - t0
        return out

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)
        self.proc.stdout.close()


def classify(outcome: dict, expect_error: str | None = None) -> str:
    """'ok', 'clear' (a ValueError, matching expect_error if given), 'crash', 'hang',
    'unclear' (another exception, or a ValueError that does not say what was expected) or
    'wrong' (finished, but the case's own check failed: result is False)."""
    import re

    s = outcome["status"]
    if s == "signal":
        return "hang" if outcome["signal"] == signal.SIGALRM else "crash"
    if s == "exit":
        return "crash"
    if s == "raised":
        if outcome["type"] == "ValueError" and (expect_error is None or re.search(expect_error, outcome["msg"])):
            return "clear"
        if outcome["type"] in ("AssertionError",):
            return "wrong"
        return "unclear"
    return "wrong" if outcome["result"] is False else "ok"


