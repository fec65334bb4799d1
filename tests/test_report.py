"""make report (yade_scripts/studies/report.py, analysis/work_precision.py): recommendations,
curves and fitted orders on synthetic rows with known errors, costs and orders; the written
report against those numbers; option parsing; the source fingerprint; and one real two-run
sweep of the modulus verification (about 10 s)."""
import os
import re

import pytest

from analysis import work_precision as wp
from yade_scripts.studies import report as R


def row(knob, value, err, wall, sigma=None, status="complete"):
    return {"verification": "synthetic", "knob": knob, "value": "" if value is None else f"{value:g}",
            "words": "base=1" + ("" if value is None else f" k={value:g}"), "exit": 0 if err is not None else 3,
            "status": status, "wall_s": wall, "dt": 1e-4, "dt_over_limit": 0.3, "steps": 100, "particles": 10,
            "error": err, "abs_error": None if err is None else abs(err), "sigma": sigma,
            "message": "" if err is not None else "stopped"}


SYN = [row("base", None, -0.03, 10.0),
       row("k", 1, 0.30, 1.0),           # cheapest, but misses every target
       row("k", 2, 0.15, 2.0),           # cheapest within 20 %
       row("k", 4, -0.04, 5.0),          # cheapest within 5 %
       row("k", 8, 0.009, 40.0),         # within 1 %, dearer
       row("k", 16, 0.008, 80.0),        # within 1 %, dearest
       row("k", 32, None, 0.5, status="failed")]   # failed runs are never recommended
SYN_VER = R.Verification("synthetic", "synthetic check", "tension", "a number", ["base=1"], None,
                         [R.Knob("k", [1, 2, 3, 4, 8, 16, 32], lambda v: [f"k={v}"], 3)])


def test_recommend_picks_cheapest_setting_meeting_each_target():
    rec = wp.recommend(SYN)
    assert rec[0.20]["value"] == "2"
    assert rec[0.05]["value"] == "4"
    assert rec[0.01]["value"] == "8"


def test_recommend_says_not_reached_and_counts_uncertainty():
    rows = [row("base", None, -0.03, 10.0, sigma=0.03), row("k", 1, 0.004, 1.0, sigma=0.02)]
    rec = wp.recommend(rows)
    assert rec[0.01] is None                      # 0.4 % +- 2 % does not demonstrate 1 %
    assert rec[0.05]["value"] == "1"              # 2.4 % does
    assert wp.recommend([row("base", None, 0.5, 1.0)]) == {0.01: None, 0.05: None, 0.20: None}


def test_merge_replaces_keys_and_keeps_order():
    assert R.merge(["a=1", "b=2", "c=3"], ["b=5", "d=4"]) == ["a=1", "c=3", "b=5", "d=4"]


def test_curve_is_the_sweep_with_the_base_at_its_value():
    """The plotted curve of knob k: (wall, |error|) of every run with an error, the base case at k = 3,
    in order of k; the failed k = 32 is left out; an error of 0 is drawn at the floor."""
    pts = wp.curves(SYN_VER, SYN)["k"]
    assert [(v, x, y) for x, y, v, _ in pts] == [(1, 1.0, 0.30), (2, 2.0, 0.15), (3, 10.0, 0.03), (4, 5.0, 0.04),
                                                (8, 40.0, 0.009), (16, 80.0, 0.008)]
    exact = [row("base", None, 0.0, 3.0), row("k", 1, 0.2, 1.0)]
    assert [y for _, y, _, _ in wp.curves(SYN_VER, exact)["k"]] == [0.2, 1e-6]


def convergent(p_value, q_wall, values, base, c=0.01, w=4.0):
    """Rows of knob 'a' with |error| = c a^p_value and wall = w a^(p_value/q_wall) (error ~ wall^q_wall)."""
    rows = []
    for a in values:
        err, wall = c * a ** p_value, w * a ** (p_value / q_wall)
        rows.append(row("base" if a == base else "a", None if a == base else a, -err, wall))
    rows.sort(key=lambda r: r["knob"] != "base")
    return rows


