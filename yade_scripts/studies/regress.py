"""Headless regression checks: every scene's headline numbers against golden values.

    /usr/bin/python3 -m yade_scripts.studies.regress [fast=1] [kernel=native] [jobs=2]    (make regress)
    /usr/bin/python3 -m yade_scripts.studies.regress update=1                              (make regress-update)
    /usr/bin/python3 -m yade_scripts.studies.regress spread=1 [runs=6]                     (make regress-spread)

data/golden.json lists cases: a scene, its key=value words, the summary.json
entries (or, for an engine's end-of-run counters such as ``creep.fractured``, the
manifest's ``info``, where the engines' reports live) that are its headline numbers
and their golden values, from seeded
one-thread runs.  Each case runs into runs/regress/<kernel>/NAME; a pass/fail
table is printed and the exit status is non-zero if a number moved beyond its
tolerance, a run failed, or a value is missing.

Determinism scope.  A seeded one-thread run is bit-identical on one machine.
Across CPUs, OpenBLAS and numpy pick other kernels (AVX-512 or not), so BLAS and
LAPACK results differ in their last bits; the scenes keep those bits out of the
trajectory (the automatic dt is rounded down to 3 digits, see engines/run/setup.py),
so the elastic cases reproduce to round-off on any x86-64 and are held to
``default_rel_tol`` (1e-6).  A case whose numbers come out of a chaotic process
(stochastic creep, fracture cascades) cannot be bit-identical across machines in
general: any last-bit difference that does reach it grows.  ``spread=1`` measures
how far: it reruns every case with its dt moved by 1 to 3 ulps either way (the
size of the difference that broke the AVX-512 machine) and records, per number,
the largest deviation from the unperturbed run.  A number is ``chaotic`` where three
times that deviation exceeds the default tolerance; its tolerance is then three
times the largest measured deviation (``tol_source`` in golden.json says from
which runs).

Kernel settings (``kernel=``): ``native`` (whatever this CPU gets),
``haswell`` (OPENBLAS_CORETYPE=Haswell and numpy without AVX-512, what an
AVX-512 machine runs as an AVX2 one) and ``sandybridge`` (OpenBLAS Sandybridge
kernels, numpy without FMA3/AVX2/AVX-512: a setting that differs from the native
one on every current x86-64, so one machine shows whether a result depends on
its kernels).  ``make test`` runs the fast cases under all three.
"""
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from engines.run import launch, params
from engines.run.params import Param, ParamError

ROOT = launch.ROOT
GOLDEN = os.path.join(ROOT, "data", "golden.json")
AVX512 = ["AVX512F", "AVX512CD", "AVX512_SKX", "AVX512_CLX", "AVX512_CNL", "AVX512_ICL"]
KERNELS = {
    "native": ("", []),
    "haswell": ("Haswell", AVX512),
    "sandybridge": ("Sandybridge", ["FMA3", "AVX2"] + AVX512),
}
CHAOS_FACTOR = 3.0          # tolerance of a chaotic number = this x its largest measured deviation
ULPS = (-3, -2, -1, 1, 2, 3)

TABLE = {p.name: p for p in (
    Param("fast", bool, False, "-", "only the cases marked fast in data/golden.json", "choice (make test)"),
    Param("kernel", str, "native", "-", "BLAS/numpy kernel setting of the runs (module docstring)", "choice",
          choices=tuple(KERNELS)),
    Param("jobs", int, 2, "-", "cases run at a time", "choice", lo=1, hi=64),
    Param("update", bool, False, "-", "write the measured values into data/golden.json as the new goldens",
          "choice (make regress-update)"),
    Param("spread", bool, False, "-", "re-measure each number's deviation under dt moved by 1-3 ulp and set kinds "
          "and tolerances in data/golden.json", "choice (make regress-spread)"),
    Param("cases", str, "", "-", "only these cases (comma-separated names in data/golden.json; empty: every case); "
          "update and spread then rewrite only theirs", "choice (a case whose scene changed)"),
    Param("runs", int, 6, "-", "spread: perturbed runs per case (the first of dt moved by -3, -2, -1, +1, +2, "
          "+3 ulp)", "choice", lo=1, hi=len(ULPS)),
)}


def kernel_env(name):
    """Environment variables of a kernel setting, limited to features this CPU has
    (numpy warns about disabling one it lacks)."""
    core, features = KERNELS[name]
    if not core:
        return {}
    from numpy.core._multiarray_umath import __cpu_features__ as have
    off = [f for f in features if have.get(f)]
    env = {"OPENBLAS_CORETYPE": core}
    if off:
        env["NPY_DISABLE_CPU_FEATURES"] = ",".join(off)
    return env


