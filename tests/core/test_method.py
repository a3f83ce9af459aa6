"""The per-pixel method: invariants, limits, and agreement with the brute-force reference."""

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from addon.core import Camera, Light, Settings, Waves, method, rdf, render
from addon.core.geometry import (
    look_at,
    normalize,
    perspective,
    pixel_centres,
    pixel_rays,
    reflect_dir,
)
from addon.core.method import MODES
from addon.core.optics import facet_fresnel, fresnel_dielectric, reflection_fresnel
from addon.core.reference import reference, relative_l2
from addon.core.scenes import SCENES, sun
from addon.core.table import load_table

SMALL = (48, 27)


@pytest.fixture(scope="module", params=sorted(SCENES))
def scene(request):
    return SCENES[request.param]()


@pytest.mark.parametrize("mode", MODES)
def test_every_mode_is_finite_and_bounded(scene, mode):
    out = render(scene.waves, scene.camera(*SMALL), scene.light, scene.t0, scene.t1,
                 Settings(mode=mode))
    for name in ("coverage", "variance", "glint", "alpha"):
        assert np.isfinite(out[name]).all(), name
    assert (out["coverage"] >= 0).all() and (out["coverage"] <= 1).all()
    assert (out["variance"] >= 0).all()
    assert out["glint"].shape == (*SMALL[::-1], 3)


def flat_sea_scene():
    light = sun(10.0, diameter_deg=8.0)
    cam = Camera.looking_at((0, 0, 5), (40, 0, 0), np.radians(60), 64, 36)
    return light, cam


def mirror_hits(cam, light, px=None, py=None):
    rays = pixel_rays(cam, px, py)
    r = reflect_dir(normalize(rays.direction), np.array([0.0, 0.0, 1.0]))
    return (np.degrees(np.arccos(np.clip(r @ light.at(0.0), -1, 1))) <= 4.0) & rays.valid


def test_flat_sea_is_an_exact_mirror_in_every_mode():
    """Without the view's own spread over the pixel (the paper's method), a flat sea is
    a mirror sampled at each pixel's centre, in every mode."""
    light, cam = flat_sea_scene()
    expected = mirror_hits(cam, light)
    assert expected.sum() > 10
    for mode in MODES:
        out = render(Waves.empty(), cam, light, 0.0, 0.04,
                     Settings(mode=mode, refine=1, view_spread=False))
        np.testing.assert_array_equal(out["coverage"], expected.astype(float), err_msg=mode)


def test_the_views_spread_antialiases_a_flat_mirrors_light():
    """With it (#25), the light's rim on flat water is the pixel's share of it, as 16 x 16
    mirror rays a pixel find (measured at 64x36 under an 8 degree sun: a relative L2 of
    0.028 uncut, 0.044 in 4 cells, against 0.256 for the centre alone; sums within
    1.6 %)."""
    light, cam = flat_sea_scene()
    px, py = pixel_centres(cam)
    n = 16
    area = np.mean([mirror_hits(cam, light, px + (i + 0.5) / n - 0.5, py + (j + 0.5) / n - 0.5)
                    for i in range(n) for j in range(n)], axis=0)
    rim = (area > 0) & (area < 1)
    assert rim.sum() >= 16
    centre = relative_l2(mirror_hits(cam, light).astype(float), area)
    for mode, cells in (("FULL", 1), ("FULL_ELLIPTICAL", 1), ("FULL_ELLIPTICAL", 4)):
        out = render(Waves.empty(), cam, light, 0.0, 0.04, Settings(mode, refine=cells))
        err = relative_l2(out["coverage"], area)
        print(f"{mode} {cells} cells: {err:.3f} (the centre alone {centre:.3f}); sums "
              f"{out['coverage'].sum() / area.sum():.4f}")
        assert err < 0.3 * centre, (mode, cells)
        assert out["coverage"].sum() == pytest.approx(area.sum(), rel=0.025)
        assert ((out["coverage"] > 0.02) & (out["coverage"] < 0.98)).sum() > 0.5 * rim.sum()


