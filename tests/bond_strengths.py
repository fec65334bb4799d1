"""The bond strengths YADE holds in a run's last checkpoint.

Run by tests/test_prestress.py as ``/usr/bin/python3 tests/bond_strengths.py RUN_FOLDER``:
loads the run's checkpoint (``checkpoint.json`` names the ``.yade.gz`` scene) with
``O.load`` and prints one JSON line: for every intact bond between two ice particles
(ids below the manifest's particle count) its ids, ``normalAdhesion`` and
``shearAdhesion`` [N], and ``kn`` [N/m], read from ``O.interactions`` -- what the law
breaks bonds against, not what the run says it set.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from engines.yade import env as yade_env  # noqa: E402

yade_env.load(1)
from yade import O  # noqa: E402

run = sys.argv[1]
with open(os.path.join(run, "checkpoint.json")) as f:
    ck = json.load(f)
with open(os.path.join(run, "manifest.json")) as f:
    n = json.load(f)["info"]["particles"]
O.load(os.path.join(run, ck["scene_file"]))
out = {"id1": [], "id2": [], "normal": [], "shear": [], "kn": []}
for i in O.interactions:
    if i.isReal and i.id1 < n and i.id2 < n and not i.phys.cohesionBroken:
        out["id1"].append(i.id1)
        out["id2"].append(i.id2)
        out["normal"].append(i.phys.normalAdhesion)
        out["shear"].append(i.phys.shearAdhesion)
        out["kn"].append(i.phys.kn)
print(json.dumps(out))
