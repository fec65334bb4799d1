"""Crash-safe restart: a run killed (SIGKILL) at any moment, during a checkpoint write included,
resumes with restart=1 and ends with the same timeseries and snapshots, byte for byte, as a run
that was never interrupted."""
import os
import signal
import subprocess
import time

import pytest

from conftest import PY, ROOT, run_scene

# creep (random state), water (permanent forces) and several checkpoints: what a restart must carry
WORDS = ["Lx=10", "Lz=10", "t_end=1.2", "creep=1", "water=1", "water_level=8", "checkpoint_every=0.2", "seed=4",
         "record_every=0.01", "snapshots=[0.3,0.7]"]
OUTPUTS = ["timeseries.csv", "snapshots/snapshots.csv"] + [f"snapshots/{k:04d}_{w}.csv" for k in range(3)
                                                          for w in ("particles", "bonds")]


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    r = run_scene("block", tmp_path_factory.mktemp("ref") / "full", *WORDS)
    assert r.rc == 0, r.stderr
    return r


def resume_and_compare(out, reference):
    r = run_scene("block", out, *WORDS, "restart=1")
    assert r.rc == 0, r.stderr
    assert r.manifest["status"] == "complete"
    for f in OUTPUTS:
        assert r.read(f) == reference.read(f), f
    left = sorted(n for n in os.listdir(out) if n.startswith(("checkpoint", "tmp_")))
    assert left == ["checkpoint.json", [n for n in os.listdir(reference.out) if n.endswith(".yade.gz")][0]], left
    return r


@pytest.mark.parametrize("stage", ["scene_written:2", "scene_renamed:2", "state_written:3", "committed:1"])
def test_kill_during_checkpoint_write(tmp_path, reference, stage):
    """Killed at each stage of a checkpoint: new scene file written but not renamed, renamed but
    the state not committed, state written but not renamed, committed but the old pair not yet
    removed."""
    out = tmp_path / "run"
    r = run_scene("block", out, *WORDS, env={"GLACIER_KILL_AT": stage})
    assert r.rc == -signal.SIGKILL, r.stderr
    assert (out / "manifest.json").exists()
    resume_and_compare(out, reference)


def _start(out, *extra):
    env = dict(os.environ, CI="1", OMP_NUM_THREADS="1")
    return subprocess.Popen([PY, os.path.join(ROOT, "yade_scripts", "block.py"), f"out={out}", *WORDS, *extra],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)


def _kill_when(proc, ready, delay, timeout=120):
    t0 = time.time()
    while not ready():
        assert proc.poll() is None, "the run ended before it could be killed"
        assert time.time() - t0 < timeout
        time.sleep(0.005)
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(signal.SIGKILL)
    proc.wait()


def _committed(out):
    try:
        return (out / "checkpoint.json").stat().st_mtime_ns
    except FileNotFoundError:
        return None


@pytest.mark.parametrize("delay", [0.0, 0.13, 0.37])
def test_kill_at_arbitrary_moments(tmp_path, reference, delay):
    """SIGKILL from outside at wall-clock moments after the first checkpoint, again during the
    resumed run (after it committed a checkpoint of its own), then a final resume."""
    out = tmp_path / "run"
    proc = _start(out)
    _kill_when(proc, lambda: _committed(out) is not None, delay)
    first = _committed(out)
    proc = _start(out, "restart=1")
    _kill_when(proc, lambda: _committed(out) != first, delay)
    if proc.returncode == 0:      # a fast machine finished before the kill: nothing left to resume
        for f in OUTPUTS:
            assert (out / f).read_bytes() == reference.read(f), f
        return
    resume_and_compare(out, reference)


