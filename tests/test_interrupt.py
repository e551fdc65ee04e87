"""Ctrl-C: stability.check and settle stop promptly with KeyboardInterrupt while HiGHS (or the
C++ re-fall) is working, and the process can check again afterwards.

Each case runs in a subprocess that says when it starts the long call; SIGINT comes a moment
later, while the call is still running (the sizes take several seconds, the signal comes after
~1 s), and the subprocess must report the KeyboardInterrupt within a few seconds of it."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from helpers import sigint_default

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a subprocess is POSIX")

CHILD = textwrap.dedent("""
    import sys, time
    import granpack
    from granpack import stability
    p = granpack.pack({n}, "S", theta=0.4, seed=1)
    stability.check(granpack.pack(20, "S", seed=0))  # HiGHS loaded before the clock starts
    print("started", flush=True)
    t = time.perf_counter()
    try:
        {call}
    except KeyboardInterrupt:
        print(f"interrupted {{time.perf_counter() - t:.3f}}", flush=True)
    else:
        print("finished", flush=True)
        sys.exit(3)
    # Nothing left broken: HiGHS and the engine work again in the same process.
    small = granpack.pack(200, "S", theta=0.4, seed=2)
    r = stability.check(small)
    q, rec = granpack.settle(small, max_rounds=3)
    print(f"again {{r.unbalanced:.6g}} {{rec.rounds}}", flush=True)
""")


def interrupt(n, call, after=1.0, limit=4.0):
    code = CHILD.format(n=n, call=call)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **sigint_default())
    try:
        line = proc.stdout.readline()
        assert line.strip() == "started", (line, proc.stderr.read())
        time.sleep(after)
        assert proc.poll() is None, "the call ended before the signal: not a real test"
        sent = time.perf_counter()
        os.kill(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=limit + 10)
        took = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, (proc.returncode, out, err)
    lines = out.splitlines()
    assert lines[0].startswith("interrupted"), out
    elapsed = float(lines[0].split()[1])
    assert elapsed < after + limit, (elapsed, out)  # stopped soon after the signal ...
    assert lines[1].startswith("again "), out       # ... and the process works on
    return took


def test_check_stops_on_ctrl_c():
    # An unstable 10^4-disk packing: the slack LP by the interior point takes several seconds.
    interrupt(10_000, "stability.check(p)")


def test_settle_stops_on_ctrl_c():
    # Settling 3000 disks takes tens of rounds, each a check and a re-fall.
    interrupt(3000, "granpack.settle(p)")


def test_a_ctrl_c_while_highs_starts_is_delivered_after_its_thread_exists():
    """Issue 20: a Ctrl-C at the moment HiGHS starts its solver thread aborted the process
    (the thread was never joined). Ctrl-C is deferred while the thread starts and delivered
    inside the block that cancels and joins it."""
    from granpack import stability

    reached = False
    # Python's own handler, even where the runner started us with SIGINT ignored
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            with stability._sigint_held():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)  # held: no KeyboardInterrupt yet
                reached = True
    finally:
        signal.signal(signal.SIGINT, previous)
    assert reached
    assert "numerical trouble" in stability.status_text("Unknown")
    assert stability.status_text("Optimal") == "status 'Optimal'"
