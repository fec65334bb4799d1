"""Every consistency check of a run's parameters, before anything is written or deleted.

Each check raises :class:`engines.run.params.ParamError` naming the parameter.  The
parser (engines/run/params.py) has already checked each value's type and range;
these are the checks between parameters, and against the machine.
"""
import math

from ..model import calibration, lattice
from .params import ParamError, has_creep, has_water

BYTES_PER_PARTICLE = {2: 24e3, 3: 48e3}   # peak memory per particle, bonds included [B]
BYTES_BASE = 150e6             # YADE, numpy and scipy loaded [B]
# (measured with /usr/bin/time on block.py, t_end=1e-3: 2D 11,500 / 23,000 particles 390 / 639 MB,
#  3D 11,040 particles 627 MB; the constants round those slopes up)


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
    """Refuse a block whose particle count or memory estimate exceeds the machine.  Returns the count."""
    counts = lattice.lattice_counts((vals["Lx"], vals["Ly"], vals["Lz"]), vals["a"], vals["dim"])
    names = ("Lx", "Ly", "Lz") if vals["dim"] == 3 else ("Lx", "Lz")
    for name, c in zip(("Lx", "Ly", "Lz"), counts):
        if c < 1:
            raise ParamError(name, f"block of {vals[name]:g} m is smaller than one particle (a={vals['a']:g} m)")
    n = math.prod(counts)
    need = BYTES_BASE + BYTES_PER_PARTICLE[vals["dim"]] * n
    have = memory_available()
    given = ", ".join(f"{k}={vals[k]:g}" for k in names + ("a",))
    if n > 2 ** 31 - 16:
        raise ParamError(names[0], f"{given} makes {n:.3g} particles, more than YADE can number")
    if have is not None and need > have:
        raise ParamError(names[0], f"{given} makes {n:.3g} particles, about {need / 2 ** 30:.3g} GiB, more than "
                                   f"the {have / 2 ** 30:.3g} GiB this machine has available")
    return n


def check_consistency(vals):
    """Checks between parameters that need no packing."""
    if vals.get("prestress", "none") != "none" and vals["packing"] != "regular":
        raise ParamError("prestress", "a cryostatic prestress needs the regular lattice (packing=regular)")
    if vals.get("prestress", "none") != "none" and vals["tilt"] != 0.0:
        raise ParamError("prestress", "a cryostatic prestress needs untilted gravity (tilt=0)")
    if has_water(vals) and vals["tilt"] != 0.0:
        raise ParamError("tilt", "water needs untilted gravity (tilt=0): the water surface is horizontal")
    if vals.get("mass_scale", 1.0) != 1.0:
        if vals.get("g", 0.0) != 0.0:
            raise ParamError("mass_scale", "mass scaling would scale the weight too: it needs g = 0")
        if vals.get("dashpot", False):
            raise ParamError("mass_scale", "mass scaling would weaken the dashpot C' against the inertia: use dashpot=0")
    if has_creep(vals):
        check_creep(vals)


def check_creep(vals):
    """Creep options that do not go together, and a calibrated mode without its constant."""
    dim = vals["dim"]
    if vals.get("relax_volume", "linear") in ("area", "isotropic") and dim != 2:
        raise ParamError("relax_volume", f"{vals['relax_volume']} is implemented for 2D (dim=2) only")
    if vals.get("relax_flip", 0.0) > 0 and (dim != 2 or vals["melt_mode"] != "relax"):
        raise ParamError("relax_flip", "flips are implemented for 2D (dim=2) relax mode only")
    if vals.get("creep_read", "yade") == "kinematic" and (dim != 2 or vals.get("creep_fracture", "pass") != "pass"):
        raise ParamError("creep_read", "kinematic is implemented for 2D (dim=2) with creep_fracture=pass only")
    energy = vals.get("melt_energy", "full")
    porosity = vals.get("porosity", 0.0)
    if vals["creep_mode"] == "calibrated" and calibration.creep_constant(dim, energy, porosity) is None:
        raise ParamError("creep_mode", f"no creep calibration for {dim}D, melt_energy={energy}, porosity={porosity:g} "
                                       "(data/calibration.json up to porosity 0.01, make calibrate-creep; data/creep_porosity.json "
                                       "beyond, make calibrate-creep-porous; or use creep_mode=raw)")


def check_floor(vals, micro):
    """Soft-floor springs stiffer than twice a bond would set the time step, not the ice."""
    if vals["floor"] == "soft":
        if vals["floor_kn"] >= 2 * micro.kn:
            raise ParamError("floor_kn", f"must be below twice the bond stiffness ({2 * micro.kn:.3g} N/m)")
        if vals["floor_ks"] >= 2 * micro.ks:
            raise ParamError("floor_ks", f"must be below twice the bond shear stiffness ({2 * micro.ks:.3g} N/m)")
        # softer contacts (engines/yade/contacts.py): a new ice-floor contact needs a floor material
        # that YADE's series rule can still bring to floor_kn, floor_ks
        r = vals.get("contact_stiffness", 1.0)
        for name, k in (("floor_kn", micro.kn), ("floor_ks", micro.ks)):
            if r < 1 and vals[name] >= 2 * r * k:
                need = vals[name] / (2 * k)
                raise ParamError("contact_stiffness", f"{r:g} is too soft for the floor's {name} = {vals[name]:g} N/m "
                                 f"(twice the contact stiffness must exceed it: contact_stiffness > {need:.3g})")


def check_bed(vals, L):
    """The slope's bed: a floor under it, anchors inside it, longer than the block of length L [m]."""
    if vals["floor"] == "none":
        raise ParamError("floor", "the slope needs a bed (rigid, frictionless or soft)")
    if vals["anchor_top"] > L:
        raise ParamError("anchor_top", f"{vals['anchor_top']:g} m is longer than the block ({L:g} m)")
    ex = vals["anchors"]
    if len(ex) % 2:
        raise ParamError("anchors", "needs pairs x0,x1 (an even number of values)")
    for k in range(0, len(ex), 2):
        a, b = ex[k], ex[k + 1]
        if not a < b:
            raise ParamError("anchors", f"interval [{a:g}, {b:g}] m is empty or reversed")
        if a < 0 or b > vals["bed_length"]:
            raise ParamError("anchors", f"interval [{a:g}, {b:g}] m lies outside the bed "
                                        f"[0, {vals['bed_length']:g}] m")
    if vals["bed_length"] < L:
        raise ParamError("bed_length", f"{vals['bed_length']:g} m is shorter than the block ({L:g} m)")


def check_dt(vals, dt, dt_limit):
    """An explicit dt above the stable limit runs only on request."""
    if dt > dt_limit and not vals["allow_unstable_dt"]:
        raise ParamError("dt", f"{dt:.3g} s is above the stable limit {dt_limit:.3g} s "
                               "(pass allow_unstable_dt=1 to run it anyway)")
    if vals["t_end"] / dt > 5e8:
        raise ParamError("t_end", f"needs {vals['t_end'] / dt:.3g} steps (more than 5e8)")
