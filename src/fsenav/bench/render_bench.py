"""Renderer timing for ``fsenav bench sim``: a dense synthetic scene, poses over its rooms and
the median frame time of :meth:`~fsenav.sim.renderer.Renderer.render`."""

from __future__ import annotations

import math
import statistics
import time

import numpy as np
from numpy.typing import NDArray

from fsenav.sim.primitives import Appearance, box, cylinder
from fsenav.sim.renderer import Renderer, RendererConfig
from fsenav.sim.scene import Pattern, Room, Scene, SceneMesh


def synthetic_benchmark_scene(seed: int = 0, rooms_per_side: int = 3) -> Scene:
    """A closed grid of furnished rooms of about 25k triangles, for timing the renderer.

    Each 4 m x 4 m room has a floor, a ceiling, four walls with doorways and about 110 boxes
    and 24 cylinders of furniture-sized clutter with varied patterns; instance ids count up
    from 1. Use generated houses for the figures you report; this scene only stands in for
    them where none exist.

    Args:
        seed: seeds the clutter layout and colours.
        rooms_per_side: the grid is ``rooms_per_side`` x ``rooms_per_side`` rooms.
    """
    rng = np.random.default_rng(seed)
    size_m, height_m, n = 4.0, 2.7, rooms_per_side
    parts: list[SceneMesh] = []
    rooms: list[Room] = []
    next_id = 1
    for i in range(n):
        for j in range(n):
            x0, z0 = i * size_m, j * size_m
            rooms.append(Room(len(rooms), "room", (x0 + 0.1, z0 + 0.1), (x0 + 3.9, z0 + 3.9)))
            parts += _room_shell(x0, z0, size_m, height_m, rng)
            for _ in range(110):
                parts.append(_clutter_box(x0, z0, size_m, rng, next_id))
                next_id += 1
            for _ in range(24):
                parts.append(_clutter_cylinder(x0, z0, size_m, rng, next_id))
                next_id += 1
    return Scene(
        scene_id=f"render_bench_{seed}",
        mesh=SceneMesh.concatenate(parts),
        rooms=tuple(rooms),
        wall_height_m=height_m,
        seed=seed,
    )


def _random_look(rng: np.random.Generator) -> Appearance:
    c1 = tuple(float(v) for v in rng.uniform(0.1, 0.9, 3))
    c2 = tuple(float(v) for v in rng.uniform(0.1, 0.9, 3))
    kind = Pattern(int(rng.integers(0, len(Pattern))))
    return Appearance(c1, c2, kind, float(rng.uniform(0.05, 0.4)))  # type: ignore[arg-type]


def _room_shell(
    x0: float, z0: float, size_m: float, height_m: float, rng: np.random.Generator
) -> list[SceneMesh]:
    """Floor, ceiling and four 0.1 m walls, each wall split around a 1 m doorway."""
    x1, z1, t = x0 + size_m, z0 + size_m, 0.1
    floor = Appearance((0.55, 0.4, 0.25), (0.4, 0.28, 0.16), Pattern.PLANKS, 0.15)
    plaster = _random_look(rng)
    parts = [
        box((x0, -t, z0), (x1, 0.0, z1), floor),
        box((x0, height_m, z0), (x1, height_m + t, z1), Appearance((0.9, 0.9, 0.88))),
    ]
    mid_x, mid_z = x0 + 0.5 * size_m, z0 + 0.5 * size_m
    for a, b in ((x0, mid_x - 0.5), (mid_x + 0.5, x1)):
        parts.append(box((a, 0.0, z0), (b, height_m, z0 + t), plaster))
        parts.append(box((a, 0.0, z1 - t), (b, height_m, z1), plaster))
    for a, b in ((z0, mid_z - 0.5), (mid_z + 0.5, z1)):
        parts.append(box((x0, 0.0, a), (x0 + t, height_m, b), plaster))
        parts.append(box((x1 - t, 0.0, a), (x1, height_m, b), plaster))
    return parts


