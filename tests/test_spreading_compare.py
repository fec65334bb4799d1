"""The Fig. 4 comparison pipeline (analysis/spreading_compare.py): outline metrics against
known outlines, and a small particle spreading run (mass, symmetry, the whole pipeline)."""
import os

import numpy as np
import pandas as pd
import pytest

from analysis import spreading_compare as sc


def rect(x0, x1, z0, z1):
    return np.array([[x0, z0], [x1, z0], [x1, z1], [x0, z1]], float)


def grid_for(*polys, h=0.05):
    P = np.vstack(polys)
    return sc.Grid.around((P[:, 0].min(), P[:, 0].max(), P[:, 1].min(), P[:, 1].max()), h, pad=1.0)


def test_identical_outlines_give_zero_area_error():
    P = np.array([[-15, 0], [15, 0], [12, 20], [0, 30], [-12, 20]], float)
    g = grid_for(P)
    m = sc.polygon_mask(P, g)
    x, z = P[:, 0], P[:, 1]
    exact = 0.5 * abs(np.sum(x * np.roll(z, -1) - np.roll(x, -1) * z))
    assert abs(sc.mask_area(m, g) - exact) < 100 * g.h      # perimeter x pixel
    met = sc.outline_metrics(m, sc.polygon_mask(P.copy(), g), g, 900.0)
    assert met["area_between_m2"] == 0.0 and met["area_error"] == 0.0


def test_shifted_and_scaled_rectangles_give_the_analytic_area():
    A = rect(-15, 15, 0, 30)
    g = grid_for(A, rect(-18, 18, 0, 30), h=0.05)   # edges on pixel boundaries: exact
    mA = sc.polygon_mask(A, g)
    assert sc.mask_area(mA, g) == pytest.approx(900.0, rel=1e-9)
    # shifted by 3 m: two 3 m x 30 m strips
    met = sc.outline_metrics(mA, sc.polygon_mask(rect(-12, 18, 0, 30), g), g, 900.0)
    assert met["area_between_m2"] == pytest.approx(180.0, rel=1e-9)
    assert met["area_error"] == pytest.approx(0.2, rel=1e-9)
    # spread (same area class as the benchmark): 36 m x 25 m against 30 m x 30 m
    B = rect(-18, 18, 0, 25)
    met = sc.outline_metrics(mA, sc.polygon_mask(B, g), g, 900.0)
    assert met["area_between_m2"] == pytest.approx(900 + 900 - 2 * 30 * 25, rel=1e-9)
    assert sc.mask_height(sc.polygon_mask(B, g), g) == pytest.approx(25.0, abs=1e-9)
    # off-grid edges: error bounded by perimeter x pixel
    C = rect(-14.97, 15.03, 0, 29.98)
    d = sc.area_between(mA, sc.polygon_mask(C, g), g)
    exact = 0.03 * 29.98 * 2 + 0.02 * 30.0
    assert abs(d - exact) <= 120 * g.h


