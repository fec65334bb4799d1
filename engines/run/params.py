"""Every parameter of every scene: one definition each, with unit, default, valid
range and source.  Scenes select the ones they use (and may change a default,
which is then recorded in the manifest) and parse them from

* ``key=value`` command-line words (``/usr/bin/python3 scene.py k=v`` or
  ``yade -n -x scene.py k=v``), or
* the line of a yade-batch table named by ``$YADE_BATCH`` (``table:line``).

Bad input never runs: :class:`ParamError` names the parameter, and
:func:`fail` prints one line and exits with status 2.
"""
import ast
import math
import os
import shlex
import sys
from dataclasses import dataclass


class ParamError(Exception):
    def __init__(self, name, msg):
        super().__init__(f"parameter '{name}': {msg}")
        self.name = name


@dataclass
class Param:
    name: str
    kind: type            # float, int, bool, str, list (of floats)
    default: object
    unit: str
    doc: str
    source: str
    lo: float = None      # inclusive bounds unless lo_open/hi_open
    hi: float = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple = None

    def range_text(self):
        if self.choices:
            return "one of " + ", ".join(map(str, self.choices))
        if self.lo is None and self.hi is None:
            return "any"
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return ("(" if self.lo_open else "[") + lo + ", " + hi + (")" if self.hi_open else "]")

    def convert(self, raw):
        v = raw
        if isinstance(raw, str):
            try:
                v = ast.literal_eval(raw)
            except (ValueError, SyntaxError):
                v = raw
        k = self.kind
        try:
            if k is bool:
                if isinstance(v, str) and v.lower() in ("true", "yes", "on"):
                    v = True
                elif isinstance(v, str) and v.lower() in ("false", "no", "off"):
                    v = False
                if v in (0, 1) and not isinstance(v, float):
                    v = bool(v)
                if not isinstance(v, bool):
                    raise TypeError
            elif k is int:
                if isinstance(v, bool) or not isinstance(v, int):
                    raise TypeError
            elif k is float:
                if isinstance(v, str) and v.lower() in ("nan", "inf", "-inf", "+inf"):
                    v = float(v)
                if isinstance(v, bool) or not isinstance(v, (int, float)):
                    raise TypeError
                v = float(v)
                if not math.isfinite(v):
                    raise ParamError(self.name, f"must be a finite number (got {raw})")
            elif k is str:
                v = str(v)
                if not v:
                    raise ParamError(self.name, "must not be empty")
            elif k is list:
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    v = [v]
                if not isinstance(v, (list, tuple)) or not all(
                        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v):
                    raise TypeError
                v = [float(x) for x in v]
        except TypeError:
            raise ParamError(self.name, f"expected {k.__name__}, got {raw!r}") from None
        self.check(v)
        return v

    def check(self, v):
        if self.choices is not None and v not in self.choices:
            raise ParamError(self.name, f"must be {self.range_text()} (got {v!r})")
        vals = v if isinstance(v, list) else [v]
        for x in vals:
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                continue
            bad = ((self.lo is not None and (x < self.lo or (self.lo_open and x == self.lo))) or
                   (self.hi is not None and (x > self.hi or (self.hi_open and x == self.hi))))
            if bad:
                raise ParamError(self.name, f"{x:g} {self.unit} is outside the valid range {self.range_text()}")


def P(*args, **kw):
    p = Param(*args, **kw)
    REGISTRY[p.name] = p
    return p


REGISTRY = {}

# --- run control ------------------------------------------------------------
P("out", str, "", "-", "output folder (default runs/<scene>)", "choice")
P("seed", int, 1, "-", "seed of every random number in the run", "choice", lo=0, hi=2 ** 32 - 1)
P("t_end", float, 1.0, "s", "simulated time to run", "choice", lo=0, lo_open=True, hi=1e9)
P("dt", float, 0.0, "s", "time step; 0 = dt_safety x the stable limit (rounded down to 3 significant digits)",
  "choice", lo=0, hi=1.0)
