"""The install: what the core needs is mandatory, the rest are extras, `pip install '.[test]'`
pulls everything the tests and the package import, and a missing extra is a one-line error
that names it."""
import ast
import sys
from pathlib import Path

import pytest

import granpack
from granpack import cli, export, plot
from granpack.scene import tomllib

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
DIST = {"dask": "dask", "distributed": "dask", "numpy": "numpy", "scipy": "scipy", "pytest": "pytest",
        "pandas": "pandas", "pyarrow": "pyarrow", "matplotlib": "matplotlib", "meshio": "meshio",
        "tqdm": "tqdm", "lammps": "lammps", "tomli": "tomli"}


def _names(reqs):
    import re

    return {re.split(r"[\s\[<>=;!~]", r, maxsplit=1)[0].lower() for r in reqs}


def _closure(extra):
    opt = PYPROJECT["project"]["optional-dependencies"]
    out = set()
    for r in opt[extra]:
        if r.startswith("granpack["):
            for e in r[len("granpack["):-1].split(","):
                out |= _closure(e.strip())
        else:
            out |= _names([r])
    return out


def _imports(paths):
    mods = set()
    for f in paths:
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                mods |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                mods.add(node.module.split(".")[0])
    stdlib = getattr(sys, "stdlib_module_names", set())
    local = {f.stem for f in (ROOT / "tests").glob("*.py")}  # the tests' own helper modules
    return {m for m in mods if m not in stdlib and m not in local | {"granpack", "__future__"}}


def test_core_dependencies_are_numpy_only():
    core = _names(PYPROJECT["project"]["dependencies"])
    assert core == {"numpy", "tomli"}


@pytest.mark.skipif(sys.version_info < (3, 10), reason="sys.stdlib_module_names is 3.10+")
def test_test_extra_covers_every_import():
    have = _closure("test") | _names(PYPROJECT["project"]["dependencies"])
    used = _imports(list((ROOT / "tests").glob("*.py")) + list((ROOT / "python").rglob("*.py")))
    missing = {m for m in used if DIST.get(m, m) not in have}
    assert not missing, f"imported but not in [test]: {missing}"
    assert {"matplotlib", "dask", "pandas", "pyarrow", "tqdm", "meshio", "lammps", "mpich"} <= have


def test_one_source_for_the_version():
    from importlib import metadata

    assert "version" in PYPROJECT["project"]["dynamic"] and "version" not in PYPROJECT["project"]
    assert metadata.version("granpack") == granpack.__version__


def test_license_matches():
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}
    assert (ROOT / "LICENSE").read_text().startswith("MIT License")
    classifiers = PYPROJECT["project"]["classifiers"]
    assert "License :: OSI Approved :: MIT License" in classifiers
    for v in ("3.10", "3.11", "3.12", "3.13"):
        assert f"Programming Language :: Python :: {v}" in classifiers


@pytest.fixture
def block(monkeypatch):
    def _block(*modules):
        for m in modules:
            monkeypatch.setitem(sys.modules, m, None)  # import m now raises ImportError
    return _block


def test_missing_extras_name_themselves(block, tmp_path, capsys):
    p = granpack.pack(30, "S", seed=0)
    block("meshio", "matplotlib", "pandas")
    with pytest.raises(ImportError, match=r"meshio is needed for VTK export; install it with: pip install 'granpack\[export\]'"):
        export.vtk(p, tmp_path / "p.vtu")
    with pytest.raises(ImportError, match=r"pip install 'granpack\[plot\]'"):
        plot.packing_figure(p)
    export.lammps(p, tmp_path / "p.data")  # text formats need nothing more
    # the default scene's packing.png is optional: skipped with a note
    assert cli.main(["run", "--out", str(tmp_path / "o")]) == 0
    assert "packing.png not drawn" in capsys.readouterr().err
    assert not (tmp_path / "o" / "packing.png").exists()
    # figures asked for by a scene: one line, before any work
    f = tmp_path / "s.toml"
    f.write_text("[pack]\nn = 10\n[figures]\ndraw = ['packing']\n")
    assert cli.main(["run", str(f), "--out", str(tmp_path / "o2")]) == 2
    err = capsys.readouterr().err
    assert err.strip() == ("granpack: error: matplotlib is needed for figures; install it with: "
                           "pip install 'granpack[plot]'")
    assert not (tmp_path / "o2").exists()
    sweep_file = ROOT / "examples" / "sweep_friction.toml"
    assert cli.main(["sweep", str(sweep_file), "--out", str(tmp_path / "sw")]) == 2
    assert "pip install 'granpack[sweep]'" in capsys.readouterr().err
    assert cli.main(["reproduce", "--seeds", "2", "--out", str(tmp_path / "r")]) == 2
    assert "pip install 'granpack[plot]'" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_progress_is_optional(block):
    from granpack import _progress

    block("tqdm", "tqdm.auto")
    b = _progress.bar(total=3, desc="x")
    b.update()
    b.close()
