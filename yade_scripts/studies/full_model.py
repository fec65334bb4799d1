"""The project's other headline results re-measured under issue 16's full model, beside the same runs under the
scenes' own defaults.

    /usr/bin/python3 -m yade_scripts.studies.full_model [jobs=2] [runs=runs/full_model]     (make full-model)

The full model is the calving scene's: HiDEM's porosity 0.1 (a tenth of the bonds broken at start), E raised by
the porosity's softening (data/porosity_modulus.json) so that the assembly keeps the scene's modulus, and the
paper's C' = 1e5 N s/m as Eq. 1's dashpot on the whole relative velocity of touching pairs in place of YADE's
local damping.  HiDEM's fracture rule is the calving scene's only (``fracture_rule``): none of these cases
breaks a bond by bending.  The cases (the runs behind the README's status rows, on the same blocks):

* ``modulus``: yade_scripts/tension.py, static load (Young's modulus, Poisson ratio) on a 40 m x 20 m bar, seeds
  1-3; the load is relaxed to rest by the scene's own local damping under both models (a solver device: the
  modulus is the bonds' alone);
* ``pull``: tension.py, the verification's pull to failure (failure strain against eps_c);
* ``float``: yade_scripts/block.py floating free, the draft against Archimedes' rho / rho_w
  (tests/test_water.py's block);
* ``glen``: yade_scripts/glen_creep.py, the 2D rows of data/glen_creep.table (Glen's n and A; under the full model
  without the two rows the sweep runs mass-scaled, see jobs_list);
* ``fig4``: yade_scripts/spreading.py at its defaults (Fig. 4's block), then analysis/spreading_compare.py
  against the FEM.

Each case runs into RUNS/<model>/<case> (model ``defaults`` or ``full``) through engines/run/launch.py; a
complete run is kept, so a killed study resumes where it stopped.  analysis/full_model.py writes the page.
"""
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

from analysis.run_folder import RunFolder, RunFolderError
from engines.model import calibration
from engines.run import batch, launch, params
from engines.run.params import Param, ParamError

ROOT = launch.ROOT
TABLE = {p.name: p for p in (
    Param("jobs", int, 2, "-", "cases run at a time", "choice", lo=1, hi=64),
    Param("runs", str, "runs/full_model", "-", "folder of the cases' runs (relative to the checkout's root)",
          "choice"),
)}
POROSITY = 0.1           # HiDEM's (joeatodd/HiDEM; issue 16)
FULL = ["dashpot=1", "dashpot_mode=full", "local_damping=0", f"porosity={POROSITY}"]


def glen_rows():
    """The 2D rows of data/glen_creep.table as (description, words), read as the batch reads a table (its out
    column left to the study)."""
    header, jobs = batch.table_lines(os.path.join(ROOT, "data", "glen_creep.table"))
    return [(vals["description"], [w for w in batch.scene_words(header, vals) if not w.startswith("out=")])
            for _, vals in jobs if vals["dim"] == "2"]


def cases():
    """(case, scene, words under both models, words under the defaults only, whether the full model's dashpot
    replaces the case's damping: not for the static modulus, whose local damping only relaxes the load)."""
    c = [(f"modulus_seed{s}", "tension", ["snapshots=[0]", "Lx=40", "Lz=20", "t_end=2", f"seed={s}"], [], False)
         for s in (1, 2, 3)]
    c.append(("pull", "tension", ["load=pull", "t_end=1.5", "strain_rate=1e-3", "record_every=0.002"],
              ["local_damping=0.2"], True))
    c.append(("float", "block", ["water=1", "floor=none", "Lx=10", "Lz=10", "water_level=9.0", "t_end=30",
                                 "record_every=0.05"], ["local_damping=0"], True))
    c += [(name, "glen_creep", words, [], True) for name, words in glen_rows()]
    c.append(("fig4", "spreading", [], [], True))
    return c


def full_words(scene, words, damping=True, porosity=POROSITY):
    """The full model's words for a case: the porosity, E so that the assembly keeps the scene's modulus, and
    (``damping``) the dashpot in place of local damping."""
    tab = launch.load_scene(scene).TABLE
    vals = {**{k: p.default for k, p in tab.items()}, **dict(w.split("=", 1) for w in words)}
    dim = int(vals.get("dim", 2))
    f = calibration.porosity_factor(dim, porosity)
    if f is None:
        raise ParamError("porosity", f"no measured modulus at {porosity:g} in {dim}D (make calibrate-porosity)")
    E = float(vals["E"]) / f
    extra = ([w for w in FULL if not w.startswith("porosity=")] if damping else []) + [f"porosity={porosity:g}"]
    return words + extra + [f"E={E:.6g}"]


def mass_scaled(words):
    return any(w.startswith("mass_scale=") and float(w.split("=", 1)[1]) > 1 for w in words)


def jobs_list(runs):
    """Every case under both models, except under the full model the Glen rows the sweep runs mass-scaled: the
    scenes refuse mass scaling with the dashpot (it would weaken C' against the inertia), and without it the lowest
    stress costs about 10 times its steps; analysis/full_model.py fits both models over the stresses both have."""
    out = []
    for name, scene, both, default_only, damping in cases():
        out.append((os.path.join(runs, "defaults", name), scene, both + default_only))
        if not mass_scaled(both):
            out.append((os.path.join(runs, "full", name), scene, full_words(scene, both, damping)))
    return out


def complete(path):
    try:
        return RunFolder(path).complete
    except (RunFolderError, OSError, ValueError):
        return False


def run_one(item):
    out, scene, words = item
    if complete(out):
        return out, 0, "kept"
    r = launch.run_scene(scene, out, words)
    if r.rc == 0 and scene == "spreading":
        p = subprocess.run([launch.PY, os.path.join(ROOT, "analysis", "spreading_compare.py"), f"run={out}",
                            f"out={out}/compare", f"fig={out}/compare/fig4.png"], capture_output=True, text=True,
                           cwd=ROOT, env=dict(os.environ, MPLBACKEND="Agg"))
        if p.returncode:
            return out, p.returncode, p.stderr.strip().splitlines()[-1:]
    return out, r.rc, r.last_line() if r.rc else f"{r.wall_s:.0f} s"


def main(argv):
    try:
        kw, _ = params.parse(TABLE, argv)
        items = jobs_list(os.path.join(ROOT, kw["runs"]))
    except ParamError as e:
        params.fail(e)
    # the longest first, so that two at a time finish together
    items.sort(key=lambda it: (it[1] != "spreading", it[1] != "glen_creep"))
    bad = 0
    with ThreadPoolExecutor(kw["jobs"]) as ex:
        for out, rc, msg in ex.map(run_one, items):
            print(f"[full-model] {os.path.relpath(out, ROOT)}: exit {rc} {msg}", file=sys.stderr)
            bad += rc != 0
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
