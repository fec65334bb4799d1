"""Glue between a scene script and the engines: parse, check, build, run.

A scene script names its parameters (``TABLE``) and writes, as functions of the
live simulation ``sim``, what YADE's own examples write at the top level:

* ``build(sim)``: the scene's own bodies, boundary conditions and measures, after
  the block is built and bonded;
* ``engines(sim)``: the engine list in the order YADE runs it every step (the
  block's ``ForceResetter``, collider, interaction loop and integrator from
  ``sim.block``, and the scene's Python engines as ``PyRunner`` s);
* ``summarize(sim)``: the scene's results, into ``summary.json``.

Everything else happens here, in this order, so that bad input never starts a run:

1. parse ``key=value`` words / the yade-batch line (unknown, mistyped or
   out-of-range values stop with one line naming the parameter, exit 2);
2. check consistency (engines/run/checks.py and the scene's ``check(vals)``), the
   block's size and the stable time step (engines/run/setup.py);
3. check the output folder: a non-empty folder that holds no run of this
   project is refused, and on ``restart=1`` the checkpoint must match the
   parameters -- still before anything is written or deleted;
4. create the output folder (manifest ``running``), import YADE, build, bond;
5. run, write the summary, mark the manifest ``complete``.
"""
import math
import os
import sys
import time
import types

import numpy as np

from ..model import calibration
from ..yade import block, env as yade_env
from . import params as P
from . import runner as R
from . import slots
from .params import has_water
from .setup import Setup

def root_dir():
    """The checkout's root folder (engines/run/ is two levels below it)."""
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def prepare(scene, table, argv=None, check=None):
    """Every check of a run, before anything is written or deleted: the parameters,
    their consistency (``check(vals)``: the scene's own), the block's size, the
    stable time step, the output folder and, on restart, the checkpoint.
    Returns (runner, setup, checkpoint state or None); raises ParamError."""
    vals, given = P.parse(table, argv)
    if check:
        check(vals)
    slots.count()                   # GLACIER_SLOTS, if set, must be readable before anything starts
    setup = Setup(vals)
    run = R.Runner(scene, table, vals, given, root_dir())
    st = run.check_output()
    return run, setup, st


def main(scene, table, engines, build=None, summarize=None, check=None, argv=None):
    """Run a scene.  ``check(vals)`` raises ParamError for the scene's own
    inconsistent input; ``build(sim)`` adds the scene's bodies, loads and measures
    after the block is bonded; ``engines(sim)`` returns the engine list in order;
    ``summarize(sim)`` fills sim.runner.summary.  Only this function exits: 2 on bad input,
    3 when the run went unstable."""
    try:
        run, setup, st = prepare(scene, table, argv, check)
    except P.ParamError as e:
        P.fail(e)
    # a CPU slot (engines/run/slots.py, make figures): waited for before anything is built or written
    slots.hold(run.root, None if run.quiet else lambda m: print(f"[{scene}] {m}", file=sys.stderr, flush=True))
    run.t0_wall = time.time()       # the run's wall time starts when it has its slot
    sim, domain = begin(run, setup, st, engines, build)
    try:
        run.run(setup.dt, engines_state=sim.engines_state, domain=domain, restarted=st is not None)
    except R.Unstable:
        sys.exit(R.EXIT_UNSTABLE)         # the manifest says failed, and why
    if summarize:
        summarize(sim)
    # the engines' counters at the end (passes, wall per pass, forces sent...): the reports the engines
    # put into info when they were built hold their configuration and zero counts (an engine without a
    # report, fracture_start, writes its own info when it acts)
    for name, e in sim.engines.items():
        if hasattr(e, "report"):
            run.info[name] = {**run.info.get(name, {}), **e.report()}
    run.finish()
    return sim


def begin(run, setup, st, engines, build=None):
    """After every check passed (``prepare``): write the ``running`` outputs, build and bond the
    block or resume from the checkpoint state ``st``, and install the scene's engines.  Returns
    (sim, domain): the live simulation, ready to step, and the box its particles must stay in."""
    sim = Sim(run, setup)
    if st is not None:
        run.restore_outputs(st)
        sim.resumed = run.resumed = True
        sim.resume(st, build, engines)
    else:
        run.prepare_output()
        sim.start(build, engines)
    lo, hi, extent = setup.domain()
    run.domain_extent = extent
    run.floor_top = setup.floor_top()
    return sim, (lo, hi)