P("dt_safety", float, 0.3, "-", "fraction of the stable limit used when dt=0",
  "choice (make stability)", lo=0, hi=1, lo_open=True)
P("allow_unstable_dt", bool, False, "-", "accept a dt above the stable limit (stability studies)", "choice")
P("record_every", float, 0.0, "s", "interval of timeseries rows; 0 = t_end/200", "choice", lo=0, hi=1e9)
P("check_every", int, 100, "steps", "period of the stability check and progress line", "choice", lo=1, hi=10 ** 6)
P("record_scan", str, "auto", "-", "how a record finds the intact bonds: auto follows those of the first record where "
  "nothing can bond a pair during the run (runner.bond_scan), full reads every interaction at every record",
  "choice", choices=("auto", "full"))
P("snapshots", list, [], "s", "times of particle/bond snapshots (t_end is always added)", "choice", lo=0, hi=1e9)
P("vtk", bool, False, "-", "also write VTK files (ParaView) at snapshot times", "choice")
P("checkpoint_every", float, 0.0, "s", "interval of checkpoints (0: only at the end)", "choice", lo=0, hi=1e9)
P("restart", bool, False, "-", "resume from the last checkpoint in out (same parameters, t_end may grow; "
  "with none yet, start again from t=0)", "choice")
P("threads", int, 1, "-", "OpenMP threads (1 = bit-reproducible)", "choice", lo=1, hi=64)
# --- geometry ---------------------------------------------------------------
P("dim", int, 2, "-", "2 = monolayer in the x-z plane (the paper), 3 = full 3D", "paper Sect. 2", choices=(2, 3))
P("Lx", float, 30.0, "m", "block length along x", "paper Fig. 2", lo=0, lo_open=True, hi=1e5)
P("Ly", float, 10.0, "m", "block width along y (3D only)", "choice", lo=0, lo_open=True, hi=1e5)
P("Lz", float, 30.0, "m", "block height along z", "paper Fig. 2", lo=0, lo_open=True, hi=1e5)
P("a", float, 1.0, "m", "particle diameter = lattice spacing", "paper Sect. 2 (about 1 m)",
  lo=0.01, hi=100)
P("packing", str, "regular", "-", "regular lattice or amorphous (jittered)", "paper Sect. 2",
  choices=("regular", "amorphous"))
P("jitter", float, 0.05, "-", "amorphous jitter amplitude as a fraction of a", "choice", lo=0, hi=0.1)
P("porosity", float, 0.0, "-", "fraction of bonds broken at start (HiDEM's porosity)", "HiDEM", lo=0, hi=1, hi_open=True)
# --- ice --------------------------------------------------------------------
P("E", float, 1e9, "Pa", "Young's modulus of the intact ice lattice (calibrated); a porosity > 0 softens the "
  "assembly below it (0.975 E at porosity 0.01, 0.748 E at 0.1 in 2D: data/porosity_modulus.json, the run's "
  "E_assembly_Pa)", "paper Sect. 2",
  lo=1e5, hi=1e12)
P("rho", float, 917.0, "kg/m^3", "bulk density of ice", "Cuffey & Paterson 2010; paper: 1000",
  lo=1.0, hi=1e4)
P("mass_scale", float, 1.0, "-", "inertial mass multiplier: the particles' masses and inertias are those of density "
  "rho * mass_scale, so the stable time step grows as sqrt(mass_scale); only without gravity (g = 0), where the density "
  "enters nothing but inertia, and only for quasi-static runs", "choice (mass scaling, a standard DEM device for "
  "quasi-static loading; glen_creep.py keeps the creep relaxation time at least 300 elastic response times)",
  lo=1, hi=1e6)
P("eps_c", float, 3e-4, "-", "fracture strain of a bond in tension", "paper Sect. 2: (1-5)e-4",
  lo=0, hi=0.1, lo_open=True)
P("shear_ratio", float, 1.0 / 13.0, "-", "bond shear/normal stiffness ks/kn (1/13 gives nu=0.3 in 2D)",
  "paper Sect. 2 (nu ~ 0.3)", lo=0, hi=1)
