"""The spreading-shapes page (analysis/spreading_shapes.py): one row per run and output time from
the comparison spreading_compare wrote, the changes since t = 0 against the FEM's, and a verdict per
shape at its finer particle size; bad input names its argument.  Slow: the study's softer simulated ice
(E = 1e8 Pa) gives the linear scheme's Fig. 4 block the outline it has at E = 1e9."""
import json
import os
import subprocess

import numpy as np
import pandas as pd
import pytest

from analysis import spreading_shapes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"


def fake_run(folder, W, H, a, heights_p, heights_f, widths_p, widths_f, **settings):
    os.makedirs(os.path.join(folder, "compare"))
    par = {"Lx": {"value": W}, "Lz": {"value": H}, "a": {"value": a}, "A": {"value": 2.4e-19}, "E": {"value": 1e8},
           "melt_energy": {"value": "deviatoric"}, "relax_volume": {"value": "linear"}, "relax_flip": {"value": 0.05}}
    par.update({k: {"value": v} for k, v in settings.items()})
    with open(os.path.join(folder, "manifest.json"), "w") as f:
        json.dump({"parameters": par, "wall_s": 30.0, "status": "complete"}, f)
    pd.DataFrame({"t": [0.0, 1.0], "creep_time_ratio": [1e9, 12.0]}).to_csv(os.path.join(folder, "timeseries.csv"),
                                                                         index=False)
    hp, hf, wp, wf = (np.asarray(x, float) for x in (heights_p, heights_f, widths_p, widths_f))
    pd.DataFrame({"t_years": [0.0, 1.0, 2.0], "height_particle_m": hp, "height_fem_m": hf,
                  "height_diff_pct": 100 * (hp / hf - 1), "base_width_particle_m": wp, "base_width_fem_m": wf,
                  "width_diff_pct": 100 * (wp / wf - 1), "area_error": [0.04, 0.05, 0.06]}
                 ).to_csv(os.path.join(folder, "compare", "fig4_compare.csv"), index=False)


def test_change_error_leaves_out_the_start_offset():
    # a particle block 1 m too tall at t = 0 that thins by the FEM's amount has no thinning error
    e = spreading_shapes.change_error([31.0, 29.0, 27.0], [30.0, 28.0, 26.0])
    assert np.isnan(e[0]) and abs(e[1]) < 1e-12 and abs(e[2]) < 1e-12
    # thinning half as fast: -50 %
    assert spreading_shapes.change_error([30.0, 29.0], [30.0, 28.0])[1] == -0.5


