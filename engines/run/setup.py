"""What a run computes before YADE starts (pure numpy): the packing, the micro
parameters, the stable time step and the box the run must stay in.

The automatic time step is ``dt_safety`` x the stable limit rounded *down* to
``DT_DIGITS`` significant digits: the limit comes from an eigenvalue whose last
bits depend on the CPU's BLAS/LAPACK kernels (AVX-512 or not), and the rounding
keeps those bits out of the run, so one seed gives one trajectory on any x86-64.
"""
import math

import numpy as np

from ..model import front, ice, lattice, material
from . import checks
from .params import has_water

DT_DIGITS = 3                  # significant digits kept of the automatic dt (rounded down)


def round_down(x, digits=DT_DIGITS):
    """x rounded towards zero to ``digits`` significant decimal digits (x > 0)."""
    e = math.floor(math.log10(x)) - (digits - 1)
    m = math.floor(x / 10.0 ** e * (1 + 1e-12))      # (1 + 1e-12): 1.2e-4 stays 1.2e-4
    return float(f"{m}e{e}")


class Setup:
    """Everything computed before YADE starts (pure numpy)."""

    def __init__(self, vals):
        self.vals = vals
        jit = vals["jitter"] if vals["packing"] == "amorphous" else 0.0
        size = (vals["Lx"], vals["Ly"], vals["Lz"])
        checks.check_size(vals)
        checks.check_consistency(vals)
        self.packing = lattice.build_packing(size, vals["a"], vals["dim"], jitter=jit, seed=vals["seed"])
        if vals.get("notch_depth", 0.0) > 0:      # waterline notch in the front face (calving)
            cut = front.notch_mask(self.packing.pos, vals["a"], vals["water_level"], vals["notch_depth"],
                                   vals["notch_height"])
            self.packing = lattice.subset(self.packing, ~cut)
        # bonds cut before t = 0 by a surface crevasse (calving), as (i, j) pairs
        self.cut_bonds = self.packing.bonds[front.crevasse_mask(self.packing.pos, self.packing.bonds, vals["a"],
                                                                vals.get("crevasse_x", 0.0),
                                                                vals.get("crevasse_depth", 0.0))]
        self.micro = material.micro_params(vals["E"], vals["rho"] * vals.get("mass_scale", 1.0), vals["a"], vals["eps_c"], vals["dim"],
                                           vals["shear_ratio"], vals["alpha_kr"], vals["shear_strength_ratio"],
                                           jitter=jit)
        checks.check_floor(vals, self.micro)
        self.dt_limit = ice.stable_timestep(self.packing, self.micro, vals)
        if vals.get("dashpot", False) and vals["contact_damping"] > 0:
            # explicit dashpots: the damping part M^-1 C has eigenvalues below 2 N_b c / m
            # (N_b bonds per particle), stable while dt lambda_max < 2 -> dt < m / (N_b c)
            nb = 6 if vals["dim"] == 2 else 12
            self.dt_limit = min(self.dt_limit, self.micro.mass / (nb * vals["contact_damping"]))
        self.dt = round_down(vals["dt_safety"] * self.dt_limit) if vals["dt"] == 0.0 else vals["dt"]
        checks.check_dt(vals, self.dt, self.dt_limit)
        if vals["local_damping"] >= 0:
            self.damping = vals["local_damping"]
        elif vals.get("dashpot", False):
            self.damping = 0.0          # C' acts as a dashpot on relative velocities instead
        else:
            # from the ice's own mass: under mass scaling the local damping (a fraction of the force) keeps the
            # damping ratio of the unscaled particle
            self.damping = material.local_damping_from_contact_damping(vals["contact_damping"], self.micro.kn,
                                                                       self.micro.mass / vals.get("mass_scale", 1.0))

    def floor_top(self):
        """z of the floor's top [m]: the lowest particle bottom at start, less the bed drop's depth
        where the floor continues lower (``bed_drop_x``); None without a floor.  The lowest point
        gravity can bring a particle to (the guard's available energy)."""
        v = self.vals
        if v["floor"] == "none":
            return None
        z = float((self.packing.pos[:, 2] - self.micro.radius).min())
        return z - v["bed_drop_depth"] if v.get("bed_drop_x", 0.0) > 0 else z

    def domain(self):
        """Box no particle may leave, and the height over which gravity can do work.

        The block grown by 5 block sizes on every side; below, a floor stops the
        block (nothing may sink more than a tenth of the block size or two
        particle diameters into it); only a block with neither floor nor water
        may fall freely, by 1/2 g t_end^2.  (A free-fall allowance on a floored
        block would make the bound of a long run meaningless.)  A bed
        (``bed_length``, slope scene) extends the box downslope to its end plus
        one block size, so that debris may run out over all of it; a bed drop
        (``bed_drop_x``, calving) lowers the bottom by ``bed_drop_depth``."""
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
            if v.get("bed_drop_x", 0.0) > 0:      # the floor in front of the bed drop lies lower
                lo[2] -= v["bed_drop_depth"]
        else:
            lo[2] -= fall
        if v["dim"] == 2:
            lo[1], hi[1] = -1e-6 + pos[:, 1].min(), 1e-6 + pos[:, 1].max()
        return lo, hi, float(hi[2] - lo[2])
