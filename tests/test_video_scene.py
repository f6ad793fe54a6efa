"""Tests of bench.video.scene: the polylines drawn into the scene, and their colours (the
desired path's green is not a colour of any scene of the videos)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from bench.video.scene import DESIRED_RGBA, TRACE_RGBA, decimate, thin_path  # imports no mujoco

ROOT = Path(__file__).resolve().parents[1]

# ---------------------------------------------------------------------------------------------
# Thinning the polylines


def test_decimate_keeps_the_ends_and_segments_of_at_least_tol() -> None:
    pts = np.c_[np.linspace(0.0, 1.0, 1001), np.zeros(1001), np.zeros(1001)]  # 1 mm apart
    idx = decimate(pts, 0.01, 300)
    assert idx[0] == 0 and idx[-1] == 1000
    assert np.all(np.diff(idx) > 0)
    seg = np.diff(pts[idx, 0])
    # each kept point is the first of its 1 cm bin: a segment spans a bin, less one sample
    assert np.all(seg[:-1] >= 0.01 - 0.001 - 1e-12)
    assert len(idx) - 1 <= 101
    assert len(decimate(pts, 0.0, 50)) - 1 <= 50  # at most max_segments
    assert decimate(pts[:2], 0.5, 10).tolist() == [0, 1]


def test_thin_path_is_contiguous_and_at_most_300_segments() -> None:
    phi = np.linspace(0.0, 2 * np.pi, 5000)
    circle = np.c_[np.cos(phi), np.sin(phi), np.zeros_like(phi)]
    thin = thin_path(circle[::-1])
    assert thin.flags.c_contiguous
    assert 2 <= len(thin) - 1 <= 300
    np.testing.assert_array_equal(thin[0], circle[-1])
    np.testing.assert_array_equal(thin[-1], circle[0])


# ---------------------------------------------------------------------------------------------
# Colours: the desired path's green is not a colour of any scene of the videos


def _lab(rgba: Any) -> np.ndarray:
    """CIELAB (L in 0..100) of an sRGB colour given in 0..1, through Pillow's ImageCms."""
    from PIL import Image, ImageCms

    tr = ImageCms.buildTransformFromOpenProfiles(ImageCms.createProfile("sRGB"),
                                                 ImageCms.createProfile("LAB"), "RGB", "LAB")
    im = Image.new("RGB", (1, 1), tuple(round(255 * c) for c in rgba[:3]))
    lum, a, b = ImageCms.applyTransform(im, tr).getpixel((0, 0))  # type: ignore[union-attr,misc]
    return np.array([lum * 100 / 255, a - 128, b - 128], dtype=float)


def _delta_e(c1: Any, c2: Any) -> float:
    """CIE76 colour difference (about 2.3: just noticeable; > 40: clearly different colours)."""
    return float(np.linalg.norm(_lab(c1) - _lab(c2)))


MIN_DELTA_E = 40.0


def _visible_colours(model: Any) -> dict[str, np.ndarray]:
    """rgba of every geom MuJoCo draws by default (groups 0-2, not transparent)."""
    out = {}
    for g in range(model.ngeom):
        if model.geom_group[g] > 2:
            continue
        mat = model.geom_matid[g]
        rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
        if rgba[3] > 0:
            out[model.geom(g).name or f"geom {g}"] = np.array(rgba)
    return out


def test_delta_e_rule_separates_the_old_green_belt_from_the_new_one() -> None:
    assert _delta_e(DESIRED_RGBA, DESIRED_RGBA) == pytest.approx(0.0, abs=0.5)
    # the shaft's former green (0.2 0.7 0.3) is too close to the desired path's green
    assert _delta_e((0.2, 0.7, 0.3), DESIRED_RGBA) < MIN_DELTA_E
    assert _delta_e(DESIRED_RGBA, TRACE_RGBA) > MIN_DELTA_E


def test_xy_table_belt_is_not_the_desired_green() -> None:
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / "xy_table" / "scene.xml"))
    shaft = _visible_colours(model)["torsion_shaft"]
    assert _delta_e(shaft, DESIRED_RGBA) > MIN_DELTA_E
    assert max(shaft[:3]) - min(shaft[:3]) < 0.05  # a neutral grey


@pytest.mark.parametrize("scene", ["xy_table/scene.xml", "xy_table/scene_rigid.xml",
                                   "rt_robot/scene.xml", "rt_robot/scene_motor.xml",
                                   "rt_robot/scene_motor_friction.xml", "puma560/scene.xml"])
def test_no_scene_geom_has_the_desired_green(scene: str) -> None:
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / scene))
    near = {n: round(_delta_e(c, DESIRED_RGBA)) for n, c in _visible_colours(model).items()
            if _delta_e(c, DESIRED_RGBA) <= MIN_DELTA_E}
    assert not near, near


def test_panda_scene_has_no_desired_green() -> None:
    from bench.robots import panda_files

    if not panda_files.available():
        pytest.skip("example-robot-data (extra 'arms') is not installed: no Panda")
    from bench.experiments.scenarios import get_scenario

    model = get_scenario("panda-payload").effective({}, "kelly").robot.built.plant().model
    near = {n: round(_delta_e(c, DESIRED_RGBA)) for n, c in _visible_colours(model).items()
            if _delta_e(c, DESIRED_RGBA) <= MIN_DELTA_E}
    assert not near, near

