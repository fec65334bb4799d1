"""Glue between a thin scene script and the engines: parse, validate, build, run.

A scene script names its parameters and composes engines; everything else
(input checking, the stable time step, outputs, restart) happens here, in this
order, so that bad input never starts a run:

1. parse ``key=value`` words / the yade-batch line (unknown, mistyped or
   out-of-range values stop with one line naming the parameter, exit 2);
2. check consistency (block at least one particle, floor springs, dt against the
   stable limit computed from the packing's stiffness matrix);
3. create the output folder (manifest ``running``), import YADE, build, bond;
4. run, write the summary, mark the manifest ``complete``.
"""
import math
import os
import sys

import numpy as np

from . import ice, lattice, material
from . import params as P
from . import runner as R
from . import yade_env

RUN = ["out", "seed", "t_end", "dt", "dt_safety", "allow_unstable_dt", "record_every", "check_every",
       "snapshots", "vtk", "checkpoint_every", "restart", "threads"]
BLOCK = ["dim", "Lx", "Ly", "Lz", "a", "packing", "jitter", "porosity", "strength_weibull"]
ICE = ["E", "rho", "eps_c", "shear_ratio", "alpha_kr", "shear_strength_ratio", "friction",
       "contact_damping", "local_damping", "damp_gravity", "prestress", "dashpot"]
ENV = ["g", "tilt", "floor", "floor_friction", "floor_kn", "floor_ks"]
CREEP = ["A", "A_phys", "creep_mode", "melt_period", "refreeze_rate", "melt", "melt_mode", "creep_fracture"]
WATER = ["water_level", "rho_w", "drag_cd", "air_drag", "water_period"]


def has_water(vals):
    """A scene has water if it says so (``water=1``) or always has it (lists WATER only)."""
    return bool(vals.get("water", "water_level" in vals))


def add_dashpot(sim):
    """Install the contact dashpot (C' on relative velocities) if the scene asks for it."""
    if sim.vals.get("dashpot", False) and sim.vals["contact_damping"] > 0:
        from . import dashpot
        return dashpot.install(sim, sim.vals["contact_damping"])
    return None


def add_water(sim):
    """Install the buoyancy/drag engine with the scene's water parameters."""
    from . import water
    return water.install(sim)


def add_creep(sim):
    """Install the creep engine with the scene's creep parameters."""
    from . import creep
    v = sim.vals
    try:
        return creep.install(sim, v["A"], v["melt_period"], v["refreeze_rate"], melt=v["melt"],
                             mode=v["creep_mode"], seed=v["seed"], A_phys=v["A_phys"], melt_mode=v["melt_mode"],
                             volume=v.get("relax_volume", "linear"), break_stretch=v.get("relax_break_stretch", 0.0),
                             fracture=v.get("creep_fracture", "pass"), flip=v.get("relax_flip", 0.0))
    except ValueError as e:
        P.fail(P.ParamError(*e.args[0]))