def test_fitted_orders_of_a_second_order_sweep():
    """|error| = 0.01 a^2 at wall 4 a^-2: order 2 in a, -1 in wall time."""
    rows = convergent(2.0, -1.0, [0.25, 0.5, 1.0, 2.0], base=1.0)
    ver = R.Verification("conv", "t", "tension", "r", ["base=1"], None, [R.Knob("a", [], None, 1.0)])
    pts = wp.curves(ver, rows)["a"]
    assert [v for _, _, v, _ in pts] == [0.25, 0.5, 1.0, 2.0]
    assert wp.order([(v, y) for _, y, v, _ in pts]) == pytest.approx(2.0, abs=1e-12)
    assert wp.order([(x, y) for x, y, _, _ in pts]) == pytest.approx(-1.0, abs=1e-12)
    notes = wp.notes_for(ver, rows)
    assert "a: fitted |error| ~ value^2 and ~ wall^-1 over the sweep" in notes, notes
    assert not any("not more accurate" in n or "monotonically" in n for n in notes), notes


def test_fitted_order_of_a_first_order_sweep_and_of_a_knob_without_effect():
    """|error| = 0.05 f (first order, error ~ wall^-0.5); a knob K whose error stays at 2 % while the
    wall time grows tenfold has order 0 and is reported as not controlling the error."""
    rows = convergent(1.0, -0.5, [0.1, 0.3, 0.9], base=0.3, c=0.05)
    assert wp.order([(float(r["value"] or 0.3), r["abs_error"]) for r in rows]) == pytest.approx(1.0, abs=1e-12)
    assert wp.order([(r["wall_s"], r["abs_error"]) for r in rows]) == pytest.approx(-0.5, abs=1e-12)
    flat = [row("base", None, 0.02, 1.0), row("K", 10, 0.02, 3.0), row("K", 100, 0.02, 10.0)]
    ver = R.Verification("flat", "t", "tension", "r", ["base=1"], None, [R.Knob("K", [], None, 1)])
    notes = wp.notes_for(ver, flat)
    assert wp.order([(1, 0.02), (10, 0.02), (100, 0.02)]) == pytest.approx(0.0, abs=1e-12)
    assert any(n.startswith("K: the most expensive setting (100) is not more accurate than the cheapest (1): "
                            "2 % vs 2 %") and "does not control the error" in n for n in notes), notes
    assert wp.order([(1.0, 0.1)]) is None and wp.order([(1.0, 0.1), (1.0, 0.2)]) is None


def test_report_states_the_known_numbers(tmp_path):
    wp.write_csv(tmp_path / "report_synthetic.csv", SYN)
    back = wp.read_csv(tmp_path / "report_synthetic.csv")
    assert [r["abs_error"] for r in back] == [0.03, 0.30, 0.15, 0.04, 0.009, 0.008, None]
    assert [r["wall_s"] for r in back] == [10.0, 1.0, 2.0, 5.0, 40.0, 80.0, 0.5] and back[6]["exit"] == 3
    wp.plot(tmp_path / "report_synthetic.png", SYN_VER, back)
    wp.write_markdown(tmp_path / "report.md", [(SYN_VER, back, "")], 12.0, False, 1)
    md = (tmp_path / "report.md").read_text()
    assert "| synthetic | 1 % | k = 8 (`k=8`) | +0.90 % | 40.0 |" in md
    assert "| synthetic | 5 % | k = 4 (`k=4`) | -4.00 % | 5.0 |" in md
    assert "| synthetic | 20 % | k = 2 (`k=2`) | +15.00 % | 2.0 |" in md
    assert "0.2 min of sweeps" in md                          # 12 s
    assert "| k | 16 | +0.80 % | 0.30 | 100 | 10 | 80.0 |" in md
    link = re.search(r"\[report_method\.md\]\(([^)]+)\)", md).group(1)
    assert os.path.samefile(os.path.join(tmp_path, link), wp.METHOD)


def test_header_names_each_entrys_revision_after_a_partial_rerun(tmp_path):
    """only=NAME reruns one entry; the header must not stamp the others with its revision."""
    a = R.Verification("alpha", "alpha check", "tension", "a number", ["base=1"], None, [])
    b = R.Verification("beta", "beta check", "tension", "a number", ["base=1"], None, [])
    same = {"alpha": {"rev": "r1", "jobs": 2}, "beta": {"rev": "r1", "jobs": 2}}
    wp.write_markdown(tmp_path / "one.md", [(a, SYN, ""), (b, SYN, "")], 1.0, False, 1, rev="r9", measured=same)
    md = (tmp_path / "one.md").read_text()
    assert "2 runs at a time" in md and "Code: git r1." in md and "r9" not in md
    mixed = {"alpha": {"rev": "r1", "jobs": 2}, "beta": {"rev": "r2", "jobs": 1}}
    wp.write_markdown(tmp_path / "two.md", [(a, SYN, ""), (b, SYN, "")], 1.0, False, 1, rev="r2", measured=mixed)
    md = (tmp_path / "two.md").read_text()
    assert "alpha: git r1, 2 runs at a time; beta: git r2, 1 run at a time" in md and "Code: git" not in md
    assert wp.provenance({}, ["alpha"], "r0", 1) == {("r0", 1): ["alpha"]}   # old metadata: the report's own


