"""Figure of the elastic-brittle verification runs (no YADE import).

usage: /usr/bin/python3 analysis/plot_verification.py VERIFY_DIR FIG.png
       /usr/bin/python3 analysis/plot_verification.py VERIFY_DIR fig=FIG.png

VERIFY_DIR holds the complete runs pull/, static/, cantilever/ and vibration/.
Panels: (a) uniaxial pull, stress against grip strain with E eps and eps_c;
(b) static tension, axial displacement against x with the slope sigma/E;
(c) cantilever deflection against Euler-Bernoulli's curve; (d) energy of the
undamped vibration.  Bad arguments: one line naming the parameter, exit 2.
"""
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from analysis.run_folder import RunFolder, as_argument, split_argv  # noqa: E402
from engines.run import params  # noqa: E402

RUNS = ("pull", "static", "cantilever", "vibration")
PARAMS = {
    "fig": params.Param("fig", str, "figures/verification_elastic_brittle.png", "-",
                        "the figure (also the second positional argument)", "make verification"),
}


def load(run):
    """(manifest, summary, timeseries DataFrame) of a complete run; raises RunFolderError."""
    r = RunFolder(run).require_complete()
    return r.manifest, r.summary, r.timeseries


def snapshots(run):
    """Particle DataFrames of every snapshot of a run, in index order."""
    r = RunFolder(run)
    return [r.particles(k) for k in range(len(r))]


def plot(root, out):
    """Draw the four panels from the runs in ``root`` into the image ``out``."""
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    # (a) pull to failure
    man, s, ts = load(os.path.join(root, "pull"))
    E = man["parameters"]["E"]["value"]
    ec = man["parameters"]["eps_c"]["value"]
    a = ax[0, 0]
    a.plot(ts["grip_strain"] * 1e4, ts["stress"] / 1e3, "k-", lw=1.2, label="bonded bar (2D)")
    e = np.linspace(0, ec, 10)
    a.plot(e * 1e4, E * e / 1e3, "b--", label=r"$E\varepsilon$, E = %.2g Pa" % E)
    a.axvline(ec * 1e4, color="r", ls=":", label=r"$\varepsilon_c$ = %.1e" % ec)
    a2 = a.twinx()
    a2.step(ts["grip_strain"] * 1e4, ts["fragments"], "g-", where="post", lw=0.8)
    a2.set_ylabel("fragments", color="g")
    a.set_xlabel(r"grip strain ($10^{-4}$)")
    a.set_ylabel("stress (kPa)")
    a.set_title("(a) pull: failure at %.3g (error %+.1f %%)" % (s["strain_at_peak"], 100 * s["eps_fail_rel_error"]))
    a.legend(loc="upper left", fontsize=8)
    # (b) static tension
    man, s, ts = load(os.path.join(root, "static"))
    snaps = snapshots(os.path.join(root, "static"))
    p0, p1 = snaps[0], snaps[-1]
    ux = p1["x"] - p0["x"]
    a = ax[0, 1]
    a.plot(p0["x"], ux * 1e6, ".", ms=3, color="0.3", label="particles")
    x = np.linspace(p0["x"].min(), p0["x"].max(), 5)
    a.plot(x, (x - x.min()) * s["stress_Pa"] / E * 1e6, "b--", label=r"$u=\sigma x/E$")
    a.set_xlabel("x (m)")
    a.set_ylabel(r"$u_x$ ($\mu$m)")
    a.set_title("(b) static tension: E error %+.2f %%, nu = %.3f" % (100 * s["E_rel_error"], s["nu_xz"]))
    a.legend(fontsize=8)
    # (c) cantilever
    man, s, ts = load(os.path.join(root, "cantilever"))
    snaps = snapshots(os.path.join(root, "cantilever"))
    p0, p1 = snaps[0], snaps[-1]
    w = -(p1["z"] - p0["z"])
    a = ax[1, 0]
    a.plot(p0["x"], w * 1e3, ".", ms=3, color="0.3", label="particles")
    L, P = s["length_m"], man["parameters"]["tip_force"]["value"]
    xi = np.linspace(0, L, 50)
    a.plot(xi + s["x_clamp_m"], P * xi ** 2 * (3 * L - xi) / (6 * E * s["I_m4"]) * 1e3, "b--",
           label="Euler-Bernoulli")
    a.set_xlabel("x (m)")
    a.set_ylabel("deflection (mm)")
    a.set_title("(c) cantilever: tip error %+.1f %% (EB), %+.1f %% (Timoshenko)"
                % (100 * s["rel_error_eb"], 100 * s["rel_error_timoshenko"]))
    a.legend(fontsize=8)
    # (d) energy
    man, s, ts = load(os.path.join(root, "vibration"))
    a = ax[1, 1]
    tot = ts["Ekin"] + ts["Eel"]
    a.plot(ts["t"], ts["Ekin"], lw=0.6, label="kinetic")
    a.plot(ts["t"], ts["Eel"], lw=0.6, label="elastic")
    a.plot(ts["t"], tot, "k", lw=0.8, label="total")
    a.set_xlabel("t (s)")
    a.set_ylabel("energy (J)")
    a.set_title("(d) undamped vibration, %d steps: drift %.1e" % (s["steps"], s["rel_drift"]))
    a.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    fig.savefig(out, dpi=120)


def main(argv):
    pos, words = split_argv(argv)
    try:
        opts, given = params.parse(PARAMS, words)
        if len(pos) == 2:
            if "fig" in given:
                raise params.ParamError("fig", "given twice (fig= and the second argument)")
            opts["fig"] = PARAMS["fig"].convert(pos.pop())
        if len(pos) != 1:
            raise params.ParamError("VERIFY_DIR", "give one folder holding " + ", ".join(RUNS))
        for name in RUNS:
            with as_argument("VERIFY_DIR"):
                r = RunFolder(os.path.join(pos[0], name)).require_complete()
                r.summary, r.timeseries
    except params.ParamError as e:
        params.fail(e)
    plot(pos[0], opts["fig"])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
