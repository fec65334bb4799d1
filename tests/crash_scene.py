"""A block whose one Python engine raises at its third call: a bug in an engine, not an
instability.  Run by tests/test_contracts.py (test_crashed_run_is_marked_failed) as
``/usr/bin/python3 tests/crash_scene.py out=DIR``; the run must end non-zero with its manifest
marked failed (never left ``running`` or marked complete)."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(sys.argv[0]))))
from engines.run import params, scene  # noqa: E402

TABLE = params.select(params.RUN + params.BLOCK + params.ICE + params.ENV, Lx=6.0, Lz=6.0, t_end=0.05)


class Broken:
    name, K = "broken", 10

    def __init__(self):
        self.calls = 0

    def step(self):
        self.calls += 1
        if self.calls == 3:
            raise RuntimeError("deliberate failure in a test engine")

    def state(self):
        return {}

    def set_state(self, s):
        pass


if __name__ == "__main__":
    scene.main("crash", TABLE, lambda sim: [sim.block.resetter, sim.block.collider, sim.block.interactions,
                                            sim.block.newton, sim.py_engine(Broken())])
