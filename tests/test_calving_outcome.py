"""analysis/calving_outcome.py: the classes of synthetic spectra whose class is known by construction,
the free Eq. 2 fit without the largest piece on a sample drawn from Eq. 2, and the command line on a
small calving run."""
import os
import subprocess

import numpy as np
import pytest

from conftest import PY, ROOT, run_scene
from analysis import calving_outcome as co
from analysis.powerlaw_fit import sample_eq2


def spectrum(*groups):
    """counts from (size, how many) groups; every particle has the same mass (1 kg)."""
    c = np.concatenate([np.full(k, s, dtype=np.int64) for s, k in groups])
    return c, c.astype(float)


def cls(*groups):
    return co.classify(co.spectrum_numbers(*spectrum(*groups)))


def test_arrest_whole_block_with_a_few_chips():
    assert cls((1000, 1), (1, 20), (10, 4)) == "arrest"          # 96 % in one piece, 4 bergs


def test_grinding_when_singles_hold_most_of_the_mass():
    assert cls((400, 1), (1, 600)) == "grinding"
    assert cls((1, 1000)) == "grinding"                          # every bond broken


def test_calving_icebergs_of_many_sizes():
    c = [(500, 1), (30, 8), (12, 2), (3, 20), (1, 100)]           # 8 + 2 bergs hold 264/924, singles 100/924
    assert cls(*c) == "calving"
    n = co.spectrum_numbers(*spectrum(*c))
    assert n["bergs"] == 10 and n["berg_fraction"] == pytest.approx(264 / 924)
    assert n["singles_fraction"] == pytest.approx(100 / 924) and n["largest"] == 500


def test_partial_a_few_big_pieces_or_debris_without_bergs():
    assert cls((500, 1), (200, 2), (1, 100)) == "partial"         # two bergs only
    assert cls((600, 1), (5, 40), (1, 200)) == "partial"          # debris of 5-particle pieces, no bergs


def test_thresholds_inclusive_and_exclusive():
    # exactly 5 bergs of 10 with 20 % of the mass and singles at exactly 20 %: calving (>=, <=)
    assert cls((150, 1), (10, 5), (1, 50)) == "calving"
    assert cls((150, 1), (10, 4), (1, 50)) == "partial"           # 4 bergs
    assert cls((150, 1), (10, 5), (1, 51)) == "partial"           # singles above 20 %
    assert cls((150, 1), (9, 6), (1, 46)) == "partial"            # pieces of 9 are not bergs
    assert cls((901, 1), (1, 99)) == "arrest" and cls((900, 1), (1, 100)) == "partial"


def test_largest_piece_is_taken_by_mass():
    counts = np.array([100, 60, 10, 10, 10, 10, 10, 1])
    masses = np.array([100.0, 600.0, 10, 10, 10, 10, 10, 1])   # the 60-particle piece is the heaviest
    n = co.spectrum_numbers(counts, masses)
    assert n["largest"] == 60 and n["bergs"] == 6               # the 100-particle piece counts as a berg


def test_free_fit_leaves_out_the_largest_and_recovers_eq2():
    s = sample_eq2(1.5, 50.0, 3000, s_min=2, rng=7)
    counts = np.concatenate([s, [5000], np.ones(300, dtype=np.int64)])   # a grounded core and singles
    fit = co.free_fit(counts, counts.astype(float))
    assert fit["n"] == 3000                                     # s >= 2 only, the core left out
    assert abs(fit["tau"] - 1.5) < 3 * fit["tau_err"] and fit["tau_err"] < 0.1
    assert co.free_fit(np.array([900, 1, 1, 2, 2])) is None     # one distinct size >= 2: no fit


