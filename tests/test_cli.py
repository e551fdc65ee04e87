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
