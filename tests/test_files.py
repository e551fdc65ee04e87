"""Packings that cannot be wrong: the constructor checks every array, the loaders refuse damaged
files naming the file and the line, and writes are atomic (no temporary left behind on errors
or SIGTERM, the user's umask)."""
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest

import granpack
from granpack import Packing
from granpack._files import atomic, folder_lock

SCENE = dict(width=1.0, walls=True, theta=0.0, cohesion=0.0, gs=1.0)


def arrays(**change):
    """Three disks: one on the floor, one on it (perched), one cradled on the wall."""
    a = dict(centers=[[0.3, 0.1], [0.3, 0.3], [0.1, 0.5]], radii=[0.1, 0.1, 0.1],
             stop_code=[0, 2, 1], supports=[[-1, -4], [0, -4], [1, -2]], params=dict(SCENE))
    a.update(change)
    return a


def build(**change):
    a = arrays(**change)
    return Packing(a["centers"], a["radii"], a["stop_code"], a["supports"], a["params"],
                   a.get("draws"))


def test_a_good_hand_made_packing():
    p = build()
    assert p.n == 3 and list(p.stop) == ["floor", "perched", "wall"]
    assert p.centers.dtype == np.float64 and p.supports.dtype == np.int64
    assert p.stop_code.dtype == np.int8 and not p.radii.flags.writeable


@pytest.mark.parametrize("change,match", [
    (dict(centers=[[0.3, 0.1], [0.3, math.nan], [0.1, 0.5]]), r"centers\[1\] must be finite"),
    (dict(centers=[[0.3, 0.1], [0.3, 0.3], [math.inf, 0.5]]), r"centers\[2\] must be finite"),
    (dict(radii=[0.1, -0.1, 0.1]), r"radii\[1\] must be positive and finite, got -0\.1"),
    (dict(radii=[0.1, 0.1, 0.0]), r"radii\[2\] must be positive"),
    (dict(radii=[math.nan, 0.1, 0.1]), r"radii\[0\] must be positive and finite, got nan"),
    (dict(radii=[0.1, 0.1, math.inf]), r"radii\[2\] must be positive and finite, got inf"),
    (dict(stop_code=[0, 5, 1]), r"stop_code\[1\] = 5 is not a stop code"),
    (dict(stop_code=[0, 2, 258]), r"stop_code\[2\] = 258 is outside \[-128, 127\]"),
    (dict(stop_code=[-1, 2, 1]), r"stop_code\[0\] = -1 is not a stop code"),
    (dict(stop_code=[0, 2.5, 1]), "stop_code must hold integers"),
    (dict(supports=[[-1, -4], [1, -4], [1, -2]]), r"supports\[1, 0\] = 1 points at nothing"),
    (dict(supports=[[-1, -4], [0, -4], [7, -2]]), r"supports\[2, 0\] = 7 points at nothing"),
    (dict(supports=[[-1, -5], [0, -4], [1, -2]]), r"supports\[0, 1\] = -5 points at nothing"),
    (dict(supports=[[-1, -4], [0, -4], [1, 2**40]]), r"supports\[2, 1\] = 1099511627776"),
    (dict(supports=[[-1, -4], [0, -4], [1, -2]], params=dict(SCENE, walls=False)),
     r"supports\[2, 1\] = -2 points at nothing.*walls are off"),
    (dict(supports=[[-1, -4], [0, -4], [1, -2.0 + 1e-9]]), "supports must hold integers"),
    (dict(centers=[[0.3, 0.1], [0.3, 0.3]]), "centers has 2 rows but radii has 3"),
    (dict(centers=[0.3, 0.1, 0.3, 0.3, 0.1, 0.5]), r"centers must have shape \(N, 2\)"),
    (dict(radii=[[0.1, 0.1, 0.1]]), r"radii must have shape \(N,\)"),
    (dict(supports=[[-1], [0], [1]]), r"supports must have shape \(N, 2\)"),
    (dict(radii=["a", "b", "c"]), "radii must hold numbers"),
    (dict(stop_code=[True, False, True]), "stop_code must hold integers"),
    (dict(params=[1, 2]), "params must be a dict"),
    (dict(params={"width": 1.0}), "params lacks 'walls', 'theta'"),
    (dict(params=dict(SCENE, width=-1.0)), "params: width must be > 0"),
    (dict(params=dict(SCENE, theta=math.nan)), "params: theta must be a finite"),
    (dict(draws=[[0.5, 0.5], [0.5, 1.0], [0.1, 0.1]]), r"draws\[1\] must be uniforms"),
    (dict(draws=[[0.5, 0.5]]), "draws has 1 rows but radii has 3"),
])
def test_constructor_refuses(change, match):
    with pytest.raises(ValueError, match=match):
        build(**change)


