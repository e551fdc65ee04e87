"""Sweeps as users start them: from a plain script with and without the __main__ guard, and
Ctrl-C from a terminal, which reaches the whole process group (workers included)."""
import os
import signal
import subprocess
import sys

import pytest

from helpers import BIG_SWEEP, sigint_default, wait_for_rows

SPEC = ('{"name": "s", "base": {"pack": {"n": 60, "gradation": "S", "r_max": 0.04}, "measure": {}}, '
        '"axes": {"pack.theta": [0.0, 0.4]}, "seeds": 2}')


def _script(tmp_path, guarded: bool):
    body = f"from granpack import sweep\ndf = sweep.run({SPEC}, workers=2, progress=False)\nprint(len(df), (df['error'] == '').all())\n"
    if guarded:
        body = body.replace("df = ", "if __name__ == '__main__':\n    df = ").replace("\nprint(", "\n    print(")
    f = tmp_path / ("guarded.py" if guarded else "plain.py")
    f.write_text(body)
    return subprocess.run([sys.executable, str(f)], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path)


def test_script_without_main_guard_works_with_one_line(tmp_path):
    res = _script(tmp_path, guarded=False)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split() == ["4", "True"]
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "outside `if __name__" in lines[0] and "threads" in lines[0], \
        res.stderr[-3000:]


def test_guarded_script_uses_processes_quietly(tmp_path):
    res = _script(tmp_path, guarded=True)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.split() == ["4", "True"] and "threads" not in res.stderr


@pytest.mark.skipif(sys.platform == "win32", reason="process groups and SIGINT are POSIX")
def test_ctrl_c_to_the_process_group_prints_one_line(tmp_path):
    spec = tmp_path / "big.toml"
    spec.write_text(BIG_SWEEP)
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-m", "granpack", "sweep", str(spec), "--out", str(out),
                              "--workers", "2"], start_new_session=True, stderr=subprocess.PIPE, text=True,
                             **sigint_default())
    wait_for_rows(out / "rows.jsonl", 10)
    os.killpg(child.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130
    assert [ln for ln in err.splitlines() if ln.strip()] == [
        "granpack: interrupted; no partial files were left"], err[-3000:]
