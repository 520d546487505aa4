"""Renderer claims: metric z-depth, instance ids, Habitat's pose conventions, determinism.

These tests need a headless EGL context; where none exists they fail with the
RendererUnavailableError message rather than skipping (CI has EGL).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from fsenav.bench.render_bench import benchmark_poses, synthetic_benchmark_scene
from fsenav.core.errors import FsenavError
from fsenav.core.observations import CameraConfig
from fsenav.sim import renderer as renderer_module
from fsenav.sim.primitives import Appearance, box
from fsenav.sim.renderer import (
    RenderedFrame,
    Renderer,
    RendererConfig,
    RendererUnavailableError,
    frustum_planes,
    projection_matrix,
    view_matrix,
)
from fsenav.sim.scene import Lighting, Pattern, Scene, SceneMesh

W, H = 160, 120
ORIGIN = (0.0, 0.0, 0.0)
GREY = Appearance((0.6, 0.6, 0.6))
CAMERA_Y = 0.88


def scene_of(*meshes: SceneMesh, lighting: Lighting | None = None) -> Scene:
    return Scene("test", mesh=SceneMesh.concatenate(list(meshes)), lighting=lighting or Lighting())


def wall_facing_camera(
    distance_m: float, instance_id: int = 0, look: Appearance = GREY
) -> SceneMesh:
    """A 16 m wide, 4 m high slab whose front face is ``distance_m`` ahead along -z."""
    return box((-8.0, -1.0, -distance_m - 0.1), (8.0, 3.0, -distance_m), look, instance_id)


def cube_at(center: tuple[float, float, float], half_m: float, instance_id: int) -> SceneMesh:
    lo = tuple(c - half_m for c in center)
    hi = tuple(c + half_m for c in center)
    return box(lo, hi, Appearance((0.2, 0.5, 0.8)), instance_id)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def renderer() -> Iterator[Renderer]:
    with Renderer(RendererConfig(CameraConfig(width_px=W, height_px=H))) as r:
        yield r


def render(r: Renderer, scene: Scene, heading_rad: float = 0.0) -> RenderedFrame:
    r.load_scene(scene)
    return r.render(ORIGIN, heading_rad)


def test_wall_depth_is_metric_z_depth(renderer: Renderer) -> None:
    """A wall 3 m ahead reads 3 m (within 1 cm) at the centre and all along the centre row."""
    frame = render(renderer, scene_of(wall_facing_camera(3.0)))
    assert frame.depth_m[H // 2, W // 2] == pytest.approx(3.0, abs=0.01)
    # z-depth, not ray length: the ray to the row's ends is 1/cos(39.5 deg) = 1.3x longer.
    np.testing.assert_allclose(frame.depth_m[H // 2], 3.0, atol=0.01)


def test_floor_depth_follows_camera_height(renderer: Renderer) -> None:
    """The bottom row sees the floor at z = 0.88 m / tan(angle below the axis)."""
    floor = box((-10.0, -0.1, -10.0), (10.0, 0.0, 10.0), GREY)
    frame = render(renderer, scene_of(floor))
    k = renderer.config.intrinsics
    tan_below = (H - 0.5 - k.cy_px) / k.fy_px
    assert frame.depth_m[H - 1, W // 2] == pytest.approx(CAMERA_Y / tan_below, rel=2e-3)
    assert np.all(frame.depth_m[: H // 2] == 0.0)  # a level camera sees no floor above the axis


def test_centre_pixel_instance_is_the_object_in_front(renderer: Renderer) -> None:
    """A cube (id 7) in front of a wall (structure, id 0) owns the centre pixel."""
    frame = render(
        renderer, scene_of(wall_facing_camera(4.0), cube_at((0.0, CAMERA_Y, -2.0), 0.2, 7))
    )
    assert frame.instance_id[H // 2, W // 2] == 7
    assert frame.depth_m[H // 2, W // 2] == pytest.approx(1.8, abs=0.01)
    assert frame.instance_id[H // 2, 2] == 0
    assert frame.depth_m[H // 2, 2] == pytest.approx(4.0, abs=0.01)


def test_wall_edge_lands_where_the_intrinsics_say(renderer: Renderer) -> None:
    """A wall edge at x = 1 m, 3 m ahead, starts at column cx + fx / 3 (within a pixel)."""
    edge = box((1.0, -1.0, -3.01), (3.0, 3.0, -3.0), GREY, instance_id=4)
    frame = render(renderer, scene_of(edge))
    k = renderer.config.intrinsics
    first_col = int(np.argmax(frame.instance_id[H // 2] == 4))
    assert abs(first_col + 0.5 - (k.cx_px + k.fx_px / 3.0)) <= 1.0
    points = k.depth_to_camera_points(frame.depth_m)
    assert points[H // 2, first_col + 1, 0] == pytest.approx(1.0, abs=0.05)


def test_heading_half_pi_looks_along_minus_x(renderer: Renderer) -> None:
    """Turning left by 90 deg brings an object at -x into the centre of the image."""
    scene = scene_of(cube_at((-3.0, CAMERA_Y, 0.0), 0.3, 5))
    assert render(renderer, scene, heading_rad=math.pi / 2).instance_id[H // 2, W // 2] == 5
    assert render(renderer, scene, heading_rad=0.0).instance_id[H // 2, W // 2] == 0


def test_object_at_plus_x_appears_on_the_right(renderer: Renderer) -> None:
    """With heading 0, an object ahead and to the right (+x) lies in the right half."""
    frame = render(renderer, scene_of(cube_at((1.2, CAMERA_Y, -3.0), 0.2, 3)))
    cols = np.nonzero(frame.instance_id == 3)[1]
    assert cols.size > 0 and cols.min() >= W // 2


def test_object_above_the_camera_appears_at_the_top(renderer: Renderer) -> None:
    """Row 0 is the image top: an object above the camera lies in the top half."""
    frame = render(renderer, scene_of(cube_at((0.0, 2.0, -3.0), 0.2, 9)))
    rows = np.nonzero(frame.instance_id == 9)[0]
    assert rows.size > 0 and rows.max() < H // 2


def test_empty_view_reads_zero_depth_and_no_instance(renderer: Renderer) -> None:
    """Looking away from everything (or at an empty scene) gives depth 0 and id 0."""
    behind = scene_of(cube_at((0.0, CAMERA_Y, 3.0), 0.3, 2))
    for frame in (render(renderer, behind), render(renderer, Scene("empty", SceneMesh.empty()))):
        assert np.all(frame.depth_m == 0.0)
        assert np.all(frame.instance_id == 0)


def test_output_types_and_shapes(renderer: Renderer) -> None:
    """rgb (H, W, 3) uint8, depth (H, W) float32, ids (H, W) int32, at any configured size."""
    frame = render(renderer, scene_of(wall_facing_camera(2.0)))
    assert frame.rgb.dtype == np.uint8 and frame.rgb.shape == (H, W, 3)
    assert frame.depth_m.dtype == np.float32 and frame.depth_m.shape == (H, W)
    assert frame.instance_id.dtype == np.int32 and frame.instance_id.shape == (H, W)
    with Renderer(RendererConfig(CameraConfig(width_px=96, height_px=64))) as small:
        small.load_scene(scene_of(wall_facing_camera(2.0)))
        assert small.render(ORIGIN, 0.0).rgb.shape == (64, 96, 3)
        small.set_resolution(40, 30)
        other = small.render(ORIGIN, 0.0)
        assert other.depth_m.shape == (30, 40)
        assert other.depth_m[15, 20] == pytest.approx(2.0, abs=0.01)


def test_same_scene_and_pose_give_identical_frames(renderer: Renderer) -> None:
    """Rendering is deterministic, across calls and across interleaved renderers."""
    scene = synthetic_benchmark_scene(seed=1, rooms_per_side=1)
    pose = (np.array([2.0, 0.0, 2.0]), 0.7)
    renderer.load_scene(scene)
    a, b = renderer.render(*pose), renderer.render(*pose)
    with Renderer(RendererConfig(CameraConfig(width_px=W, height_px=H))) as other:
        other.load_scene(scene)
        c = other.render(*pose)
        d = renderer.render(*pose)  # the other renderer's context was current
    for x in (b, c, d):
        np.testing.assert_array_equal(a.rgb, x.rgb)
        np.testing.assert_array_equal(a.depth_m, x.depth_m)
        np.testing.assert_array_equal(a.instance_id, x.instance_id)


def test_frustum_culling_changes_nothing_in_the_image() -> None:
    """Drawing only the chunks that meet the view gives the same frames as drawing all."""
    scene = synthetic_benchmark_scene(seed=2, rooms_per_side=2)
    culled_cfg = RendererConfig(CameraConfig(width_px=W, height_px=H))
    full_cfg = RendererConfig(CameraConfig(width_px=W, height_px=H), frustum_culling=False)
    with Renderer(culled_cfg) as culled, Renderer(full_cfg) as full:
        culled.load_scene(scene)
        full.load_scene(scene)
        for position, heading in benchmark_poses(scene, 12, seed=5):
            a, b = culled.render(position, heading), full.render(position, heading)
            np.testing.assert_array_equal(a.depth_m, b.depth_m)
            np.testing.assert_array_equal(a.instance_id, b.instance_id)
            np.testing.assert_array_equal(a.rgb, b.rgb)


def test_frustum_planes_keep_points_ahead_and_drop_points_behind() -> None:
    """A point 3 m ahead is inside all six planes; points behind or far to the side are not."""
    config = RendererConfig(CameraConfig(width_px=W, height_px=H))
    eye = np.array([1.0, CAMERA_Y, 2.0])
    heading = math.pi / 2  # looking along -x
    planes = frustum_planes(projection_matrix(config) @ view_matrix(eye, heading))

    def inside(point: tuple[float, float, float]) -> bool:
        return bool(np.all(planes[:, :3] @ np.asarray(point) + planes[:, 3] >= 0))

    assert inside((1.0 - 3.0, CAMERA_Y, 2.0))
    assert not inside((1.0 + 3.0, CAMERA_Y, 2.0))  # behind
    assert not inside((1.0 - 3.0, CAMERA_Y, 2.0 + 5.0))  # 59 deg off the axis, beyond 39.5
    assert not inside((1.0 - 60.0, CAMERA_Y, 2.0))  # beyond far_m


def test_load_scene_replaces_the_previous_one(renderer: Renderer) -> None:
    """After loading a second scene nothing of the first is drawn."""
    render(renderer, scene_of(wall_facing_camera(2.0, instance_id=1)))
    frame = render(renderer, scene_of(wall_facing_camera(3.0, instance_id=2)))
    assert set(np.unique(frame.instance_id)) == {2}


def test_lighting_changes_colours(renderer: Renderer) -> None:
    """A brighter key light makes the same wall brighter; a tinted one tints it."""
    dim = Lighting(direction=(0.0, 0.0, -1.0), intensity=0.3, ambient=0.2)
    bright = Lighting(direction=(0.0, 0.0, -1.0), intensity=0.9, ambient=0.2)
    red = Lighting(direction=(0.0, 0.0, -1.0), color=(1.0, 0.2, 0.2), intensity=0.9, ambient=0.0)
    means = [
        render(renderer, scene_of(wall_facing_camera(2.0), lighting=light))
        .rgb.reshape(-1, 3)
        .mean(0)
        for light in (dim, bright, red)
    ]
    assert means[1].sum() > means[0].sum() + 30
    assert means[2][0] > means[2][1] + 30


def test_patterns_vary_and_flat_does_not(renderer: Renderer) -> None:
    """Each procedural pattern adds texture along a wall's rows; a flat wall's rows are uniform."""
    stds = {}
    for pattern in Pattern:
        look = Appearance((0.7, 0.6, 0.5), (0.2, 0.25, 0.3), pattern, 0.2)
        rgb = render(renderer, scene_of(wall_facing_camera(2.0, look=look))).rgb
        stds[pattern] = float(rgb[20:100, 20:140].astype(np.float32).std(axis=1).mean())
    assert stds[Pattern.FLAT] < 1.0
    for pattern in (Pattern.TILES, Pattern.PLANKS, Pattern.NOISE, Pattern.STRIPES):
        assert stds[pattern] > 2.0 * stds[Pattern.FLAT] + 3.0, pattern


def test_config_gives_habitat_intrinsics_and_refuses_nonsense() -> None:
    """Defaults are Habitat's camera (640x480, HFOV 79 deg); bad sizes and ranges are refused."""
    k = RendererConfig().intrinsics
    assert (k.width_px, k.height_px) == (640, 480)
    assert k.fx_px == pytest.approx(320.0 / math.tan(math.radians(39.5)))
    with pytest.raises(ValueError):
        RendererConfig(CameraConfig(width_px=0))
    with pytest.raises(ValueError):
        RendererConfig(near_m=2.0, far_m=1.0)


def test_render_after_close_is_refused() -> None:
    """A closed renderer says so instead of touching a released context."""
    r = Renderer(RendererConfig(CameraConfig(width_px=8, height_px=8)))
    r.close()
    r.close()  # closing twice is harmless
    with pytest.raises(RuntimeError):
        r.render(ORIGIN, 0.0)


def test_missing_egl_is_a_one_line_error_naming_packages(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without EGL the renderer raises a one-line FsenavError naming the Debian packages."""
    import moderngl

    def no_egl(*args: object, **kwargs: object) -> None:
        raise OSError("libEGL.so: cannot open shared object file\n(details)")

    monkeypatch.setattr(moderngl, "create_standalone_context", no_egl)
    with pytest.raises(RendererUnavailableError) as info:
        Renderer()
    message = str(info.value)
    assert isinstance(info.value, FsenavError) and "\n" not in message
    for package in renderer_module.SYSTEM_PACKAGES.split():
        assert package in message
