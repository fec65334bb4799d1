"""CPU slots (engines/run/slots.py, make figures): never more runs at once than slots, a killed run
frees its slot, a run that asks for every slot runs alone, and a bad GLACIER_SLOTS stops a scene
before it writes anything."""
import json
import os
import signal
import subprocess
import time

from conftest import PY, ROOT, run_scene

# a holder: takes a slot, writes its start and end times, holds the slot for HOLD seconds
HOLDER = """
import json, sys, time
sys.path.insert(0, {root!r})
from engines.run import slots
waited = slots.hold({root!r})
t0 = time.time()
time.sleep(float(sys.argv[2]))
print(json.dumps({{"start": t0, "end": time.time(), "waited": waited}}), file=open(sys.argv[1], "w"))
"""
HOLD = 0.8


def start(tmp_path, k, n, hold=HOLD, every=False):
    env = dict(os.environ, GLACIER_SLOTS=str(n), GLACIER_SLOTS_DIR=str(tmp_path / "slots"))
    env.pop("GLACIER_SLOTS_ALL", None)
    if every:
        env["GLACIER_SLOTS_ALL"] = "1"
    return subprocess.Popen([PY, "-c", HOLDER.format(root=ROOT), str(tmp_path / f"h{k}.json"), str(hold)], env=env)


def intervals(tmp_path, ks):
    return [json.load(open(tmp_path / f"h{k}.json")) for k in ks]


def most_at_once(iv):
    """The largest number of the intervals that overlap at any instant."""
    ev = sorted([(x["start"], 1) for x in iv] + [(x["end"], -1) for x in iv], key=lambda e: (e[0], e[1]))
    now = best = 0
    for _, d in ev:
        now += d
        best = max(best, now)
    return best


def test_never_more_runs_than_slots(tmp_path):
    procs = [start(tmp_path, k, 2) for k in range(5)]
    assert all(p.wait(timeout=60) == 0 for p in procs)
    iv = intervals(tmp_path, range(5))
    assert most_at_once(iv) == 2
    # five holders of 0.8 s on two slots take at least three rounds, and someone waited a round
    span = max(x["end"] for x in iv) - min(x["start"] for x in iv)
    assert span >= 3 * HOLD - 0.05
    assert max(x["waited"] for x in iv) >= 2 * HOLD - 0.3


def test_a_killed_run_frees_its_slot(tmp_path):
    victim = start(tmp_path, 0, 1, hold=60)
    time.sleep(1.0)                              # it holds the only slot
    waiter = start(tmp_path, 1, 1, hold=0.1)
    time.sleep(0.8)
    assert waiter.poll() is None                 # still waiting for it
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    t_kill = time.time()
    assert waiter.wait(timeout=30) == 0
    (x,) = intervals(tmp_path, [1])
    assert x["start"] - t_kill < 1.0             # got the slot within a few polls of the kill


def test_a_run_that_takes_every_slot_runs_alone(tmp_path):
    first = start(tmp_path, 0, 2, hold=1.0)
    time.sleep(0.3)
    alone = start(tmp_path, 1, 2, hold=1.0, every=True)
    time.sleep(0.3)
    others = [start(tmp_path, k, 2, hold=0.5) for k in (2, 3)]
    assert all(p.wait(timeout=60) == 0 for p in [first, alone, *others])
    iv = intervals(tmp_path, range(4))
    a = iv[1]
    for k in (0, 2, 3):
        assert iv[k]["end"] <= a["start"] + 0.05 or iv[k]["start"] >= a["end"] - 0.05, (k, iv[k], a)


def test_bad_slot_count_stops_the_scene_before_it_writes(tmp_path):
    out = tmp_path / "run"
    r = run_scene("block", out, "Lx=4", "Lz=4", "t_end=0.01", env={"GLACIER_SLOTS": "two"})
    assert r.rc == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "GLACIER_SLOTS" in lines[0], r.stderr
    assert not out.exists()


def test_a_scene_run_waits_for_its_slot_and_times_from_it(tmp_path):
    """A real scene run under GLACIER_SLOTS=1 while another process holds the slot: it starts after
    the holder ends, and its manifest's wall time leaves the wait out."""
    holder = start(tmp_path, 0, 1, hold=4.0)
    time.sleep(0.5)
    out = tmp_path / "run"
    t0 = time.time()
    r = run_scene("block", out, "Lx=4", "Lz=4", "t_end=0.01",
                  env={"GLACIER_SLOTS": "1", "GLACIER_SLOTS_DIR": str(tmp_path / "slots")})
    elapsed = time.time() - t0
    assert holder.wait(timeout=30) == 0 and r.rc == 0, r.stderr
    (h,) = intervals(tmp_path, [0])
    man = json.load(open(out / "manifest.json"))
    assert man["status"] == "complete"
    assert elapsed >= h["end"] - t0 - 0.05       # it could not finish before the holder let go
    assert man["wall_s"] < elapsed - 2.0         # the ~3.5 s wait is not in the run's wall time


def test_a_batch_line_reports_its_wait_apart(tmp_path):
    """A batch line that waited ~7 s for its slot reports its whole time and, apart, its run's own
    time from the slot (its manifest's)."""
    holder = start(tmp_path, 0, 1, hold=8.0)
    time.sleep(0.5)
    table = tmp_path / "t.table"
    table.write_text(f"description  Lx  Lz  t_end  out\nwait  4  4  0.01  {tmp_path / 'run'}\n")
    env = dict(os.environ, GLACIER_SLOTS="1", GLACIER_SLOTS_DIR=str(tmp_path / "slots"))
    env.pop("GLACIER_SLOTS_ALL", None)
    p = subprocess.run([PY, "-m", "engines.run.batch", str(table), "yade_scripts/block.py", "jobs=1"], cwd=ROOT,
                       env=env, capture_output=True, text=True, timeout=120)
    assert holder.wait(timeout=30) == 0 and p.returncode == 0, p.stderr
    line = next(ln for ln in p.stderr.splitlines() if ln.startswith("[batch] wait"))
    whole = float(line.split(" in ")[1].split(" s")[0])
    own = float(line.split("(")[2].split(" s from its CPU slot")[0])
    man = json.load(open(tmp_path / "run" / "manifest.json"))
    assert own == round(man["wall_s"]) and whole - own >= 6.0, line