def test_a_sharp_lobe_cuts_a_flat_mirrors_rim_finer(monkeypatch):
    """On flat water the lobe is the view's spread alone, far narrower than the light:
    the rim is an edge, and each cell's Gaussian rounds off its share of the cell.  The
    sharp lobe's floor of cells (``rdf.SHARP_LOBE``) against the same render without it,
    both against 32 x 32 mirror rays a pixel (measured: 0.0109 against 0.0228 at 16
    cells, the floor 8 x 4 where the sweep asked for 4 x 4 and the cap allowed 2
    across; sums within 1.1 %)."""
    light, cam = flat_sea_scene()
    px, py = pixel_centres(cam)
    n = 32
    area = np.mean([mirror_hits(cam, light, px + (i + 0.5) / n - 0.5, py + (j + 0.5) / n - 0.5)
                    for i in range(n) for j in range(n)], axis=0)
    settings = Settings("FULL_ELLIPTICAL", refine=16)
    errors = []
    for edge in (rdf.SHARP_LOBE, 0.0):
        monkeypatch.setattr(rdf, "SHARP_LOBE", edge)
        out = render(Waves.empty(), cam, light, 0.0, 0.04, settings)["coverage"]
        errors.append(relative_l2(out, area))
        assert out.sum() == pytest.approx(area.sum(), rel=0.02)
    print(f"rim with the floor {errors[0]:.4f}, without {errors[1]:.4f}")
    assert errors[0] < 0.6 * errors[1]


def flat_sea_lobe(settings, cam):
    """The flat sea's shot, the rays of ``cam``'s pixels flattened and their lobes
    (``method.shade_cell``'s)."""
    light, _cam = flat_sea_scene()
    rays = pixel_rays(cam)
    flat = type(rays)(**{name: getattr(rays, name).reshape(-1, 3)
                         for name in ("origin", "direction", "hit", "dpdx", "dpdy")},
                      valid=rays.valid.reshape(-1))
    shot = method.Shot(Waves.empty(), light, 0.0, 0.04, settings,
                       load_table(settings.table_shape))
    return shot, flat, method.shade_cell(shot, flat)["lobe"]


@given(st.floats(1e-9, 3.14159), st.floats(0.0, 6.2831), st.floats(1e-3, 1e3))
@example(1e-9, 0.0, 1.0)
@example(3.14159, 1.0, 1e3)
def test_angle_between_is_the_rotation_that_made_it(theta, spin, scale):
    """A direction turned by theta about an axis at right angles to it, and scaled: the
    angle comes back to a few ulps of theta even where acos of the cosine would lose it
    (near 0, 1 - cos(1e-9) is 0 in doubles)."""
    u = np.array([np.cos(spin), np.sin(spin), 0.3])
    u /= np.linalg.norm(u)
    axis = np.cross(u, [0.0, 0.0, 1.0])
    axis /= np.linalg.norm(axis)
    v = np.cos(theta) * u + np.sin(theta) * np.cross(axis, u)  # Rodrigues, axis _|_ u
    got = method.angle_between(u, scale * v)
    assert abs(got - theta) <= 1e-12 + 1e-12 * theta


def test_the_rim_test_reaches_every_pixel_that_sees_the_light():
    """``method.rim_weight`` against 16 x 16 mirror rays a pixel: on flat water the lobe
    is the view's spread alone, sharp everywhere, so every pixel a ray of which mirrors
    into the light is reached, at full weight where the lobe is narrower than half the
    sharp edge; and the reach is a ring, not the frame (measured at 192 x 108: 160
    pixels see the light, 192 are reached, of 12,672 that see the sea; at a reach of 1
    standard deviation, not 3, 4 of the 160 are missed)."""
    settings = Settings("FULL_ELLIPTICAL")
    light, _cam = flat_sea_scene()
    cam = Camera.looking_at((0, 0, 5), (40, 0, 0), np.radians(60), 192, 108)  # 3 x its pixels
    shot, rays, lobe = flat_sea_lobe(settings, cam)
    px, py = pixel_centres(cam)
    n = 16
    sees = np.any([mirror_hits(cam, light, px + (i + 0.5) / n - 0.5, py + (j + 0.5) / n - 0.5)
                   for i in range(n) for j in range(n)], axis=0).reshape(-1)
    weight = method.rim_weight(shot, lobe)
    narrow = np.sqrt(lobe.traces[-1]) <= 0.5 * rdf.SHARP_LOBE * lobe.cones[-1][1]
    print(f"{sees.sum()} see the light, {(weight > 0).sum()} reached, {rays.valid.sum()} "
          "see the sea")
    assert sees.sum() > 100 and np.all(narrow[rays.valid])
    assert np.all(weight[sees] == 1.0)
    assert (weight > 0).sum() < 1.5 * sees.sum()


