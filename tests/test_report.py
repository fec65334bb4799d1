"""make report (engines/report.py): the recommendation logic on synthetic rows, the written files,
and one real two-run sweep of the modulus verification (about 10 s)."""
import csv
import os

import pytest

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


def test_recommend_picks_cheapest_setting_meeting_each_target():
    rec = R.recommend(SYN)
    assert rec[0.20]["value"] == "2"
    assert rec[0.05]["value"] == "4"
    assert rec[0.01]["value"] == "8"


def test_recommend_says_not_reached_and_counts_uncertainty():
    rows = [row("base", None, -0.03, 10.0, sigma=0.03), row("k", 1, 0.004, 1.0, sigma=0.02)]
    rec = R.recommend(rows)
    assert rec[0.01] is None                      # 0.4 % +- 2 % does not demonstrate 1 %
    assert rec[0.05]["value"] == "1"              # 2.4 % does
    assert R.recommend([row("base", None, 0.5, 1.0)]) == {0.01: None, 0.05: None, 0.20: None}


def test_merge_replaces_keys_and_keeps_order():
    assert R.merge(["a=1", "b=2", "c=3"], ["b=5", "d=4"]) == ["a=1", "c=3", "b=5", "d=4"]


def test_outputs_written_from_synthetic_rows(tmp_path):
    ver = R.Verification("synthetic", "synthetic check", "tension", "a number", ["base=1"], None,
                         [R.Knob("k", [1, 2, 3, 4, 8, 16, 32], lambda v: [f"k={v}"], 3)])
    R.write_csv(tmp_path / "report_synthetic.csv", SYN)
    R.plot(tmp_path / "report_synthetic.png", ver, SYN)
    R.write_markdown(tmp_path / "report.md", [(ver, SYN, "")], 12.0, False, 1)
    with open(tmp_path / "report_synthetic.csv") as f:
        got = list(csv.DictReader(f))
    assert len(got) == len(SYN) and got[3]["value"] == "4"
    assert (tmp_path / "report_synthetic.png").stat().st_size > 1000
    md = (tmp_path / "report.md").read_text()
    assert "| synthetic | 5 % | k = 4 (`k=4`) | -4.00 % | 5.0 |" in md
    assert "![synthetic](report_synthetic.png)" in md
    assert "offers none" in md                   # the mass/density scaling statement


def test_header_names_each_entrys_revision_after_a_partial_rerun(tmp_path):
    """only=NAME reruns one entry; the header must not stamp the others with its revision."""
    a = R.Verification("alpha", "alpha check", "tension", "a number", ["base=1"], None, [])
    b = R.Verification("beta", "beta check", "tension", "a number", ["base=1"], None, [])
    same = {"alpha": {"rev": "r1", "jobs": 2}, "beta": {"rev": "r1", "jobs": 2}}
    R.write_markdown(tmp_path / "one.md", [(a, SYN, ""), (b, SYN, "")], 1.0, False, 1, rev="r9", measured=same)
    md = (tmp_path / "one.md").read_text()
    assert "2 runs at a time" in md and "Code: git r1." in md and "r9" not in md
    mixed = {"alpha": {"rev": "r1", "jobs": 2}, "beta": {"rev": "r2", "jobs": 1}}
    R.write_markdown(tmp_path / "two.md", [(a, SYN, ""), (b, SYN, "")], 1.0, False, 1, rev="r2", measured=mixed)
    md = (tmp_path / "two.md").read_text()
    assert "alpha: git r1, 2 runs at a time; beta: git r2, 1 run at a time" in md and "Code: git" not in md
    assert R.provenance({}, ["alpha"], "r0", 1) == {("r0", 1): ["alpha"]}   # old metadata: the report's own


def test_render_rebuilds_report_from_csv(tmp_path):
    R.write_csv(tmp_path / "report_modulus.csv", SYN)
    assert R.read_csv(tmp_path / "report_modulus.csv")[3]["abs_error"] == pytest.approx(0.04)
    assert R.main([f"out={tmp_path}", "render=1"]) == 0
    md = (tmp_path / "report.md").read_text()
    assert "![modulus](report_modulus.png)" in md and "| modulus | 1 % |" in md
    assert "not measured in the last run" in md           # the other verifications have no CSV here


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
    out = tmp_path / "report"
    out.mkdir()
    R.write_csv(out / "report_modulus.csv", rows)
    R.write_markdown(out / "report.md", [(ver, rows, note)], 1.0, True, 1)
    assert "| modulus | 5 % |" in (out / "report.md").read_text()
    assert os.path.getsize(out / "report_modulus.csv") > 100