def test_page_rows_and_verdicts(tmp_path):
    fake_run(tmp_path / "S1_a3", 30, 30, 3, [29, 28, 27], [28.6, 27.6, 26.6], [30, 32, 34], [30, 32, 34])
    fake_run(tmp_path / "S1_a2", 30, 30, 2, [29.4, 28.4, 27.4], [29.4, 28.4, 27.4], [30, 32, 34], [30, 32, 34])
    fake_run(tmp_path / "S5_a2", 150, 30, 2, [29.4, 29.2, 29.0], [29.4, 28.9, 28.4], [150, 151, 152], [150, 152, 154])
    md = tmp_path / "page.md"
    fig = tmp_path / "page.png"
    p = subprocess.run([PY, "analysis/spreading_shapes.py", f"md={md}", f"fig={fig}",
                        *(str(tmp_path / n) for n in ("S1_a3", "S1_a2", "S5_a2"))],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    text = md.read_text()
    assert sum(ln.startswith("| S") for ln in text.splitlines()) == 9
    doc = json.loads((tmp_path / "page.json").read_text())
    v = {d["shape"]: d for d in doc["verdicts"]}
    assert v["30 x 30 m"]["a_m"] == 2 and v["30 x 30 m"]["within_goal"]
    # the 150 m block thins at 0.4 / 1.0 of the FEM's rate and widens at half of it: -60 % and -50 %
    s5 = next(r for r in doc["runs"] if r["run"] == "S5_a2")["rows"][2]
    assert abs(s5["thinning_pct"] + 60.0) < 1e-9 and abs(s5["widening_pct"] + 50.0) < 1e-9
    assert v["150 x 30 m"]["within_goal"] is True      # 2.1 % and 1.3 %: the levels pass, the changes do not
    assert abs(v["150 x 30 m"]["thinning_last_pct"] + 60.0) < 1e-9
    assert next(r for r in doc["runs"] if r["run"] == "S1_a2")["creep_time_ratio_median"] == 12.0
    assert fig.exists() and fig.stat().st_size > 0


def test_a_run_without_its_comparison_is_refused(tmp_path):
    os.makedirs(tmp_path / "r")
    with open(tmp_path / "r" / "manifest.json", "w") as f:
        json.dump({"parameters": {}, "status": "complete"}, f)
    p = subprocess.run([PY, "analysis/spreading_shapes.py", str(tmp_path / "r")], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "RUN_DIR" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_variants_get_their_own_verdict(tmp_path):
    dev = {"melt_energy": "deviatoric", "relax_volume": "linear", "relax_flip": 0.0}
    fake_run(tmp_path / "a", 30, 30, 3, [29, 28, 27], [28.6, 27.6, 26.6], [30, 32, 34], [30, 32, 34], **dev)
    fake_run(tmp_path / "b", 60, 20, 3, [19, 18, 17], [19, 18, 17], [60, 62, 64], [60, 62, 64], **dev)
    fake_run(tmp_path / "c", 60, 20, 3, [19, 18.5, 18], [19, 18, 17], [60, 61, 62], [60, 62, 64],
             melt_energy="full", relax_volume="area", relax_flip=0.05)
    entries = [spreading_shapes.load(str(tmp_path / n)) for n in "abc"]
    assert spreading_shapes.main_settings(entries) == "deviatoric melt energy, linear volume rule, flips 0"
    v = spreading_shapes.verdicts(entries)
    assert [(d["shape"], d["settings"]) for d in v] == [
        ("30 x 30 m", "deviatoric melt energy, linear volume rule, flips 0"),
        ("60 x 20 m", "deviatoric melt energy, linear volume rule, flips 0"),
        ("60 x 20 m", "full melt energy, area volume rule, flips 0.05")]
    assert v[2]["thinning_last_pct"] == -50.0 and not v[2]["within_goal"]     # 18 against 17 m: +5.9 %


@pytest.mark.slow
def test_the_default_scheme_spreads_the_same_at_a_softer_simulated_ice(scene_runner):
    """The melt model's creep rate does not depend on E (lambda = 2 A_raw E^2 U / V, U ~ sigma^2 V / E, each melt
    relaxes sigma / E), so Fig. 4's block under spreading.py's scheme (deviatoric energy, linear volume rule, flips),
    at E = 1e8 and A sqrt(10) (the same creep/elastic time), must reach Fig. 4's physical times with the same outline
    as at E = 1e9 (measured at a = 3 m to 7 yr: heights within 0.05 m, base widths within 0.08 m; without flips
    heights equal and widths within 0.2 m; docs/notebook.md).  To 3 yr here: about 5 min at E = 1e9."""
    words = ["a=3", "out_years=[0,1.5,3]"]
    stiff = scene_runner("spreading", *words, "E=1e9", "A=2.4e-19", "t_end=946.73", sub="E1e9")
    soft = scene_runner("spreading", *words, "E=1e8", f"A={2.4e-19 * 10 ** 0.5:.6g}", f"t_end={946.73 / 10 ** 0.5:.6g}",
                        sub="E1e8")
    assert stiff.rc == 0 and soft.rc == 0, (stiff.stderr[-1000:], soft.stderr[-1000:])
    # the outline at each asked time (a run may add its end snapshot at t_end too)
    s1, s2 = ([{round(s["t_phys_years"], 2): s for s in r.summary["outline_stats"]}[y] for y in (0.0, 1.5, 3.0)]
              for r in (stiff, soft))
    a = 3.0
    for x, y in zip(s1, s2):
        assert abs(x["height_m"] - y["height_m"]) <= 0.1 * a, (x, y)      # a tenth of a particle
        assert abs(x["base_width_m"] - y["base_width_m"]) <= 0.1 * a, (x, y)
    assert s1[-1]["height_m"] < s1[0]["height_m"] - a      # and it did spread (by about 3.6 m at 3 yr)
    assert soft.manifest["steps"] < 0.2 * stiff.manifest["steps"]    # at a tenth of the steps
