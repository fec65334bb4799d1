"""The results page reports the last make figures' wall time from runs/make_figures.json, and counts
only the runs whose manifests were written while it ran."""
import json
import os
import subprocess
import time

from conftest import PY, ROOT


def manifest(root, rel, mtime):
    d = os.path.join(root, rel)
    os.makedirs(d)
    p = os.path.join(d, "manifest.json")
    with open(p, "w") as f:
        json.dump({"scene": "glen_creep", "status": "complete", "parameters": {}, "wall_s": 10.0,
                   "git_revision": "abc1234"}, f)
    os.utime(p, (mtime, mtime))


def page(tmp_path, timing):
    runs = tmp_path / "runs"
    now = time.time()
    manifest(str(runs), "glen/a", now - 100)      # made during the make figures below
    manifest(str(runs), "glen/b", now - 5000)     # made before it
    (runs / "glen" / "fit.json").write_text(json.dumps({"2d": {"n": 3.0, "n_err": 0.02, "A_rel_error": 0.01,
                                                               "points": 5, "c_measured": 4.0}}))
    if timing is not None:
        (runs / "make_figures.json").write_text(json.dumps(timing(now)))
    readme = tmp_path / "README.md"
    readme.write_text("x\n<!-- status:begin -->\n<!-- status:end -->\n")
    p = subprocess.run([PY, "analysis/results_page.py", f"runs={runs}", "report=-", f"out={tmp_path / 'r.md'}",
                        f"readme={readme}", "params=-"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    return p, readme.read_text()


def test_status_block_states_the_last_make_figures(tmp_path):
    p, text = page(tmp_path, lambda now: {"start": now - 1000, "end": now - 1000 + 1032, "jobs": 2, "cores": 2})
    assert p.returncode == 0, p.stderr
    assert "took 17.2 min wall on 2 cores, 2 runs at a time" in text, text
    assert "made 1 of these 2 runs" in text, text
    # only the run it made counts: its own 10 s over 1032 s on 2 cores
    assert "The own wall times of the 1 runs it made sum to 0.2 core-min (glen 0.2), the cores busy 0 % of the time" in text, text


def test_no_timing_file_no_sentence(tmp_path):
    p, text = page(tmp_path, None)
    assert p.returncode == 0, p.stderr
    assert "make figures` took" not in text


def test_a_torn_timing_file_is_refused(tmp_path):
    p, _ = page(tmp_path, lambda now: {"start": now})
    assert p.returncode == 2 and "make_figures.json" in p.stderr, p.stderr
