"""Parameter sweeps on Dask: a LocalCluster in-process, and a real scheduler with two workers
started here as separate processes; resume, failures and bad sweep files."""
import json
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

import granpack
from granpack import cli, sweep
from helpers import BIG_SWEEP, wait_for_rows

SPEC = {"name": "small", "base": {"pack": {"n": 150, "gradation": "S", "r_max": 0.03},
                                  "measure": {}},
        "axes": {"pack.theta": [0.0, 0.4], "pack.cohesion": [0.0, 0.003]}, "seeds": 3}
RESULTS = ["n", "height", "e", "z", "anisotropy", "stop_perched", "run_time_s"]


def comparable(df):
    return df.drop(columns=["run_time_s"]).to_dict("records")


@pytest.fixture(scope="module")
def local_client():
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c, \
            Client(c) as client:
        yield client


def test_small_sweep_on_a_local_cluster(local_client, tmp_path):
    df = sweep.run(SPEC, local_client, out=tmp_path, progress=False)
    assert len(df) == 2 * 2 * 3 and (df["error"] == "").all()
    for col in ["pack.theta", "pack.cohesion", "pack.seed"] + RESULTS:
        assert col in df.columns
    assert df["n"].eq(150).all() and df["e"].between(0.05, 3).all()
    names = sorted(f.name for f in tmp_path.iterdir())
    assert names == sorted(["sweep.json", "rows.jsonl", "results.csv", "results.parquet", "summary.csv",
                            "e_vs_pack_theta.png", "e_vs_pack_cohesion.png"])
    import pandas as pd

    summary = pd.read_csv(tmp_path / "summary.csv")
    assert len(summary) == 4 and summary["count"].eq(3).all()
    assert (summary["e_ci_lo"] <= summary["e_mean"]).all() and (summary["e_mean"] <= summary["e_ci_hi"]).all()
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "results.parquet"), df, check_dtype=False)
    # without cohesion, friction loosens the packing
    e = summary.set_index(["pack.theta", "pack.cohesion"])["e_mean"]
    assert e[(0.4, 0.0)] > e[(0.0, 0.0)]


def test_same_rows_as_a_plain_loop(local_client):
    df = sweep.run(SPEC, local_client, progress=False)
    spec = sweep.from_dict(SPEC)
    loop = [sweep.run_task(spec.base, t) for t in spec.tasks]
    import pandas as pd

    assert comparable(df) == comparable(pd.DataFrame(loop))


def test_resume_skips_finished_tasks(local_client, tmp_path):
    first = sweep.run(SPEC, local_client, out=tmp_path, progress=False)
    lines = (tmp_path / "rows.jsonl").read_text().splitlines()
    kept = [json.loads(x) for x in lines[:5]]
    (tmp_path / "rows.jsonl").write_text("\n".join(lines[:5]) + "\n{\"task\": \"cut")  # interrupted
    again = sweep.run(SPEC, local_client, out=tmp_path, progress=False)
    assert len(again) == len(first) and (again["error"] == "").all()
    by_task = again.set_index("task")
    for row in kept:  # not recomputed: even the run times are the recorded ones
        assert by_task.loc[row["task"], "run_time_s"] == row["run_time_s"]
    assert comparable(again) == comparable(first)


def test_a_failing_task_is_recorded_and_the_others_run(local_client, tmp_path):
    # a window too narrow for a disk of radius 0.03 fails when the task draws its disks (the
    # scene checks can only see its shape)
    spec = dict(SPEC, axes={"pack.drop_window": [[0.0, 1.0], [0.0, 0.01]]}, seeds=2)
    df = sweep.run(spec, local_client, out=tmp_path, progress=False)
    bad = df[df["pack.drop_window"] == "[0.0, 0.01]"]
    assert len(bad) == 2 and bad["error"].str.contains("leaves no room inside the box").all()
    assert (df[df["pack.drop_window"] == "[0.0, 1.0]"]["error"] == "").all()
    assert (tmp_path / "results.csv").exists()
    # an r_max over half the width is caught when the sweep is read, before any task runs
    with pytest.raises(ValueError, match="pack.r_max = 0.6 makes disks of radius 0.6, more than half"):
        sweep.from_dict(dict(SPEC, axes={"pack.r_max": [0.03, 0.6]}))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_real_scheduler_and_two_worker_processes(tmp_path):
    from dask.distributed import Client

    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    exe = Path(sys.executable).parent
    sched_cmd = ([str(exe / "dask"), "scheduler"] if (exe / "dask").exists()
                 else [sys.executable, "-m", "distributed.cli.dask_scheduler"])
    work_cmd = ([str(exe / "dask"), "worker"] if (exe / "dask").exists()
                else [sys.executable, "-m", "distributed.cli.dask_worker"])
    logs = open(tmp_path / "dask.log", "w")
    procs = [subprocess.Popen(sched_cmd + ["--host", "127.0.0.1", "--port", str(port),
                                           "--dashboard-address", ":0"], stdout=logs, stderr=logs)]
    try:
        time.sleep(1.0)
        procs.append(subprocess.Popen(work_cmd + [address, "--nworkers", "2", "--nthreads", "1",
                                                  "--dashboard-address", ":0"], stdout=logs, stderr=logs))
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=60)
            remote = sweep.run(SPEC, client, out=tmp_path / "remote", progress=False)
        local = sweep.run(SPEC, workers=1, progress=False)  # a LocalCluster of one process
        assert comparable(remote) == comparable(local)
        # and through the command line, with --scheduler
        spec_file = tmp_path / "s.toml"
        spec_file.write_text('name = "cli"\nseeds = 2\n[base.pack]\nn = 80\ngradation = "S"\n'
                             'r_max = 0.04\n[base.measure]\n[axes]\n"pack.theta" = [0.0, 0.4]\n')
        assert cli.main(["sweep", str(spec_file), "--scheduler", address, "--out", str(tmp_path / "c")]) == 0
        assert len((tmp_path / "c" / "results.csv").read_text().splitlines()) == 1 + 4
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            p.wait(timeout=30)
        logs.close()


