"""Run a scene in a subprocess as a user would, and read what it wrote.

    from engines.run.launch import run_scene
    r = run_scene("block", "runs/x", ["Lx=6", "t_end=0.1"])
    r.rc, r.stderr, r.out, r.wall_s, r.summary, r.manifest, r.json("manifest.json", None)

The command is ``/usr/bin/python3 yade_scripts/<scene>.py out=<out> <words>``
(Debian's python3, the interpreter YADE is installed for), run in the checkout's
root with ``CI=1`` (no windows, no progress bars), ``MPLBACKEND=Agg`` and
``OMP_NUM_THREADS`` = the run's thread count (one unless asked otherwise, the
bit-reproducible setting).  This is the one place studies and tests start scenes.
"""
import json
import os
import subprocess
import time

PY = "/usr/bin/python3"
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
_MISSING = object()


class Result:
    """A finished (or timed-out) scene run: exit status, stderr, output folder, wall time."""

    def __init__(self, rc, stdout, stderr, out, wall_s, timed_out=False):
        self.rc = rc
        self.stdout = stdout
        self.stderr = stderr
        self.out = str(out)
        self.wall_s = wall_s
        self.timed_out = timed_out

    def path(self, name):
        return os.path.join(self.out, name)

    def json(self, name, default=_MISSING):
        """The JSON file ``name`` of the output folder; ``default`` if given and the file is absent."""
        if default is not _MISSING and not os.path.exists(self.path(name)):
            return default
        with open(self.path(name)) as f:
            return json.load(f)

    @property
    def summary(self):
        return self.json("summary.json")

    @property
    def manifest(self):
        return self.json("manifest.json")

    def read(self, name):
        with open(self.path(name), "rb") as f:
            return f.read()

    def last_line(self, prefixes=None):
        """The last non-empty stderr line (starting with one of ``prefixes`` if given), or ''."""
        lines = [ln for ln in self.stderr.splitlines() if ln.strip()]
        if prefixes:
            lines = [ln for ln in lines if ln.startswith(tuple(prefixes))]
        return lines[-1] if lines else ""


def scene_path(scene):
    """yade_scripts/<scene>.py for a scene name; a path ending in .py is taken as it is (relative to ROOT)."""
    if scene.endswith(".py"):
        return scene if os.path.isabs(scene) else os.path.join(ROOT, scene)
    return os.path.join(ROOT, "yade_scripts", scene + ".py")


def load_scene(scene):
    """A scene's module (its TABLE, check, build, engines, summarize), loaded from its file without
    running it: a scene runs only under ``__main__``, and importing one imports no YADE."""
    import importlib.util
    path = scene_path(scene)
    spec = importlib.util.spec_from_file_location(f"scene_{os.path.splitext(os.path.basename(path))[0]}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def threads_of(words):
    """The ``threads=`` word's value, 1 if there is none."""
    for w in words:
        k, _, v = w.partition("=")
        if k == "threads":
            return int(v)
    return 1


def run_scene(scene, out, words=(), threads=None, timeout=None, env=None):
    """Run ``scene`` with ``out=<out>`` and ``words``; wait for it; return a :class:`Result`.

    threads: OMP_NUM_THREADS (default: the ``threads=`` word, else 1); timeout [s]: a run
    still going then is killed and comes back with rc 124 and ``timed_out``; env: extra
    environment variables (e.g. regress's kernel settings), applied last."""
    words = [str(w) for w in words]
    e = dict(os.environ, CI="1", MPLBACKEND="Agg",
             OMP_NUM_THREADS=str(threads_of(words) if threads is None else threads))
    e.update(env or {})
    cmd = [PY, scene_path(scene), f"out={out}", *words]
    t0 = time.time()
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=e, cwd=ROOT)
    except subprocess.TimeoutExpired as ex:
        def text(b):
            return b.decode(errors="replace") if isinstance(b, bytes) else (b or "")
        return Result(124, text(ex.stdout), text(ex.stderr) + f"\nerror: timed out after {timeout:g} s\n", out,
                      time.time() - t0, timed_out=True)
    return Result(p.returncode, p.stdout, p.stderr, out, time.time() - t0)