def kernel_report(name):
    """What a kernel setting amounts to on this machine: OpenBLAS core, numpy SIMD, CPU."""
    code = ("import ctypes,json,platform\n"
            "import numpy\n"
            "from numpy.core._multiarray_umath import __cpu_features__ as f, __cpu_dispatch__ as d\n"
            "path=[l.split()[-1] for l in open('/proc/self/maps') if 'openblas' in l.lower()][:1]\n"
            "core=None\n"
            "if path:\n"
            "    lib=ctypes.CDLL(path[0]); lib.openblas_get_corename.restype=ctypes.c_char_p\n"
            "    core=lib.openblas_get_corename().decode()\n"
            "cpu=[l.split(':',1)[1].strip() for l in open('/proc/cpuinfo') if l.startswith('model name')][:1]\n"
            "print(json.dumps({'openblas_core':core,'numpy_simd':[x for x in d if f.get(x)],\n"
            "  'numpy':numpy.__version__,'cpu':cpu[0] if cpu else platform.processor()}))\n")
    p = subprocess.run([launch.PY, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, **kernel_env(name)))
    rep = json.loads(p.stdout) if p.returncode == 0 else {}
    return {"kernel": name, **kernel_env(name), **rep}


def lookup(d, path):
    for k in path.split("."):
        d = d[k]
    return d


def run_case(case, kernel="native", extra=(), tag=""):
    """Run one golden case (``extra`` words replace the case's own); its exit status, last
    stderr line, dt and headline numbers (None where missing)."""
    out = os.path.join(ROOT, "runs", "regress", kernel, case["name"] + tag)
    keys = {w.split("=", 1)[0] for w in extra}
    words = [w for w in case["words"] if w.split("=", 1)[0] not in keys] + list(extra)
    r = launch.run_scene(case["scene"], out, words, threads=1, env=kernel_env(kernel))
    res = {"rc": r.rc, "err": r.last_line(), "values": {}, "dt": None}
    if r.rc == 0:
        m = r.manifest
        s = {**m.get("info", {}), **r.summary}      # summary.json over the engines' reports in info
        res["dt"] = m["dt"]
        for key in case["golden"]:
            try:
                res["values"][key] = float(lookup(s, key))
            except (KeyError, TypeError, ValueError):
                res["values"][key] = None
    return res


def tolerance(case, key, gold):
    """(relative, absolute) tolerance of one headline number."""
    t = case.get("tol", {}).get(key)
    if t is not None:
        return t["rel"], t["abs"]
    return case.get("rel_tol", gold["default_rel_tol"]), case.get("abs_tol", 0.0)


def compare(gold, cases, results, update):
    rows, bad = [], 0
    for c, r in zip(cases, results):
        if r["rc"] != 0:
            rows.append((c["name"], "(run)", "", "", "", "", f"FAIL: exit {r['rc']}: {r['err'][:80]}"))
            bad += 1
            continue
        for key, g in c["golden"].items():
            v = r["values"].get(key)
            if update and v is not None:
                c["golden"][key] = g = v
            rel, ab = tolerance(c, key, gold)
            ok = v is not None and g is not None and abs(v - g) <= rel * abs(g) + ab
            bad += 0 if ok else 1
            rows.append((c["name"], key, f"{g:.10g}" if g is not None else "-",
                         f"{v:.10g}" if v is not None else "missing", f"{rel:.3g}" + (f" + {ab:.3g}" if ab else ""),
                         c.get("kind", "deterministic"), "pass" if ok else "FAIL"))
    return rows, bad


def measure_spread(gold, cases, jobs, runs):
    """Rerun each case with dt moved by a few ulps; classify and set tolerances."""
    ulps = ULPS[:runs]
    with ThreadPoolExecutor(jobs) as ex:
        base = list(ex.map(run_case, cases))
    jobs_list = []
    for c, b in zip(cases, base):
        if b["rc"] != 0:
            raise RuntimeError(f"{c['name']}: the unperturbed run failed: {b['err']}")
        for u in ulps:
            dt = float(b["dt"])
            step = math.copysign(math.inf, u)
            for _ in range(abs(u)):
                dt = float(np.nextafter(dt, step))
            jobs_list.append((c, u, dt))
    with ThreadPoolExecutor(jobs) as ex:
        pert = list(ex.map(lambda j: run_case(j[0], extra=[f"dt={j[2]!r}"], tag=f"_ulp{j[1]:+d}"), jobs_list))
    lines = []
    for c, b in zip(cases, base):
        mine = [r for (cc, u, _), r in zip(jobs_list, pert) if cc is c]
        failed = [r for r in mine if r["rc"] != 0]
        if failed:
            raise RuntimeError(f"{c['name']}: a perturbed run failed: {failed[0]['err']}")
        lines += classify(c, b["values"], [r["values"] for r in mine], ulps, gold["default_rel_tol"])
    return lines