P("alpha_kr", float, 2.0, "-", "bending and twist stiffness kr = alpha_kr ks R^2", "YADE default", lo=0, hi=100)
P("shear_strength_ratio", float, 1.0, "-", "shear/normal breaking force of a bond", "choice (ice: similar "
  "tensile and shear strength)", lo=0, lo_open=True, hi=100)
P("friction", float, 0.5, "-", "ice-ice friction coefficient of unbonded contacts", "Schulson & Fortt 2012",
  lo=0, hi=10)
P("contact_damping", float, 1e5, "N s/m", "collision damping C' (mapped to YADE local damping)",
  "paper Sect. 2", lo=0, hi=1e12)
P("local_damping", float, -1.0, "-", "YADE local damping; -1 = derived from contact_damping", "choice",
  lo=-1, hi=1, hi_open=True)
P("damp_gravity", bool, False, "-", "local damping acts on the net force incl. gravity (no dead band around "
  "buoyant equilibrium; free fall slowed by 1-D)", "YADE NewtonIntegrator.dampGravity")
P("dashpot", bool, False, "-", "apply contact_damping C' as a dashpot on the relative velocity of touching "
  "pairs (engines/yade/dashpot.py, every step; see dashpot_mode) instead of local damping", "paper Sect. 2 (C' for collisions)")
P("dashpot_mode", str, "normal", "-", "what the dashpot damps: normal (the normal relative velocity) or full (the whole "
  "relative velocity, as Eq. 1 writes C' r_ij and HiDEM applies it: also damps shear between neighbours)",
  "paper Eq. 1; joeatodd/HiDEM", choices=("normal", "full"))
P("prestress", str, "none", "-", "initial stress: none (stress-free lattice) or cryostatic (-rho g depth, creep-relaxed ice; "
  "buoyancy taken off under water)", "choice (calving: a terminus that has flowed is cryostatic)", choices=("none", "cryostatic"))
P("strength_weibull", float, 0.0, "-", "Weibull modulus m of the bond strengths (mean kept at eps_c; 0 = all equal)",
  "choice (disorder that lets cracks localise; ice: m about 3-10, Kendig & Schulson)", lo=0, hi=100)
# --- environment ------------------------------------------------------------
P("g", float, 9.81, "m/s^2", "gravitational acceleration", "standard", lo=0, hi=1000)
P("tilt", float, 0.0, "rad", "gravity tilt from -z towards +x (a slope of that angle)", "choice",
  lo=-1.5708, hi=1.5708)
P("floor", str, "rigid", "-", "none, rigid (frictional), frictionless, soft (linear springs)", "choice",
  choices=("none", "rigid", "frictionless", "soft"))
P("floor_friction", float, 0.5, "-", "friction coefficient ice-floor (rigid and soft floors)", "choice",
  lo=0, hi=10)
P("floor_kn", float, 1e8, "N/m", "normal spring per particle contact of the soft floor", "choice (Fig. 2 mud)",
  lo=0, lo_open=True, hi=1e15)
P("floor_ks", float, 1e7, "N/m", "tangential spring per particle contact of the soft floor", "choice",
  lo=0, lo_open=True, hi=1e15)


def select(names, **defaults):
    """The scene's parameter table: registry entries, defaults possibly changed."""
    table = {}
    for n in names:
        p = REGISTRY[n]
        if n in defaults:
            p = Param(**{**p.__dict__, "default": defaults.pop(n)})
            p.check(p.default)
        table[n] = p
    if defaults:
        raise KeyError(f"defaults for unselected parameters: {sorted(defaults)}")
    return table


def batch_words():
    """key=value words of this job's line of a yade-batch table ($YADE_BATCH)."""
    spec = os.environ.get("YADE_BATCH")
    if not spec:
        return None
    path, _, line = spec.rpartition(":")
    with open(path) as f:
        lines = f.read().splitlines()
    header = None
    for ln in lines:
        s = ln.split("#")[0].strip()
        if s:
            header = shlex.split(s)
            break
    values = shlex.split(lines[int(line) - 1].split("#")[0])
    words = []
    for k, v in zip(header, values):
        if k.startswith("!") or k == "description":
            continue
        words.append(f"{k}={v}")
    return words


