"""The bench: YADE's own engine timers account for no more than the wall time of a run, every
engine of the scene is accounted for, and bad options are refused."""
import csv
import subprocess

from conftest import PY, ROOT


def test_engine_shares_are_within_the_wall_time(tmp_path):
    p = subprocess.run([PY, "-m", "yade_scripts.studies.bench", "quick=1", "repeat=1", "only=glen_creep",
                        f"out={tmp_path}", f"report={tmp_path / 'bench.md'}"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    rows = list(csv.reader(open(tmp_path / "bench.csv")))[1:]
    assert [r[0] for r in rows] == ["glen_creep 2D (creep)", "glen_creep 2D (read pass)"]   # (quoted labels)
    ratio = float(rows[0][7])
    assert float(rows[0][8]) > 0                       # creep cost per bond and pass [us]
    shares = dict(kv.split("=") for kv in rows[0][9].split(";"))
    shares = {k: float(v) for k, v in shares.items()}
    # the scene's engines, each timed by YADE, and the runner's remainder
    assert {"ForceResetter", "InsertionSortCollider", "InteractionLoop", "NewtonIntegrator", "creep"} <= set(shares)
    assert all(v >= 0 for v in shares.values())
    assert abs(sum(shares.values()) - 1.0) < 1e-3                  # (each written to 4 decimals)
    assert ratio > 0
    page = (tmp_path / "bench.md").read_text().splitlines()
    assert page[0].startswith("# ") and sum(1 for x in page if x.startswith("| glen_creep 2D")) == 2


def test_bench_refuses_unknown_scene(tmp_path):
    p = subprocess.run([PY, "-m", "yade_scripts.studies.bench", "only=glacier", f"out={tmp_path}"], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "'only'" in p.stderr
