"""Every scene that takes a switch for an engine carries that engine when it is switched on.

The scenes share the ice's parameter list (engines/run/params.py ICE), so each accepts ``dashpot=1``; a scene
whose engine list left the dashpot out would run without it, undamped, and say nothing.  Each scene here runs a
few steps with the dashpot on (C' = 1e5 N s/m, the paper's; vibration.py's default is 0), and the run's manifest must report the engine (engines/yade/dashpot.py writes
its settings there when it is built).
"""
import glob
import os

import pytest

from engines.run import launch

SCENES = sorted(os.path.basename(f)[:-3] for f in glob.glob(os.path.join(launch.ROOT, "yade_scripts", "*.py"))
                if not f.endswith("__init__.py"))
# smaller blocks where the default is large; slope.py summarises two records at least (record_every 0.1 s)
SHORT = {"calving": ["Lx=10", "Lz=10", "Ly=4"], "slope": ["Lx=60", "Lz=10", "anchor_top=20"], "spreading": ["Lx=12", "Lz=12"]}


@pytest.mark.parametrize("scene", SCENES)
def test_dashpot_switch_builds_the_engine(scene_runner, scene):
    r = scene_runner(scene, "dashpot=1", "dashpot_mode=full", "contact_damping=1e5", "local_damping=0", "snapshots=[0]",
                     f"t_end={0.25 if scene == 'slope' else 0.005}", *SHORT.get(scene, []))
    assert r.rc == 0, r.stderr[-2000:]
    info = r.manifest["info"]
    assert info["local_damping"] == 0.0
    assert info["dashpot"]["mode"] == "full" and info["dashpot"]["c_N_s_per_m"] == 1e5, info.get("dashpot")
