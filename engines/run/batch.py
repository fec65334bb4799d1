"""Run every line of a yade-batch table through Debian's python3, a few at a time, on this
machine or on a Dask cluster.

    /usr/bin/python3 -m engines.run.batch TABLE SCENE [jobs=2] [lines=4,5] [backend=processes|dask]
                                          [scheduler=tcp://HOST:PORT] [key=value ...]

Each line runs as ``/usr/bin/python3 SCENE k=v ...`` with the line's columns as words, so the
scene parses them exactly as it parses a yade-batch line (yade-batch's ``!`` columns and the
``description`` are not parameters); ``key=value`` words replace that column for every line (or
add it); ``{column}`` in a value is replaced by that line's column, e.g.
``out=runs/raw/{description}``.  Unlike ``yade-batch`` this starts no TCP/XML-RPC service.

Every line's parameters are parsed with the scene's own table before the first job starts: a bad
value on any line stops the batch with one line naming the line and the parameter (exit 2).

Back ends:

* ``processes`` (default): ``jobs`` subprocesses at a time on this machine;
* ``dask``: each line is a task of a Dask ``distributed`` cluster: a local cluster of ``jobs``
  single-threaded worker processes bound to 127.0.0.1, or the existing cluster at
  ``scheduler=tcp://HOST:PORT`` (docs/running.md says how to start one).  Workers need the
  checkout at the same path as here, and the out folders on a file system they share.

Every line is reported when it ends (exit status, wall time, the run's last error line); a line
whose worker died is reported as such, not retried.  At the end the failed lines are listed with
the ``lines=`` word that reruns them alone.  Exits 1 if any line failed.
"""
import os
import shlex
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from .launch import PY, ROOT, load_scene
from .outputs import read_json
from .params import Param, ParamError, fail, parse

KILL_ENV = "GLACIER_BATCH_KILL_WORKER_AT"   # fault injection for the tests: the line whose worker dies

OPTIONS = {p.name: p for p in (
    Param("jobs", int, 2, "-", "lines run at a time (local back ends: worker processes)", "choice", lo=1, hi=256),
    Param("lines", list, [], "-", "table line numbers to run (all if empty)", "choice", lo=1, hi=1e9),
    Param("backend", str, "processes", "-", "processes: subprocesses here; dask: tasks of a Dask cluster",
          "choice", choices=("processes", "dask")),
    Param("scheduler", str, "", "-", "dask: address of an existing scheduler (tcp://HOST:PORT); empty: a "
          "local cluster on 127.0.0.1", "choice"),
)}


def table_lines(path):
    """(line number, {column: raw value}) for every job line of a table, and its header."""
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


def line_env(header, vals):
    """The line's ``!NAME`` columns as environment variables (yade-batch's convention)."""
    return {k[1:]: vals[k] for k in header if k.startswith("!") and k in vals}


def check_lines(script, jobs):
    """Parse every job's words with the scene's table (and its own check) before any job starts."""
    mod = load_scene(script)
    for job in jobs:
        try:
            v, _ = parse(mod.TABLE, job["words"])
            if getattr(mod, "check", None):
                mod.check(v)
        except ParamError as e:
            e.line = job["line"]
            raise


def run_line(script, words, env, root, die=False):
    """Run one table line to its end; returns {rc, wall_s, message, host}.  Runs in the caller's
    process (processes back end) or in a Dask worker."""
    import socket
    host = socket.gethostname()
    if die:                       # fault injection: this worker dies while it holds the line
        os._exit(1)
    if not os.path.isfile(script):
        return {"rc": 127, "wall_s": 0.0, "host": host, "message": f"no {script} on {host}: workers need the "
                                                                   f"checkout at {root}"}
    e = dict(os.environ, OMP_NUM_THREADS="1", CI=os.environ.get("CI", "1"))
    e.update(env)
    t0 = time.time()
    p = subprocess.run([PY, script, *words], env=e, cwd=root, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       text=True)
    err = [ln for ln in p.stderr.strip().splitlines() if ln.strip()]
    msg = err[-1] if (p.returncode and err) else ("ok" if not p.returncode else "")
    return {"rc": p.returncode, "wall_s": time.time() - t0, "host": host, "message": msg,
            "run_s": manifest_wall(root, words)}


def manifest_wall(root, words):
    """The run's own wall time [s] from its manifest (after it took its CPU slot), None if unknown.  A batch
    line's wall time also holds the scene's start and, under GLACIER_SLOTS, its wait for a slot; the report
    shows both when they differ by more than a start (5 s)."""
    out = next((w[4:] for w in words if w.startswith("out=")), None)
    m = read_json(os.path.join(root, out, "manifest.json")) if out is not None else None
    try:
        return float(m["wall_s"])
    except (TypeError, KeyError, ValueError):
        return None