@pytest.mark.parametrize("data,match", [
    (dict(SPEC, axes={"pack.colour": [1]}), "axis 'pack.colour' is not a scene parameter"),
    (dict(SPEC, axes={"pack.theta": []}), "axis 'pack.theta' is empty"),
    (dict(SPEC, axes={"pack.width": {"start": 1}}), "a range needs start, stop and num"),
    (dict(SPEC, seeds=0), "key 'seeds' must be a positive integer"),
    (dict(SPEC, speed=3), "unknown key 'speed'"),
    (dict(SPEC, axes={"pack.theta": ["steep"]}), "key 'pack.theta' must be a number"),
    ({"name": "x", "axes": {}}, "exactly one of 'scene'"),
    # more tasks than a sweep runs, refused before any list of them is built (10^9 seeds ran
    # out of memory)
    (dict(SPEC, seeds=10**9), "'seeds' = 1000000000 asks for more than the 1000000 tasks"),
    (dict(SPEC, axes={"pack.theta": {"start": 0, "stop": 1, "num": 10**8}}), "num = 100000000"),
    (dict(SPEC, seeds=1000, axes={"pack.theta": [0.1, 0.2], "pack.cohesion":
                                  {"start": 0, "stop": 1, "num": 1000}}),
     "2 x 1000 x 1000 seeds = 2000000 tasks, more than the 1000000"),
])
def test_bad_sweep_specs(data, match):
    with pytest.raises(ValueError, match=match):
        sweep.from_dict(data)


def test_bad_sweep_file_on_the_command_line(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('scene = "missing.toml"\n[axes]\n"pack.theta" = [0.0]\n')
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "missing.toml" in err and "does not exist" in err
    assert not (tmp_path / "o").exists()


def test_ctrl_c_keeps_the_finished_rows(tmp_path):
    import signal

    spec = tmp_path / "big.toml"
    spec.write_text(BIG_SWEEP)
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-m", "granpack.cli", "sweep", str(spec), "--out", str(out),
                              "--workers", "1"],
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                             stderr=subprocess.PIPE, text=True)
    rows = out / "rows.jsonl"
    wait_for_rows(rows, 10)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130 and "interrupted" in err
    kept = len(rows.read_text().splitlines())
    assert 10 <= kept < 800
    assert len((out / "results.csv").read_text().splitlines()) == kept + 1


def test_changed_base_scene_is_refused_not_resumed(local_client, tmp_path):
    """Resume keys on the whole task: rows of a base scene with n = 50 are never reported for a
    sweep whose base has n = 200."""
    spec = dict(SPEC, base={"pack": {"n": 50, "gradation": "S", "r_max": 0.03}, "measure": {}},
                axes={"pack.theta": [0.0, 0.4]}, seeds=2)
    first = sweep.run(spec, local_client, out=tmp_path, progress=False)
    assert first["n"].eq(50).all()
    bigger = dict(spec, base={"pack": {"n": 200, "gradation": "S", "r_max": 0.03}, "measure": {}})
    with pytest.raises(ValueError, match=r"different base scene \(base.pack.n: 50 -> 200\): refusing to resume"):
        sweep.run(bigger, local_client, out=tmp_path, progress=False)
    fresh = sweep.run(bigger, local_client, out=tmp_path / "new", progress=False)
    assert fresh["n"].eq(200).all()
    # same base, one more seed: the old rows are reused, the new seed computed
    more = sweep.run(dict(spec, seeds=3), local_client, out=tmp_path, progress=False)
    assert len(more) == 6 and more["n"].eq(50).all()
    by_task = more.set_index("task")
    for row in first.to_dict("records"):
        assert by_task.loc[row["task"], "run_time_s"] == row["run_time_s"]
    # and the tables hold this sweep's tasks only
    import pandas as pd

    assert len(pd.read_csv(tmp_path / "results.csv")) == 6
    # task keys differ whenever the scene does, even with equal axis values and seed
    s50, s200 = sweep.from_dict(spec), sweep.from_dict(bigger)
    assert sweep.task_id(s50.base, s50.tasks[0]) != sweep.task_id(s200.base, s200.tasks[0])


