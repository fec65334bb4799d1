"""A settled start: the bonds cannot break before ``fracture_start``, then they get their real strengths.

HiDEM (the authors' code) keeps fracture off until ``fractime`` so that a block first settles
elastically under gravity and buoyancy; the paper's own event starts unsettled, with fracture live
from t = 0 (``fracture_start = 0``, the default, when this engine is not in the scene at all).

When the scene is built (after bonding, porosity, Weibull draws and any prestress,
engines/yade/block.py), :func:`engine` records every intact bond's strengths -- YADE's
``normalAdhesion`` and ``shearAdhesion`` [N], which already carry the Weibull factor of that bond;
the bonds broken for porosity are left broken -- and sets both to ``HELD`` (1e30 N, far above any
force in a scene), so the fragile cohesive law cannot break them.  At the first step that starts
at t >= fracture_start the engine (a PyRunner placed before the interaction loop, so the same
step's law already uses the real strengths) writes the recorded strengths back once, on every bond
that is still a bond, and then switches itself off (``dead``).  The recorded strengths are the
engine's checkpoint state, so a run killed before the release resumes with them.

Cost: one Python call per step until the release (a test of the time), none after.
"""
from .block import intact_bonds

HELD = 1e30    # N: normal and shear adhesion of a held bond


class FractureStart:
    name = "fracture_start"

    def __init__(self, sim, t_start):
        self.O = sim.O
        self.runner = sim.runner
        self.n = sim.setup.packing.n
        self.t_start = float(t_start)
        self.K = 1
        self.strengths = []      # [id1, id2, normalAdhesion, shearAdhesion] of each held bond
        self.done = False
        self.t_released = None

    def hold(self):
        """Record every intact bond's strengths and make it unbreakable; returns the number held."""
        held = []
        for i in intact_bonds(self.O, self.n):
            ph = i.phys
            held.append([int(i.id1), int(i.id2), float(ph.normalAdhesion), float(ph.shearAdhesion)])
            ph.normalAdhesion = HELD
            ph.shearAdhesion = HELD
        self.strengths = sorted(held)
        return len(held)

    def release(self):
        """Give every held bond that is still a bond its recorded strengths; returns how many."""
        O, k = self.O, 0
        for a, b, fn, fs in self.strengths:
            try:
                i = O.interactions[a, b]
            except IndexError:                     # the pair has separated for good (cannot happen to a held bond)
                continue
            if i is None or not i.isReal or i.phys.cohesionBroken:
                continue
            i.phys.normalAdhesion = fn
            i.phys.shearAdhesion = fs
            k += 1
        self.done = True
        self.t_released = float(O.time)
        self.strengths = []
        for e in O.engines:                        # the installed PyRunner (after a restart: the saved one)
            if getattr(e, "label", "") == self.name:
                e.dead = True
        self.runner.info["fracture_start"] = {**self.runner.info.get("fracture_start", {}),
                                              "released_at_s": self.t_released, "released_step": int(O.iter),
                                              "bonds_released": k}
        return k

    def step(self):
        if self.done:
            return
        O = self.O
        if O.time + 0.5 * O.dt >= self.t_start:
            self.release()

    def state(self):
        return {"t_start": self.t_start, "done": self.done, "t_released": self.t_released,
                "strengths": self.strengths}

    def set_state(self, s):
        self.t_start, self.done, self.t_released = float(s["t_start"]), bool(s["done"]), s["t_released"]
        self.strengths = [list(x) for x in s["strengths"]]


def engine(sim):
    """The settled-start engine of ``fracture_start`` (a PyRunner every step, to be placed before the
    interaction loop), or None when fracture is live from t = 0 (fracture_start = 0).  On a fresh start
    it holds the bonds at once; on a restart the checkpoint state brings the recorded strengths back."""
    t = float(sim.vals.get("fracture_start", 0.0))
    if t <= 0 or sim.vals.get("fracture_rule", "yade") != "yade":    # under hidem, bending_fracture holds the bonds
        return None
    f = FractureStart(sim, t)
    runner = sim.py_engine(f)
    if not sim.resumed:
        held = f.hold()
        sim.runner.info["fracture_start"] = {"t_start_s": t, "bonds_held": held, "held_adhesion_N": HELD}
    return runner