def test_empty_packing_is_fine():
    p = Packing(np.zeros(0), np.zeros(0), [], [], dict(SCENE))
    assert p.n == 0 and p.centers.shape == (0, 2) and p.supports.shape == (0, 2)


# -- files -------------------------------------------------------------------------------------
@pytest.fixture
def saved(tmp_path):
    p = granpack.pack(100, "M", theta=0.4, seed=2)
    return p, p.save(tmp_path / "p.csv"), p.save(tmp_path / "p.npz")


def csv_lines(path):
    return path.read_text().splitlines(keepends=True)


def refuses(path, match):
    with pytest.raises(ValueError, match=match) as e:
        Packing.load(path)
    assert str(path) in str(e.value)  # every message names the file
    return str(e.value)


def test_csv_truncated_at_a_line_boundary(saved):
    _, csv, _ = saved
    lines = csv_lines(csv)
    csv.write_text("".join(lines[:3 + 50]))
    refuses(csv, "the file is truncated")
    # rows lost in the middle, the end line kept: the header's count and the end line's disagree
    csv.write_text("".join(lines[:3 + 50] + lines[-1:]))
    refuses(csv, "the header says n = 100 disks but the file holds 50 rows")
    csv.write_text("".join(lines[:3 + 50] + [lines[-1].replace("100 disks", "50 disks")]).replace('"n": 100', '"n": 50'))
    refuses(csv, "checksum mismatch")