def test_the_rim_test_finds_the_lakes_rim_pixels():
    """The calm lake's frame 2 at 320x180 against its reference (the bench's strata):
    the rim pixels whose whole lobe says dark while a corner catches the moon are cut
    (``method.rim_weight``), against the same render without the test (measured: 0.0017
    against 0.0032, light 0.9999 and 0.9997)."""
    shot = SCENES["calm_lake"]().at_frame(2)
    cam = shot.camera(320, 180)
    ref = reference(shot.waves, cam, shot.light, shot.t0, shot.t1, spatial=64, temporal=8,
                    near=32, floor=6, seed=2).coverage
    settings = Settings("FULL_ELLIPTICAL")
    cut = render(shot.waves, cam, shot.light, shot.t0, shot.t1, settings)["coverage"]
    uncut = render(shot.waves, cam, shot.light, shot.t0, shot.t1,
                   replace(settings, rim=False))["coverage"]  # the ablation's row
    errors = relative_l2(cut, ref), relative_l2(uncut, ref)
    print(f"with the rim test {errors[0]:.4f}, without {errors[1]:.4f}")
    assert errors[0] < 0.7 * errors[1]
    assert cut.sum() == pytest.approx(ref.sum(), rel=1e-3)


def flat_sea_cells(monkeypatch, along, across):
    """The flat sea's light and camera with every lit pixel cut into ``along`` x
    ``across`` cells (``rdf.cell_counts`` set here; it chooses them in
    tests/core/test_refine.py), the pixels whose centre mirrors into the light, and
    ``hits(o, q)``: whether the point ``o`` pixels along the footprint's largest singular
    vector (from an SVD) and ``q`` across it mirrors into the light, per pixel."""
    monkeypatch.setattr(rdf, "cell_counts", lambda *a, **k: (
        np.full(a[3].shape[0], along), np.full(a[3].shape[0], across)))
    light, cam = flat_sea_scene()
    rays = pixel_rays(cam)
    px, py = pixel_centres(cam)
    jac = np.stack([rays.dpdx[..., :2], rays.dpdy[..., :2]], -1)
    axis = np.linalg.svd(jac)[2][..., 0, :]  # right singular vector of s_max
    perp = np.stack([-axis[..., 1], axis[..., 0]], -1)

    def hits(o, q):
        return mirror_hits(cam, light, px + o * axis[..., 0] + q * perp[..., 0],
                           py + o * axis[..., 1] + q * perp[..., 1])

    return light, cam, mirror_hits(cam, light), hits


@pytest.mark.parametrize("along, across", [(4, 1), (3, 2), (8, 4)])
def test_a_refined_pixel_on_a_flat_sea_counts_its_cells_in_the_light(monkeypatch, along,
                                                                        across):
    """A lit pixel's coverage is the fraction of its grid of cells (``along`` along the
    footprint's largest singular vector, here from an SVD, ``across`` across it) whose
    centre mirrors into the light.  The counts are set here (``rdf.cell_counts`` chooses
    them: tests/core/test_refine.py); without the view's spread, a flat sea's cell is
    the mirror at its centre."""
    light, cam, lit, hits = flat_sea_cells(monkeypatch, along, across)
    cells = [hits(o, q) for o in (np.arange(along) + 0.5) / along - 0.5
             for q in (np.arange(across) + 0.5) / across - 0.5]
    expected = np.where(lit, np.mean(cells, axis=0), 0.0)
    out = render(Waves.empty(), cam, light, 0.0, 0.04,
                 Settings("FULL_ELLIPTICAL", view_spread=False, coarse=False))
    np.testing.assert_allclose(out["coverage"], expected, atol=1e-12)
    assert ((expected > 0) & (expected < 1)).sum() >= 4  # the rim is really cut