def parse(table, argv=None):
    """Parse key=value words: ``argv`` if given, else this job's yade-batch line when
    $YADE_BATCH names one, else sys.argv[1:]."""
    words = list(argv) if argv is not None else batch_words()
    if words is None:
        words = list(sys.argv[1:])
    vals = {n: p.default for n, p in table.items()}
    given = set()
    for w in words:
        if "=" not in w:
            raise ParamError(w, "arguments are key=value")
        k, v = w.split("=", 1)
        if k not in table:
            raise ParamError(k, "unknown here (known: " + ", ".join(sorted(table)) + ")")
        if k in given:
            raise ParamError(k, "given twice")
        vals[k] = table[k].convert(v)
        given.add(k)
    return vals, given


def fail(err):
    print(f"error: {err}", file=sys.stderr)
    sys.exit(2)


def describe(table):
    """Markdown rows for docs/parameters.md: name, unit, default, range, meaning, source."""
    rows = ["| name | unit | default | range | meaning | source |", "|---|---|---|---|---|---|"]
    for p in table.values():
        d = p.default
        d = f"{d:g}" if isinstance(d, float) else repr(d) if isinstance(d, str) else str(d)
        rows.append(f"| `{p.name}` | {p.unit} | {d} | {p.range_text()} | {p.doc} | {p.source} |")
    return "\n".join(rows)
# --- verification scenes -------------------------------------------------------
P("load", str, "static", "-", "tension: static (constant stress, damped to rest) or pull (to failure)",
  "choice", choices=("static", "pull"))
P("load_strain", float, 1e-5, "-", "static tension: applied stress as a strain of the target E (sigma = E x this)",
  "choice (well below eps_c)", lo=0, hi=0.1, lo_open=True)
P("strain_rate", float, 1e-3, "1/s", "pull: grip separation rate / bar length", "choice (quasi-static)",
  lo=0, hi=10, lo_open=True)
P("tip_force", float, 1e4, "N", "cantilever: total downward force on the free end", "choice", lo=0, hi=1e12)
P("clamp", float, 2.0, "m", "cantilever: length of the clamped (fixed) end", "choice", lo=0, lo_open=True, hi=1e5)
P("v0", float, 0.01, "m/s", "vibration: amplitude of the initial longitudinal velocity mode", "choice", lo=0, hi=1e3)
# --- creep (melt / refreeze) ----------------------------------------------------
P("creep", bool, False, "-", "add the melt/refreeze creep engine", "choice")
P("A", float, 5e-19, "Pa^-3 s^-1", "Glen's rate factor of the simulated ice (A_sim)", "paper Sect. 3 (about 1e5 x real ice)",
  lo=0, hi=1e-10, lo_open=True)
P("A_phys", float, 2.4e-24, "Pa^-3 s^-1", "rate factor of real ice, for physical time t_sim A/A_phys",
  "Cuffey & Paterson 2010, ice at 0 C", lo=0, hi=1e-10, lo_open=True)
P("creep_mode", str, "calibrated", "-", "calibrated: A is the measured Glen A; raw: lambda = 2 A E^2 U/V as written",
  "choice", choices=("calibrated", "raw"))
P("melt_period", int, 20, "steps", "K: steps between melt/refreeze passes (with melt_lambda_dt > 0: the longest)", "creep K study (make creep-k, report/results.md)",
  lo=1, hi=100000)
P("melt_lambda_dt", float, 0.0, "-", "theta: > 0: after each pass the period is set so that the melt-weighted rate "
  "sum(lambda^2)/sum(lambda) times the time between passes is theta (1 <= K <= melt_period, growing at most 2x "
  "a pass; melting is then under-counted by about theta/2); 0: K = melt_period, fixed",
  "choice, measured by the creep K study (make creep-k, adaptive rows)", lo=0, hi=0.5)