def _result(first=0.5, fs=0.0, duration=15.0, groups=((500, 1), (30, 8), (12, 2), (3, 20), (1, 100)),
            tau_early=1.5, tau_late=1.6):
    late = co.spectrum_numbers(*spectrum(*groups))
    r = {"first_crack_s": first, "duration_s": duration, "late": {**late, "fit": {"tau": tau_late, "tau_err": 0.2}},
         "early": {"fit": None if tau_early is None else {"tau": tau_early, "tau_err": 0.2}}}
    if fs > 0:
        r["first_crack_after_start_s"] = first - fs
    return r


def test_paper_criteria_are_the_issues_numbers():
    """Issue 16's target (the paper's Sect. 3 and Fig. 3A): a crack within 1 s, 10-20 s of calving, >= 5 bergs with
    >= 20 % of the mass, singles <= 20 %, tau in 1.5 +- 0.3 early and late."""
    ok = co.paper_criteria(_result())
    assert all(v[0] for v in ok.values()) and len(ok) == 6
    def failed(**kw):
        return [k for k, (met, _) in co.paper_criteria(_result(**kw)).items() if not met]
    assert failed(first=1.6) == ["first crack ≤ 1 s"]
    assert failed(first=10.6, fs=10.0) == []                     # settled: counted from fracture_start
    assert failed(first=None) == ["first crack ≤ 1 s"]
    assert failed(duration=7.6) == ["duration 10-20 s"] and failed(duration=20.0) == []
    assert failed(groups=((617, 1), (378, 1), (3, 3), (2, 2), (1, 12))) == ["≥ 5 bergs, ≥ 20 %"]
    assert failed(groups=((500, 1), (30, 8), (1, 300))) == ["singles ≤ 20 %"]
    assert failed(tau_early=None) == ["τ early in 1.5 ± 0.3"]
    assert failed(tau_late=1.81) == ["τ late in 1.5 ± 0.3"] and failed(tau_late=1.2) == []


def test_mid_event_stage_is_half_the_final_broken_bonds():
    """The mid-event time: the first row at which half of the run's final broken bonds are broken; none
    without a break.  The criteria with ``early="mid"`` judge that stage's exponent, not met without it."""
    t = np.arange(7) * 0.5
    assert co.mid_event_time(t, [0, 0, 10, 40, 49, 50, 100]) == 2.5
    assert co.mid_event_time(t, [0, 3, 3, 3, 3, 3, 3]) == 0.5           # one burst: at its first row
    assert co.mid_event_time(t, np.zeros(7)) is None
    r = _result(tau_early=2.5)
    r["mid"] = {"fit": {"tau": 1.4, "tau_err": 0.2}}
    assert all(met for met, _ in co.paper_criteria(r, early="mid").values())
    assert not co.paper_criteria(r)["τ early in 1.5 ± 0.3"][0]
    r["mid"] = None
    assert [k for k, (met, _) in co.paper_criteria(r, early="mid").items() if not met] == ["τ early in 1.5 ± 0.3"]


def test_command_line_on_a_small_run(tmp_path):
    r = run_scene("calving", tmp_path / "run", "Lx=12", "Lz=12", "water_level=8", "eps_c=3e-5",
                  "local_damping=0.03", "t_end=0.6", "early_time=0.3", "snapshots=[0,0.3]",
                  "prestress=cryostatic")
    assert r.rc == 0, r.stderr[-2000:]
    out = tmp_path / "map.md"
    p = subprocess.run([PY, os.path.join(ROOT, "analysis", "calving_outcome.py"), r.out, f"out={out}"],
                       capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert p.returncode == 0, p.stderr
    rows = [ln for ln in out.read_text().splitlines() if ln.startswith("| cryostatic")]
    assert len(rows) == 2                                       # the run's row and its cell's summary
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[7] == f"{r.summary.get('bonds_broken', 0)}/{r.manifest['info']['bonds_initial']}"
    assert cells[6] in co.CLASSES
    bad = subprocess.run([PY, os.path.join(ROOT, "analysis", "calving_outcome.py"), str(tmp_path / "nope")],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert bad.returncode == 2 and "RUN" in bad.stderr
