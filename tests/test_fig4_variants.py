"""The Fig. 4 variants page (analysis/fig4_variants.py): one row per run and output time, from the
comparison table spreading_compare wrote and the run's manifest; bad input names its argument."""
import json
import os
import subprocess
import sys

import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"


def fake_comparison(folder, A, energy, heights):
    os.makedirs(os.path.join(folder, "particles"))
    params = {"a": {"value": 3.0}, "E": {"value": 1e9}, "A": {"value": A}, "melt_energy": {"value": energy}, "relax_volume": {"value": "area"},
              "relax_flip": {"value": 0.05}}
    with open(os.path.join(folder, "particles", "manifest.json"), "w") as f:
        json.dump({"parameters": params, "wall_s": 12.0, "status": "complete"}, f)
    pd.DataFrame({"t_years": [0.0, 3.0], "height_diff_pct": heights, "width_diff_pct": [0.0, 2.5],
                  "area_error": [0.045, 0.077]}).to_csv(os.path.join(folder, "fig4_compare.csv"), index=False)


def test_page_has_one_row_per_run_and_time(tmp_path):
    fake_comparison(tmp_path / "base", 2.4e-19, "full", [1.3, -1.0])
    fake_comparison(tmp_path / "dev", 2.4e-19, "deviatoric", [1.3, -1.5])
    md = tmp_path / "page.md"
    p = subprocess.run([PY, "analysis/fig4_variants.py", f"md={md}", f"base={tmp_path / 'base'}", str(tmp_path / "dev")],
                       cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    rows = [ln for ln in md.read_text().splitlines() if ln.startswith("| base") or ln.startswith("| dev")]
    assert len(rows) == 4
    assert "| dev | 3 | 1e+09 | 2.4e-19 | deviatoric | area | 0.05 | – | complete | 12 | 3 | -1.5 % | +2.5 % | 7.7 % |" in rows


def test_a_folder_without_its_comparison_is_refused(tmp_path):
    p = subprocess.run([PY, "analysis/fig4_variants.py", str(tmp_path)], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "RUN_DIR" in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_a_manifest_without_the_settings_is_refused(tmp_path):
    fake_comparison(tmp_path / "old", 2.4e-19, "full", [1.3, -1.0])
    m = tmp_path / "old" / "particles" / "manifest.json"
    doc = json.loads(m.read_text())
    del doc["parameters"]["E"]
    m.write_text(json.dumps(doc))
    p = subprocess.run([PY, "analysis/fig4_variants.py", str(tmp_path / "old")], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "RUN_DIR" in p.stderr and "E" in p.stderr, p.stderr