def test_particle_mask_of_a_lattice_block_is_its_rectangle():
    """Discs of a triangular lattice block, closed, against the block it stands for:
    the representation error (jagged rows, disc tops) is a few per cent."""
    a = 2.0
    h = a * np.sqrt(3) / 2
    pts = [((i + 0.5 + 0.5 * (j % 2)) * a, a / 2 + j * h) for j in range(17) for i in range(15 - (j % 2))]
    x, z = np.array(pts).T
    r = np.full(len(x), a / 2)
    R = rect(0, 30, 0, z.max() + a / 2)
    g = grid_for(R, h=a / 20)
    mp = sc.particle_mask(x, z, r, g, close_radius=0.6 * a, bed=0.0)
    mr = sc.polygon_mask(R, g)
    met = sc.outline_metrics(mp, mr, g, sc.mask_area(mr, g))
    assert met["area_error"] < 0.04, met
    assert sc.mask_height(mp, g) == pytest.approx(z.max() + a / 2, abs=g.h)
    assert sc.base_width(x, z, a) == pytest.approx(30.0)
    # interior holes filled: no hole in the mask of a lattice with a missing particle
    keep = np.ones(len(x), bool)
    keep[len(x) // 2] = False
    assert sc.mask_area(sc.particle_mask(x[keep], z[keep], r[keep], g, close_radius=0.6 * a), g) \
        == pytest.approx(sc.mask_area(mp, g), rel=0.01)


def test_load_run_refuses_a_folder_that_is_not_a_spreading_run(tmp_path):
    from analysis.run_folder import RunFolderError
    with pytest.raises(RunFolderError, match="no manifest.json"):
        sc.load_run(tmp_path)
    (tmp_path / "manifest.json").write_text('{"status": "complete", "parameters": {"a": {"value": 1.0}}, '
                                            '"info": {}}')
    with pytest.raises(RunFolderError, match="not a spreading run"):
        sc.load_run(tmp_path)


# ---------------------------------------------------------------- a small particle run
# 12 m block of a = 3 m particles (16); A = 1e7 x real ice (creep time 0.2 s at the base, still 20x
# the elastic response time) so 10 physical years (about 3 % strain) are 31.6 s simulated
SMALL = ["a=3", "Lx=12", "Lz=12", "A=2.4e-17", "melt_period=2", "out_years=[0,5,10]", "t_end=31.6"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    from conftest import run_scene
    out = tmp_path_factory.mktemp("spread") / "run"
    r = run_scene("spreading", out, *SMALL)
    assert r.rc == 0, r.stderr
    return r


def test_area_volume_mode_is_2d_only(scene_runner):
    r = scene_runner("spreading", "dim=3", "Lx=6", "Ly=6", "Lz=6", "a=2", "t_end=1", "relax_volume=area", "relax_flip=0")
    assert r.rc == 2 and "relax_volume" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not os.path.exists(r.out)


def test_small_spreading_conserves_mass_and_spreads_symmetrically(small_run):
    run = sc.load_run(small_run.out)
    (_, _, p0), (_, _, p1) = run["snaps"][0], run["snaps"][-1]
    assert run["snaps"][-1][1] == pytest.approx(10.0, rel=0.01)        # 10 physical years
    assert len(p1) == len(p0) and p1["mass"].sum() == pytest.approx(p0["mass"].sum(), rel=1e-12)
    a = run["a"]
    xc = 0.5 * (p0["x"].min() + p0["x"].max())
    # symmetric spreading about the centre line: centre of mass and the two edges
    assert abs(np.average(p1["x"], weights=p1["mass"]) - xc) < 0.05 * a
    assert abs((p1["x"].max() - xc) - (xc - p1["x"].min())) < 0.25 * a
    # it did spread, and the occupied area stays within 5 % (incompressible flow)
    assert p1["z"].max() < p0["z"].max() - 0.01 * a
    areas = []
    for _, _, df in (run["snaps"][0], run["snaps"][-1]):
        g = sc.Grid.around((df["x"].min(), df["x"].max(), 0, df["z"].max()), a / 20, pad=2 * a)
        areas.append(sc.mask_area(sc.particle_mask(df["x"], df["z"], df["radius"], g, 0.6 * a), g))
    assert areas[1] == pytest.approx(areas[0], rel=0.05)


def test_comparison_pipeline_on_a_small_block(small_run, tmp_path):
    """Against a synthetic 'FEM' made of the block the particles stand for (error = representation
    floor) and the same outline raised by one particle (error grows by the analytic amount)."""
    run = sc.load_run(small_run.out)
    W, _, H = run["size"]
    fem = {y: {"outline": rect(0, W, 0, H), "height_m": H, "base_width_m": W, "area_m2": W * H}
           for y in (0.0, 5.0, 10.0)}
    rows, masks = sc.compare(run, fem)
    assert [r["t_years"] for r in rows] == [0.0, 5.0, 10.0]
    r0 = rows[0]
    assert r0["base_width_particle_m"] == pytest.approx(W)
    assert r0["area_error"] < 0.15       # representation floor: 4 particles across, jagged rows
    # the FEM outline is re-centred on the particle block in x, not in z: raised by one particle
    # diameter, it misses a strip a x W at the bed and gains one on top
    a = run["a"]
    shifted = {0.0: dict(fem[0.0], outline=rect(0, W, a, H + a))}
    rs, _ = sc.compare(run, shifted)
    assert rs[0]["area_between_m2"] == pytest.approx(r0["area_between_m2"] + 2 * a * W, abs=0.5 * a * W)
    text = sc.write_tables(rows, str(tmp_path), "test")
    assert "| 5 |" in text
    df = pd.read_csv(tmp_path / "fig4_compare.csv")
    assert list(df["t_years"]) == [0.0, 5.0, 10.0] and np.isfinite(df["area_error"]).all()
    # the block spread: wider at the base at 10 yr than at 0
    assert rows[2]["base_width_particle_m"] > r0["base_width_particle_m"]
    sc.plot(masks, rows, str(tmp_path / "f.png"))
    assert os.path.getsize(tmp_path / "f.png") > 1000