@pytest.mark.parametrize("along, across", [(8, 4), (10, 2)])
def test_a_coarse_pass_counts_the_cells_of_the_runs_it_finds_lit(monkeypatch, along, across):
    """With the coarse pass, each run of ``COARSE`` cells along (the last one shorter),
    all across, is first shaded as one cell through its centre; its own cells count only
    where that cell is lit.  On a flat sea without the view's spread a cell's coverage is
    the mirror at its centre, 0 or 1: the pixel's coverage is then the fraction of its
    cells in the light that lie in runs whose centre mirrors into the light."""
    light, cam, lit, hits = flat_sea_cells(monkeypatch, along, across)
    total = np.zeros(lit.shape)
    runs = 0
    for first in range(0, along, method.COARSE):
        width = min(method.COARSE, along - first)
        centre = (first + 0.5 * width) / along - 0.5
        cells = sum(hits((i + 0.5) / along - 0.5, (j + 0.5) / across - 0.5)
                    for i in range(first, first + width) for j in range(across))
        total += hits(centre, 0.0) * cells
        runs += 1
    assert runs == -(-along // method.COARSE)
    expected = np.where(lit, total / (along * across), 0.0)
    out = render(Waves.empty(), cam, light, 0.0, 0.04,
                 Settings("FULL_ELLIPTICAL", view_spread=False))
    np.testing.assert_allclose(out["coverage"], expected, atol=1e-12)
    full = render(Waves.empty(), cam, light, 0.0, 0.04,
                  Settings("FULL_ELLIPTICAL", view_spread=False, coarse=False))["coverage"]
    assert (np.abs(out["coverage"] - full) > 0.01).sum() >= 2  # the runs really decide


def test_zero_shutter_makes_temporal_integration_a_point_sample(scene):
    cam = scene.camera(*SMALL)
    a = render(scene.waves, cam, scene.light, scene.t1, scene.t1, Settings(mode="TEMPORAL"))
    b = render(scene.waves, cam, scene.light, scene.t1, scene.t1, Settings(mode="OFF"))
    np.testing.assert_array_equal(a["coverage"], b["coverage"])


def test_segments_split_the_interval_consistently():
    scene = SCENES["moving_light"]()
    cam = scene.camera(*SMALL)
    one = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings(segments=1))
    four = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings(segments=4))
    # A finer path changes the answer a little, never the total much.
    assert four["coverage"].sum() == pytest.approx(one["coverage"].sum(), rel=0.2)


def test_small_time_steps_change_the_antialiased_image_smoothly():
    """Against the image's own peak (0.011 here, so a fixed bound would hold for any
    image): a 0.1 ms step changes it by 1.2e-4 of its peak, and a 10 ms step by about
    a hundred times as much (130x measured), as a smooth function of time does."""
    scene = SCENES["glitter"]()
    cam = scene.camera(*SMALL)

    def at(dt):
        return render(scene.waves, cam, scene.light, scene.t0 + dt, scene.t1 + dt,
                      Settings("FULL_ELLIPTICAL"))["coverage"]
    a = at(0.0)
    small, large = (np.abs(at(dt) - a).max() for dt in (1e-4, 1e-2))
    assert (a > 1e-3).sum() >= 20  # a lit image
    assert small <= 1e-3 * a.max()
    assert 20 * small <= large <= 500 * small


