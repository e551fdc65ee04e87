"""The documentation (docs/) as a user meets it: every Python example of its pages runs on its
own, as test_readme.py runs the README's; the docstrings' Examples run; and the site builds
with ``sphinx-build -W`` (warnings are errors), running its examples and showing their figures."""
import doctest
import importlib
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
PAGES = sorted(p for p in DOCS.rglob("*.md") if "_build" not in p.relative_to(DOCS).parts)
# ```python blocks, and ```{run-python} blocks (the build runs those; their option lines first)
FENCE = re.compile(r"^```(python|\{run-python\})\n(.*?)^```", re.S | re.M)


def _blocks():
    out = []
    for page in PAGES:
        for m in FENCE.finditer(page.read_text()):
            code = m.group(2)
            if m.group(1) != "python":
                code = re.sub(r"\A(:[\w-]+:.*\n)+\n?", "", code)
            line = page.read_text()[:m.start()].count("\n") + 1
            out.append((f"{page.relative_to(DOCS)}:{line}", code))
    return out


BLOCKS = _blocks()
# the public modules whose docstrings carry Examples (granpack's own top level included)
MODULES = ["granpack.packing", "granpack.gradation", "granpack.contacts", "granpack.measure",
           "granpack.frame", "granpack.loads", "granpack.stability", "granpack.settle",
           "granpack.certificate", "granpack.plot", "granpack.export", "granpack.io",
           "granpack.scene", "granpack.sweep"]


def test_every_example_page_runs_code():
    examples = {b.split(":")[0] for b, _ in BLOCKS if b.startswith("examples/")}
    pages = {str(p.relative_to(DOCS)) for p in (DOCS / "examples").glob("*.md")} - {"examples/index.md"}
    assert pages and examples == pages, pages - examples
    assert len(BLOCKS) >= 25


@pytest.mark.parametrize("k", range(len(BLOCKS)), ids=[b for b, _ in BLOCKS])
def test_docs_example_runs_alone(k, tmp_path, monkeypatch):
    where, code = BLOCKS[k]
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"docs/{where}", "exec"), {"__name__": "__main__"})
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    module = importlib.import_module(name)
    tests = [t for t in doctest.DocTestFinder().find(module) if t.examples]
    assert tests, f"{name}: no docstring has an Examples section"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for t in tests:
        runner.run(t)
    assert runner.failures == 0, f"{name}: {runner.failures} docstring example(s) failed (see above)"


def test_sphinx_build_with_warnings_as_errors(tmp_path):
    out = tmp_path / "html"
    run = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
                          str(DOCS), str(out)], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, f"sphinx-build -W failed:\n{run.stdout}\n{run.stderr}"
    for page in (DOCS / "examples").glob("*.md"):
        if page.stem != "index":
            html = (out / "examples" / f"{page.stem}.html").read_text()
            assert "<img" in html, f"{page.name}: no figure in the built page"
    api = (out / "api.html").read_text()
    for name in ("granpack.pack", "granpack.measure.void_ratio", "granpack.frame.analyze",
                 "granpack.stability.check", "granpack.export.vtk", "granpack.io.read_xyz"):
        assert name in api, f"{name} is not in the API reference"
