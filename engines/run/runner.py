"""The run loop shared by every scene: records, snapshots, checkpoints, the stability guard, progress.

The output folder holds

* ``manifest.json`` -- scene, every parameter with its unit, seed, YADE version,
  git revision, dt and its stable limit, steps, simulated and wall time and
  ``status``: ``running`` while it runs, ``failed`` (with ``reason``) when it
  stopped on bad state, ``complete`` only once everything else is written;
* ``timeseries.csv`` -- t [s], step, Ekin, Eel, Epot, Etot [J], bonds, contacts,
  fragments, max_overlap [-] (largest overlap/radius), plus scene columns;
* ``snapshots/`` -- ``NNNN_particles.csv`` (id,x,y,z,radius,mass,vx,vy,vz) and
  ``NNNN_bonds.csv`` (id1,id2 of intact bonds) with an index ``snapshots.csv``;
  VTK files for ParaView with ``vtk=1``;
* ``checkpoint_<step>.yade.gz`` + ``checkpoint.json`` -- the saved scene and
  the runner's state (parameters and derived info included), committed
  atomically, so ``restart=1`` resumes bit-identically after a kill at any moment;
* ``summary.json`` -- whatever the scene reports.

The loop steps YADE from Python (``O.step()``), which costs a few microseconds per
step, and every ``check_every`` steps tests the state: non-finite energy or
positions, particles outside the domain, kinetic energy above the bound that
energy conservation allows (also tested at every record, so a spike between two
checks is caught), or (at record times) overlaps beyond half a radius.
Any of these stops the run with a one-line message, keeps what was written,
writes no non-finite number, marks the manifest ``failed`` and raises :class:`Unstable`
(engines/run/scene.py then exits with 3).  The files themselves: engines/run/outputs.py.
"""
import json
import math
import os
import platform
import signal
import sys
import time

import numpy as np

from .outputs import (check_output, clear_outputs, cut_back, fmt, fsync, git_revision, json_default, lock_output,
                      write_json)
from ..model.graph import components
from .guard import Unstable, available_energy, check_domain, check_energy, check_record, energy_bound
from ..yade import env as yade_env
from ..yade.block import FollowedBonds, interaction_rows, particle_positions, wall_overlap

EXIT_UNSTABLE = 3


