"""The depth sensor model: each effect changes depth the way its configuration says.

Scenes are analytic depth images (planes, steps, stripes), so every expectation is exact.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import ndimage
from scipy.stats import norm

from datasets import sensor_noise
from datasets.sensor_noise import (
    EFFECTS,
    SensorNoiseConfig,
    apply_sensor_noise,
    axial_sigma_m,
    incidence_cos,
)
from geometry.camera import Intrinsics
from infra.config_io import from_dict, to_json

INTR = Intrinsics()
SMALL = Intrinsics(width=64, height=48, cx=32.0, cy=24.0)  # +-3 degrees around the axis


def _rays(intr: Intrinsics) -> np.ndarray:
    u, v = np.meshgrid(np.arange(intr.width), np.arange(intr.height))
    return np.stack(
        [(u + 0.5 - intr.cx) / intr.fx, (v + 0.5 - intr.cy) / intr.fy, np.ones(u.shape)], -1
    )


def _plane(intr: Intrinsics, z0: float, tilt_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Depth of a plane through (0, 0, z0) tilted by ``tilt_deg`` about the camera's x axis,
    and the exact incidence angle (degrees) per pixel; depth 0 where the ray misses it."""
    t = np.deg2rad(tilt_deg)
    n = np.array([0.0, np.sin(t), -np.cos(t)])
    r = _rays(intr)
    rn = r @ n
    with np.errstate(divide="ignore"):
        z = (n @ np.array([0.0, 0.0, z0])) / rn
    z = np.where(z > 0, z, 0.0).astype(np.float32)
    incidence = np.degrees(np.arccos(np.abs(rn) / np.linalg.norm(r, axis=-1)))
    return z, incidence


def _ids(depth: np.ndarray) -> np.ndarray:
    return np.where(depth > 0, 0, -1).astype(np.int16)


def _apply(depth, cfg, seed=0, intr=INTR) -> np.ndarray:
    return apply_sensor_noise(depth, _ids(depth), intr, np.random.default_rng(seed), cfg)


