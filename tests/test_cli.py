"""The command line: the default scene, scene files, and bad scene files."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from granpack import cli

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_default_run_writes_fig9a(tmp_path, capsys):
    assert cli.main(["run", "--out", str(tmp_path / "out")]) == 0
    out = tmp_path / "out"
    assert sorted(f.name for f in out.iterdir()) == ["packing.csv", "packing.npz", "packing.png",
                                                     "summary.json"]
    s = json.loads((out / "summary.json").read_text())
    assert s["n"] == 100 and s["params"]["gradation"] == "S" and s["params"]["seed"] == 0
    assert s["params"]["r_max"] == 0.04 and s["params"]["theta"] == 0.0
    assert sum(s["stop_counts"].values()) == 100 and s["height"] > 0 and s["run_time_s"] > 0
    assert (out / "packing.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "fig9a: 100 disks" in capsys.readouterr().out


def test_console_script(tmp_path):
    exe = Path(sys.executable).parent / "granpack"
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "granpack.cli"]
    res = subprocess.run(cmd + ["run", "--out", str(tmp_path), "--quiet"], capture_output=True,
                         text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "summary.json").exists()


@pytest.mark.parametrize("scene", sorted(EXAMPLES.glob("fig9*.toml")), ids=lambda p: p.stem)
def test_fig9_examples(scene, tmp_path):
    assert cli.main(["run", str(scene), "--out", str(tmp_path), "--quiet"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["n"] == 100 and s["scene"] == scene.stem


def test_seven_examples_exist():
    assert len(list(EXAMPLES.glob("fig9*.toml"))) == 7


@pytest.mark.parametrize("text,match", [
    ("[pack]\nn = 10\ncolour = 'red'\n", "unknown key 'pack.colour'"),
    ("[pack]\nn = 'ten'\n", "key 'pack.n' must be int"),
    ("[pack]\nn = 10\ntheta = true\n", "key 'pack.theta' must be float"),
    ("speed = 3\n[pack]\nn = 10\n", "unknown key 'speed'"),
    ("[pack]\ntheta = 0.1\n", "missing key 'pack.n'"),
    ("[pack]\nn = 10\ngradation = {sizes = [0, 1], fractions = [0, 2]}\n", "end at F = 1"),
    ("[pack\n", "not valid TOML"),
    ("[pack]\nn = 10\ntheta = 3.0\n", "theta must be <"),
])
def test_bad_scene_files(tmp_path, capsys, text, match):
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert match.split(".*")[0] in err
    if "must be <" not in match:
        assert "bad.toml" in err
    assert not out.exists() or not any(out.iterdir())  # nothing half-written


def test_missing_scene_file(tmp_path, capsys):
    assert cli.main(["run", str(tmp_path / "nope.toml")]) == 2
    assert "nope.toml" in capsys.readouterr().err


def test_scene_with_table_gradation(tmp_path):
    scene = tmp_path / "mix.toml"
    scene.write_text("[pack]\nn = 50\nseed = 1\ntheta = 0.4\n"
                     "gradation = {diameters = [0.04, 0.08, 0.16], ratio = [40, 40, 20]}\n")
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["params"]["r_max"] == 0.08


FULL_SCENE = """
name = "full"
[pack]
n = 120
gradation = "M"
theta = 0.4
seed = 0
[measure]
bins = 12
[frame]
G = 1e6
nu = 0.3
P = 0.01
loads = ["self-weight", "fig12"]
[figures]
draw = ["packing", "size", "gradation", "rose", "axial", "shear", "random"]
dpi = 60
"""


def test_scene_with_every_stage(tmp_path):
    scene = tmp_path / "full.toml"
    scene.write_text(FULL_SCENE)
    out = tmp_path / "out"
    assert cli.main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    names = sorted(f.name for f in out.iterdir())
    assert names == sorted(["packing.csv", "packing.npz", "summary.json", "measure.json",
                            "members.csv", "frame.json", "packing.png", "packing_size.png",
                            "gradation.png", "rose.png", "axial.png", "shear.png", "random.png"])
    s = json.loads((out / "summary.json").read_text())
    assert 0 < s["measure"]["e"] < 2 and s["frame"]["equilibrium_error"] < 1e-9
    assert len((out / "members.csv").read_text().splitlines()) == s["frame"]["members"] + 1


def test_stages_not_asked_for_do_not_run(tmp_path):
    scene = tmp_path / "only.toml"
    scene.write_text("[pack]\nn = 30\nseed = 1\n[figures]\ndraw = []\n")
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert sorted(f.name for f in (tmp_path / "o").iterdir()) == ["packing.csv", "packing.npz",
                                                                  "summary.json"]


@pytest.mark.parametrize("text,match", [
    ("[pack]\nn = 10\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nGx = 1\n", "unknown key 'frame.Gx'"),
    ("[pack]\nn = 10\n[frame]\nnu = 0.3\nP = 0.01\n", "missing key 'frame.G'"),
    ("[pack]\nn = 10\n[measure]\nbins = 'many'\n", "key 'measure.bins' must be int"),
    ("[pack]\nn = 10\n[measure]\nwindow = [0, 1]\n", "key 'measure.window' must be 4 numbers"),
    ("[pack]\nn = 10\n[figures]\ndraw = ['axial']\n", "needs a [frame] table"),
    ("[pack]\nn = 10\n[figures]\ndraw = ['movie']\n", "key 'figures.draw' has 'movie'"),
    ("[pack]\nn = 10\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nloads = ['wind']\n", "key 'frame.loads' has 'wind'"),
])
def test_bad_stage_keys(tmp_path, capsys, text, match):
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert match in err and "bad.toml" in err
    assert not out.exists()


def test_reproduce_end_to_end(tmp_path):
    out = tmp_path / "rep"
    assert cli.main(["reproduce", "--seeds", "2", "--out", str(out), "--quiet"]) == 0
    report = (out / "report.md").read_text()
    for section in ("Fig. 9", "Table 1", "Angle of repose", "Figs. 13 and 14", "Random numbers"):
        assert section in report
    for row in ("0/100/0", "40/40/20", "20/30/50", "10/20/70"):
        assert f"| {row} |" in report
    figs = sorted(f.name for f in (out / "figures").iterdir())
    assert figs == sorted([f"fig9{k}.png" for k in "abcdefg"] + ["heap.png", "fig13.png",
                                                                   "fig14.png", "fig7.png"])
    assert not list(out.rglob("*.tmp"))


def test_reproduce_rejects_bad_seeds(tmp_path, capsys):
    assert cli.main(["reproduce", "--seeds", "1", "--out", str(tmp_path / "r")]) == 2
    assert "seeds must be an integer >= 2" in capsys.readouterr().err


def test_examples_match_the_paper_table():
    from granpack import paper
    from granpack.scene import tomllib  # tomllib, or tomli before Python 3.11

    for key, spec in paper.FIG9.items():
        data = tomllib.loads((EXAMPLES / f"fig9{key}.toml").read_text())["pack"]
        assert data["n"] == paper.N_PARTICLES
        for field in ("gradation", "r_max", "theta", "cohesion"):
            assert data[field] == spec[field], (key, field)


def test_fig12_example_runs_every_stage(tmp_path):
    assert cli.main(["run", str(EXAMPLES / "fig12.toml"), "--out", str(tmp_path), "--quiet"]) == 0
    for name in ("members.csv", "frame.json", "measure.json", "axial.png", "shear.png"):
        assert (tmp_path / name).stat().st_size > 0