def test_csv_cut_inside_a_line(saved):
    _, csv, _ = saved
    text = csv.read_text()
    for cut in (len(text) // 2, len(text) - 3, len(text) - 60):
        csv.write_text(text[:cut])
        refuses(csv, "truncated")


def test_csv_rows_swapped_or_edited_are_refused(saved):
    _, csv, _ = saved
    lines = csv_lines(csv)
    a, b = lines[60], lines[61]
    csv.write_text("".join(lines[:60] + [b, a] + lines[62:]))
    refuses(csv, "line 104: checksum mismatch|line 61 .*points at nothing")
    digit = lines[40].replace("0.", "0.9", 1)
    csv.write_text("".join(lines[:40] + [digit] + lines[41:]))
    refuses(csv, "checksum mismatch")


def test_csv_reordered_columns_are_read_by_name(saved, tmp_path):
    p, csv, _ = saved
    lines = csv_lines(csv)
    rows = [ln.rstrip("\n").split(",") for ln in lines[2:]]
    order = [1, 0, 3, 2, 5, 4]  # y,x,stop,r,support_1,support_0
    out = tmp_path / "swapped.csv"
    body = "".join(",".join(r[k] for k in order) + "\n" for r in rows[:-1])
    out.write_text("".join(lines[:2]) + body + lines[-1])
    assert out.read_text().splitlines()[2] == "y,x,stop,r,support_1,support_0"
    refuses(out, "checksum mismatch")  # edited after saving: refused unless marked
    out.write_text("".join(lines[:2]) + body + "# end of granpack packing: 100 disks, unchecked\n")
    assert Packing.load(out) == p  # x and y not swapped


@pytest.mark.parametrize("edit,match", [
    (lambda L: L[:2] + ["x,x,r,stop,support_0,support_1\n"] + L[3:], "repeats column"),
    (lambda L: L[:2] + ["x,y,r,stop,support_0\n"] + L[3:], "lacks column"),
    (lambda L: L[:3] + [L[3].replace(",floor,", ",258,").replace(",cradled,", ",258,")
                        .replace(",wall,", ",258,").replace(",perched,", ",258,")] + L[4:],
     r"line 4: stop must be one of"),
    (lambda L: L[:5] + ["nan," + L[5].split(",", 1)[1]] + L[6:], r"line 6 \(disk 2\): Packing: centers\[2\]"),
    (lambda L: L[:4] + [",".join(L[4].split(",")[:2] + ["-0.4"] + L[4].split(",")[3:])] + L[5:],
     r"line 5 \(disk 1\): Packing: radii\[1\] must be positive and finite, got -0.4"),
    (lambda L: L[:4] + [",".join(L[4].split(",")[:2] + ["nan"] + L[4].split(",")[3:])] + L[5:],
     r"line 5 \(disk 1\).*radii\[1\].*nan"),
    (lambda L: L[:4] + [L[4].rstrip("\n") + ",7\n"] + L[5:], "line 5: 7 fields, the header has 6"),
    (lambda L: L[:4] + ["a,b,c,floor,-1,-4\n"] + L[5:], "line 5: x, y, r must be numbers"),
    (lambda L: L[:4] + [",".join(L[4].split(",")[:4] + ["1.5", "-4\n"])] + L[5:], "line 5: support_0 and support_1 must be integers"),
    (lambda L: L[:4] + [",".join(L[4].split(",")[:4] + ["999", "-4\n"])] + L[5:], r"line 5 \(disk 1\).*supports\[1, 0\] = 999"),
    (lambda L: ["# something else\n"] + L[1:], "line 1 must be"),
    (lambda L: [L[0].replace("{", "{{")] + L[1:], "params are not valid JSON"),
    (lambda L: ["# granpack packing; params = [1]\n"] + L[1:], "params must be a JSON object"),
    (lambda L: L[:2], "the file is truncated"),
    (lambda L: L[:2] + L[-1:], "no header line"),
    (lambda L: [], "line 1 must be"),
])
def test_damaged_csv_files(saved, edit, match):
    _, csv, _ = saved
    csv.write_text("".join(edit(csv_lines(csv))))
    refuses(csv, match)


def test_non_utf8_csv(saved):
    _, csv, _ = saved
    csv.write_bytes(csv.read_bytes()[:200] + b"\xff\xfe" + csv.read_bytes()[200:])
    refuses(csv, "not a UTF-8 text file")


def rewrite_npz(path, **change):
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    for k, v in change.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    np.savez(path, **data)


@pytest.mark.parametrize("change,match", [
    (dict(centers=None), "missing array.*centers"),
    (dict(params=None), "missing array.*params"),
    (dict(params=np.array("{not json")), "params are not valid JSON"),
    (dict(params=np.array([1.0, 2.0])), "'params' must be a JSON string"),
    (dict(radii=np.zeros((100, 2))), r"radii must have shape \(N,\)"),
    (dict(radii=np.full(50, 0.1)), "the header says n = 100 disks but the file holds 50 radii"),
    (dict(centers=np.zeros((100, 3))), r"centers must have shape \(N, 2\)"),
    (dict(stop_code=np.full(100, 258, np.int64)), r"stop_code\[0\] = 258 is outside"),
    (dict(stop_code=np.full(100, 258, np.uint16)), r"stop_code\[0\] = 258 is outside"),
    (dict(radii=np.full(100, -0.1)), r"radii\[0\] must be positive"),
    (dict(supports=np.full((100, 2), 500)), r"supports\[0, 0\] = 500"),
    (dict(radii=np.array(["x"] * 100)), "radii must hold numbers"),
])
def test_damaged_npz_files(saved, change, match):
    _, _, npz = saved
    rewrite_npz(npz, **change)
    refuses(npz, match)


@pytest.mark.parametrize("damage", ["garbage", "empty", "truncated", "pickled"])
def test_npz_that_is_not_a_zip_or_is_cut(saved, damage):
    _, _, npz = saved
    data = npz.read_bytes()
    if damage == "garbage":
        npz.write_bytes(b"hello, not a zip file" * 10)
    elif damage == "empty":
        npz.write_bytes(b"")
    elif damage == "truncated":
        npz.write_bytes(data[: len(data) // 2])
    else:  # an object array needs pickle, which load never allows
        np.savez(npz, centers=np.array([None], dtype=object))
    msg = refuses(npz, "damaged or not a granpack file|missing array")
    assert "Packing file" in msg


def test_npz_with_a_corrupt_member(saved):
    _, _, npz = saved
    rewrite_member(npz, "radii.npy", lambda b: b[:40])  # a cut .npy inside a valid zip
    refuses(npz, "damaged or not a granpack file")


def rewrite_member(npz, name, edit):
    """Replace one member of a zip file by edit(its bytes), keeping the others."""
    with zipfile.ZipFile(npz) as z:
        members = {n: z.read(n) for n in z.namelist()}
    members[name] = edit(members[name])
    with zipfile.ZipFile(npz, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)


def test_round_trips_keep_everything(saved):
    p, csv, npz = saved
    for path in (csv, npz):
        q = Packing.load(path)
        assert q == p and q.params == json.loads(json.dumps(p.params))
    assert np.array_equal(Packing.load(npz).draws, p.draws)


def test_hand_made_packing_saves_its_count(tmp_path):
    p = build()
    q = Packing.load(p.save(tmp_path / "h.csv"))
    assert q == p and q.params["n"] == 3


# -- writes --------------------------------------------------------------------------------------
def test_save_onto_a_directory_leaves_nothing(tmp_path):
    p = build()
    (tmp_path / "d.npz").mkdir()
    with pytest.raises(ValueError, match="is a directory"):
        p.save(tmp_path / "d.npz")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["d.npz"]
    assert not any((tmp_path / "d.npz").iterdir())


def test_failed_write_removes_its_temporary(tmp_path):
    target = tmp_path / "x.json"
    with pytest.raises(RuntimeError):
        with atomic(target) as tmp:
            with open(tmp, "w") as fh:
                fh.write("half")
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []
    # a rename that fails (the target became a folder) also removes it
    with pytest.raises(OSError):
        with atomic(target) as tmp:
            with open(tmp, "w") as fh:
                fh.write("x")
            target.mkdir()
    assert [f.name for f in tmp_path.iterdir()] == ["x.json"] and target.is_dir()


def test_write_errors_name_the_users_path_not_the_temporary(tmp_path, monkeypatch):
    """A read-only folder, a full disk, a file where a folder should be: the error is the
    operating system's, naming the path the user gave, and nothing is left behind."""
    import errno

    from granpack import _files, export

    p = build()
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(NotADirectoryError, match="a_file/p.npz"):
        p.save(tmp_path / "a_file" / "p.npz")
    real_open = os.open

    def read_only(path, *args):
        if str(path).endswith(".tmp"):
            raise OSError(errno.EROFS, "Read-only file system", path)
        return real_open(path, *args)

    monkeypatch.setattr(_files.os, "open", read_only)
    for write, name in [(p.save, "p.npz"), (p.save, "p.csv"), (lambda f: export.lammps(p, f), "p.data")]:
        with pytest.raises(OSError, match="Read-only file system") as e:
            write(tmp_path / name)
        assert e.value.filename == str(tmp_path / name) and ".tmp" not in str(e.value)
    monkeypatch.setattr(_files.os, "open", real_open)
    with pytest.raises(OSError, match="No space left") as e:  # the disk fills during the write
        with atomic(tmp_path / "big.json") as tmp:
            with open(tmp, "w") as fh:
                fh.write("half")
            raise OSError(errno.ENOSPC, "No space left on device")
    assert e.value.errno == errno.ENOSPC and e.value.filename == str(tmp_path / "big.json")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["a_file"]


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077])
def test_files_get_the_users_umask(tmp_path, umask):
    code = textwrap.dedent(f"""
        import os, granpack
        os.umask({umask})
        p = granpack.pack(20, "S", seed=0)
        p.save({str(tmp_path / "p.csv")!r}); p.save({str(tmp_path / "p.npz")!r})
        from granpack import cli
        assert cli.main(["run", "--out", {str(tmp_path / "run")!r}, "--quiet"]) == 0
    """)
    subprocess.run([sys.executable, "-c", code], check=True)
    files = [tmp_path / "p.csv", tmp_path / "p.npz", *(tmp_path / "run").iterdir()]
    assert len(files) == 7  # p.csv, p.npz; packing.csv/.npz, packing.png, summary.json, manifest.json
    for f in files:
        assert f.stat().st_mode & 0o777 == 0o666 & ~umask, f


def test_sigterm_during_a_write_leaves_no_temporary(tmp_path):
    code = textwrap.dedent(f"""
        import os, signal
        from granpack._files import atomic
        with atomic({str(tmp_path / "x.csv")!r}) as tmp:
            open(tmp, "w").write("half a file")
            assert os.path.exists(tmp)
            os.kill(os.getpid(), signal.SIGTERM)
            import time; time.sleep(5)
        print("not reached")
    """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == -signal.SIGTERM and "not reached" not in res.stdout
    assert list(tmp_path.iterdir()) == []


def test_sigterm_at_random_moments_of_a_run(tmp_path):
    """SIGTERM a `granpack run` that writes large files, at several moments: never a .tmp,
    and every final file that exists is complete (it loads)."""
    scene = tmp_path / "s.toml"
    scene.write_text("[pack]\nn = 60000\ngradation = 'S'\nr_max = 0.002\nseed = 0\n[figures]\ndraw = []\n")
    for k, delay in enumerate((0.6, 0.9, 1.2, 1.5, 1.8, 2.4)):
        out = tmp_path / f"o{k}"
        child = subprocess.Popen([sys.executable, "-m", "granpack.cli", "run", str(scene), "--out",
                                  str(out), "--quiet"], stderr=subprocess.DEVNULL)
        try:
            child.wait(timeout=delay)
        except subprocess.TimeoutExpired:
            child.send_signal(signal.SIGTERM)
        child.wait(timeout=60)
        names = [f.name for f in out.iterdir()] if out.exists() else []
        assert not [n for n in names if n.endswith(".tmp")], (delay, names)
        for name in ("packing.csv", "packing.npz"):
            if name in names:
                assert Packing.load(out / name).n == 60000


# -- concurrency -----------------------------------------------------------------------------------
def test_folder_lock_refuses_a_second_holder(tmp_path):
    with folder_lock(tmp_path / "o"):
        with pytest.raises(ValueError, match="is in use by another granpack run"):
            with folder_lock(tmp_path / "o"):
                pass
    with folder_lock(tmp_path / "o"):  # released
        pass
    assert list((tmp_path / "o").iterdir()) == []  # no lock file left


def test_two_runs_into_one_folder(tmp_path):
    """Two `granpack run` at once into the same --out: one may be refused (exit 2, one line),
    never both succeed with mixed files: summary.json always describes packing.csv."""
    scenes = []
    for k, n in enumerate((40000, 40001)):
        s = tmp_path / f"s{k}.toml"
        s.write_text(f"[pack]\nn = {n}\ngradation = 'S'\nr_max = 0.002\nseed = {k}\n[figures]\ndraw = []\n")
        scenes.append(s)
    out = tmp_path / "o"
    for _ in range(3):
        procs = [subprocess.Popen([sys.executable, "-m", "granpack.cli", "run", str(s), "--out",
                                   str(out), "--quiet"], stderr=subprocess.PIPE, text=True)
                 for s in scenes]
        res = [(p.communicate(timeout=120)[1], p.returncode)[::-1] for p in procs]
        for rc, err in res:
            assert rc == 0 or (rc == 2 and "is in use by another granpack run" in err
                               and len(err.strip().splitlines()) == 1), (rc, err)
        summary = json.loads((out / "summary.json").read_text())
        p = Packing.load(out / "packing.csv")
        q = Packing.load(out / "packing.npz")
        assert summary["n"] == p.n == q.n and summary["height"] == p.height == q.height


# -- seeds -------------------------------------------------------------------------------------------
def test_generator_seed_is_recorded_and_replays(tmp_path):
    g = np.random.default_rng(12345)
    p = granpack.pack(200, "G", seed=g)
    assert p.params["seed"] is None and p.params["rng_state"]["bit_generator"] == "PCG64"
    q = Packing.load(p.save(tmp_path / "g.npz"))
    Packing.load(p.save(tmp_path / "g.csv"))
    replay = np.random.Generator(np.random.PCG64())
    replay.bit_generator.state = q.params["rng_state"]
    assert granpack.pack(200, "G", seed=replay) == p
    assert granpack.pack(200, "G", seed=12345) == p  # the same stream as the integer seed


def test_a_second_run_removes_what_the_first_wrote_and_it_did_not(tmp_path):
    from granpack import cli

    full = tmp_path / "full.toml"
    full.write_text("[pack]\nn = 60\nseed = 1\n[measure]\n[frame]\nG = 1e6\nnu = 0.3\nP = 0.01\n"
                    "[figures]\ndraw = ['packing', 'size', 'rose']\ndpi = 30\n")
    bare = tmp_path / "bare.toml"
    bare.write_text("[pack]\nn = 40\nseed = 2\n[figures]\ndraw = []\n")
    out = tmp_path / "o"
    (tmp_path / "o").mkdir()
    (out / "notes.txt").write_text("mine")  # not granpack's: kept
    assert cli.main(["run", str(full), "--out", str(out), "--quiet"]) == 0
    assert {"measure.json", "frame.json", "members.csv", "rose.png"} <= {f.name for f in out.iterdir()}
    assert cli.main(["run", str(bare), "--out", str(out), "--quiet"]) == 0
    assert sorted(f.name for f in out.iterdir()) == ["manifest.json", "notes.txt", "packing.csv",
                                                     "packing.npz", "summary.json"]
    assert Packing.load(out / "packing.csv").n == 40


def test_out_that_cannot_be_a_folder(tmp_path, capsys):
    from granpack import cli

    (tmp_path / "file").write_text("x")
    assert cli.main(["run", "--out", str(tmp_path / "file")]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert cli.main(["run", "--out", str(tmp_path / "file" / "sub")]) == 2
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and len(err.strip().splitlines()) == 1


def test_npz_header_claiming_a_huge_array(saved):
    """A damaged .npy header that claims 1e11 radii: a ValueError, not a MemoryError."""
    _, _, npz = saved

    def claim_huge(b):
        end = b.index(b"\n")
        header = b[:end].replace(b"(100,)", b"(100000000000,)")
        assert header.endswith(b" " * 9)  # the header's padding: drop 9 spaces to keep its length
        return header[:-9] + b[end:]

    rewrite_member(npz, "radii.npy", claim_huge)
    refuses(npz, "need more memory than is available|damaged or not a granpack file")


def test_sigterm_handler_only_around_writes(tmp_path):
    from granpack import _files

    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    with atomic(tmp_path / "x.txt"):
        assert signal.getsignal(signal.SIGTERM) == _files._on_sigterm
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL  # a long C++ call dies at once