def _step(intr: Intrinsics, near=0.8, far=1.2, col=None) -> np.ndarray:
    depth = np.full((intr.height, intr.width), far, np.float32)
    depth[:, : intr.width // 2 if col is None else col] = near
    return depth


def _scene() -> np.ndarray:
    """A bit of everything: a tilted table, a box, thin stripes, empty space."""
    depth, _ = _plane(INTR, 1.0, 55.0)
    depth[depth > 2.5] = 0
    depth[150:300, 250:400] = 0.7  # a box face
    depth[100:400, 100] = 0.6  # a wire
    depth[100:400, 500:502] = 0.6  # a rod
    depth[:40] = 0  # nothing up there
    return depth


# --- axial noise and quantisation -------------------------------------------------------------


@pytest.mark.parametrize("z", [0.5, 1.0, 2.0])
def test_axial_noise_has_the_configured_standard_deviation(z):
    cfg = SensorNoiseConfig().only("axial")
    depth = np.full((INTR.height, INTR.width), z, np.float32)
    residual = _apply(depth, cfg).astype(np.float64) - z
    sigma = axial_sigma_m(z, cfg)
    # within 20% is the requirement; 307k samples measure it to about 0.2%
    assert abs(residual.std() / sigma - 1) < 0.05
    assert abs(residual.mean()) < 5 * sigma / np.sqrt(residual.size)  # unbiased


def test_axial_sigma_follows_nguyen_et_al():
    cfg = SensorNoiseConfig()
    assert axial_sigma_m(0.4, cfg) == pytest.approx(0.0012)
    assert axial_sigma_m(1.0, cfg) == pytest.approx(0.0012 + 0.0019 * 0.36)
    np.testing.assert_allclose(
        axial_sigma_m(np.array([0.5, 3.0]), cfg), 0.0012 + 0.0019 * np.array([0.01, 6.76])
    )
    # flat in angle up to the limit, then the hyperbolic term
    assert axial_sigma_m(1.0, cfg, incidence_deg=59.0) == axial_sigma_m(1.0, cfg)
    theta = np.deg2rad(70.0)
    expected = 0.0012 + 0.0019 * 0.36 + 0.0001 * (theta / (np.pi / 2 - theta)) ** 2
    assert axial_sigma_m(1.0, cfg, incidence_deg=70.0) == pytest.approx(expected)
    # and about 4 cm at 5 m, Khoshelham and Elberink's figure
    assert 0.035 < axial_sigma_m(5.0, cfg) < 0.045


def test_axial_noise_grows_at_grazing_incidence_as_configured():
    cfg = SensorNoiseConfig().only("axial")
    depth, incidence = _plane(INTR, 1.0, 70.0)
    keep = (depth > 0) & (depth < 4)
    residual = _apply(depth, cfg).astype(np.float64) - depth
    sigma = axial_sigma_m(depth.astype(np.float64), cfg, incidence_deg=incidence)
    standardised = residual[keep] / sigma[keep]
    assert abs(standardised.std() - 1) < 0.03
    # the angle term matters here: without it the spread would be far off
    flat = axial_sigma_m(depth.astype(np.float64), cfg)
    assert (residual[keep] / flat[keep]).std() > 1.3


def test_quantisation_rounds_to_millimetres():
    cfg = SensorNoiseConfig().only("axial", "quantisation")
    out = _apply(_scene(), cfg).astype(np.float64)
    mm = out * 1000
    assert np.abs(mm - np.rint(mm)).max() < 1e-3
    assert len(np.unique(out[out > 0])) > 100  # still a spread of values
    alone = _apply(_scene(), SensorNoiseConfig().only("quantisation"))
    np.testing.assert_allclose(alone, np.rint(_scene().astype(np.float64) * 1000) / 1000, atol=1e-6)


# --- dropouts ---------------------------------------------------------------------------------


def test_grazing_dropout_removes_only_surfaces_beyond_the_limit():
    cfg = SensorNoiseConfig(grazing_dropout_deg=75.0).only("grazing")
    steep, inc_steep = _plane(SMALL, 1.0, 80.0)
    assert inc_steep.min() > 76
    assert (_apply(steep, cfg, intr=SMALL) == 0).all()
    shallow, inc_shallow = _plane(SMALL, 1.0, 70.0)
    assert inc_shallow.max() < 74
    np.testing.assert_array_equal(_apply(shallow, cfg, intr=SMALL), shallow)
    # across a wide field of view the cut follows the exact per-pixel angle
    depth, incidence = _plane(INTR, 1.0, 62.0)
    out = _apply(depth, cfg)
    hit = depth > 0
    assert (hit & (incidence > 75.01)).sum() > 1000 and (hit & (incidence < 74.99)).sum() > 1000
    assert (out[hit & (incidence > 75.01)] == 0).all()
    np.testing.assert_array_equal(out[incidence < 74.99], depth[incidence < 74.99])


def test_incidence_angle_of_a_plane_is_exact():
    for tilt in (0.0, 30.0, 60.0, 78.0):
        depth, incidence = _plane(INTR, 0.8, tilt)
        near = (depth > 0) & (depth < 3)  # far rows have jumps beyond the edge threshold
        cos = incidence_cos(depth, depth > 0, INTR, 0.02)
        angle = np.degrees(np.arccos(cos))
        np.testing.assert_allclose(angle[near], incidence[near], atol=0.01)


def test_normals_in_row_blocks_equal_one_block():
    depth = _scene()
    valid = depth > 0
    a, b, inv_r = sensor_noise._rays(INTR, INTR.height, INTR.width)
    whole = sensor_noise._incidence_cos_block(depth, valid, a, b, inv_r, INTR, 0.02)
    np.testing.assert_array_equal(incidence_cos(depth, valid, INTR, 0.02), whole)


@pytest.mark.parametrize("before, after", [(1, 1), (1, 0), (0, 2), (2, 1)])
def test_window_extremes_match_scipy(before, after):
    a = np.random.default_rng(3).random((37, 53)).astype(np.float32)
    size = before + after + 1
    origin = before - size // 2  # scipy's window for a size is [-(size // 2), size - 1 - size // 2]
    for ours, theirs in (
        (np.minimum, ndimage.minimum_filter),
        (np.maximum, ndimage.maximum_filter),
    ):
        expected = theirs(a, size=size, mode="nearest", origin=origin)
        np.testing.assert_array_equal(
            sensor_noise._window_extreme(a, before, after, ours), expected
        )


def test_thin_structures_lose_depth_with_the_configured_probability():
    depth = np.full((INTR.height, INTR.width), 1.0, np.float32)
    depth[240:] = 0  # empty space behind the lower half of the stripes
    stripes = {1: 100, 2: 200, 3: 300, 20: 400}  # width -> first column
    for width, col in stripes.items():
        depth[:, col : col + width] = 0.8
    cfg = SensorNoiseConfig(thin_dropout_px=2, thin_dropout_prob=0.5).only("thin")
    out = _apply(depth, cfg)
    thin = np.zeros(depth.shape, bool)
    thin[:, 100] = thin[:, 200:202] = True
    lost = (out == 0) & (depth > 0)
    assert abs(lost[thin].mean() - 0.5) < 0.06
    assert not lost[~thin].any()  # wide stripes, the background, the borders keep their depth
    np.testing.assert_array_equal(out[~lost], depth[~lost])
    always = _apply(depth, dataclasses.replace(cfg, thin_dropout_prob=1.0))
    assert (always[thin] == 0).all() and (always[~thin] == depth[~thin]).all()


def test_random_dropout_rate():
    cfg = SensorNoiseConfig(random_dropout_prob=0.1).only("random_dropout")
    depth = np.full((INTR.height, INTR.width), 1.0, np.float32)
    out = _apply(depth, cfg)
    assert abs((out == 0).mean() - 0.1) < 0.005
    np.testing.assert_array_equal(out[out > 0], 1.0)


def test_range_limits():
    cfg = SensorNoiseConfig(min_depth_m=0.11, max_depth_m=5.0).only("range")
    depth = np.full((2, 3), 1.0, np.float32)
    depth[0] = [0.05, 0.11, 5.0]
    depth[1] = [5.5, 0.0, 2.0]
    out = _apply(depth, cfg)
    np.testing.assert_array_equal(out, np.float32([[0.0, 0.11, 5.0], [0.0, 0.0, 2.0]]))


# --- edges: lateral jitter and flying pixels --------------------------------------------------


def test_flying_pixels_appear_only_next_to_discontinuities():
    depth = _step(INTR)  # 0.8 m left of column 320, 1.2 m from it on
    depth[:, 600:] = 0  # and a border to empty space, which has no far side
    cfg = SensorNoiseConfig(flying_pixel_prob=1.0).only("flying")
    out = _apply(depth, cfg)
    changed = out != depth
    assert changed[:, 319:321].all()
    assert not changed[:, :319].any() and not changed[:, 321:].any()
    assert ((out[:, 319:321] > 0.8) & (out[:, 319:321] < 1.2)).mean() > 0.99
    some = _apply(depth, dataclasses.replace(cfg, flying_pixel_prob=0.3))
    assert abs((some != depth)[:, 319:321].mean() - 0.3) < 0.04
    assert ((some != depth)[:, :319] | (some != depth)[:, 321:]).sum() == 0


def test_no_flying_pixels_on_a_steep_but_continuous_surface():
    u = np.arange(INTR.width, dtype=np.float32)
    depth = np.broadcast_to(0.5 + 0.015 * u, (INTR.height, INTR.width)).copy()  # 1.5 cm / px
    cfg = SensorNoiseConfig(flying_pixel_prob=1.0).only("flying", "lateral")
    np.testing.assert_array_equal(_apply(depth, cfg), depth)


def test_lateral_jitter_moves_edges_by_the_configured_spread():
    intr = Intrinsics(width=64, height=4000, cx=32.0, cy=2000.0)
    depth = _step(intr, col=32)  # the jump lies between columns 31 and 32
    cfg = SensorNoiseConfig(lateral_sigma_px=0.8, lateral_angle_coeff_px=0.0).only("lateral")
    out = _apply(depth, cfg, intr=intr)
    changed = out != depth
    assert set(np.unique(out)) <= {np.float32(0.8), np.float32(1.2)}
    assert not changed[:, :30].any() and not changed[:, 34:].any()
    # a pixel k columns from the jump crosses it when its offset rounds to at least k
    for k in (1, 2):
        expected = norm.sf((k - 0.5) / 0.8)
        measured = (changed[:, 32 - k].mean() + changed[:, 31 + k].mean()) / 2
        assert abs(measured - expected) < 0.02 + 0.1 * expected


def test_lateral_jitter_at_silhouettes_against_empty_space():
    depth = np.zeros((INTR.height, INTR.width), np.float32)
    depth[100:300, 200:400] = 1.0
    out = _apply(depth, SensorNoiseConfig().only("lateral"))
    changed = out != depth
    assert changed.sum() > 100
    assert set(np.unique(out)) <= {np.float32(0.0), np.float32(1.0)}
    rows, cols = np.nonzero(changed)
    inside_by = np.minimum.reduce([rows - 100, 299 - rows, cols - 200, 399 - cols])
    assert np.all((inside_by >= -3) & (inside_by <= 2))  # within three pixels of the border
    assert np.isin(inside_by, [-1, 0]).mean() > 0.85  # mostly the pixels on either side


# --- the whole model --------------------------------------------------------------------------


def test_effects_off_leave_depth_unchanged():
    depth = _scene()
    none = SensorNoiseConfig().only()
    out = _apply(depth, none)
    assert out.dtype == np.float32
    np.testing.assert_array_equal(out, depth)
    rounded = _apply(depth, none.only("quantisation"))
    np.testing.assert_allclose(rounded, np.rint(depth.astype(np.float64) * 1000) / 1000, atol=1e-6)
    zero_probabilities = SensorNoiseConfig(
        flying_pixel_prob=0.0, thin_dropout_prob=0.0, random_dropout_prob=0.0
    ).only("flying", "thin", "random_dropout")
    np.testing.assert_array_equal(_apply(depth, zero_probabilities), depth)


def test_same_seed_same_output_and_inputs_untouched():
    depth = _scene()
    ids = _ids(depth)
    before_depth, before_ids = depth.copy(), ids.copy()
    cfg = SensorNoiseConfig()
    a = apply_sensor_noise(depth, ids, INTR, np.random.default_rng(7), cfg)
    b = apply_sensor_noise(depth, ids, INTR, np.random.default_rng(7), cfg)
    c = apply_sensor_noise(depth, ids, INTR, np.random.default_rng(8), cfg)
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    np.testing.assert_array_equal(depth, before_depth)
    np.testing.assert_array_equal(ids, before_ids)


def test_default_model_on_a_scene():
    depth = _scene()
    out = _apply(depth, SensorNoiseConfig())
    assert out.shape == depth.shape and out.dtype == np.float32
    hit = depth > 0
    assert 0.7 < ((out > 0) & hit).sum() / hit.sum() < 0.995  # some returns are lost
    # empty space gains depth only at silhouettes (lateral jitter), never far from a return
    far_from_hits = np.ones(depth.shape, bool)
    for dv in range(-3, 4):
        for du in range(-3, 4):
            far_from_hits &= ~np.roll(hit, (dv, du), axis=(0, 1))
    assert not (out[far_from_hits] > 0).any()
    # the box face keeps its depth up to sensor noise
    face = out[170:280, 270:380]
    assert np.abs(face[face > 0] - 0.7).max() < 6 * axial_sigma_m(0.7, SensorNoiseConfig())
    # the background label means no return whatever the depth says
    ids = _ids(depth)
    ids[200:210, 300:310] = -1
    masked = apply_sensor_noise(depth, ids, INTR, np.random.default_rng(0), SensorNoiseConfig())
    assert (masked[202:208, 302:308] == 0).all()


def test_memory_layout_does_not_matter():
    depth = _scene()
    ids = _ids(depth)
    cfg = SensorNoiseConfig()
    expected = apply_sensor_noise(depth, ids, INTR, np.random.default_rng(3), cfg)
    fortran = apply_sensor_noise(
        np.asfortranarray(depth.astype(np.float64)),
        np.asfortranarray(ids),
        INTR,
        np.random.default_rng(3),
        cfg,
    )
    np.testing.assert_array_equal(fortran, expected)
    assert fortran.flags.c_contiguous


def test_shapes_are_checked():
    with pytest.raises(ValueError, match="same shape"):
        apply_sensor_noise(
            np.ones((4, 5), np.float32),
            np.zeros((4, 4), np.int16),
            INTR,
            np.random.default_rng(0),
            SensorNoiseConfig(),
        )


# --- configuration ----------------------------------------------------------------------------


def test_config_round_trips():
    cfg = SensorNoiseConfig(flying_pixel_prob=0.25, thin_dropout_px=3).only("axial", "thin")
    assert SensorNoiseConfig(**dataclasses.asdict(cfg)) == cfg
    assert SensorNoiseConfig(**json.loads(json.dumps(dataclasses.asdict(cfg)))) == cfg
    assert from_dict(SensorNoiseConfig, json.loads(to_json(cfg))) == cfg
    for f in dataclasses.fields(SensorNoiseConfig):
        assert type(getattr(SensorNoiseConfig(), f.name)) in (bool, int, float), f.name


def test_config_flags_and_validation():
    flags = {f.name for f in dataclasses.fields(SensorNoiseConfig) if f.name.endswith("_enabled")}
    assert flags == {f"{e}_enabled" for e in EFFECTS}
    assert SensorNoiseConfig().enabled_effects == EFFECTS
    assert SensorNoiseConfig().only("axial", "range").enabled_effects == ("axial", "range")
    with pytest.raises(ValueError, match="unknown sensor effects"):
        SensorNoiseConfig().only("blur")
    for bad in (
        {"flying_pixel_prob": 1.5},
        {"random_dropout_prob": -0.1},
        {"quantisation_m": 0.0},
        {"grazing_dropout_deg": 95.0},
        {"thin_dropout_px": 0},
        {"thin_dropout_px": 1.5},
        {"min_depth_m": 2.0, "max_depth_m": 1.0},
        {"lateral_sigma_px": -1.0},
    ):
        with pytest.raises(ValueError):
            SensorNoiseConfig(**bad)
