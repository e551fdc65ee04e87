"""The ``{run-python}`` directive: runs a block of Python while the docs build, and shows the
code, what it printed and the figures it made, so that no example in the docs can rot.

matplotlib's own plot directive only sees figures that pyplot manages, and granpack's figures
are plain ``matplotlib.figure.Figure`` objects (pyplot adopts those only from matplotlib 3.11,
which needs Python 3.11): this directive takes every Figure the code leaves in its namespace
(also inside lists, tuples and dicts) and every pyplot figure, in that order.

Each block runs on its own, as tests/test_docs.py runs it: a fresh namespace whose __name__ is
"__main__", in a fresh temporary folder holding a copy of examples/. An exception fails the
build (sphinx-build -W)."""
from __future__ import annotations

import contextlib
import io
import os
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]


def figures_in(namespace: dict) -> list:
    """Every matplotlib Figure among the namespace's values (and one level inside containers),
    then pyplot's open figures; each once."""
    from matplotlib.figure import Figure

    found = []
    for value in namespace.values():
        items = value.values() if isinstance(value, dict) else (
            value if isinstance(value, (list, tuple)) else [value])
        found += [v for v in items if isinstance(v, Figure)]
    if "matplotlib.pyplot" in sys.modules:
        plt = sys.modules["matplotlib.pyplot"]
        found += [plt.figure(k) for k in plt.get_fignums()]
        plt.close("all")
    return list({id(f): f for f in found}.values())


def run(code: str, where: str) -> tuple[str, list]:
    """Run ``code`` as tests/test_docs.py does; return what it printed (and warned) and its
    figures."""
    here = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(ROOT / "examples", Path(tmp) / "examples")
        os.chdir(tmp)
        out = io.StringIO()
        namespace = {"__name__": "__main__"}
        try:
            with contextlib.redirect_stdout(out), warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                exec(compile(code, where, "exec"), namespace)
            # a reader sees the warnings a user would see (libraries' deprecations are not those)
            said = "".join(f"{w.category.__name__}: {w.message}\n" for w in caught
                           if not issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning)))
            return out.getvalue() + said, figures_in(namespace)
        finally:
            os.chdir(here)


class RunPython(SphinxDirective):
    has_content = True
    option_spec = {"dpi": directives.positive_int, "hide-output": directives.flag}

    def run(self):
        code = "\n".join(self.content) + "\n"
        source, line = self.get_source_info()
        try:
            printed, figures = run(code, f"{self.env.docname}.md, line {line}")
        except Exception as e:  # the build stops here, naming the block
            raise self.error(f"run-python block at {source}:{line} failed: {type(e).__name__}: {e}")
        result = [nodes.literal_block(code, code, language="python")]
        if printed.strip() and "hide-output" not in self.options:
            out = nodes.literal_block(printed, printed, language="none")
            out["classes"].append("run-python-output")
            result.append(out)
        folder = Path(self.env.app.outdir) / "_run_python"
        folder.mkdir(parents=True, exist_ok=True)
        k = self.env.new_serialno("run-python")
        for j, fig in enumerate(figures):
            png = folder / f"{self.env.docname.replace('/', '-')}-{k}-{j}.png"
            fig.savefig(png, dpi=self.options.get("dpi", 80), bbox_inches="tight", pad_inches=0.05)
            doc_dir = (Path(self.env.srcdir) / self.env.docname).parent
            result.append(nodes.image(uri=os.path.relpath(png, doc_dir), alt=f"figure {j + 1} of this example"))
        return result


def setup(app):
    app.add_directive("run-python", RunPython)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
