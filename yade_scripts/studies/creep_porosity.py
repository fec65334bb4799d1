"""The creep lattice constant c of the porous lattice, under the calving scene's full model.

    /usr/bin/python3 -m yade_scripts.studies.creep_porosity [porosity=0.1] [jobs=2] [runs=runs/glen_raw_porous]
                                                                               (make calibrate-creep-porous)

The 2D rows of data/glen_creep.table, run in raw mode at A_raw = 2e-20 (the A_raw its calibrated sweep runs at,
A / c), under the full model of yade_scripts/studies/full_model.py: a fraction ``porosity`` of the bonds broken at
start, E raised by that porosity's softening (data/porosity_modulus.json) and the paper's C' as Eq. 1's dashpot in
place of local damping.  Both melt energies (full, the Glen sweep's; deviatoric, Fig. 4's).  The rows the sweep
mass-scales run without it (the scenes refuse mass scaling with the dashpot), t_end unchanged: 5.2e4 Pa costs
about 10 times its mass-scaled steps; 3e4 Pa (100 times) is left out.  A row that fails (at 3e5 Pa the porous
block can fracture) is reported and left out of the fit.  Then analysis/glen_fit.py ``calibrate=1`` writes each
energy's c into data/creep_porosity.json (engines/model/calibration.py).  A complete run is kept, so a killed
study resumes.
"""
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

from engines.run import launch, params
from engines.run.params import Param, ParamError
from yade_scripts.studies import full_model

ROOT = launch.ROOT
TABLE = {p.name: p for p in (
    Param("porosity", float, 0.1, "-", "fraction of bonds broken at start (needs its modulus factor in "
          "data/porosity_modulus.json)", "HiDEM", lo=0.01, hi=0.2, lo_open=True),
    Param("jobs", int, 2, "-", "runs at a time", "choice", lo=1, hi=64),
    Param("runs", str, "runs/glen_raw_porous", "-", "folder of the runs (relative to the checkout's root)", "choice"),
)}
ENERGIES = ("full", "deviatoric")
A_RAW = 2e-20          # Pa^-3 s^-1: data/glen_creep.table's A / c
MAX_MASS_SCALE = 10    # rows scaled by more are left out (their unscaled cost)


def jobs_list(porosity, runs):
    out = []
    for name, words in full_model.glen_rows():
        ms = next((float(w.split("=", 1)[1]) for w in words if w.startswith("mass_scale=")), 1.0)
        if ms > MAX_MASS_SCALE:
            continue
        base = [w for w in words if not w.startswith(("mass_scale=", "A="))] + [
            "mass_scale=1", "creep_mode=raw", f"A={A_RAW:g}"]
        for energy in ENERGIES:
            w = full_model.full_words("glen_creep", base + [f"melt_energy={energy}"], True, porosity)
            out.append((os.path.join(ROOT, runs, f"p{porosity:g}", energy, name), energy, w))
    return out


def run_one(item):
    out, energy, words = item
    if full_model.complete(out):
        return out, energy, 0, "kept"
    r = launch.run_scene("glen_creep", out, words)
    return out, energy, r.rc, r.last_line() if r.rc else f"{r.wall_s:.0f} s"


def main(argv):
    try:
        kw, _ = params.parse(TABLE, argv)
        items = jobs_list(kw["porosity"], kw["runs"])
    except ParamError as e:
        params.fail(e)
    done = {e: [] for e in ENERGIES}
    with ThreadPoolExecutor(kw["jobs"]) as ex:
        for out, energy, rc, msg in ex.map(run_one, items):
            print(f"[creep-porosity] {os.path.relpath(out, ROOT)}: exit {rc} {msg}", file=sys.stderr)
            if rc == 0:
                done[energy].append(out)
    bad = 0
    folder = os.path.join(ROOT, kw["runs"], f"p{kw['porosity']:g}")
    for energy, dirs in done.items():
        if len(dirs) < 2:
            print(f"[creep-porosity] {energy}: {len(dirs)} complete runs, no fit", file=sys.stderr)
            bad += 1
            continue
        p = subprocess.run([launch.PY, os.path.join(ROOT, "analysis", "glen_fit.py"), "calibrate=1",
                            "source=make calibrate-creep-porous",
                            f"out={os.path.join(folder, energy, 'fit.json')}", *dirs],
                           cwd=ROOT, text=True, capture_output=True)
        print(p.stdout.strip(), p.stderr.strip(), sep="\n", file=sys.stderr)
        bad += p.returncode != 0
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