class Setup:
    """Everything computed before YADE starts (pure numpy)."""

    def __init__(self, vals):
        self.vals = vals
        jit = vals["jitter"] if vals["packing"] == "amorphous" else 0.0
        size = (vals["Lx"], vals["Ly"], vals["Lz"])
        counts = lattice.lattice_counts(size, vals["a"], vals["dim"])
        for name, c in zip(("Lx", "Ly", "Lz"), counts):
            if c < 1:
                raise P.ParamError(name, f"block of {vals[name]:g} m is smaller than one particle "
                                         f"(a={vals['a']:g} m)")
        self.packing = lattice.build_packing(size, vals["a"], vals["dim"], jitter=jit, seed=vals["seed"])
        self.micro = material.micro_params(vals["E"], vals["rho"], vals["a"], vals["eps_c"], vals["dim"],
                                           vals["shear_ratio"], vals["alpha_kr"], vals["shear_strength_ratio"],
                                           jitter=jit)
        try:
            ice.check_floor(vals, self.micro)
        except ValueError as e:
            raise P.ParamError(*e.args[0]) from None
        self.dt_limit = ice.stable_timestep(self.packing, self.micro, vals)
        if vals.get("dashpot", False) and vals["contact_damping"] > 0:
            # explicit dashpots: the damping part M^-1 C has eigenvalues below 2 N_b c / m
            # (N_b bonds per particle), stable while dt lambda_max < 2 -> dt < m / (N_b c)
            nb = 6 if vals["dim"] == 2 else 12
            self.dt_limit = min(self.dt_limit, self.micro.mass / (nb * vals["contact_damping"]))
        if vals["dt"] == 0.0:
            self.dt = vals["dt_safety"] * self.dt_limit
        else:
            self.dt = vals["dt"]
            if self.dt > self.dt_limit and not vals["allow_unstable_dt"]:
                raise P.ParamError("dt", f"{self.dt:.3g} s is above the stable limit {self.dt_limit:.3g} s "
                                         "(pass allow_unstable_dt=1 to run it anyway)")
        if vals["local_damping"] >= 0:
            self.damping = vals["local_damping"]
        elif vals.get("dashpot", False):
            self.damping = 0.0          # C' acts as a dashpot on relative velocities instead
        else:
            self.damping = material.local_damping_from_contact_damping(vals["contact_damping"], self.micro.kn,
                                                                       self.micro.mass)
        if vals.get("prestress", "none") != "none" and vals["packing"] != "regular":
            raise P.ParamError("prestress", "a cryostatic prestress needs the regular lattice (packing=regular)")
        if vals.get("prestress", "none") != "none" and vals["tilt"] != 0.0:
            raise P.ParamError("prestress", "a cryostatic prestress needs untilted gravity (tilt=0)")
        if has_water(vals) and vals["tilt"] != 0.0:
            raise P.ParamError("tilt", "water needs untilted gravity (tilt=0): the water surface is horizontal")
        if vals.get("relax_volume") == "area" and vals["dim"] != 2:
            raise P.ParamError("relax_volume", "area is implemented for 2D (dim=2) only")
        if vals["t_end"] / self.dt > 5e8:
            raise P.ParamError("t_end", f"needs {vals['t_end'] / self.dt:.3g} steps (more than 5e8)")

    def domain(self):
        """Box no particle may leave, and the height over which gravity can do work.

        The block grown by 5 block sizes on every side; below, a floor stops the
        block (nothing may sink more than a tenth of the block size or two
        particle diameters into it); only a block with neither floor nor water
        may fall freely, by 1/2 g t_end^2.  (A free-fall allowance on a floored
        block would make the bound of a long run meaningless.)  A bed
        (``bed_length``, slope scene) extends the box downslope to its end plus
        one block size, so that debris may run out over all of it."""
        v = self.vals
        pos = self.packing.pos
        lo, hi = pos.min(0), pos.max(0)
        L = float(np.max(hi - lo)) + self.packing.a
        free = v["floor"] == "none" and not has_water(v)
        fall = 0.5 * v["g"] * v["t_end"] ** 2 if free else 0.0
        m = 5.0 * L
        x0 = float(lo[0])
        lo, hi = lo - m, hi + m
        if "bed_length" in v:
            hi[0] = max(hi[0], x0 + v["bed_length"] + L)
        if v["floor"] != "none":
            lo[2] = pos[:, 2].min() - 0.5 * self.packing.a - max(2.0 * self.packing.a, 0.1 * L)
        else:
            lo[2] -= fall
        if v["dim"] == 2:
            lo[1], hi[1] = -1e-6 + pos[:, 1].min(), 1e-6 + pos[:, 1].max()
        return lo, hi, float(hi[2] - lo[2])


def root_dir():
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main(scene, table, compose=None, summarize=None, argv=None):
    """Run a scene.  ``compose(sim)`` adds the scene's engines (and measures)
    after the block is built; ``summarize(sim)`` fills sim.runner.summary."""
    try:
        vals, given = P.parse(table, argv)
        setup = Setup(vals)
    except P.ParamError as e:
        P.fail(e)
    run = R.Runner(scene, table, vals, given, root_dir())
    sim = Sim(run, setup)
    if vals["restart"]:
        try:
            st = run.load_checkpoint()
        except P.ParamError as e:
            P.fail(e)
        sim.resume(st, compose)
    else:
        run.prepare_output()
        sim.start(compose)
    lo, hi, extent = setup.domain()
    run.domain_extent = extent
    run.run(setup.dt, engines_state=sim.engines_state, domain=(lo, hi), restarted=vals["restart"])
    if summarize:
        summarize(sim)
    run.finish()
    return sim