P("refreeze_rate", float, 0.01, "1/s", "lambda_f: rate at which touching unbonded pairs refreeze", "choice "
  "(slow against a 10-20 s calving event; test_refreezing_rate checks the rate)", lo=0, hi=1e6)
P("creep_read", str, "auto", "-", "how a creep pass gets its bonds' forces: yade = read every bond from YADE's "
  "interactions (6-16 us a bond); kinematic (2D, creep_fracture=pass) = computed from the particles' positions "
  "and angles and reference states that the engine owns, YADE read again every creep_sync passes; auto = "
  "kinematic where it is implemented, else yade",
  "measured: forces equal YADE's law to 2e-5 (tests/test_creep_kinematic.py), the slope sweep's classes unchanged "
  "(docs/notebook.md)", choices=("auto", "yade", "kinematic"))
P("creep_sync", int, 50, "passes", "creep_read=kinematic: passes between reads of YADE's bonds (tensile yields, "
  "refreezing of loose pairs, the reference states)", "choice (a sync costs 20-30 us a bond; refreezing at the default 0.01/s sees intervals of about 0.25 s in the slope)", lo=1, hi=100000)
P("melt_energy", str, "full", "-", "the bond energy U of a bond's melt rate lambda = 2 A E^2 U / V: full = all "
  "of its elastic energy (the paper, Sect. 2); deviatoric = its normal force less the share of the local mean "
  "strain (the mean stretch of its two particles' bonds, what a melt keeps), so that a pressure melts nothing "
  "(Glen's law is pressure-independent)", "measured (a confined Glen test, p = 2.1 sigma: full creeps 6.8x "
  "faster than unconfined; docs/notebook.md)", choices=("full", "deviatoric"))
P("melt_mode", str, "relax", "-", "relax: a melted bond refreezes at once, releasing its deviatoric strain; "
  "break: it breaks (paper's rule; refreezes only while touching)", "choice (see engines/yade/creep.py)",
  choices=("relax", "break"))
P("relax_break_stretch", float, 0.0, "-", "relax mode: a melted bond that would rest longer than a(1 + this) "
  "breaks instead (neighbour exchange; 0 = never)", "choice (spreading: base bonds reach 1.4 a by 3 yr)", lo=0, hi=5)
P("relax_flip", float, 0.0, "rad", "relax mode (2D): a bond whose two triangles' opposite angles sum to more "
  "than pi + this is replaced by the other diagonal of their quadrilateral (Delaunay flip: neighbour exchange "
  "without losing the bond; 0 = never)", "choice (spreading.py: 0.05 rad; 0.005 and 0.01 give Fig. 4's block the same height, docs/notebook.md)",
  lo=0, hi=1.0)
P("relax_volume", str, "linear", "-", "relax mode: the volumetric strain kept by linear trace removal (small "
  "strain), by each particle's bonded-triangle rest area through the melted bonds (area; 2D, finite strain), or "
  "by that area restored through all bonds of the melted bonds' particles alike (isotropic; 2D, finite strain)",
  "choice (linear: every scene; area and isotropic: make finite-strain, Fig. 4's former settings)", choices=("linear", "area", "isotropic"))
P("melt", bool, True, "-", "melting on (off: refreezing only)", "choice")
P("creep_fracture", str, "pass", "-", "with creep: pass = bonds yield at their strength and the creep pass "
  "breaks them (a broken crept bond keeps its rest overlap: no repulsion kick); law = YADE's fragile bonds",
  "measured (engines/yade/creep.py: the law's kick broke 95 % of the slope's bonds)", choices=("pass", "law"))
P("stress", float, 1e5, "Pa", "glen_creep: applied uniaxial compressive stress", "choice (below fracture)",
  lo=0, lo_open=True, hi=1e8)
P("confining", float, 0.0, "Pa", "glen_creep: lateral compressive stress on the side faces, added to the axial "
  "load as well (the deviator stays stress; Glen's law is independent of it)", "choice (a test of pressure "
  "independence; the Weertman slab has p/tau up to 3)", lo=0, hi=1e8)
