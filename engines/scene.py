"""Glue between a thin scene script and the engines: parse, validate, build, run.

A scene script names its parameters and composes engines; everything else
(input checking, the stable time step, outputs, restart) happens here, in this
order, so that bad input never starts a run:

1. parse ``key=value`` words / the yade-batch line (unknown, mistyped or
   out-of-range values stop with one line naming the parameter, exit 2);
2. check consistency (block at least one particle, floor springs, dt against the
   stable limit computed from the packing's stiffness matrix);
3. check the output folder: a non-empty folder that holds no run of this
   project is refused, and on ``restart=1`` the checkpoint must match the
   parameters -- still before anything is written or deleted;
4. create the output folder (manifest ``running``), import YADE, build, bond;
5. run, write the summary, mark the manifest ``complete``.

The automatic time step is ``dt_safety`` x the stable limit rounded *down* to
``DT_DIGITS`` significant digits: the limit comes from an eigenvalue whose last
bits depend on the CPU's BLAS/LAPACK kernels (AVX-512 or not), and the rounding
keeps those bits out of the run, so one seed gives one trajectory on any x86-64.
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


DT_DIGITS = 3                  # significant digits kept of the automatic dt (rounded down)
BYTES_PER_PARTICLE = {2: 24e3, 3: 48e3}   # peak memory per particle, bonds included [B]
BYTES_BASE = 150e6             # YADE, numpy and scipy loaded [B]
# (measured with /usr/bin/time on block.py, t_end=1e-3: 2D 11,500 / 23,000 particles 390 / 639 MB,
#  3D 11,040 particles 627 MB; the constants round those slopes up)


def round_down(x, digits=DT_DIGITS):
    """x rounded towards zero to ``digits`` significant decimal digits (x > 0)."""
    e = math.floor(math.log10(x)) - (digits - 1)
    m = math.floor(x / 10.0 ** e * (1 + 1e-12))      # (1 + 1e-12): 1.2e-4 stays 1.2e-4
    return float(f"{m}e{e}")


def memory_available():
    """Bytes this machine can give a run now (MemAvailable of /proc/meminfo)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def check_size(vals):
    """Refuse a block whose particle count or memory estimate exceeds the machine."""
    counts = lattice.lattice_counts((vals["Lx"], vals["Ly"], vals["Lz"]), vals["a"], vals["dim"])
    names = ("Lx", "Ly", "Lz") if vals["dim"] == 3 else ("Lx", "Lz")
    for name, c in zip(("Lx", "Ly", "Lz"), counts):
        if c < 1:
            raise P.ParamError(name, f"block of {vals[name]:g} m is smaller than one particle "
                                     f"(a={vals['a']:g} m)")
    n = math.prod(counts)
    need = BYTES_BASE + BYTES_PER_PARTICLE[vals["dim"]] * n
    have = memory_available()
    given = ", ".join(f"{k}={vals[k]:g}" for k in names + ("a",))
    if n > 2 ** 31 - 16:
        raise P.ParamError(names[0], f"{given} makes {n:.3g} particles, more than YADE can number")
    if have is not None and need > have:
        raise P.ParamError(names[0], f"{given} makes {n:.3g} particles, about {need / 2 ** 30:.3g} GiB, more than "
                                     f"the {have / 2 ** 30:.3g} GiB this machine has available")
    return n


def has_creep(vals):
    """A scene has creep if it says so (``creep=1``) or always has it (lists CREEP only)."""
    return bool(vals.get("creep", "A" in vals))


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
    return creep.install(sim, v["A"], v["melt_period"], v["refreeze_rate"], melt=v["melt"],
                         mode=v["creep_mode"], seed=v["seed"], A_phys=v["A_phys"], melt_mode=v["melt_mode"],
                         volume=v.get("relax_volume", "linear"), break_stretch=v.get("relax_break_stretch", 0.0),
                         fracture=v.get("creep_fracture", "pass"), flip=v.get("relax_flip", 0.0))


class Setup:
    """Everything computed before YADE starts (pure numpy)."""

    def __init__(self, vals):
        self.vals = vals
        jit = vals["jitter"] if vals["packing"] == "amorphous" else 0.0
        size = (vals["Lx"], vals["Ly"], vals["Lz"])
        check_size(vals)
        self.check_consistency(vals)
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
            self.dt = round_down(vals["dt_safety"] * self.dt_limit)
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
        if vals["t_end"] / self.dt > 5e8:
            raise P.ParamError("t_end", f"needs {vals['t_end'] / self.dt:.3g} steps (more than 5e8)")

    @staticmethod
    def check_consistency(vals):
        """Checks between parameters that need no packing (scene-level ones included)."""
        if vals.get("prestress", "none") != "none" and vals["packing"] != "regular":
            raise P.ParamError("prestress", "a cryostatic prestress needs the regular lattice (packing=regular)")
        if vals.get("prestress", "none") != "none" and vals["tilt"] != 0.0:
            raise P.ParamError("prestress", "a cryostatic prestress needs untilted gravity (tilt=0)")
        if has_water(vals) and vals["tilt"] != 0.0:
            raise P.ParamError("tilt", "water needs untilted gravity (tilt=0): the water surface is horizontal")
        if has_creep(vals):
            from . import creep
            creep.check_params(vals)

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


def prepare(scene, table, argv=None, check=None):
    """Every check of a run, before anything is written or deleted: the parameters,
    their consistency (``check(vals)``: the scene's own), the block's size, the
    stable time step, the output folder and, on restart, the checkpoint.
    Returns (runner, setup, checkpoint state or None); raises ParamError."""
    vals, given = P.parse(table, argv)
    if check:
        check(vals)
    setup = Setup(vals)
    run = R.Runner(scene, table, vals, given, root_dir())
    st = run.check_output()
    return run, setup, st


def main(scene, table, compose=None, summarize=None, argv=None, check=None):
    """Run a scene.  ``check(vals)`` raises ParamError for the scene's own
    inconsistent input; ``compose(sim)`` adds the scene's engines (and measures)
    after the block is built; ``summarize(sim)`` fills sim.runner.summary."""
    try:
        run, setup, st = prepare(scene, table, argv, check)
    except P.ParamError as e:
        P.fail(e)
    sim = Sim(run, setup)
    vals = setup.vals
    if st is not None:
        run.restore_outputs(st)
        sim.resumed = run.resumed = True
        sim.resume(st, compose)
    else:
        run.prepare_output()
        sim.start(compose)
    lo, hi, extent = setup.domain()
    run.domain_extent = extent
    run.run(setup.dt, engines_state=sim.engines_state, domain=(lo, hi), restarted=st is not None)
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
        self.resumed = False       # True while resuming from a checkpoint (restart=1 with one)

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
        O.load(os.path.join(self.runner.out, st["scene_file"]))
        self.O = O
        n = self.setup.packing.n
        law = [e for e in O.engines if getattr(e, "label", "") == "iloop"][0].lawDispatcher.functors[0]
        newton = [e for e in O.engines if getattr(e, "label", "") == "newton"][0]
        ip2 = [e for e in O.engines if getattr(e, "label", "") == "iloop"][0].physDispatcher.functors[0]
        self.h = {"ids": np.arange(n), "mass": np.array([O.bodies[i].state.mass for i in range(n)]),
                  "radius": np.array([O.bodies[i].shape.radius for i in range(n)]), "law": law,
                  "newton": newton, "ip2": ip2}
        self._bind()
        self.runner.info = st["info"]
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