class Runner:
    """Owns the output folder and the loop.  A scene builds the YADE scene through
    the engines modules, registers extra timeseries columns (``measure``) and
    summary items, then calls :meth:`run`."""

    def __init__(self, scene, table, vals, given, root):
        self.scene = scene
        self._step_pos = None
        self.table = table
        self.p = vals
        self.given = given
        self.root = root
        self.out = vals["out"] or os.path.join(root, "runs", scene)
        self.measures = []          # callables returning dict of extra columns
        self.summary = {}
        self.info = {}              # derived quantities for the manifest
        self.energy_sources = []    # callables returning extra energy that may enter [J]
        self.open_work = False      # loads, grips or creep do work the guard cannot count (guard.available_energy)
        self.bonds_change = False   # an engine bonds pairs or moves rest offsets during the run (creep): records
        #                             rescan every interaction (bond_scan)
        self._follow = None         # the bonds a record follows (bond_scan): None until the first scan, False
        #                             where records rescan every interaction
        self.floor_top = None       # z of the floor's top [m] (Setup.floor_top), set with the domain
        self.quiet = bool(os.environ.get("CI"))
        self.t0_wall = time.time()
        self.wall_before = 0.0      # wall time of the earlier segments of a resumed run [s] (its checkpoint)
        self.segments = 1           # this segment and the earlier ones it resumes
        self.status = "running"
        self.reason = None
        self.resumed = False        # set when resuming from a checkpoint
        self.e_bound = math.inf     # the guard's kinetic-energy bound, set when the loop starts
        self._ts_cols = None
        self._ts_file = None        # timeseries.csv, open for appending while the loop runs
        self.wall_records = 0.0     # wall time spent in records and snapshots [s] (make bench)
        self.snap_index = 0
        self.next_snap = 0
        self.rows = 0

    # ------------------------------------------------------------ manifest
    def manifest(self):
        O = self.O
        m = {
            "scene": self.scene,
            "status": self.status,
            "reason": self.reason,
            "parameters": {n: {"value": self.p[n], "unit": t.unit, "given": n in self.given}
                           for n, t in self.table.items()},
            "seed": self.p.get("seed"),
            "yade_version": yade_env.version() if "yade" in sys.modules else None,
            "python": sys.version.split()[0],
            "platform": platform.platform(),
            "git_revision": git_revision(self.root),
            "threads": self.p.get("threads", 1),
            "dt": getattr(self, "dt", None),
            "dt_limit": self.info.get("dt_limit"),
            "steps": int(O.iter) if O is not None else 0,
            "t_sim": float(O.time) if O is not None else 0.0,
            "wall_s": round(self.wall_total(), 3),
            "segments": self.segments,
            "info": self.info,
            "outputs": ["manifest.json", "timeseries.csv", "snapshots/snapshots.csv", "summary.json"],
        }
        return m

    def wall_total(self):
        """Wall time of this run [s]: this segment's, plus the earlier segments' up to the
        checkpoint this one resumed from (work a kill lost after its last checkpoint is redone,
        and counted, here)."""
        return self.wall_before + time.time() - self.t0_wall

    def write_manifest(self):
        write_json(os.path.join(self.out, "manifest.json"), self.manifest())

    def check_output(self):
        """Every check of the output folder (and, on restart, the checkpoint) before anything
        is written; the checkpoint state or None (engines/run/outputs.py)."""
        st = check_output(self.out, self.scene, self.p)
        lock_output(self.out)
        return st

    def prepare_output(self):
        """Fresh start: remove this project's earlier outputs from ``out`` (only those),
        then write the ``running`` manifest (replacing the old one)."""
        clear_outputs(self.out)
        self.O = None
        self.write_manifest()

    def restore_outputs(self, st):
        """Restart: cut the files back to the checkpoint and take up its loop state."""
        cut_back(self.out, st)
        self.rows, self.snap_index, self.next_snap = st["rows"], st["snap_index"], st["next_snap"]
        self.next_record, self._ts_cols = st["next_record"], st["cols"]
        self._ck_file = st["scene_file"]
        self.wall_before = float(st.get("wall_s", 0.0))
        self.segments = int(st.get("segments", 1)) + 1

    def bind(self, O, law, newton, masses, radius, ids):
        """Tell the runner what to measure: the Omega, the contact law, Newton,
        and per-particle arrays (mass [kg], radius [m], body ids)."""
        self.O, self.law, self.newton = O, law, newton
        self.mass = np.asarray(masses, float)
        self.radius = np.asarray(radius, float)
        self.ids = np.asarray(ids, int)
        self.total_mass = float(self.mass.sum())

    def positions(self):
        return particle_positions(len(self.ids))

    def step_positions(self):
        """The particles' positions [m] at the start of this step (O.iter), read from YADE once per step: for
        the Python engines placed before NewtonIntegrator (HiDEM's fracture rule, the dashpot), which all see
        the same positions.  An engine after the integrator must call positions().  Read-only."""
        it = self.O.iter
        if self._step_pos is None or self._step_pos[0] != it:
            pos = self.positions()
            pos.flags.writeable = False
            self._step_pos = (it, pos)
        return self._step_pos[1]

    def epot(self, pos):
        g = np.asarray(self.newton.gravity)    # (no BLAS: the same bits on every CPU)
        return float(-(self.mass * (pos[:, 0] * g[0] + pos[:, 1] * g[1] + pos[:, 2] * g[2])).sum())

    def bond_scan(self):
        """Intact bonds, real contacts and the largest overlap/radius, cached per step (a record and a
        snapshot at the same step need the same scan).

        A scan reads every interaction (_full_scan, about 2-4 us each in Python), unless nothing can bond a
        pair or move a rest offset during the run (no creep), every particle has the same radius and every
        rest offset |unp| is below REST_TOL radii (the lattice bonded in contact, no prestress).  Then the
        first scan of a run segment lists the intact bonds, sorted by pair (FollowedBonds: the same list
        after a restart), and every scan follows them (record_scan=auto, _follow_scan): it asks only whether
        each is still intact (no bond forms again), counts the contacts with YADE's countReal and takes the
        largest overlap from YADE's maxOverlapRatio (pen / r on equal spheres) and the few floor contacts.
        That overlap differs from (pen - unp) / r by at most the largest rest offset, which the manifest
        gives (info.record_scan)."""
        cached = getattr(self, "_scan", None)
        if cached is not None and cached[0] == self.O.iter:
            return cached[1]
        if self._follow is None:
            self._follow = self._start_following()
        result = self._follow_scan(self._follow) if self._follow else self._full_scan()
        self._scan = (self.O.iter, result)
        return result

    REST_TOL = 1e-5     # largest rest offset |unp| / r under which records follow the bonds [-] (choice: 5e4 x
    #                     below the overlap bound OVERLAP_MAX, and below the 1e-4 radii a record's overlap shows)

    def _start_following(self):
        """The bonds to follow from now on (bond_scan), or False, with the reason in info.record_scan."""
        n = len(self.ids)
        why = None
        if self.p.get("record_scan", "auto") == "full":
            why = "record_scan=full"
        elif self.bonds_change:
            why = "an engine bonds pairs or moves rest offsets (creep)"
        elif n == 0:
            why = "no particles"
        elif float(self.radius.max() - self.radius.min()) > 0.0:
            why = "the particles' radii differ"
        if why is None:
            f = FollowedBonds(self.O, n)
            r = float(self.radius[0])
            if f.offset > self.REST_TOL * r:
                why = f"a rest offset of {f.offset / r:.3g} radii (above {self.REST_TOL:g})"
        if why is not None:
            self.info["record_scan"] = {"mode": "full", "reason": why}
            return False
        f.walls = [b.id for b in self.O.bodies if b is not None and b.id >= n]
        self.info["record_scan"] = {"mode": "follow", "bonds_followed": len(f.ij),
                                    "max_overlap_offset_bound": f.offset / r}
        return f

    def _follow_scan(self, f):
        f.update()
        worst = max(0.0, float(self.utils.maxOverlapRatio()), wall_overlap(self.O, f.walls, self.radius))
        return f.ij, int(self.O.interactions.countReal()), worst

    def _full_scan(self):
        # one pass reading five fields of each real interaction, the rest in numpy
        rows = interaction_rows(self.O)
        contacts = len(rows)
        if not contacts:
            return np.zeros((0, 2), dtype=np.int64), 0, 0.0
        ij = np.array([(r[0], r[1]) for r in rows], dtype=np.int64)
        pen = np.array([r[2] for r in rows], dtype=float)
        broken = np.array([r[3] for r in rows], dtype=bool)
        n = len(self.ids)
        ice = ij < n
        both = ice[:, 0] & ice[:, 1]
        bonds = ij[both & ~broken]
        # the radius of an ice-ice pair is the smaller one, of an ice-wall pair the particle's
        r = np.where(ice, self.radius[np.where(ice, ij, 0)], np.inf).min(axis=1)
        ratio = pen / r
        ratio = ratio[~np.isnan(ratio)]          # (a NaN never counted as the largest)
        worst = max(0.0, float(ratio.max())) if len(ratio) else 0.0
        return bonds, contacts, worst

    def fragments(self, bonds):
        """Connected components of the intact-bond graph (engines/model/graph.py), recounted
        only when the bonds changed since the last record."""
        cached = getattr(self, "_frag", None)
        if cached is not None and (cached[0] is bonds or np.array_equal(cached[0], bonds)):
            return cached[1]
        nfrag = len(components(len(self.ids), bonds)[1])
        self._frag = (bonds, nfrag)
        return nfrag

    # ------------------------------------------------------------ outputs
    def record(self):
        O = self.O
        pos = self.positions()
        ek = float(self.utils.kineticEnergy())
        el = float(self.law.elasticEnergy())
        ep = self.epot(pos)
        bonds, contacts, worst = self.bond_scan()
        nfrag = self.fragments(bonds)
        row = {"t": float(O.time), "step": int(O.iter), "Ekin": ek, "Eel": el, "Epot": ep,
               "Etot": ek + el + ep, "bonds": len(bonds), "contacts": contacts, "fragments": int(nfrag),
               "max_overlap": worst}
        for m in self.measures:
            row.update(m())
        check_record(row, worst, O.time)
        # also between the check_every checks: a short spike is caught here
        check_energy(ek, self.e_bound, O.time, f"record at step {O.iter}", self.dt)
        if self._ts_cols is None:
            self._ts_cols = list(row)
            if not self.resumed:
                with open(os.path.join(self.out, "timeseries.csv"), "w") as f:
                    f.write(",".join(self._ts_cols) + "\n")
        f = self._ts_file
        if f is None:       # kept open between records (opening costs more than a row); flushed each row
            f = self._ts_file = open(os.path.join(self.out, "timeseries.csv"), "a")
        f.write(",".join(fmt(row[c]) for c in self._ts_cols) + "\n")
        f.flush()
        self.rows += 1
        self.last_row = row
        return row

    def close_timeseries(self):
        if self._ts_file is not None:
            self._ts_file.close()
            self._ts_file = None

    def snapshot(self):
        O = self.O
        k = self.snap_index
        d = os.path.join(self.out, "snapshots")
        rows = []
        for bid in self.ids:
            b = O.bodies[int(bid)]
            s = b.state
            p, v = s.pos, s.vel
            rows.append((int(bid), p[0], p[1], p[2], b.shape.radius, s.mass, v[0], v[1], v[2]))
        arr = np.array([r[1:] for r in rows], float)
        if not np.isfinite(arr).all():
            raise Unstable(f"non-finite particle state at t={O.time:.6g} s")
        with open(os.path.join(d, f"{k:04d}_particles.csv"), "w") as f:
            f.write("id,x,y,z,radius,mass,vx,vy,vz\n")
            for r in rows:
                f.write(",".join(fmt(x) for x in r) + "\n")
        bonds, _, _ = self.bond_scan()
        with open(os.path.join(d, f"{k:04d}_bonds.csv"), "w") as f:
            f.write("id1,id2\n")
            for a, b in bonds:
                f.write(f"{int(self.ids[a])},{int(self.ids[b])}\n")
        idx = os.path.join(d, "snapshots.csv")
        new = not os.path.exists(idx)
        with open(idx, "a") as f:
            if new:
                f.write("index,t,step,particles,bonds\n")
            f.write(f"{k},{fmt(O.time)},{O.iter},{k:04d}_particles.csv,{k:04d}_bonds.csv\n")
        if self.p.get("vtk"):
            from yade import export
            vtk = export.VTKExporter(os.path.join(d, f"{k:04d}"))
            vtk.exportSpheres(ids=[int(i) for i in self.ids], what={"vel": "b.state.vel"})
        self.snap_index += 1

    # ------------------------------------------------------------ checkpoint
    def checkpoint(self, extra_state):
        """Save the scene and the runner's state so that ``restart=1`` resumes
        bit-identically.  Crash-safe: the scene goes to a new file
        ``checkpoint_<step>.yade.gz`` (written under a temporary name, then renamed),
        then ``checkpoint.json`` -- self-sufficient: parameters, derived info, loop
        state, engine states and the name of its scene file -- is replaced
        atomically; that rename is the commit.  The previous scene file is removed
        only after it.  A kill at any moment leaves the last committed pair whole."""
        O = self.O
        self._ck_count = getattr(self, "_ck_count", 0) + 1
        name = f"checkpoint_{int(O.iter):012d}.yade.gz"
        tmp = os.path.join(self.out, "tmp_" + name)
        O.save(tmp)
        fsync(tmp)
        self._fault("scene_written")
        os.replace(tmp, os.path.join(self.out, name))
        self._fault("scene_renamed")
        fsync(os.path.join(self.out, "timeseries.csv"))
        st = {"scene": self.scene, "scene_file": name, "t": float(O.time), "step": int(O.iter),
              "rows": self.rows, "snap_index": self.snap_index, "next_snap": self.next_snap,
              "next_record": self.next_record, "cols": self._ts_cols,
              "parameters": {n: self.p[n] for n in self.table}, "info": self.info,
              "wall_s": self.wall_total(), "segments": self.segments,
              "engines": extra_state()}
        path = os.path.join(self.out, "checkpoint.json")
        with open(path + ".tmp", "w") as f:
            json.dump(st, f, default=json_default)
            f.flush()
            os.fsync(f.fileno())
        self._fault("state_written")
        os.replace(path + ".tmp", path)
        fsync(self.out)
        self._fault("committed")
        old, self._ck_file = getattr(self, "_ck_file", None), name
        if old and old != name and os.path.exists(os.path.join(self.out, old)):
            os.remove(os.path.join(self.out, old))
        self.write_manifest()

    def _fault(self, stage):
        """Fault injection for the crash-safety test: ``GLACIER_KILL_AT=stage:n`` sends
        SIGKILL to this process at that stage of its n-th checkpoint."""
        if os.environ.get("GLACIER_KILL_AT") == f"{stage}:{self._ck_count}":
            os.kill(os.getpid(), signal.SIGKILL)

    # ------------------------------------------------------------ the loop
    def run(self, dt, engines_state=lambda: {}, domain=None, restarted=False):
        """Step until t_end.  ``domain`` = (lo, hi) corners that no particle may leave."""
        O = self.O
        from yade import utils
        self.utils = utils
        p = self.p
        self.dt = dt
        t_end = p["t_end"]
        rec_dt = p["record_every"] or t_end / 200.0
        snaps = sorted(set([s for s in p["snapshots"] if s <= t_end] + [t_end]))
        if not restarted:
            self.next_record = 0.0
        else:   # snapshot times already passed were taken (or not asked for) by the first run; one at the
            # restart time itself too (a checkpoint follows the snapshots of its step, the last one t_end's)
            self.next_snap = sum(1 for s in snaps if s < O.time + 0.5 * dt)
        ck_dt = p["checkpoint_every"]
        next_ck = (math.floor(O.time / ck_dt + 1e-9) + 1) * ck_dt if ck_dt > 0 else math.inf
        check = p["check_every"]
        if restarted:
            e_bound = self.info["energy_bound_J"]   # (the law is not callable before a step)
        else:
            e_bound = self.info["energy_bound_J"] = self.energy_bound(domain)
        self.e_bound = e_bound
        last_print = time.time()
        start_wall, start_iter = time.time(), O.iter
        eps = 0.5 * dt
        try:
            while True:
                t = O.time
                w = time.perf_counter()
                if t >= self.next_record - eps:
                    self.record()
                    self.next_record += rec_dt
                while self.next_snap < len(snaps) and t >= snaps[self.next_snap] - eps:
                    self.snapshot()
                    self.next_snap += 1
                self.wall_records += time.perf_counter() - w
                if t >= t_end - eps:
                    break
                if t >= next_ck - eps:
                    self.checkpoint(engines_state)
                    next_ck += ck_dt
                target = min(self.next_record, snaps[self.next_snap], next_ck, t_end)
                nsteps = max(1, int(round((target - t) / dt)))
                for k in range(nsteps):
                    O.step()
                    if O.iter % check == 0:
                        self.check(e_bound, domain)
                if not self.quiet and time.time() - last_print > 5.0:
                    last_print = time.time()
                    self.progress(start_wall, start_iter, t_end)
        except Unstable as e:
            self.fail(str(e))
            raise
        except Exception as e:          # a bug, not an instability: still never left marked running
            self.status, self.reason = "failed", f"{type(e).__name__} at t={O.time:.6g} s: {e}"
            self.write_manifest()
            raise
        finally:
            self.close_timeseries()
        self.checkpoint(engines_state)
        if not self.quiet:
            self.progress(start_wall, start_iter, t_end)
        return self

    def energy_bound(self, domain=None):
        """The guard's kinetic-energy bound for this run [J] (engines/run/guard.py): energy_bound, or,
        in a run without open external work inside a known box, the smaller available_energy."""
        ek, el = float(self.utils.kineticEnergy()), float(self.law.elasticEnergy())
        extra = sum(f() for f in self.energy_sources)
        loose = energy_bound(ek, el, self.info.get("bond_energy_max_J", 0.0), self.total_mass,
                             np.linalg.norm(np.asarray(self.newton.gravity)), self.domain_extent,
                             extra, self.info.get("p_wave_speed", 1000.0))
        self.info["energy_bound_rule"] = "loose"
        if self.open_work or domain is None:
            return loose
        lo = np.array(domain[0], dtype=float)
        if self.floor_top is not None:      # the floor's top, not the domain's allowance for sinking into it
            lo[2] = self.floor_top
        tight = available_energy(ek, el, self.info.get("prestress_energy_max_J", 0.0), self.mass, self.positions(),
                                 self.newton.gravity, lo, domain[1], extra)
        floor = 1e-9 * self.total_mass * self.info.get("p_wave_speed", 1000.0) ** 2   # a block at rest
        if tight + floor < loose:
            self.info["energy_bound_rule"] = "available"
            return tight + floor
        return loose

    def check(self, e_bound, domain):
        O = self.O
        check_energy(float(self.utils.kineticEnergy()), e_bound, O.time, f"step {O.iter}", self.dt)
        if domain is not None:
            check_domain(self.positions(), domain, O.time, O.iter)

    def progress(self, start_wall, start_iter, t_end):
        O = self.O
        el = time.time() - start_wall
        rate = (O.iter - start_iter) / el if el > 0 else 0.0
        left = (t_end - O.time) / self.dt / rate if rate > 0 else float("nan")
        print(f"[{self.scene}] t={O.time:.4g}/{t_end:.4g} s  step {O.iter}  {rate:.0f} steps/s  ETA {left:.0f} s",
              file=sys.stderr, flush=True)

    def fail(self, reason):
        self.status = "failed"
        self.reason = reason
        self.write_manifest()
        print(f"error: run unstable, stopped: {reason}; outputs in {self.out} are marked failed",
              file=sys.stderr)

    def finish(self):
        write_json(os.path.join(self.out, "summary.json"), self.summary)
        self.status = "complete"
        self.write_manifest()