class Sim:
    """The live simulation handed to scene hooks: Omega, engine handles, setup."""

    def __init__(self, runner, setup):
        self.runner = runner
        self.setup = setup
        self.vals = setup.vals
        self.engines = {}          # name -> object with state()/set_state() (for checkpoints)
        self.resumed = False       # True while resuming from a checkpoint (restart=1 with one)

    def _yade(self):
        yade = yade_env.load(self.vals["threads"])
        from yade import O
        return yade, O

    def start(self, build, engines):
        yade, O = self._yade()
        O.reset()
        O.dt = self.setup.dt
        self.O = O
        self.h = block.build(O, self.setup.packing, self.setup.micro, self.vals, self.setup.damping)
        nb = block.bond(O, self.h, self.setup.packing, self.vals["porosity"], self.vals["seed"],
                        self.vals["strength_weibull"], cut=self.setup.cut_bonds)
        v = self.vals
        if v.get("prestress", "none") == "cryostatic":
            water = has_water(v)
            self.runner.info["prestress_bond_force_max_N"] = block.prestress(
                O, self.h, self.setup.packing, v["rho"], v["g"], v["water_level"] if water else None,
                v["rho_w"] if water else 0.0)
        self._bind()
        r = self.runner
        r.info.update(dt_limit=self.setup.dt_limit, particles=self.setup.packing.n, bonds_initial=nb,
                      block_size_effective_m=self.setup.packing.size, local_damping=self.setup.damping,
                      micro=self.setup.micro.asdict(), total_mass_kg=r.total_mass,
                      p_wave_speed=math.sqrt(self.vals["E"] / (self.vals["rho"] * self.vals.get("mass_scale", 1.0))))
        f = calibration.porosity_factor(self.setup.packing.dim, v["porosity"])
        # the assembly's Young's modulus: E is the intact lattice's, and the porosity's broken bonds soften it
        # (data/porosity_modulus.json, make calibrate-porosity; None beyond the porosities measured there)
        r.info["E_assembly_Pa"] = None if f is None else float(f"{v['E'] * f:.4g}")
        mp = self.setup.micro
        r.info["bond_energy_max_J"] = nb * 0.5 * mp.break_force ** 2 * (
            1.0 / mp.kn + (self.vals["shear_strength_ratio"] ** 2 / mp.ks if mp.ks > 0 else 0.0))
        m = self.vals["strength_weibull"]
        if m > 0:    # mean square of the strength factors
            r.info["bond_energy_max_J"] *= math.gamma(1 + 2 / m) / math.gamma(1 + 1 / m) ** 2
        # energy stored by a prestress is released too
        r.info["prestress_energy_max_J"] = nb * 0.5 * r.info.get("prestress_bond_force_max_N", 0.0) ** 2 / mp.kn
        r.info["bond_energy_max_J"] += r.info["prestress_energy_max_J"]
        if build:
            build(self)
        self.set_engines(engines(self))
        r.write_manifest()

    def resume(self, st, build, engines):
        yade, O = self._yade()
        O.load(os.path.join(self.runner.out, st["scene_file"]))
        self.O = O
        n = self.setup.packing.n
        labelled = {getattr(e, "label", ""): e for e in O.engines}
        iloop = labelled["iloop"]
        self.h = {"ids": np.arange(n), "mass": np.array([O.bodies[i].state.mass for i in range(n)]),
                  "radius": np.array([O.bodies[i].shape.radius for i in range(n)]),
                  "law": iloop.lawDispatcher.functors[0], "ip2": iloop.physDispatcher.functors[0],
                  "resetter": O.engines[0], "collider": labelled["collider"], "iloop": iloop,
                  "newton": labelled["newton"]}
        self._bind()
        self.runner.info = st["info"]
        if build:
            build(self)
        self.set_engines(engines(self))
        for name, s in st.get("engines", {}).items():
            self.engines[name].set_state(s)
        self.runner.write_manifest()

    def _bind(self):
        h = self.h
        self.runner.bind(self.O, h["law"], h["newton"], h["mass"], h["radius"], h["ids"])
        # the engines the block was bonded with, for the scene's engine list
        self.block = types.SimpleNamespace(resetter=h["resetter"], collider=h["collider"],
                                           interactions=h["iloop"], newton=h["newton"])

    def py_engine(self, engine, init_run=False):
        """Register a Python engine (an object with name, K, step(), state(), set_state())
        and return the YADE PyRunner that calls its step() every K steps.  PyRunner
        commands run in __main__, so the registry is bound there."""
        import __main__
        from yade.wrapper import PyRunner
        self.engines[engine.name] = engine
        __main__._ice_engines = self.engines
        return PyRunner(command=f"_ice_engines['{engine.name}'].step()", iterPeriod=engine.K, initRun=init_run,
                        label=engine.name)

    def set_engines(self, engines):
        """Make ``engines`` (None entries left out) YADE's engine list.  After a restart the
        saved scene brings its own engine objects back; the scene's list must then name
        the same engines in the same order."""
        engines = [e for e in engines if e is not None]
        if not self.resumed:
            self.O.engines = engines
            return
        key = lambda e: (type(e).__name__, getattr(e, "label", ""))  # noqa: E731
        want, have = [key(e) for e in engines], [key(e) for e in self.O.engines]
        if want != have:
            raise RuntimeError(f"the checkpoint's engine list {have} is not the scene's {want}")

    def engines_state(self):
        return {name: e.state() for name, e in self.engines.items()}