def test_render_rebuilds_report_from_csv(tmp_path):
    wp.write_csv(tmp_path / "report_modulus.csv", SYN)
    with open(tmp_path / "report_meta.json", "w") as f:
        f.write('{"quick": true, "jobs": 2, "notes": {}, "total_s": 90.0, "rev": "abc"}')
    assert R.main([f"out={tmp_path}", "render=1"]) == 0
    md = (tmp_path / "report.md").read_text()
    assert "| modulus | 1 % | k = 8 (`k=8`) | +0.90 % | 40.0 |" in md
    assert "| modulus | 20 % | k = 2 (`k=2`) | +15.00 % | 2.0 |" in md
    assert "1.5 min of sweeps in all, 2 runs at a time" in md and "Code: git abc." in md
    names = {v.name for v in R.verifications()} - {"modulus"}
    assert not [n for n in names if re.search(rf"\| {n} \| \d+ % \|", md)]    # no CSV, no recommendation


def test_bad_options_stop_before_anything_is_written(tmp_path, capsys):
    out = tmp_path / "rep"
    for words, name in ((["quick=2"], "quick"), (["only=modulus,drat"], "only"), (["jbos=1"], "jbos"),
                        (["jobs=0"], "jobs")):
        with pytest.raises(SystemExit) as e:
            R.main([f"out={out}", *words])
        err = capsys.readouterr().err
        assert e.value.code == 2 and err.count("\n") == 1 and f"'{name}'" in err, err
        assert not out.exists()
    opts = R.options(["only=glen,modulus", "quick=1", "out=/tmp/x"])
    assert opts["only"] == {"glen", "modulus"} and opts["out"] == "/tmp/x"
    assert opts["runs"] == os.path.join(R.ROOT, "runs", "report_quick")


def test_fingerprint_covers_what_the_runs_execute(tmp_path, monkeypatch):
    """A scene's fingerprint covers the scene, the engine modules it imports (nested packages too)
    and the calibration, not the studies or other scenes; any change of one of them changes it."""
    files = R.fingerprint_files(["tension"])
    for f in ("yade_scripts/tension.py", "engines/run/params.py", "engines/run/setup.py", "engines/model/material.py",
              "data/calibration.json"):
        assert f in files, f
    assert not [f for f in files if f.startswith("yade_scripts/studies/") or f == "yade_scripts/calving.py"], files
    for f in ("a/x.py", "b/y.json"):
        os.makedirs(tmp_path / os.path.dirname(f), exist_ok=True)
        (tmp_path / f).write_text("1")
    monkeypatch.setattr(R, "ROOT", str(tmp_path))
    fp = R.sources_fingerprint(["a/x.py", "b/y.json"])
    (tmp_path / "b/y.json").write_text("2")
    assert R.sources_fingerprint(["a/x.py", "b/y.json"]) != fp
    (tmp_path / "b/y.json").write_text("1")
    assert R.sources_fingerprint(["b/y.json", "a/x.py"]) == fp
    assert R.sources_fingerprint(["a/x.py"]) != fp


def test_quick_sweep_of_one_verification(tmp_path):
    """Two real runs (base and a=2) of the static-tension modulus check, through the report's own path."""
    ver = [v for v in R.verifications() if v.name == "modulus"][0]
    ver.knobs = [k for k in ver.knobs if k.name.startswith("particle diameter")]
    rows, note = R.run_verification(ver, True, str(tmp_path / "runs"), 1, lambda r: None)
    assert [r["knob"] for r in rows] == ["base", "particle diameter a (m)"]
    assert all(r["status"] == "complete" and r["wall_s"] > 0 for r in rows), rows
    base, coarse = rows
    assert base["abs_error"] < 0.02                  # README: -0.5 % at a = 1
    assert coarse["abs_error"] > base["abs_error"]   # the coarser lattice is less accurate ...
    assert coarse["particles"] < base["particles"]   # ... and smaller
    wp.write_csv(tmp_path / "report_modulus.csv", rows)
    back = wp.read_csv(tmp_path / "report_modulus.csv")
    assert [r["error"] for r in back] == pytest.approx([r["error"] for r in rows], rel=1e-12)
    assert [r["particles"] for r in back] == [r["particles"] for r in rows]
