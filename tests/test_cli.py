"""The command line: the default scene, scene files, and bad scene files."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

import granpack
from granpack import cli, reproduce

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_default_run_writes_fig9a(tmp_path, capsys):
    assert cli.main(["run", "--out", str(tmp_path / "out")]) == 0
    out = tmp_path / "out"
    assert sorted(f.name for f in out.iterdir()) == ["manifest.json", "packing.csv", "packing.npz",
                                                     "packing.png", "summary.json"]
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
    ("[pack]\nn = 'ten'\n", "key 'pack.n' must be an integer"),
    ("[pack]\nn = 10\ntheta = true\n", "key 'pack.theta' must be a number"),
    ("speed = 3\n[pack]\nn = 10\n", "unknown key 'speed'"),
    ("[pack]\ntheta = 0.1\n", "missing key 'pack.n'"),
    ("[pack]\nn = 10\ngradation = {sizes = [0, 1], fractions = [0, 2]}\n", "end at F = 1"),
    ("[pack\n", "not valid TOML"),
    ("[pack]\nn = 10\ntheta = 3.0\n", "pack.theta = 3.0 must be in [0, pi/2) radians"),
    ("[pack]\nn = -1\n", "pack.n = -1 must be >= 0 disks"),
    ("[pack]\nn = 10\ncohesion = -0.1\n", "pack.cohesion = -0.1 must be >= 0"),
    ("[pack]\nn = 10\ngs = 0\n", "pack.gs = 0 must be > 0"),
    ("[pack]\nn = 10\ndrop_window = [0.6, 0.2]\n", "pack.drop_window = [0.6, 0.2] must be"),
    ("[pack]\nn = 10\ngradation = 'M'\nwidth = 0.2\n",
     "pack.r_max = 0.15 (from preset 'M': pack.r_max is not set) makes disks of radius 0.15, more "
     "than half of pack.width = 0.2"),
    ("[pack]\nn = 10\nr_max = 0.6\n", "pack.r_max = 0.6 makes disks"),
])
def test_bad_scene_files(tmp_path, capsys, text, match):
    err = _refused_scene(tmp_path, capsys, text)
    assert match in err and f"scene {tmp_path / 'bad.toml'}:" in err


def _refused_scene(tmp_path, capsys, text):
    """`granpack run` on a scene with this text: exit 2, one line on stderr, nothing written."""
    scene = tmp_path / "bad.toml"
    scene.write_text(text)
    out = tmp_path / "out"
    assert cli.main(["run", str(scene), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists() or not any(out.iterdir())  # nothing half-written
    return err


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
    assert names == sorted(["packing.csv", "packing.npz", "summary.json", "manifest.json", "measure.json",
                            "members.csv", "frame.json", "packing.png", "packing_size.png",
                            "gradation.png", "rose.png", "axial.png", "shear.png", "random.png"])
    s = json.loads((out / "summary.json").read_text())
    assert 0 < s["measure"]["e"] < 2 and s["frame"]["equilibrium_error"] < 1e-9
    assert len((out / "members.csv").read_text().splitlines()) == s["frame"]["members"] + 1


def test_stages_not_asked_for_do_not_run(tmp_path):
    scene = tmp_path / "only.toml"
    scene.write_text("[pack]\nn = 30\nseed = 1\n[figures]\ndraw = []\n")
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert sorted(f.name for f in (tmp_path / "o").iterdir()) == ["manifest.json", "packing.csv",
                                                                  "packing.npz", "summary.json"]


@pytest.mark.parametrize("text,match", [
    ("[pack]\nn = 10\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nGx = 1\n", "unknown key 'frame.Gx'"),
    ("[pack]\nn = 10\n[frame]\nnu = 0.3\nP = 0.01\n", "missing key 'frame.G'"),
    ("[pack]\nn = 10\n[measure]\nbins = 'many'\n", "key 'measure.bins' must be an integer"),
    ("[pack]\nn = 10\n[measure]\nwindow = [0, 1]\n", "key 'measure.window' must be 4 numbers"),
    ("[pack]\nn = 10\n[figures]\ndraw = ['axial']\n", "needs a [frame] table"),
    ("[pack]\nn = 10\n[figures]\ndraw = ['movie']\n", "key 'figures.draw' has 'movie'"),
    ("[pack]\nn = 10\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nloads = ['wind']\n", "key 'frame.loads' has 'wind'"),
    ("[pack]\nn = 10\n[export]\nto = [['vtk']]\n", "key 'export.to' has ['vtk']"),  # was a TypeError
    ("[pack]\nn = 10\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\nloads = [['fig12']]\n",
     "key 'frame.loads' has ['fig12']"),
])
def test_bad_stage_keys(tmp_path, capsys, text, match):
    err = _refused_scene(tmp_path, capsys, text)
    assert match in err and "bad.toml" in err and not (tmp_path / "out").exists()


def test_reproduce_end_to_end(tmp_path, monkeypatch):
    # The settled section's heaps smaller and shorter than the command's (300 disks, 20 descent
    # steps; 50 of this test's 90 s): what this test checks is the report's structure
    monkeypatch.setattr(reproduce, "SETTLE_HEAP_N", 80)
    monkeypatch.setattr(reproduce, "HEAP_STEPS", 5)
    out = tmp_path / "rep"
    assert cli.main(["reproduce", "--seeds", "2", "--out", str(out), "--quiet"]) == 0
    report = (out / "report.md").read_text()
    for section in ("Fig. 9", "Table 1", "Angle of repose", "Figs. 13 and 14", "Random numbers"):
        assert section in report
    for row in ("0/100/0", "40/40/20", "20/30/50", "10/20/70"):
        assert f"| {row} |" in report
    assert "**Verdict (Figs. 13-14):** " in report and "**Warning.** Only 2 seeds" in report
    params = json.loads((out / "reproduce.json").read_text())
    assert params["seeds"] == 2 and params["granpack"] == granpack.__version__
    assert f"granpack {granpack.__version__}" in report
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


def test_python_dash_m(tmp_path):
    res = subprocess.run([sys.executable, "-m", "granpack", "run", "--out", str(tmp_path), "--quiet"],
                         capture_output=True, text=True, check=False)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "summary.json").exists()


def test_set_overrides_scene_keys(tmp_path):
    assert cli.main(["run", str(EXAMPLES / "fig9a.toml"), "--set", "pack.theta=0.3", "--set",
                     "pack.n=50", "--set", "pack.gradation=G", "--set", "pack.r_max=0.05",
                     "--out", str(tmp_path), "--quiet"]) == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["n"] == 50 and s["params"]["theta"] == 0.3 and s["params"]["gradation"] == "G"
    assert "--set pack.theta=0.3 --set pack.n=50" in s["source"]  # as typed, every --set named
    assert cli.main(["run", "--set", "measure.bins=6", "--out", str(tmp_path / "d"), "--quiet"]) == 0
    assert (tmp_path / "d" / "measure.json").exists()  # a new table turns its stage on


@pytest.mark.parametrize("sets,match", [
    (["pack.theta=40"], "pack.theta = 40 must be in [0, pi/2) radians"),
    (["pack.n=many"], "key 'pack.n' must be an integer, got 'many'"),
    (["pack.colour=1"], "unknown key 'pack.colour'"),
    (["theta"], "expected section.key=VALUE"),
    (["name.x=1"], "is not a table"),
    (["pack=3"], "key 'pack' must be a table, got 3"),  # TOML's words, not Python's
    (["pack.seed=-1"], "(with --set pack.seed=-1): [pack] seed must be"),  # found by pack()
    (["pack.n=1000000000000"], "(with --set pack.n=1000000000000): [pack] n"),
])
def test_bad_set(tmp_path, capsys, sets, match):
    argv = ["run", str(EXAMPLES / "fig9a.toml"), "--out", str(tmp_path / "o")]
    for item in sets:
        argv += ["--set", item]
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert match in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_example_scene_has_every_key_and_runs(tmp_path, capsys):
    from granpack import scene

    assert cli.main(["scene", "--example"]) == 0
    text = capsys.readouterr().out
    data = scene.tomllib.loads(text)
    tables = {"": scene._TOP, "pack": scene._PACK, "measure": scene._MEASURE,
              "frame": scene._FRAME, "figures": scene._FIGURES, "export": scene._EXPORT,
              "settle": scene._SETTLE}
    for section, allowed in tables.items():
        have = data if not section else data[section]
        assert set(allowed) == set(have), (section, set(allowed) ^ set(have))
    assert set(data["figures"]["draw"]) == set(scene.FIGURES)
    assert set(data["frame"]["loads"]) <= set(scene.LOADS)
    assert set(data["export"]["to"]) == set(scene.EXPORTS)
    from granpack import frame

    comment = text[text.index("\nordering ="):text.index("[figures]")]
    assert all(f'"{o}"' in comment for o in frame.ORDERINGS + frame.METIS_ORDERINGS)
    f = tmp_path / "example.toml"
    f.write_text(text)
    assert cli.main(["run", str(f), "--set", "pack.n=80", "--set", "figures.dpi=40",
                     "--out", str(tmp_path / "o"), "--quiet"]) == 0
    page = (Path(__file__).resolve().parent.parent / "docs" / "cli.md").read_text()
    assert text in page  # the docs document the format with this very text


@pytest.mark.parametrize("command", [["run"], ["reproduce", "--seeds", "2"], ["sweep", "SWEEP"]])
def test_out_is_a_file_or_not_writable(tmp_path, capsys, monkeypatch, command):
    import os

    command = [str(EXAMPLES / "sweep_friction.toml") if c == "SWEEP" else c for c in command]
    f = tmp_path / "afile"
    f.write_text("x")
    assert cli.main(command + ["--out", str(f)]) == 2
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and len(err.strip().splitlines()) == 1
    assert cli.main(command + ["--out", str(f / "sub")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    ro = tmp_path / "ro"
    ro.mkdir(mode=0o500)
    real_access = os.access
    # root may write anywhere: ask os.access as a user without write permission would
    monkeypatch.setattr(cli.os, "access", lambda p, mode: False if Path(p) == ro else real_access(p, mode))
    assert cli.main(command + ["--out", str(ro / "x" / "y")]) == 2
    err = capsys.readouterr().err
    assert f"{str(ro)!r} is not writable" in err and len(err.strip().splitlines()) == 1
    assert not (ro / "x").exists()


def test_reused_output_folder(tmp_path, capsys):
    full = tmp_path / "full.toml"
    full.write_text(FULL_SCENE)
    out = tmp_path / "out"
    assert cli.main(["run", str(full), "--out", str(out), "--quiet"]) == 0
    (out / "mine.txt").write_text("a user's file")
    assert cli.main(["run", "--out", str(out)]) == 0  # the default scene: packing only
    err = capsys.readouterr().err
    names = sorted(f.name for f in out.iterdir())
    assert names == ["manifest.json", "mine.txt", "packing.csv", "packing.npz", "packing.png",
                     "summary.json"]  # the stale members.csv, rose.png, ... are gone
    manifest = json.loads((out / "manifest.json").read_text())
    assert sorted(manifest["files"]) == ["packing.csv", "packing.npz", "packing.png", "summary.json"]
    assert "members.csv" in manifest["removed_from_earlier_run"]
    assert "1 file(s) this run did not write: mine.txt" in err


def test_csv_files_read_with_pandas(tmp_path):
    import pandas as pd
    scene = tmp_path / "s.toml"
    scene.write_text("[pack]\nn = 80\ngradation = 'M'\ntheta = 0.4\nseed = 0\n"
                     "[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\n[figures]\ndraw = []\n")
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    import granpack

    p = granpack.Packing.load(tmp_path / "o" / "packing.npz")
    # as the README shows; pandas before 3.0 parses floats exactly only when asked to
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    df = pd.read_csv(tmp_path / "o" / "packing.csv", comment="#", **exact)
    assert list(df.columns) == ["x", "y", "r", "stop", "support_0", "support_1"]
    assert (df["x"].to_numpy() == p.centers[:, 0]).all() and (df["stop"] == p.stop).all()
    m = pd.read_csv(tmp_path / "o" / "members.csv", **exact)
    disk = m["j"] >= 0
    np_ = __import__("numpy")
    np_.testing.assert_array_equal(m[["x_i", "y_i"]].to_numpy(), p.centers[m["i"]])
    np_.testing.assert_array_equal(m.loc[disk, ["x_j", "y_j"]].to_numpy(), p.centers[m.loc[disk, "j"]])
    length = np_.hypot(m["x_j"] - m["x_i"], m["y_j"] - m["y_i"])
    np_.testing.assert_allclose(length, m["length"], rtol=1e-12)
    ang = np_.radians(m["angle_deg"])
    np_.testing.assert_allclose(m["x_i"] + m["length"] * np_.cos(ang), m["x_j"], atol=1e-12)
    floor = m["kind"] == "floor"
    np_.testing.assert_allclose(m.loc[floor, "y_j"], 0.0, atol=1e-12)
    np_.testing.assert_allclose(m.loc[floor, "angle_deg"], -90.0)


def test_every_stage_reports_progress(tmp_path, monkeypatch):
    """From runner.LARGE disks on, each stage after deposition names itself on the progress line."""
    from granpack import _progress, runner

    seen = []

    class Recorder:
        def __init__(self, **kw):
            self.kw = kw

        def update(self, n=1):
            seen.append(("update", self.kw["desc"]))

        def set_postfix_str(self, s="", refresh=True):
            seen.append(("stage", s))

        def close(self):
            pass

    monkeypatch.setattr(runner, "LARGE", 0)
    monkeypatch.setattr(_progress, "bar", lambda **kw: Recorder(**kw) if not kw.get("disable") else _progress._Null())
    scene = tmp_path / "s.toml"
    scene.write_text(FULL_SCENE.replace('dpi = 60', 'dpi = 30') + '[export]\nto = ["lammps", "vtk"]\n')
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "o")]) == 0
    stages = [s for kind, s in seen if kind == "stage"]
    assert stages == ["measure", "frame"] + [f"figure {f}" for f in
                                             ("packing", "size", "gradation", "rose", "axial", "shear", "random")] + \
        ["export lammps", "export vtk"]
    assert sum(1 for kind, d in seen if kind == "update" and d == "full") == len(stages)


@pytest.mark.parametrize("command", ["run", "sweep", "reproduce", "export", "scene"])
def test_each_command_help_says_what_it_does(capsys, command):
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0
    listed = capsys.readouterr().out
    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"])
    assert e.value.code == 0
    own = " ".join(capsys.readouterr().out.split("\n\n")[1].split())  # the paragraph after usage
    assert own.endswith(".") and own[:-1].lower() in " ".join(listed.lower().split()), own


def test_a_flank_that_cannot_be_measured_is_null_in_measure_json(tmp_path):
    """Issue 17: a heap scene wrote repose.right = NaN (invalid JSON) into measure.json."""
    scene = tmp_path / "s.toml"
    scene.write_text('[pack]\nn = 8\ngradation = "S"\nr_max = 0.03\ntheta = 0.4\nwalls = false\n'
                     'drop_window = [0.45, 0.55]\nseed = 5\n[measure]\nrepose = true\n[figures]\ndraw = []\n')
    out = tmp_path / "o"
    assert cli.main(["run", str(scene), "--out", str(out), "--quiet"]) == 0
    text = (out / "measure.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    rep = json.loads(text)["repose"]
    assert rep["right"] is None and "not measurable" in rep["right_note"] and rep["left"] > 0


def test_a_full_disk_is_one_line_naming_the_file(tmp_path, capsys, monkeypatch):
    """The operating system's error (here a full disk while a file is written) ends the command
    in one line with its path and reason, exit status 1, and no temporary left behind."""
    import errno

    from granpack import packing

    def full(fh, **arrays):
        fh.write(b"PK")  # a start, then the disk is full
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(packing.np, "savez_compressed", full)
    assert cli.main(["run", "--out", str(tmp_path / "o"), "--quiet"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0], err
    assert not any(f.name.endswith(".tmp") for f in (tmp_path / "o").rglob("*"))