def report(job, res):
    where = f" on {res['host']}" if res.get("remote") else ""
    run_s = res.get("run_s")
    own = f" ({run_s:.0f} s from its CPU slot)" if run_s is not None and res["wall_s"] - run_s > 5.0 else ""
    print(f"[batch] {job['name']} (line {job['line']}): exit {res['rc']} in {res['wall_s']:.0f} s{own}{where}  "
          f"{res['message']}", file=sys.stderr, flush=True)


def run_processes(script, jobs, n):
    """Every job as a subprocess here, n at a time; yields (job, result) as they end."""
    with ThreadPoolExecutor(max_workers=n) as pool:
        futures = {pool.submit(run_line, script, j["words"], j["env"], ROOT): j for j in jobs}
        for f in as_completed(futures):
            yield futures[f], f.result()


def run_dask(script, jobs, n, scheduler, kill_line=None):
    """Every job as a task of a Dask cluster (a local one of n workers unless ``scheduler``);
    yields (job, result) as they end; a worker that dies fails its line, it is not retried."""
    import logging

    import dask
    from distributed import Client, LocalCluster, as_completed as dask_completed
    dask.config.set({"distributed.scheduler.allowed-failures": 0})
    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="30s")
    else:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
    try:
        futures = {}
        for j in jobs:
            f = client.submit(run_line, script, j["words"], j["env"], ROOT, j["line"] == kill_line,
                              key=f"line-{j['line']}-{time.time_ns()}", pure=False)
            futures[f] = j
        for f in dask_completed(futures):
            j = futures[f]
            try:
                res = f.result()
                res["remote"] = bool(scheduler)
            except Exception as e:        # KilledWorker, a lost connection: the line did not finish
                res = {"rc": -1, "wall_s": 0.0, "message": f"worker lost ({type(e).__name__}: {e})"}
            yield j, res
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def parse_args(argv):
    """(table, script, options, overrides); raises ParamError."""
    if len(argv) < 2 or "=" in argv[0] or "=" in argv[1]:
        raise ParamError("TABLE SCENE", "usage: python3 -m engines.run.batch TABLE SCENE [jobs=2] [lines=4,5] "
                                        "[backend=processes|dask] [scheduler=tcp://HOST:PORT] [key=value ...]")
    table, script = argv[0], argv[1]
    for name, path in (("TABLE", table), ("SCENE", script)):
        if not os.path.isfile(path):
            raise ParamError(name, f"no such file: {path}")
    mine = [w for w in argv[2:] if w.partition("=")[0] in OPTIONS]
    opts, given = parse(OPTIONS, mine)
    if any(x != int(x) for x in opts["lines"]):
        raise ParamError("lines", "line numbers are integers")
    if opts["scheduler"] and opts["backend"] != "dask":
        raise ParamError("scheduler", "needs backend=dask")
    over = {}
    for w in argv[2:]:
        k, eq, v = w.partition("=")
        if k in OPTIONS:
            continue
        if not eq:
            raise ParamError(w, "arguments after TABLE SCENE are key=value")
        over[k] = v
    return table, os.path.abspath(script), opts, over


def make_jobs(table, opts, over):
    header, lines = table_lines(table)
    only = {int(x) for x in opts["lines"]}
    missing = only - {ln for ln, _ in lines}
    if missing:
        raise ParamError("lines", f"no job on line(s) {', '.join(map(str, sorted(missing)))} of {table}")
    cols = header + [k for k in over if k not in header]
    jobs = []
    for ln, vals in lines:
        if only and ln not in only:
            continue
        try:
            vals = {**vals, **{k: v.format(**vals) for k, v in over.items()}}
        except (KeyError, IndexError, ValueError) as e:
            raise ParamError(next(iter(over)), f"cannot fill in {e} from line {ln}") from None
        jobs.append({"line": ln, "name": vals.get("description", vals.get("out", str(ln))),
                     "words": scene_words(cols, vals), "env": line_env(cols, vals)})
    return jobs


def main(argv):
    over = {}
    try:
        table, script, opts, over = parse_args(argv)
        jobs = make_jobs(table, opts, over)
        check_lines(script, jobs)
    except ParamError as e:
        line = getattr(e, "line", None)
        if line is not None:
            print(f"error: line {line} of {argv[0]}" + (" (with the overrides)" if over else "") + f": {e}",
                  file=sys.stderr)
            return 2
        fail(e)
    t0 = time.time()
    if opts["backend"] == "dask":
        kill = os.environ.get(KILL_ENV)
        results = run_dask(script, jobs, opts["jobs"], opts["scheduler"], int(kill) if kill else None)
    else:
        results = run_processes(script, jobs, opts["jobs"])
    failed = []
    for job, res in results:
        report(job, res)
        if res["rc"]:
            failed.append(job["line"])
    tail = ""
    if failed:
        ls = ",".join(map(str, sorted(failed)))
        tail = f" (lines {ls}; rerun them alone with lines={ls})"
    print(f"[batch] {len(jobs)} jobs, {len(failed)} failed{tail}, {time.time() - t0:.0f} s", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
