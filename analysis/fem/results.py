"""Results of a spreading run: the snapshot records, the summary and the output files."""
import json
import os
from dataclasses import dataclass, field

import numpy as np

from analysis.fem.params import UNITS, analytic_initial_area, eps_reg_value, strain_rate_scale


@dataclass
class Snapshot:
    t_years: float
    outline: np.ndarray  # (N, 2) x, z in m, counter-clockwise, starts at (0, 0)
    height: float  # max z, m
    base_width: float  # extent of the ice at z = 0, m
    max_width: float  # overall horizontal extent, m
    area: float  # m^2 (per unit width: m^3/m)
    min_radius_ratio: float  # mesh quality (1 = equilateral; 0 = degenerate)


@dataclass
class SpreadingResult:
    params: dict
    snapshots: list = field(default_factory=list)
    velocity0: dict = field(default_factory=dict)  # initial velocity summary (SI)
    iterations: list = field(default_factory=list)  # nonlinear iterations per solve
    n_steps: int = 0
    wall_time_s: float = 0.0
    jit_and_setup_s: float = 0.0
    dolfin_version: str = ""

    def snapshot(self, t_years):
        for s in self.snapshots:
            if abs(s.t_years - t_years) < 1e-9:
                return s
        raise KeyError(t_years)

    @property
    def area0(self):
        return self.snapshots[0].area if self.snapshots else float("nan")

    def summary(self):
        a0 = analytic_initial_area(self.params)
        return dict(
            scene="stokes_spreading",
            status="complete",
            description="plane-strain full-Stokes Glen-law block spreading on a "
                        "frictionless bed (Fig. 4 continuum reference, DOLFIN)",
            params=_jsonable(self.params),
            units=UNITS,
            dolfin_version=self.dolfin_version,
            elements="Taylor-Hood P2-P1, crossed structured triangles",
            mesh_motion=("Lagrangian (vertices move with the velocity)"
                         if self.params["mesh_motion"] == "lagrangian" else
                         "boundary vertices Lagrangian, interior harmonic extension"),
            n_steps=self.n_steps,
            eps_reg_per_s=eps_reg_value(self.params),
            strain_rate_scale_per_s=strain_rate_scale(self.params),
            t_years=[s.t_years for s in self.snapshots],
            heights_m=[s.height for s in self.snapshots],
            base_widths_m=[s.base_width for s in self.snapshots],
            max_widths_m=[s.max_width for s in self.snapshots],
            areas_m2=[s.area for s in self.snapshots],
            rel_area_change=[(s.area - a0) / a0 for s in self.snapshots],
            min_radius_ratio=[s.min_radius_ratio for s in self.snapshots],
            velocity_t0=self.velocity0,
            nonlinear_iterations=dict(
                total=int(sum(self.iterations)),
                max=int(max(self.iterations)) if self.iterations else 0,
                solves=len(self.iterations)),
            wall_time_s=self.wall_time_s,
            setup_and_jit_s=self.jit_and_setup_s,
        )


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, tuple):
            v = list(v)
        out[k] = v
    return out


def write_outputs(res, out_dir):
    """Write out_dir/outlines.csv (t_years, x, z, point_index) and out_dir/summary.json;
    returns the summary."""
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "outlines.csv"), "w") as fh:
        fh.write("t_years,x,z,point_index\n")
        for s in res.snapshots:
            for i, (x, z) in enumerate(s.outline):
                fh.write(f"{s.t_years:.9g},{x:.12g},{z:.12g},{i}\n")
    summ = res.summary()
    tmp = os.path.join(out_dir, "summary.json.tmp")
    with open(tmp, "w") as fh:
        json.dump(summ, fh, indent=2)
    os.replace(tmp, os.path.join(out_dir, "summary.json"))
    return summ
