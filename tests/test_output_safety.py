"""A run deletes only files that the project wrote, and every check (scene-level ones included)
runs before anything in the output folder is written or deleted."""
import json
import os
import subprocess

import pytest

from conftest import PY, ROOT, run_scene

SMALL = ["Lx=4", "Lz=4", "t_end=0.05"]


def tree(d):
    """{relative path: (bytes, mtime_ns)} of every file under d."""
    out = {}
    for root, _, files in os.walk(d):
        for f in files:
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                out[os.path.relpath(p, d)] = (fh.read(), os.stat(p).st_mtime_ns)
    return out


def test_foreign_folder_is_refused_untouched(tmp_path):
    """The issue's case: a folder with a user's file is never wiped, and the refusal comes first."""
    d = tmp_path / "mine"
    d.mkdir()
    (d / "precious.txt").write_text("thesis draft\n")
    before = tree(d)
    for scene, words, name in [("block", SMALL, "out"),
                               ("spreading", ["melt_mode=break"], "relax_flip"),   # a scene-level check
                               ("spreading", ["t_end=1"], "out")]:
        r = run_scene(scene, d, *words)
        assert r.rc == 2, r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and f"'{name}'" in lines[0], r.stderr
        assert tree(d) == before


def test_out_dot_in_a_users_folder(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    p = subprocess.run([PY, os.path.join(ROOT, "yade_scripts", "block.py"), "out=.", *SMALL], cwd=tmp_path,
                       capture_output=True, text=True, env=dict(os.environ, CI="1"), timeout=120)
    assert p.returncode == 2 and "'out'" in p.stderr
    assert sorted(os.listdir(tmp_path)) == ["notes.txt"]


def test_rerun_replaces_only_project_files(tmp_path):
    d = tmp_path / "run"
    first = run_scene("block", d, *SMALL, "snapshots=[0.01,0.02,0.03]")
    assert first.rc == 0, first.stderr
    assert (d / "snapshots" / "0003_particles.csv").exists()
    (d / "notes.txt").write_text("mine")
    (d / "snapshots" / "my_plot.png").write_bytes(b"png")
    again = run_scene("block", d, *SMALL)
    assert again.rc == 0, again.stderr
    assert (d / "notes.txt").read_text() == "mine"
    assert (d / "snapshots" / "my_plot.png").read_bytes() == b"png"
    assert not (d / "snapshots" / "0003_particles.csv").exists()       # the first run's, removed
    assert again.manifest["parameters"]["snapshots"]["value"] == []


@pytest.mark.parametrize("scene,words,name", [
    ("slope", ["Lx=40", "Lz=10", "a=2", "anchor_top=10", "anchors=[30,20]"], "anchors"),
    ("slope", ["Lx=40", "Lz=10", "a=2", "anchor_top=10", "floor=none"], "floor"),
    ("spreading", ["dim=3", "Lx=6", "Ly=6", "Lz=6", "relax_volume=area", "relax_flip=0"], "relax_volume"),
    ("spreading", ["dim=3", "Lx=6", "Ly=6", "Lz=6"], "relax_flip"),      # the default flips are 2D only
    ("block", ["floor=soft", "floor_kn=1e12"], "floor_kn"),
    ("block", ["Lx=1e4", "Lz=1e4"], "Lx"),                 # 1.2e8 particles: the memory estimate
    ("block", [*SMALL, "restart=1", "E=2e9"], "E"),              # against the checkpoint of the run there
])
def test_scene_checks_run_before_anything_is_written(tmp_path, scene, words, name):
    d = tmp_path / "run"
    ok = run_scene("block", d, *SMALL)
    assert ok.rc == 0, ok.stderr
    before = tree(d)
    r = run_scene(scene, d, *words)
    assert r.rc == 2, r.stderr
    assert f"'{name}'" in r.stderr.strip().splitlines()[-1]
    assert tree(d) == before


def test_a_second_process_on_a_running_folder_is_refused(tmp_path):
    """Two runs writing one folder at once interleave their files (a batch line started twice wrote
    each snapshot row of a Fig. 4 variant twice).  While a run holds its folder, a second one stops
    with one line naming 'out' and touches nothing there; once the first is gone, a run may start."""
    import time
    d = tmp_path / "run"
    first = subprocess.Popen([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={d}", "Lx=4", "Lz=4",
                              "t_end=1000"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             env=dict(os.environ, CI="1"))
    try:
        deadline = time.time() + 120
        while not (d / "timeseries.csv").exists():          # the first is past its checks and writing
            assert first.poll() is None and time.time() < deadline, "the first run did not start"
            time.sleep(0.2)
        second = run_scene("block", d, "Lx=4", "Lz=4", "t_end=0.05")
        assert first.poll() is None, "the first run ended before the second was tried"
        assert second.rc == 2, second.stderr
        lines = second.stderr.strip().splitlines()
        assert len(lines) == 1 and "'out'" in lines[0] and "another running process" in lines[0], second.stderr
        m = json.loads((d / "manifest.json").read_text())          # still the first's (written atomically)
        assert m["status"] == "running" and m["parameters"]["t_end"]["value"] == 1000.0, m["status"]
    finally:
        first.kill()
        first.wait(timeout=60)
    again = run_scene("block", d, "Lx=4", "Lz=4", "t_end=0.05")      # the lock went with the killed process
    assert again.rc == 0, again.stderr