class Sim:
    """The live simulation handed to scene hooks: Omega, engine handles, setup."""

    def __init__(self, runner, setup):
        self.runner = runner
        self.setup = setup
        self.vals = setup.vals
        self.engines = {}          # name -> object with state()/set_state() (for checkpoints)

    def _yade(self):
        yade = yade_env.load(self.vals["threads"])
        from yade import O
        return yade, O

    def start(self, compose):
        yade, O = self._yade()
        O.reset()
        O.dt = self.setup.dt
        self.O = O
        self.h = ice.build(O, self.setup.packing, self.setup.micro, self.vals, self.setup.damping)
        nb = ice.bond(O, self.h, self.setup.packing, self.vals["porosity"], self.vals["seed"],
                      self.vals["strength_weibull"])
        v = self.vals
        if v.get("prestress", "none") == "cryostatic":
            water = has_water(v)
            self.runner.info["prestress_bond_force_max_N"] = ice.prestress(
                O, self.h, self.setup.packing, v["rho"], v["g"], v["water_level"] if water else None,
                v["rho_w"] if water else 0.0)
        self._bind()
        r = self.runner
        r.info.update(dt_limit=self.setup.dt_limit, particles=self.setup.packing.n, bonds_initial=nb,
                      block_size_effective_m=self.setup.packing.size, local_damping=self.setup.damping,
                      micro=self.setup.micro.asdict(), total_mass_kg=r.total_mass,
                      p_wave_speed=math.sqrt(self.vals["E"] / self.vals["rho"]))
        mp = self.setup.micro
        r.info["bond_energy_max_J"] = nb * 0.5 * mp.break_force ** 2 * (
            1.0 / mp.kn + (self.vals["shear_strength_ratio"] ** 2 / mp.ks if mp.ks > 0 else 0.0))
        m = self.vals["strength_weibull"]
        if m > 0:    # mean square of the strength factors
            r.info["bond_energy_max_J"] *= math.gamma(1 + 2 / m) / math.gamma(1 + 1 / m) ** 2
        # energy stored by a prestress is released too
        r.info["bond_energy_max_J"] += nb * 0.5 * r.info.get("prestress_bond_force_max_N", 0.0) ** 2 / mp.kn
        if compose:
            compose(self)
        r.write_manifest()

    def resume(self, st, compose):
        yade, O = self._yade()
        O.load(os.path.join(self.runner.out, "checkpoint.yade.gz"))
        self.O = O
        n = self.setup.packing.n
        law = [e for e in O.engines if getattr(e, "label", "") == "iloop"][0].lawDispatcher.functors[0]
        newton = [e for e in O.engines if getattr(e, "label", "") == "newton"][0]
        ip2 = [e for e in O.engines if getattr(e, "label", "") == "iloop"][0].physDispatcher.functors[0]
        self.h = {"ids": np.arange(n), "mass": np.array([O.bodies[i].state.mass for i in range(n)]),
                  "radius": np.array([O.bodies[i].shape.radius for i in range(n)]), "law": law,
                  "newton": newton, "ip2": ip2}
        self._bind()
        import json
        with open(os.path.join(self.runner.out, "manifest.json")) as f:
            self.runner.info = json.load(f)["info"]
        if compose:
            compose(self)
        for name, s in st.get("engines", {}).items():
            self.engines[name].set_state(s)
        self.runner.write_manifest()

    def _bind(self):
        h = self.h
        self.runner.bind(self.O, h["law"], h["newton"], h["mass"], h["radius"], h["ids"])

    def add_engine(self, engine, init_run=False):
        """Register a Python engine (an object with name, K, step(), state(), set_state())
        and run its step() every K steps from a YADE PyRunner.  PyRunner commands run in
        __main__, so the registry is bound there; after a restart the PyRunner comes back
        with the saved scene and is not added again."""
        import __main__
        self.engines[engine.name] = engine
        __main__._ice_engines = self.engines
        if not any(getattr(e, "label", "") == engine.name for e in self.O.engines):
            from yade.wrapper import PyRunner
            self.O.engines = self.O.engines + [PyRunner(command=f"_ice_engines['{engine.name}'].step()",
                                                        iterPeriod=engine.K, initRun=init_run,
                                                        label=engine.name)]
        return engine

    def engines_state(self):
        return {name: e.state() for name, e in self.engines.items()}
