"""The table runner: the same lines give the same runs on both back ends (subprocesses here and a
local Dask cluster of 2 workers), a failed line and a dead worker are reported per line and can be
rerun alone, and no finished line's result is lost."""
import os
import subprocess

import pytest

from conftest import PY, ROOT

pytest.importorskip("distributed")


def write_table(tmp_path):
    t = tmp_path / "lines.table"
    t.write_text(
        "# three short blocks; the last one at a time step far above the stable limit\n"
        "description  out                 Lx   Lz   t_end  dt     allow_unstable_dt  !OMP_NUM_THREADS\n"
        f"small        '{tmp_path}/small'  4.0  4.0  0.02   0.0    0                  1\n"
        f"tall         '{tmp_path}/tall'   4.0  6.0  0.02   0.0    0                  1\n"
        f"unstable     '{tmp_path}/unst'   4.0  4.0  0.5    0.01   1                  1\n")
    return str(t)


def batch(*words, env=None):
    e = dict(os.environ, CI="1")
    e.update(env or {})
    return subprocess.run([PY, "-m", "engines.run.batch", *words], cwd=ROOT, capture_output=True, text=True,
                          timeout=600, env=e)


def lines_of(stderr):
    return {ln.split("(line ")[1].split(")")[0]: ln for ln in stderr.splitlines() if "(line " in ln}


def test_both_back_ends_give_the_same_runs_and_report_every_line(tmp_path):
    table = write_table(tmp_path)
    scene = os.path.join(ROOT, "yade_scripts", "block.py")
    runs = {}
    for backend in ("processes", "dask"):
        sub = tmp_path / backend
        p = batch(table, scene, "jobs=2", f"backend={backend}", f"out={sub}/{{description}}")
        assert p.returncode == 1, p.stderr                 # one line failed
        rep = lines_of(p.stderr)
        assert sorted(rep) == ["3", "4", "5"]
        assert "exit 0" in rep["3"] and "exit 0" in rep["4"]
        assert "exit 3" in rep["5"] and "unstable" in rep["5"]
        assert "rerun them alone with lines=5" in p.stderr
        runs[backend] = {d: (sub / d / "timeseries.csv").read_bytes() for d in ("small", "tall")}
    assert runs["processes"] == runs["dask"]            # the same trajectories, byte for byte


def test_a_dead_worker_fails_its_line_only_and_the_line_reruns_alone(tmp_path):
    table = write_table(tmp_path)
    scene = os.path.join(ROOT, "yade_scripts", "block.py")
    out = f"out={tmp_path}/run/{{description}}"
    p = batch(table, scene, "jobs=2", "backend=dask", "lines=3,4", out, env={"GLACIER_BATCH_KILL_WORKER_AT": "4"})
    assert p.returncode == 1, p.stderr
    rep = lines_of(p.stderr)
    assert "exit 0" in rep["3"]
    assert "worker lost" in rep["4"]
    assert "lines=4" in p.stderr
    assert (tmp_path / "run" / "small" / "summary.json").exists()       # the finished line is kept
    again = batch(table, scene, "backend=dask", "jobs=1", "lines=4", out)
    assert again.returncode == 0, again.stderr
    assert "exit 0" in lines_of(again.stderr)["4"]


@pytest.mark.parametrize("words,name", [(["jobs=0"], "jobs"), (["backend=mpi"], "backend"),
                                        (["scheduler=tcp://127.0.0.1:1"], "scheduler"), (["lines=99"], "lines"),
                                        (["Lx=-1"], "Lx"), (["Lxx=3"], "Lxx")])
def test_bad_batch_input_is_refused_before_any_line_runs(tmp_path, words, name):
    table = write_table(tmp_path)
    p = batch(table, os.path.join(ROOT, "yade_scripts", "block.py"), *words)
    assert p.returncode == 2
    assert f"'{name}'" in p.stderr and len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "small").exists()