def test_glint_is_coverage_times_fresnel_times_radiance():
    scene = SCENES["calm"]()
    light = Light("POINT", scene.light.position, scene.light.size, (2.0, 1.0, 0.5))
    out = render(scene.waves, scene.camera(*SMALL), light, scene.t0, scene.t1)
    cov, fres = out["coverage"], out["fresnel"]
    head_on = fresnel_dielectric(1.0)  # the least water reflects: 0.0204
    assert ((fres >= head_on * (1 - 1e-12)) | (out["alpha"] == 0)).all() and (fres <= 1).all()
    np.testing.assert_allclose(out["glint"], (cov * fres)[..., None] * [2.0, 1.0, 0.5])
    no_fresnel = render(scene.waves, scene.camera(*SMALL), light, scene.t0, scene.t1,
                        Settings(fresnel=False))
    np.testing.assert_allclose(no_fresnel["glint"][..., 0], 2.0 * no_fresnel["coverage"])


@given(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-0.99, -0.01),
       st.floats(-3.0, 3.0), st.floats(-3.0, 3.0))
@example(1.0, 0.5, -0.6875, -0.6875, 0.0)  # v . n = 0: the half-angle form cancelled here
def test_a_facets_fresnel_is_that_of_the_reflection_it_makes(vx, vy, vz, sx, sy):
    """Front- or back-facing, a facet's Fresnel factor is the one its reflection's
    half-angle gives (the angle between -v and r is twice the angle of incidence), the
    environment pass's convention; front-facing it is the dielectric's at -v . n."""
    v = normalize(np.array([vx, vy, vz]))
    n = normalize(np.array([-sx, -sy, 1.0]))
    r = reflect_dir(v, n)
    assert facet_fresnel(v, n) == pytest.approx(reflection_fresnel(v, r), abs=1e-9)
    if np.dot(v, n) < 0:
        assert facet_fresnel(v, n) == pytest.approx(fresnel_dielectric(-np.dot(v, n)))


def test_camera_below_the_water_sees_no_glint():
    light = sun(20.0)
    cam = Camera.looking_at((0, 0, -3), (30, 0, -10), np.radians(60), 32, 18)
    out = render(SCENES["calm"]().waves, cam, light, 0.0, 0.04)
    assert out["coverage"].max() == 0.0 and out["alpha"].max() == 0.0


@pytest.mark.parametrize("kwargs,match", [
    ({"settings": Settings(mode="BEST")}, "mode"),
    ({"settings": Settings(segments=0)}, "segments"),
    ({"t0": 2.0, "t1": 1.0}, "reversed"),
])
def test_bad_input_is_refused_with_a_message(kwargs, match):
    scene = SCENES["calm"]()
    args = {"t0": scene.t0, "t1": scene.t1, **kwargs}
    with pytest.raises(ValueError, match=match):
        render(scene.waves, scene.camera(8, 8), scene.light, **args)


@pytest.mark.heavy(40)  # seconds under make test (tests/conftest.py)
@pytest.mark.parametrize("wave_amplitude, error", [(0.0, 0.11), (0.002, 0.016)])
def test_a_light_ninety_degrees_wide_meets_its_rim_where_the_sphere_does(wave_amplitude,
                                                                         error):
    """A sphere light 92 degrees wide over flat and rippled water, seen low: the blurred
    disk's plane keeps the arcs' true distances from the light (arc.equidistant_ends).
    Measured against a seeded reference (16^2 x 8 samples a lit pixel, 142 and 260 lit
    pixels of 32 x 32): light 0.986 and 1.001 of the reference's, relative L2 0.104 and
    0.0135; in the tangent plane's coordinates 0.961 and 0.985, 0.118 and 0.0198."""
    eye = np.array([0.0, 0.0, 5.0])
    e = np.radians(10.0)
    view = look_at(eye, eye + np.array([np.cos(e), 0.0, -np.sin(e)]), (0.0, 0.0, 1.0))
    cam = Camera(view, perspective(np.radians(40.0), 1.0), 32, 32)
    waves = Waves.from_lists([wave_amplitude, 1.5 * wave_amplitude], [0.3, 0.7], [0.0, 1.0],
                             [0.0, 0.0])
    light = Light("POINT", (60.0, 0.0, 100.0), 100.0 * np.sin(0.8), (1.0, 1.0, 1.0))
    t0, t1 = 10.0 - 1.0 / 24.0, 10.0
    ref = reference(waves, cam, light, t0, t1, spatial=16, temporal=8, seed=0)
    got = render(waves, cam, light, t0, t1, Settings("FULL_ELLIPTICAL"))["coverage"]
    assert (ref.coverage > 0.01).sum() > 100
    assert got.sum() / ref.coverage.sum() == pytest.approx(1.0, abs=0.02)
    assert relative_l2(got, ref.coverage) <= error