def test_kill_before_the_first_checkpoint(tmp_path, reference):
    """Killed before any checkpoint: restart=1 starts again from t = 0 (and says so)."""
    out = tmp_path / "run"
    proc = _start(out)
    _kill_when(proc, lambda: (out / "timeseries.csv").exists(), 0.0)
    assert not (out / "checkpoint.json").exists()
    r = run_scene("block", out, *WORDS, "restart=1")
    assert r.rc == 0 and "starting from t=0" in r.stderr, r.stderr
    for f in OUTPUTS:
        assert r.read(f) == reference.read(f), f


def test_restart_needs_no_manifest_info(tmp_path, reference):
    """The checkpoint is self-sufficient: a resume works with the manifest of the killed run still
    'running' (it lacks the derived info that the old restart read from a completed manifest)."""
    out = tmp_path / "run"
    r = run_scene("block", out, *WORDS, env={"GLACIER_KILL_AT": "committed:2"})
    assert r.rc == -signal.SIGKILL
    assert r.manifest["status"] == "running"
    resume_and_compare(out, reference)


@pytest.mark.slow      # 14-45 s: make test-slow (the fast suite runs the adaptive period in test_creep)
def test_adaptive_melt_period_resumes_bit_identically(tmp_path):
    """With the adaptive creep period (melt_lambda_dt > 0) the period in force, kept by the saved
    PyRunner and the engine's checkpoint state, comes back with a restart: same bytes."""
    words = [w for w in WORDS if not w.startswith("water")] + ["melt_lambda_dt=0.05", "melt_period=200",
                                                                "A=5e-18"]
    ref = run_scene("block", tmp_path / "full", *words)
    assert ref.rc == 0, ref.stderr
    periods = ref.read("timeseries.csv").decode().splitlines()
    col = periods[0].split(",").index("melt_period")
    assert len({ln.split(",")[col] for ln in periods[1:]}) > 2      # the period did change during the run
    out = tmp_path / "run"
    r = run_scene("block", out, *words, env={"GLACIER_KILL_AT": "committed:3"})
    assert r.rc == -signal.SIGKILL, r.stderr
    r = run_scene("block", out, *words, "restart=1")
    assert r.rc == 0, r.stderr
    for f in OUTPUTS:
        assert r.read(f) == ref.read(f), f


def test_extending_a_finished_run_adds_only_the_new_snapshots(tmp_path):
    """A finished run extended to a larger t_end (restart=1) keeps its snapshots once each: the old
    t_end, itself a requested snapshot time, is not written again."""
    import pandas as pd
    words = ["Lx=4", "Lz=4", "local_damping=0.2", "snapshots=[0.1,0.2]", "record_every=0.02"]
    first = run_scene("block", tmp_path / "r", *words, "t_end=0.2")
    assert first.rc == 0, first.stderr[-2000:]
    again = run_scene("block", tmp_path / "r", *words, "t_end=0.3", "restart=1")
    assert again.rc == 0, again.stderr[-2000:]
    t = pd.read_csv(tmp_path / "r" / "snapshots" / "snapshots.csv")["t"].round(6).tolist()
    assert t == sorted(set(t)) and len(t) == 3, t        # 0.1, 0.2 (the first t_end), 0.3


def test_resumed_run_keeps_the_wall_time_of_every_segment(tmp_path):
    """A run extended with restart=1 reports the wall time of both segments, not only the last,
    and counts its segments."""
    words = ["Lx=4", "Lz=4", "local_damping=0.2", "record_every=0.05"]
    first = run_scene("block", tmp_path / "r", *words, "t_end=0.3")
    assert first.rc == 0, first.stderr[-2000:]
    w1, seg1 = first.manifest["wall_s"], first.manifest["segments"]
    again = run_scene("block", tmp_path / "r", *words, "t_end=0.6", "restart=1")
    assert again.rc == 0, again.stderr[-2000:]
    m = again.manifest
    assert m["segments"] == 2 and seg1 == 1
    # the second segment stepped as long again (the same steps): the sum exceeds the first alone
    assert m["wall_s"] > w1, (w1, m["wall_s"])
