"""Run every line of a yade-batch table through Debian's python3, a few at a time.

    /usr/bin/python3 -m engines.run.batch TABLE SCENE [jobs=2] [lines=4,5] [key=value ...]

Each job gets ``YADE_BATCH=TABLE:LINE`` exactly as under ``yade-batch``, so the
scene reads the same line the same way; ``key=value`` words replace that column
for every line (or add it); ``{column}`` in a value is replaced by that line's
column, e.g. ``out=runs/raw/{description}``.  Unlike ``yade-batch`` this starts no TCP/XML-RPC
service.  Every line's parameters are parsed with the scene's own table before the
first job starts: a bad value on any line stops the batch with one line naming the
line and the parameter (exit 2).  Exits 1 if any job failed, after printing one line per job.
"""
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
import tempfile
import time

from .params import ParamError, parse


def table_lines(path):
    """(line number, {column: raw value}) for every job line of a table."""
    with open(path) as f:
        lines = f.read().splitlines()
    header, jobs = None, []
    for k, ln in enumerate(lines, start=1):
        s = ln.split("#")[0].strip()
        if not s:
            continue
        if header is None:
            header = shlex.split(s)
            continue
        jobs.append((k, dict(zip(header, shlex.split(s)))))
    return header, jobs


def scene_words(header, vals):
    """The key=value words a scene reads from one table line (yade-batch's ! columns and the
    description are not parameters)."""
    return [f"{k}={vals[k]}" for k in header if not k.startswith("!") and k != "description" and k in vals]


def check_lines(script, header, jobs):
    """Parse every job line with the scene's table (and its own check) before any job starts."""
    spec = importlib.util.spec_from_file_location("batch_scene", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    saved = os.environ.pop("YADE_BATCH", None)
    try:
        for ln, vals in jobs:
            try:
                v, _ = parse(mod.TABLE, scene_words(header, vals))
                if getattr(mod, "check", None):
                    mod.check(v)
            except ParamError as e:
                e.line = ln
                raise
    finally:
        if saved is not None:
            os.environ["YADE_BATCH"] = saved


def main(argv):
    if len(argv) < 2:
        raise SystemExit(__doc__)
    table, script = argv[0], argv[1]
    jobs_n, only, over = 2, None, {}
    for w in argv[2:]:
        k, _, v = w.partition("=")
        try:
            if k == "jobs":
                jobs_n = int(v)
                if not 1 <= jobs_n <= 256:
                    raise ValueError
            elif k == "lines":
                only = {int(x) for x in v.split(",")}
            else:
                over[k] = v
        except ValueError:
            print(f"error: parameter '{k}': {v!r} is not valid (jobs: an integer 1-256; lines: n,m,...)",
                  file=sys.stderr)
            return 2
    if not os.path.isfile(table) or not os.path.isfile(script):
        print(f"error: no such file: {table if not os.path.isfile(table) else script}", file=sys.stderr)
        return 2
    header, jobs = table_lines(table)
    if only:
        jobs = [j for j in jobs if j[0] in only]
    tmpdir = None
    if over:
        # write a table with the overrides so the scene still reads one line of a table
        tmpdir = tempfile.mkdtemp(prefix="batch-")
        cols = header + [k for k in over if k not in header]
        path = os.path.join(tmpdir, os.path.basename(table))
        with open(path, "w") as f:
            f.write(" ".join(cols) + "\n")
            newjobs = []
            for i, (ln, vals) in enumerate(jobs):
                vals = {**vals, **{k: v.format(**vals) for k, v in over.items()}}
                f.write(" ".join(shlex.quote(vals[c]) for c in cols) + "\n")
                newjobs.append((i + 2, vals))
        table, jobs = path, newjobs
        header = cols
    try:
        check_lines(script, header, jobs)
    except ParamError as e:
        where = f"line {e.line} of the table" + (" (with the overrides)" if over else "")
        print(f"error: {where}: {e}", file=sys.stderr)
        if tmpdir:
            shutil.rmtree(tmpdir, ignore_errors=True)
        return 2
    env = dict(os.environ, OMP_NUM_THREADS="1", CI=os.environ.get("CI", "1"))
    pending = list(jobs)
    running, failed = [], []
    t0 = time.time()
    while pending or running:
        while pending and len(running) < jobs_n:
            ln, vals = pending.pop(0)
            e = dict(env, YADE_BATCH=f"{table}:{ln}")
            p = subprocess.Popen(["/usr/bin/python3", script], env=e, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, text=True)
            running.append((p, ln, vals, time.time()))
        time.sleep(0.2)
        for item in list(running):
            p, ln, vals, ts = item
            if p.poll() is None:
                continue
            running.remove(item)
            err = p.stderr.read().strip().splitlines()
            name = vals.get("description", vals.get("out", str(ln)))
            msg = err[-1] if (p.returncode and err) else "ok"
            print(f"[batch] {name}: exit {p.returncode} in {time.time() - ts:.0f} s  {msg}", file=sys.stderr)
            if p.returncode:
                failed.append(name)
    print(f"[batch] {len(jobs)} jobs, {len(failed)} failed, {time.time() - t0:.0f} s", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
