"""Every Python snippet in README.md runs on its own, as a user would paste it into a fresh
interpreter (each has its imports), in a script's __main__."""
import re
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BLOCKS = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def test_enough_snippets():
    assert len(BLOCKS) >= 9


@pytest.mark.parametrize("k", range(len(BLOCKS)), ids=lambda k: f"block{k + 1}")
def test_readme_snippet_runs_alone(k, tmp_path, monkeypatch):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(BLOCKS[k], f"README.md python block {k + 1}", "exec"), {"__name__": "__main__"})