def classify(case, base, perturbed, ulps, default_rel):
    """Set a case's golden values (``base``), its kind and its tolerances from the values of
    its perturbed runs.  A number is chaotic where CHAOS_FACTOR x its largest deviation exceeds
    the default tolerance; its tolerance is then that product (counts: an absolute one)."""
    tol, lines = {}, []
    for key, g in base.items():
        dev = max(abs(r[key] - g) for r in perturbed)
        rel = dev / abs(g) if g else dev
        case["golden"][key] = g
        if CHAOS_FACTOR * rel > default_rel:
            integer = all(float(r[key]).is_integer() for r in perturbed) and float(g).is_integer()
            tol[key] = ({"rel": 0.0, "abs": max(1.0, math.ceil(CHAOS_FACTOR * dev))} if integer else
                        {"rel": CHAOS_FACTOR * rel, "abs": 0.0})
        lines.append(f"{case['name']:22s} {key:36s} golden {g:.10g}  largest deviation {dev:.3g} ({rel:.2g} rel)")
    case["kind"] = "chaotic" if tol else "deterministic"
    case["tol"] = tol
    case["tol_source"] = (f"make regress-spread: {len(perturbed)} runs with dt moved by "
                          f"{', '.join(f'{u:+d}' for u in ulps)} ulp; a number whose largest deviation x "
                          f"{CHAOS_FACTOR:g} exceeds {default_rel:g} is chaotic and gets that as its tolerance")
    return lines


def options(argv):
    """The options as a dict (TABLE); raises ParamError."""
    opts, _ = params.parse(TABLE, argv)
    opts["cases"] = [c for c in opts["cases"].split(",") if c]
    if opts["cases"]:
        with open(GOLDEN) as f:
            known = {c["name"] for c in json.load(f)["cases"]}
        unknown = sorted(set(opts["cases"]) - known)
        if unknown:
            raise ParamError("cases", f"not in data/golden.json: {', '.join(unknown)}")
    for k in ("spread", "update"):
        if opts[k] and opts["kernel"] != "native":
            raise ParamError(k, "golden values are written from the native kernels only")
    return opts


def main(argv):
    try:
        opts = options(argv)
    except ParamError as e:
        params.fail(e)
    kernel, jobs = opts["kernel"], opts["jobs"]
    with open(GOLDEN) as f:
        gold = json.load(f)
    cases = [c for c in gold["cases"] if c.get("fast") or not opts["fast"]]
    if opts["cases"]:
        cases = [c for c in cases if c["name"] in opts["cases"]]
    if opts["spread"]:
        for line in measure_spread(gold, cases, jobs, opts["runs"]):
            print(line)
        gold["produced_with"] = kernel_report(kernel)
        with open(GOLDEN, "w") as f:
            json.dump(gold, f, indent=1)
        return 0
    with ThreadPoolExecutor(jobs) as ex:
        results = list(ex.map(lambda c: run_case(c, kernel), cases))
    rows, bad = compare(gold, cases, results, opts["update"])
    made = gold.get("produced_with", {})
    now = kernel_report(kernel)
    print(f"golden values produced with: {_describe(made)}")
    print(f"this run:                    {_describe(now)}")
    print()
    print("| case | headline number | golden | measured | tolerance (rel + abs) | kind | result |")
    print("|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print(f"{sum(1 for r in rows if r[-1] == 'pass')} passed, {bad} failed")
    if opts["update"]:
        gold["produced_with"] = now
        with open(GOLDEN, "w") as f:
            json.dump(gold, f, indent=1)
        return 0
    return 1 if bad else 0


def _describe(rep):
    if not rep:
        return "(not recorded)"
    env = " ".join(f"{k}={rep[k]}" for k in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES") if k in rep)
    return (f"kernel={rep.get('kernel')} {env} -> OpenBLAS {rep.get('openblas_core')}, numpy {rep.get('numpy')} "
            f"SIMD {'+'.join(rep.get('numpy_simd', [])) or 'baseline'}, on {rep.get('cpu')}").replace("  ", " ")


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