# --- water ----------------------------------------------------------------------
P("water", bool, False, "-", "add still water (buoyancy, drag) below water_level", "choice")
P("water_level", float, 20.0, "m", "height of the water surface above the bed (block bottom at z=0)",
  "paper Fig. 2 (20 m)", lo=0, lo_open=True, hi=1e4)
P("rho_w", float, 1028.0, "kg/m^3", "density of the water", "sea water; HiDEM: 1030", lo=1.0, hi=1e4)
P("drag_cd", float, 1.0, "-", "drag coefficient: F = -1/2 rho_w C_d a^2 f |v| v", "choice (bluff body)", lo=0, hi=100)
P("air_drag", bool, False, "-", "also drag in air (rho 1.2 kg/m^3) above the water", "choice")
P("water_period", int, 10, "steps", "steps between buoyancy/drag updates", "choice (water study)",
  lo=1, hi=10000)
P("early_time", float, 2.0, "s", "calving: time of the early fragment-size distribution (nearest snapshot)",
  "choice (paper Fig. 3A: early in the event; the default block's flanks collapse within 2-3 s)", lo=0, hi=1e9)
P("fracture_start", float, 0.0, "s", "calving: bonds cannot break before this time (the block settles "
  "elastically first), then they get their real strengths at once (engines/yade/fracture_start.py); "
  "0 = fracture live from t = 0", "paper Sect. 3 / HiDEM fractime (choice)", lo=0, hi=1e9)
P("fracture_rule", str, "yade", "-", "calving: how a bond breaks: yade (YADE's fragile cohesive law: tension beyond "
  "eps_c a, shear beyond shear_strength_ratio of it, never by bending) or hidem (stretch + bend_arm |relative rotation| "
  "beyond eps_c a, no shear term, compression protects: engines/yade/bending_fracture.py, a Python pass every step; "
  "2D only)", "paper Sect. 2 (beams that break when stretched or bent); joeatodd/HiDEM src/wave2.f90",
  choices=("yade", "hidem"))
P("bend_arm", float, 0.05, "m", "calving, fracture_rule=hidem: the length that turns a bond's bending angle into load, "
  "beside its stretch", "joeatodd/HiDEM src/wave2.f90 (LOAD = (DL - L) + 0.05 MAXV, lengths in m)", lo=0, hi=100)
P("notch_depth", float, 0.0, "m", "calving: horizontal depth of a waterline notch cut into the front (+x) face: "
  "particles less than this behind the face and less than notch_height/2 from water_level are removed before "
  "bonding (engines/model/front.py; 0 = no notch)", "choice (issue 16: melt undercutting at the waterline of "
  "tidewater fronts, Benn et al. 2007b)", lo=0, hi=1e4)
P("notch_height", float, 4.0, "m", "calving: vertical extent of the waterline notch, centred on water_level",
  "choice (issue 16)", lo=0, lo_open=True, hi=1e4)
P("bed_drop_x", float, 0.0, "m", "calving: the floor under the block ends this far behind the front (+x) face "
  "and continues bed_drop_depth lower in front of that, so the front part stands over deeper water "
  "(engines/yade/bed_drop.py; 0 = flat floor)", "choice (issue 16: a bed that drops away under the front)",
  lo=0, hi=1e4)
P("bed_drop_depth", float, 10.0, "m", "calving: how much lower the floor lies in front of the bed drop",
  "choice (issue 16)", lo=0, lo_open=True, hi=1e4)
P("crevasse_x", float, 0.0, "m", "calving: distance behind the front (+x) face of a vertical surface crevasse: the "
  "bonds crossing that plane less than crevasse_depth below the top are cut before t = 0, the particles stay "
  "(engines/model/front.py; 0 = no crevasse)", "choice (issue 16: crevasse-depth calving, Benn et al. 2007a, "
  "Nick et al. 2010, paper Sect. 1)", lo=0, hi=1e4)
P("crevasse_depth", float, 10.0, "m", "calving: depth of the surface crevasse below the block's top surface",
  "choice (issue 16)", lo=0, lo_open=True, hi=1e4)