# Glint's relative L2 against the seeded coarse reference below (96 x 54, 24^2 x 4
# samples a lit pixel), measured on this code: the reference is seeded, so the figure
# repeats exactly and moves only with the method.  Its own noise is large (0.05 to
# 0.34; another seed moves Glint's figure by up to 0.03), which is why the guard is
# the figure, not an absolute accuracy: a regression of 15 % fails.
QUICK_ERRORS = {"calm": 0.0893, "glitter": 0.305, "moving_light": 0.147, "grazing": 0.365,
                "dusk": 0.155, "calm_lake": 0.0059}  # 0.8.0; 0.9.0 the same to 4 digits;
# 0.10.0's sharp lobes (rdf.SHARP_LOBE): the calm lake 0.0082 -> 0.0059, the rest the same
QUICK_MARGIN = 1.15


@pytest.mark.parametrize("name", sorted(QUICK_ERRORS))
def test_default_run_keeps_its_measured_error_on_a_small_frame(name):
    """A quick version of the slow check below, with a coarse reference."""
    scene = SCENES[name]()
    cam = scene.camera(96, 54)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=24, temporal=4)
    point = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings("OFF"))
    glint = render(scene.waves, cam, scene.light, scene.t0, scene.t1, Settings("FULL_ELLIPTICAL"))
    error = relative_l2(glint["coverage"], ref.coverage)
    print(f"{name}: Glint {error:.4f} (guard {QUICK_MARGIN * QUICK_ERRORS[name]:.3f}), point "
          f"{relative_l2(point['coverage'], ref.coverage):.3f}")
    assert error <= QUICK_MARGIN * QUICK_ERRORS[name]
    if name in ("glitter", "dusk", "calm_lake"):  # point sampling: 11.9, 2.55, 0.654
        assert error * 5 < relative_l2(point["coverage"], ref.coverage)


# The converged comparison.  Measured here (96 x 54, reference 128^2 x 4 samples a
# pixel the pilot saw lit and 64^2 x 4 one it saw dark, in 8 time strata) and printed
# with -s; the bound asserted is the issue's: the full method is at least 5x better
# than point sampling in relative L2.
VARIANTS = {
    "point": Settings("OFF"),
    "temporal": Settings("TEMPORAL"),
    "spatial": Settings("SPATIAL"),
    "paper": Settings("FULL"),
    "paper+footprint": Settings("FULL", footprint=True),
    "paper+elliptical": Settings("FULL", elliptical=True),
    "uncut": Settings("FULL_ELLIPTICAL", refine=1),
    "full_elliptical": Settings("FULL_ELLIPTICAL"),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", ["calm", "glitter", "moving_light", "dusk", "calm_lake"])
def test_method_against_converged_reference(name):
    scene = SCENES[name]()
    cam = scene.camera(96, 54)
    ref = reference(scene.waves, cam, scene.light, scene.t0, scene.t1, spatial=128, temporal=8,
                    floor=64)
    errors = {label: relative_l2(render(scene.waves, cam, scene.light, scene.t0, scene.t1,
                                        st)["coverage"], ref.coverage)
              for label, st in VARIANTS.items()}
    print(f"\n{name}: reference noise {ref.noise:.3f}, "
          + ", ".join(f"{k} {v:.3f}" for k, v in errors.items()))
    assert ref.noise < 0.07  # measured 0.005, 0.056, 0.017
    assert errors["full_elliptical"] * 5 <= errors["point"]
    assert errors["full_elliptical"] < errors["paper"]
    assert errors["full_elliptical"] <= 1.02 * errors["uncut"]  # the cells never cost