def _clutter_box(
    x0: float, z0: float, size_m: float, rng: np.random.Generator, instance_id: int
) -> SceneMesh:
    lo = rng.uniform(0.3, size_m - 0.8, 2)
    ext = rng.uniform(0.05, 0.5, 3)
    y0 = float(rng.uniform(0.0, 1.5))
    return box(
        (x0 + lo[0], y0, z0 + lo[1]),
        (x0 + lo[0] + ext[0], y0 + ext[1], z0 + lo[1] + ext[2]),
        _random_look(rng),
        instance_id,
    )


def _clutter_cylinder(
    x0: float, z0: float, size_m: float, rng: np.random.Generator, instance_id: int
) -> SceneMesh:
    cx, cz = rng.uniform(0.5, size_m - 0.5, 2)
    y0 = float(rng.uniform(0.0, 1.0))
    return cylinder(
        (x0 + float(cx), z0 + float(cz)),
        float(rng.uniform(0.05, 0.25)),
        y0,
        y0 + float(rng.uniform(0.1, 0.9)),
        _random_look(rng),
        instance_id,
        segments=int(rng.integers(8, 24)),
    )


def benchmark_poses(
    scene: Scene, count: int, seed: int = 0
) -> list[tuple[NDArray[np.float64], float]]:
    """``count`` agent poses ``(position_xyz, heading_rad)`` spread over the scene's rooms.

    Positions are uniform inside the rooms' inner rectangles shrunk by 0.3 m (or the mesh's
    bounds when the scene has no rooms), on the floor ``y = 0``; headings are uniform.
    """
    rng = np.random.default_rng(seed)
    if scene.rooms:
        boxes = [(r.min_xz, r.max_xz) for r in scene.rooms]
    else:
        lo, hi = scene.mesh.bounds()
        boxes = [((float(lo[0]), float(lo[2])), (float(hi[0]), float(hi[2])))]
    poses = []
    for k in range(count):
        (ax, az), (bx, bz) = boxes[k % len(boxes)]
        margin_x, margin_z = min(0.3, 0.25 * (bx - ax)), min(0.3, 0.25 * (bz - az))
        x = rng.uniform(ax + margin_x, bx - margin_x)
        z = rng.uniform(az + margin_z, bz - margin_z)
        poses.append((np.array([x, 0.0, z]), float(rng.uniform(-math.pi, math.pi))))
    return poses


def benchmark_render(
    scene: Scene, config: RendererConfig | None = None, frames: int = 200
) -> dict[str, float | int | str]:
    """Time :meth:`Renderer.render` (draw plus read-back of all three outputs).

    Renders ``frames`` views from :func:`benchmark_poses` after 10 warm-up frames, timing
    each with :func:`time.perf_counter`.

    Returns:
        ``fps_median`` (1 / median seconds per frame), ``ms_per_frame_median``,
        ``ms_per_frame_p90``, ``width_px``, ``height_px``, ``triangles``, ``frames`` and
        ``gl_renderer``.
    """
    config = config if config is not None else RendererConfig()
    poses = benchmark_poses(scene, max(frames, 1))
    with Renderer(config) as renderer:
        renderer.load_scene(scene)
        for position, heading in poses[:10]:
            renderer.render(position, heading)
        times = []
        for position, heading in poses[:frames]:
            start = time.perf_counter()
            renderer.render(position, heading)
            times.append(time.perf_counter() - start)
        gl_name = renderer.gl_renderer
    median_s = statistics.median(times)
    return {
        "fps_median": 1.0 / median_s,
        "ms_per_frame_median": 1e3 * median_s,
        "ms_per_frame_p90": 1e3 * float(np.percentile(times, 90)),
        "width_px": config.camera.width_px,
        "height_px": config.camera.height_px,
        "triangles": scene.mesh.num_triangles,
        "frames": len(times),
        "gl_renderer": gl_name,
    }