def test_rows_of_an_unknown_sweep_are_refused(local_client, tmp_path):
    (tmp_path / "rows.jsonl").write_text(json.dumps({"task": "0123456789abcdef", "error": ""}) + "\n")
    with pytest.raises(ValueError, match="rows.jsonl holds 1 rows that no task of this sweep has"):
        sweep.run(SPEC, local_client, out=tmp_path, progress=False)


def test_a_rows_file_that_holds_no_rows_is_refused(local_client, tmp_path):
    (tmp_path / "rows.jsonl").write_text("[1, 2]\n")
    with pytest.raises(ValueError, match=r"rows.jsonl, line 1: not a row of a sweep \(a JSON list\)"):
        sweep.run(SPEC, local_client, out=tmp_path, progress=False)


def test_frame_axes_reach_the_frame_stage(local_client):
    """The sweep runs the runner's frame stage: every frame key, ordering included, is used."""
    from granpack import frame, runner, scene

    spec = {"name": "ord", "seeds": [1],
            "base": {"pack": {"n": 300, "gradation": "G", "theta": 0.4},
                     "frame": {"G": 1e6, "nu": 0.3, "P": 0.01}},
            "axes": {"frame.ordering": ["natural", "nd", "amd"]}}
    df = sweep.run(spec, local_client, progress=False)
    assert (df["error"] == "").all()
    nnz = df.set_index("frame.ordering")["frame_factor_nonzeros"]
    assert len(set(nnz)) == 3  # three orderings, three different factors
    for ordering in ("natural", "nd", "amd"):
        sc = scene.from_dict(sweep._apply(spec["base"], {"frame.ordering": ordering, "pack.seed": 1}))
        p = granpack.pack(**sc.pack)
        assert nnz[ordering] == frame.analyze(p, G=1e6, nu=0.3, P=0.01, ordering=ordering).factor_nonzeros
        assert nnz[ordering] == runner.frame_stage(p, sc.frame).factor_nonzeros
    with pytest.raises(ValueError, match="key 'frame.ordering' must be one of"):
        sweep.from_dict(dict(spec, axes={"frame.ordering": ["natural", "sideways"]}))


@pytest.mark.parametrize("kwargs,match", [
    (dict(chunk=0), "chunk must be a positive integer or None, got 0"),
    (dict(chunk=-2), "chunk must be a positive integer"),
    (dict(chunk=1.5), "chunk must be a positive integer"),
    (dict(chunk=True), "chunk must be a positive integer"),
    (dict(workers=0), "workers must be a positive integer or None, got 0"),
])
def test_bad_run_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        sweep.run(SPEC, progress=False, **kwargs)


@pytest.mark.parametrize("data,match", [
    (dict(SPEC, base=5), "key 'base' must be a table"),
    (dict(SPEC, base=[1, 2]), "key 'base' must be a table"),
    (dict(SPEC, axes=[1, 2]), "key 'axes' must be a table"),
    (dict(SPEC, axes="pack.theta"), "key 'axes' must be a table"),
    (dict(SPEC, seeds=[-1, 2]), "list of non-negative integers"),
    (dict(SPEC, seeds=[1, 1]), "repeats a seed"),
    (dict(SPEC, name=3), "key 'name' must be a string"),
    ({"name": "x", "scene": 5}, "key 'scene' must be a file name"),
])
def test_bad_sweep_tables(data, match):
    with pytest.raises(ValueError, match=match):
        sweep.from_dict(data)


def test_sweep_file_that_is_not_utf8(tmp_path, capsys):
    f = tmp_path / "latin1.toml"
    f.write_bytes('name = "caf\xe9"\n[base.pack]\nn = 10\n'.encode("latin-1"))
    assert cli.main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "latin1.toml" in err and "not a UTF-8 text file" in err


def test_two_sweeps_into_one_folder_are_refused(tmp_path):
    from granpack._files import folder_lock

    with folder_lock(tmp_path / "o"):  # as if another sweep were running there
        with pytest.raises(ValueError, match="sweep out folder .* is in use by another granpack run"):
            sweep.run(SPEC, out=tmp_path / "o", progress=False)
