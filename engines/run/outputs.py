"""A run's output folder: which files are the project's, the checks before anything is
written, the clean-up of a fresh start, the cut-back of a restart, and atomic writes.

The runner (engines/run/runner.py) decides what to write and when; this module only
touches files.  Nothing outside the names below is ever removed from a folder, and
only from a folder that holds a project manifest.
"""
import fcntl
import json
import os
import re
import subprocess
import sys

import numpy as np

from .params import ParamError

# names of the files a run writes into its folder (nothing else there is ever removed)
CHECKPOINT_SCENE = re.compile(r"(tmp_)?checkpoint_\d{12}\.yade\.gz")
OUTPUT_NAME = re.compile(r"(manifest\.json|summary\.json|timeseries\.csv|checkpoint\.json)(\.tmp)?|"
                         r"checkpoint\.yade\.gz|" + CHECKPOINT_SCENE.pattern)
SNAPSHOT_NAME = re.compile(r"snapshots\.csv(\.tmp)?|\d{4}_(particles|bonds)\.csv|\d{4}-spheres-\d{8}\.vtk")
# parameters a restart may change
RESTART_FREE = ("t_end", "restart", "checkpoint_every", "snapshots", "out")


def read_json(path):
    """The JSON object in ``path``, or None if it is missing, torn or not an object."""
    try:
        with open(path) as f:
            obj = json.load(f)
    except (OSError, ValueError):
        return None
    return obj if isinstance(obj, dict) else None


def is_project_run(out):
    """True if ``out`` holds a manifest written by this project's runner."""
    m = read_json(os.path.join(out, "manifest.json"))
    return m is not None and {"scene", "status", "parameters"} <= set(m)


def read_checkpoint(out):
    """The committed checkpoint state of ``out``, or None if there is none whole."""
    st = read_json(os.path.join(out, "checkpoint.json"))
    if st is None or "scene_file" not in st or not os.path.isfile(os.path.join(out, st["scene_file"])):
        return None
    return st


def truncate_lines(path, n):
    """Keep the first n complete lines of a text file (a torn last line goes)."""
    if not os.path.exists(path):
        return
    with open(path) as f:
        lines = f.readlines()
    lines = [ln for ln in lines[:n] if ln.endswith("\n")]
    with open(path + ".tmp", "w") as f:        # replaced atomically: a kill here loses nothing
        f.writelines(lines)
    os.replace(path + ".tmp", path)


def fsync(path):
    """Flush a file's (or a folder's entries') data to disk, if it exists."""
    if os.path.exists(path):
        fd = os.open(path, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def git_revision(root):
    try:
        rev = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True, text=True,
                             timeout=10).stdout.strip()
        # dirty: the code differs from the commit; the committed outputs make figures rewrites
        # (figures, reports, the README's status block) do not count
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "--untracked-files=no", "--", ".",
                                ":!figures", ":!report", ":!README.md", ":!docs/parameters.md"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
        return (rev or "unknown") + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _fmt(x):
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))



def write_json(path, obj):
    """Replace ``path`` by ``obj`` as JSON atomically (a temporary file, then a rename)."""
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1, default=json_default)
    os.replace(tmp, path)


def fmt(x):
    """A number as the timeseries and snapshots write it (ints exact, floats repr)."""
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    return repr(float(x))


def project_files(out):
    """Paths (relative to out) of the files in ``out`` that this project wrote:
    the names the runner gives its outputs, and only in a folder that holds a
    project manifest.  Anything else in the folder is the user's and is kept."""
    if not is_project_run(out):
        return []
    found = [n for n in os.listdir(out) if OUTPUT_NAME.fullmatch(n) and os.path.isfile(os.path.join(out, n))]
    snaps = os.path.join(out, "snapshots")
    if os.path.isdir(snaps):
        found += [os.path.join("snapshots", n) for n in os.listdir(snaps) if SNAPSHOT_NAME.fullmatch(n)
                  and os.path.isfile(os.path.join(snaps, n))]
    return sorted(found)


def check_output(out, scene, vals):
    """Before anything is written: refuse an ``out`` that is a file, or a non-empty
    folder that holds no run of this project; on ``restart=1`` read the checkpoint
    and refuse parameters that differ from it.  Returns the checkpoint state, or
    None for a fresh start (also on ``restart=1`` when no checkpoint was written
    yet: the run then starts again from t = 0)."""
    if os.path.exists(out) and not os.path.isdir(out):
        raise ParamError("out", f"{out} is a file, not a folder")
    if os.path.isdir(out) and os.listdir(out) and not is_project_run(out):
        raise ParamError("out", f"{out} is not empty and holds no run of this project (no manifest.json "
                                "written by a scene): refusing to write into it; name a new or empty folder")
    if not vals.get("restart"):
        return None
    st = read_checkpoint(out)
    if st is None:
        print(f"warning: restart=1 but {out} holds no complete checkpoint yet: starting from t=0",
              file=sys.stderr)
        return None
    if st.get("scene") != scene:
        raise ParamError("restart", f"the checkpoint in {out} is of scene {st.get('scene')!r}, not {scene!r}")
    for n, v in st["parameters"].items():
        if n in RESTART_FREE or n not in vals:
            continue
        if v != vals[n]:
            raise ParamError(n, f"differs from the checkpointed run ({v!r})")
    if vals["t_end"] <= st["t"]:
        raise ParamError("t_end", f"must exceed the checkpoint time {st['t']:g} s")
    return st


_LOCKS = {}     # real path of a locked output folder -> the open descriptor that holds its lock


def lock_output(out):
    """The last check before a run writes: hold an exclusive lock on the folder ``out`` for the
    rest of this process, so that a second run on the same folder (a batch line started twice,
    a restart while the first process still runs) is refused instead of interleaving its files
    with the first's.  The lock is the kernel's flock on the folder itself: no file is written
    for it, and it goes with the process however the process ends.  Creates ``out`` if missing."""
    key = os.path.realpath(out)
    if key in _LOCKS:
        return
    os.makedirs(out, exist_ok=True)
    fd = os.open(out, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        os.close(fd)
        raise ParamError("out", f"{out} is being written by another running process (a run of this project): "
                                "wait for it to end, or name another folder") from None
    _LOCKS[key] = fd


def clear_outputs(out):
    """Fresh start: remove this project's earlier outputs from ``out`` (only those) except
    the manifest, which the caller replaces, so a kill during the clean-up leaves a
    folder that is still recognised as a run."""
    for rel in project_files(out):
        if rel != "manifest.json":
            os.remove(os.path.join(out, rel))
    os.makedirs(os.path.join(out, "snapshots"), exist_ok=True)


def cut_back(out, st):
    """Restart: cut the timeseries and the snapshot index back to the checkpoint (a run
    killed later wrote rows and snapshots the resumed run writes again; a kill during a
    write leaves at most a torn last line, which goes too), and remove the scene files of
    checkpoints that were never committed."""
    truncate_lines(os.path.join(out, "timeseries.csv"), st["rows"] + 1)
    truncate_lines(os.path.join(out, "snapshots", "snapshots.csv"), st["snap_index"] + 1)
    for name in os.listdir(out):
        if CHECKPOINT_SCENE.fullmatch(name) and name != st["scene_file"]:
            os.remove(os.path.join(out, name))


def json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "__iter__"):
        return list(o)
    return str(o)