P("contact_stiffness", float, 1.0, "-", "calving: stiffness of the contacts made after bonding (between particles "
  "not bonded to each other, and after a broken bond has opened) as a fraction of the bond stiffness; the floor's "
  "springs stay floor_kn, floor_ks (engines/yade/contacts.py; 1 = contacts as stiff as the bonds)",
  "choice (issue 16: HiDEM's Hertzian contacts are softer than its bonds at small overlaps)", lo=0, lo_open=True, hi=1)
P("out_years", list, [0.0, 3.0, 5.0, 7.0], "yr", "spreading: physical times of the outline snapshots",
  "paper Fig. 4", lo=0, hi=1e6)
# --- slope and surge (issue 5) ---------------------------------------------------
P("bed_length", float, 1000.0, "m", "slope: length of the bed downslope of the block's upper edge (anchors must "
  "lie in [0, bed_length]; a frictionless apron of 10 a extends upslope)", "choice (room for a surge's runout)",
  lo=0, lo_open=True, hi=1e5)
P("anchor_top", float, 50.0, "m", "slope: anchored length of the base from the block's upper edge (Fig. 5 red line)",
  "paper Sect. 3 (length not stated; choice: a quarter of the block)", lo=0, hi=1e5)
P("anchor_fraction", float, 0.0, "-", "slope: anchored fraction of the lower base (from anchor_top to the lower "
  "edge), in anchor_count equal patches", "paper Sect. 3 / Fig. 6-7 (the swept parameter)", lo=0, hi=1)
P("anchor_count", int, 4, "-", "slope: number of equal anchor patches on the lower base", "choice (Fig. 6: several "
  "markers)", lo=1, hi=1000)
P("anchors", list, [], "m", "slope: extra anchored intervals [x0,x1,x2,x3,...] along the bed from the block's upper "
  "edge", "choice", lo=-1e5, hi=1e5)
P("anchor_friction", float, 10.0, "-", "slope: friction coefficient ice-bed on anchors (free bed: floor_friction)",
  "choice (paper: 'high friction')", lo=0, hi=1000)
P("overburden", float, 1.0, "-", "slope: factor on the overburden pressure rho g cos(tilt) depth on the upper "
  "vertical edge (0 = off)", "paper Sect. 3 (upstream slab of the same thickness)", lo=0, hi=10)
P("surge_speed", float, 0.5, "m/s", "slope: a run is surging while more than a quarter of its mass moves faster than this",
  "choice (analysis/slope_classify.py)", lo=0, lo_open=True, hi=1e3)


# --- parameter groups a scene selects from (params.select(RUN + BLOCK + ...)) ---
RUN = ["out", "seed", "t_end", "dt", "dt_safety", "allow_unstable_dt", "record_every", "record_scan", "check_every",
       "snapshots", "vtk", "checkpoint_every", "restart", "threads"]
BLOCK = ["dim", "Lx", "Ly", "Lz", "a", "packing", "jitter", "porosity", "strength_weibull"]
ICE = ["E", "rho", "eps_c", "shear_ratio", "alpha_kr", "shear_strength_ratio", "friction",
       "contact_damping", "local_damping", "damp_gravity", "prestress", "dashpot", "dashpot_mode"]
ENV = ["g", "tilt", "floor", "floor_friction", "floor_kn", "floor_ks"]
CREEP = ["A", "A_phys", "creep_mode", "melt_period", "melt_lambda_dt", "creep_read", "creep_sync", "refreeze_rate", "melt", "melt_mode", "melt_energy",
         "creep_fracture"]
WATER = ["water_level", "rho_w", "drag_cd", "air_drag", "water_period"]
SLOPE = ["bed_length", "anchor_top", "anchor_fraction", "anchor_count", "anchors", "anchor_friction",
         "overburden", "surge_speed"]


def has_creep(vals):
    """A scene has creep if it says so (``creep=1``) or always has it (lists the CREEP group only)."""
    return bool(vals.get("creep", "A" in vals))


def has_water(vals):
    """A scene has water if it says so (``water=1``) or always has it (lists the WATER group only)."""
    return bool(vals.get("water", "water_level" in vals))
