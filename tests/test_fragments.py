"""Tests of the fragment-size analysis layer (engines.model.graph, analysis.run_folder,
analysis.fragments, analysis.powerlaw_fit).

Pure Python; never imports YADE.  Run:
    /usr/bin/python3 -m pytest -q tests/test_fragments.py
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.special import zeta

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.fragments import (  # noqa: E402
    fragment_labels, fragment_sizes, fragments_from_snapshot, log_binned_distribution)
from analysis.run_folder import RunFolder, RunFolderError, read_snapshot, split_argv  # noqa: E402
from engines.model.graph import components  # noqa: E402
from analysis.powerlaw_fit import (  # noqa: E402
    fit_eq2, fit_power_law, likelihood_ratio_test, range_test, sample_eq2, theory_exponent)


ROOT = Path(__file__).resolve().parents[1]


# ---------------------------------------------------------------- engines.model.graph
def test_components_hand_made_graph():
    # 0-1-2 path, 3 isolated, 4-5 edge given twice and reversed, 6 with a self-loop, 7-8-9-7 cycle
    pairs = [[1, 0], [1, 2], [4, 5], [5, 4], [4, 5], [6, 6], [7, 8], [8, 9], [9, 7]]
    labels, sizes = components(10, pairs)
    assert labels.dtype == np.int64 and sizes.dtype == np.int64
    assert labels.tolist() == [0, 0, 0, 1, 2, 2, 3, 4, 4, 4]      # numbered by smallest vertex
    assert sizes.tolist() == [3, 1, 2, 1, 3]
    assert sizes.sum() == 10 and np.all(sizes[labels] == [3, 3, 3, 1, 2, 2, 1, 3, 3, 3])


def test_components_numbering_follows_smallest_vertex():
    # component of vertex 0 reached only through high vertices; 2 and 5 form the second component
    labels, sizes = components(6, [[4, 0], [3, 4], [5, 2], [1, 3]])
    assert labels.tolist() == [0, 0, 1, 0, 0, 1] and sizes.tolist() == [4, 2]


def test_components_no_edges_and_empty_graph():
    for pairs in (None, [], np.empty((0, 2), int)):
        labels, sizes = components(4, pairs)
        assert labels.tolist() == [0, 1, 2, 3] and sizes.tolist() == [1, 1, 1, 1]
    labels, sizes = components(0, [])
    assert labels.size == 0 and sizes.size == 0


def test_components_one_big_component():
    rng = np.random.default_rng(0)
    n = 200
    order = rng.permutation(n)                    # a random spanning path plus random chords
    pairs = np.column_stack([order[:-1], order[1:]])
    pairs = np.vstack([pairs, rng.integers(0, n, size=(300, 2))])
    labels, sizes = components(n, pairs)
    assert np.all(labels == 0) and sizes.tolist() == [n]


@pytest.mark.parametrize("n,pairs", [(3, [[0, 3]]), (3, [[-1, 0]]), (3, [[0, 1, 2]]), (3, [0, 1]), (-1, [])])
def test_components_bad_input(n, pairs):
    with pytest.raises(ValueError):
        components(n, pairs)


# ---------------------------------------------------------------- fragments
def test_chain_is_one_fragment():
    bonds = np.array([[i, i + 1] for i in range(9)])
    labels = fragment_labels(10, bonds)
    assert np.all(labels == labels[0])
    assert fragment_sizes(10, bonds).tolist() == [10]


def test_two_triangles_and_isolated_nodes():
    bonds = np.array([[0, 1], [1, 2], [2, 0], [3, 4], [4, 5], [5, 3], [5, 5], [0, 1]])
    masses = np.arange(1.0, 9.0)                  # kg, particles 0..7
    labels = fragment_labels(8, bonds)
    assert len(set(labels[:3])) == 1 and len(set(labels[3:6])) == 1
    assert len(set(labels)) == 4                  # 2 triangles + particles 6, 7
    counts, mass = fragment_sizes(8, bonds, masses)
    assert sorted(counts.tolist()) == [1, 1, 3, 3]
    assert mass[labels[0]] == pytest.approx(6.0)
    assert mass[labels[3]] == pytest.approx(15.0)
    assert mass[labels[6]] == pytest.approx(7.0)
    assert mass.sum() == pytest.approx(masses.sum())
    assert np.all(counts[labels] == [3, 3, 3, 3, 3, 3, 1, 1])


def test_no_bonds_and_bad_bonds():
    assert fragment_sizes(4, np.empty((0, 2), int)).tolist() == [1, 1, 1, 1]
    assert fragment_labels(0, []).size == 0
    with pytest.raises(ValueError):
        fragment_labels(3, [[0, 3]])
    with pytest.raises(ValueError):
        fragment_sizes(3, [[0, 1]], masses=[1.0, 2.0])


def _write_snapshot(tmp_path, ids, bonds):
    rows = ["id,x,y,z,radius,mass,vx,vy,vz"]
    for k, i in enumerate(ids):
        rows.append(f"{i},{k}.0,0.0,{-k}.5,0.5,{10.0 * (k + 1)},0.1,0,{k}")
    pf, bf = tmp_path / "particles.csv", tmp_path / "bonds.csv"
    pf.write_text("\n".join(rows) + "\n")
    bf.write_text("id1,id2\n" + "".join(f"{a},{b}\n" for a, b in bonds))
    return pf, bf


def test_snapshot_noncontiguous_ids(tmp_path):
    ids = [107, 3, 55, 12, 900, 41]               # file order, masses 10..60 kg
    pf, bf = _write_snapshot(tmp_path, ids, [(3, 55), (55, 107), (900, 41)])
    snap = read_snapshot(pf, bf)
    assert snap.ids.tolist() == ids
    assert snap.pos.shape == (6, 3) and snap.vel.shape == (6, 3)
    assert snap.pos[2].tolist() == [2.0, 0.0, -2.5]
    assert sorted(map(sorted, snap.bonds.tolist())) == [[0, 2], [1, 2], [4, 5]]
    fr = fragments_from_snapshot(pf, bf)
    assert fr.n_fragments == 3
    assert sorted(fr.counts.tolist()) == [1, 2, 3]
    by_id = dict(zip(ids, fr.labels))
    assert fr.counts[by_id[107]] == 3 and fr.masses[by_id[107]] == pytest.approx(10 + 20 + 30)
    assert fr.counts[by_id[12]] == 1 and fr.masses[by_id[12]] == pytest.approx(40)
    assert fr.masses[by_id[41]] == pytest.approx(50 + 60)


def test_snapshot_header_only_bonds_and_unknown_id(tmp_path):
    pf, bf = _write_snapshot(tmp_path, [5, 9, 2], [])
    assert fragments_from_snapshot(pf, bf).counts.tolist() == [1, 1, 1]
    pf, bf = _write_snapshot(tmp_path, [5, 9, 2], [(5, 7)])
    with pytest.raises(ValueError, match="unknown particle id 7"):
        read_snapshot(pf, bf)


# ---------------------------------------------------------------- analysis.run_folder
def _write_run(path, status="complete", summary=True):
    """A run folder as the runner writes it: two snapshots of 3 particles (ids 7, 3, 5)."""
    snaps = path / "snapshots"
    snaps.mkdir(parents=True)
    man = {"scene": "test", "status": status, "reason": None if status == "complete" else "why",
           "parameters": {"a": {"value": 1.0, "unit": "m", "given": False},
                          "seed": {"value": 4, "unit": "-", "given": True}},
           "info": {"particles": 3}, "steps": 20, "t_sim": 2.0, "wall_s": 1.0}
    (path / "manifest.json").write_text(json.dumps(man))
    if summary:
        (path / "summary.json").write_text(json.dumps({"answer": 42}))
    (path / "timeseries.csv").write_text("t,step,Ekin\n0.0,0,1.5\n1.0,10,2.5\n")
    (snaps / "snapshots.csv").write_text("index,t,step,particles,bonds\n0,0.0,0,0000_particles.csv,0000_bonds.csv\n"
                                         "1,2.0,20,0001_particles.csv,0001_bonds.csv\n")
    for k, bonds in enumerate(([(7, 3), (3, 5)], [(5, 3)])):
        rows = ["id,x,y,z,radius,mass,vx,vy,vz"] + [f"{i},{i}.0,0,{k},0.5,2.0,0,0,0" for i in (7, 3, 5)]
        (snaps / f"000{k}_particles.csv").write_text("\n".join(rows) + "\n")
        (snaps / f"000{k}_bonds.csv").write_text("id1,id2\n" + "".join(f"{a},{b}\n" for a, b in bonds))
    return RunFolder(path)


def test_run_folder_reads_every_file(tmp_path):
    run = _write_run(tmp_path / "r")
    assert run.complete and run.status == "complete" and run.require_complete() is run
    assert run.params == {"a": 1.0, "seed": 4} and run.units == {"a": "m", "seed": "-"}
    assert run.info == {"particles": 3} and run.summary == {"answer": 42}
    assert run.timeseries["Ekin"].tolist() == [1.5, 2.5]
    assert len(run) == 2 and run.snapshot_times.tolist() == [0.0, 2.0] and run.snapshot_time(-1) == 2.0
    assert [run.nearest_snapshot(t) for t in (-5, 0.9, 1.0, 1.1, 99)] == [0, 0, 0, 1, 1]  # tie: the first
    s0, s1 = run.snapshot(0), run.snapshot(-1)
    assert s0.ids.tolist() == [7, 3, 5] and s0.bonds.tolist() == [[0, 1], [1, 2]]
    assert s1.bond_ids.tolist() == [[5, 3]] and s1.bonds.tolist() == [[2, 1]]
    assert s1.index_of(s0.bond_ids).tolist() == [[0, 1], [1, 2]]
    assert run.particles(1)["z"].tolist() == [1.0, 1.0, 1.0]
    assert fragments_from_snapshot(*run.snapshot_files(0)).counts.tolist() == [3]
    assert sorted(fragments_from_snapshot(*run.snapshot_files(1)).counts.tolist()) == [1, 2]
    with pytest.raises(RunFolderError, match="no snapshot 2"):
        run.snapshot(2)


def test_run_folder_errors(tmp_path):
    run = _write_run(tmp_path / "r", status="failed", summary=False)
    assert not run.complete and run.is_run()
    with pytest.raises(RunFolderError, match="failed, not complete"):
        run.require_complete()
    with pytest.raises(RunFolderError, match="no summary.json"):
        run.summary
    empty = RunFolder(tmp_path / "nothing")
    assert not empty.is_run()
    with pytest.raises(RunFolderError, match="no manifest.json"):
        empty.manifest
    (tmp_path / "torn").mkdir()
    (tmp_path / "torn" / "manifest.json").write_text('{"status": "comp')
    with pytest.raises(RunFolderError, match="not valid JSON"):
        RunFolder(tmp_path / "torn").status


def test_split_argv(tmp_path):
    odd = tmp_path / "D_=_0"                       # a run folder with '=' in its name
    odd.mkdir()
    assert split_argv(["a=1", "runs/x", str(odd), "b=c=d"]) == (["runs/x", str(odd)], ["a=1", "b=c=d"])


# ---------------------------------------------------------------- command lines
@pytest.mark.parametrize("script,words,name", [
    ("calving_figures.py", ["fig2=F.png", "times=a,b", "RUN"], "times"),
    ("calving_figures.py", ["fig2=F.png"], "RUN"),
    ("creep_k_plot.py", ["out=F.csv", "bogus=1", "RUN"], "bogus"),
    ("glen_fit.py", ["out=F.json", "calibrate=maybe", "RUN"], "calibrate"),
    ("glen_fit.py", ["out=F.json", "RUN"], "RUN_DIR"),
    ("plot_verification.py", ["RUN", "F.png"], "VERIFY_DIR"),
    ("slope_plots.py", ["RUN", "figdir=FIGS", "only=fig9"], "only"),
    ("spreading_compare.py", ["run=RUN", "out=OUT", "close=-1"], "close"),
])
def test_bad_arguments_exit_2_naming_the_parameter_and_write_nothing(tmp_path, script, words, name):
    run = _write_run(tmp_path / "run")
    sub = {"RUN": str(run.path), "F.png": str(tmp_path / "f.png"), "F.csv": str(tmp_path / "f.csv"),
           "F.json": str(tmp_path / "f.json"), "FIGS": str(tmp_path / "figs"), "OUT": str(tmp_path / "out")}
    argv = []
    for w in words:
        k, eq, v = w.partition("=")
        argv.append(k + eq + sub.get(v, v) if eq else sub.get(w, w))
    before = sorted(p.name for p in tmp_path.iterdir())
    p = subprocess.run([sys.executable, str(ROOT / "analysis" / script), *argv], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and f"parameter '{name}'" in lines[0], p.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


# ---------------------------------------------------------------- sampler
def test_theory_exponent():
    assert theory_exponent(2) == pytest.approx(1.5)
    assert theory_exponent(3) == pytest.approx(5 / 3)


def test_sampler_matches_pmf():
    tau, s0, n = 1.5, 20.0, 200_000
    s = sample_eq2(tau, s0, n, rng=1)
    k = np.arange(1, 2000)
    p = k ** -tau * np.exp(-k / s0)
    p /= p.sum()
    obs = np.bincount(s, minlength=2000)[1:2000]
    for j in range(8):                            # s = 1..8: within 4 sigma
        assert abs(obs[j] - n * p[j]) < 4 * np.sqrt(n * p[j])


def test_sampler_power_law_tail_beyond_table():
    tau, n = 1.5, 200_000                         # mass above 2^21 ~ 5e-4: uses the tail branch
    s = sample_eq2(tau, np.inf, n, rng=2)
    expect = n * zeta(tau, 2**21) / zeta(tau, 1)
    assert abs((s >= 2**21).sum() - expect) < 4 * np.sqrt(expect)
    p1 = n / zeta(tau, 1)
    assert abs((s == 1).sum() - p1) < 4 * np.sqrt(p1)


# ---------------------------------------------------------------- fits
@pytest.mark.parametrize("tau,s0,seed", [(1.5, 50.0, 11), (5 / 3, 200.0, 12)])
def test_free_fit_recovers_parameters(tau, s0, seed):
    s = sample_eq2(tau, s0, 5000, rng=seed)
    f = fit_eq2(s)
    assert f.converged and f.model == "eq2" and not f.tau_fixed and f.n == 5000
    assert abs(f.tau - tau) < 3 * f.tau_err and abs(f.tau - tau) < 0.1
    assert abs(f.s0 - s0) < 3 * f.s0_err
    assert 0 < f.tau_err < 0.05 and f.s0_err > 0


@pytest.mark.parametrize("tau,s0,seed", [(1.5, 50.0, 21), (5 / 3, 200.0, 22)])
def test_fixed_tau_fit_recovers_s0(tau, s0, seed):
    s = sample_eq2(tau, s0, 5000, rng=seed)
    f = fit_eq2(s, tau=tau)
    assert f.converged and f.tau_fixed and f.tau == tau and np.isnan(f.tau_err)
    assert abs(f.s0 - s0) < 3 * f.s0_err
    lrt = likelihood_ratio_test(f, fit_eq2(s))     # true tau: no evidence against it
    assert lrt["dof"] == 1 and lrt["p_value"] > 0.003


def test_reported_errors_are_honest():
    fits = [fit_eq2(sample_eq2(1.5, 50.0, 1000, rng=100 + k)) for k in range(30)]
    spread = np.std([f.tau for f in fits], ddof=1)
    reported = np.mean([f.tau_err for f in fits])
    assert reported / 1.5 < spread < 1.5 * reported


def test_s_min_excludes_small_sizes():
    s = sample_eq2(1.5, 50.0, 5000, s_min=3, rng=5)
    assert s.min() >= 3
    f = fit_eq2(np.concatenate([s, np.ones(500, int)]), s_min=3)   # sizes 1 ignored
    assert f.n == 5000 and f.s_min == 3 and abs(f.tau - 1.5) < 3 * f.tau_err


def test_pure_power_law_fit_recovers_grinding_exponent():
    s = sample_eq2(2.3, np.inf, 5000, rng=7)
    f = fit_power_law(s)
    assert f.converged and f.model == "power_law" and np.isinf(f.s0)
    assert abs(f.tau - 2.3) < 3 * f.tau_err and abs(f.tau - 2.3) < 0.1
    g = fit_eq2(s)                                # free Eq. 2 fit: s0 large or infinite
    assert g.model == "power_law" or g.s0 > 10 * s.mean()


def test_fit_rejects_bad_input():
    with pytest.raises(ValueError):
        fit_eq2([1.5, 2, 3])
    with pytest.raises(ValueError):
        fit_eq2([4, 4, 4])
    with pytest.raises(ValueError):
        fit_eq2([1, 2] * 10)                      # no maximum-likelihood estimate exists
    assert fit_eq2([1, 2] * 10, tau=1.5).converged


# ---------------------------------------------------------------- binning
def test_log_binned_integer_bins_and_normalisation():
    s = sample_eq2(1.5, 50.0, 5000, rng=3)
    d = log_binned_distribution(s, bins_per_decade=5)
    assert d.lo[:5].tolist() == [1, 2, 3, 4, 7] and d.hi[:5].tolist() == [1, 2, 3, 6, 9]
    assert np.all(d.widths == d.hi - d.lo + 1)
    assert np.all(d.lo[1:] == d.hi[:-1] + 1) and d.hi[-1] >= s.max()
    assert d.counts.sum() == s.size
    assert np.sum(d.n * d.widths) == pytest.approx(1.0)
    raw = log_binned_distribution(s, bins_per_decade=5, normalise="none")
    assert np.sum(raw.n * raw.widths) == pytest.approx(s.size)
    k = np.arange(1, 5000)
    p = k ** -1.5 * np.exp(-k / 50.0)
    p /= p.sum()
    assert abs(d.n[0] - p[0]) < 4 * d.err[0]      # first bin is s = 1: n(1) = P(1)
    assert np.all(d.err[d.counts > 0] > 0) and np.all(d.err[d.counts == 0] == 0)


def test_log_binned_continuous_masses():
    m = np.random.default_rng(4).pareto(1.0, 3000) * 900.0 + 900.0   # kg
    d = log_binned_distribution(m, bins_per_decade=4, s_min=900.0)
    assert d.counts.sum() == m.size
    assert np.sum(d.n * d.widths) == pytest.approx(1.0)
    assert np.allclose(d.centres, np.sqrt(d.lo * d.hi))


def test_spectrum_convention_reports_apart_and_tests_the_exponent():
    """fit_spectrum: singles and the largest piece counted apart, the fit over s >= 2 without the
    largest; the LR test keeps tau = 1.5 for an Eq. 2 sample drawn at 1.5 (p > 0.01 for 18 of 20
    seeds at least: a 1 % test) and rejects it (p < 0.01) for a grinding sample at tau = 3."""
    from analysis.powerlaw_fit import fit_spectrum
    kept = 0
    for seed in range(20):
        s = sample_eq2(1.5, 50.0, 300, s_min=2, rng=np.random.default_rng(seed))
        f = fit_spectrum(np.concatenate([s, np.ones(40, int), [5000]]), 1.5)
        assert f.largest == 5000 and f.singles == 40 and f.n == 300
        assert f.singles_frac == pytest.approx(40 / (s.sum() + 40 + 5000))
        kept += f.lr_p > 0.01
    assert kept >= 18
    g = sample_eq2(3.0, np.inf, 300, s_min=2, rng=np.random.default_rng(7))
    f = fit_spectrum(np.concatenate([g, [4000]]), 1.5)
    assert f.free.tau > 2.3 and f.lr_p < 0.01
    few = fit_spectrum([1, 1, 2, 900], 1.5)
    assert few.free is None and few.n == 1 and "pieces to fit" in few.error


def test_range_test_keeps_one_eq2_and_flags_steep_small_pieces():
    """Samples of known laws: one Eq. 2 (tau 1.5, s0 1000) over its whole range is not flagged; the
    same bergs with as many pieces again from a steep power law (tau 3, grain-scale debris) are, and
    the fit over s >= 8 finds the bergs' 1.5 within its error."""
    one = sample_eq2(1.5, 1000.0, 300, s_min=2, rng=11)
    t = range_test(one, 8, n_boot=60, rng=2)
    assert t["p"] > 0.1 and abs(t["drop"]) < 3 * t["high"].tau_err, t
    debris = sample_eq2(3.0, np.inf, 300, s_min=2, rng=12)
    t = range_test(np.concatenate([one, debris]), 8, n_boot=60, rng=2)
    assert t["p"] < 0.05 and t["drop"] > 0.2, t
    assert abs(t["high"].tau - 1.5) < 2 * t["high"].tau_err, t
    with pytest.raises(ValueError):
        range_test(np.array([2, 3, 9, 10]), 8)
