"""Headless OpenGL rendering of a :class:`~fsenav.sim.scene.Scene`: RGB, depth, instance ids.

The only module of fsenav that imports :mod:`moderngl`. A :class:`Renderer` owns one
standalone EGL context (Mesa's llvmpipe on a CPU, the GPU driver where there is one) and one
framebuffer with three colour attachments, drawn in a single pass:

* ``RGBA8`` colour: procedural pattern (:class:`~fsenav.sim.scene.Pattern`) times Lambert
  shading from the scene's :class:`~fsenav.sim.scene.Lighting`, gamma-encoded (gamma 2);
* ``R32F`` depth along the optical axis in metres (z-depth, as Habitat's depth sensor), 0 where
  nothing was hit;
* ``R32I`` instance id (:attr:`~fsenav.sim.scene.SceneMesh.instance_ids`), 0 for structure
  and for nothing.

Camera: a pinhole (:class:`~fsenav.core.geometry.CameraIntrinsics`) at
``camera_height_m`` above the agent's base, heading about ``+y`` in Habitat's world frame
(``x`` right, ``y`` up, ``z`` backwards; heading 0 looks along ``-z``, positive headings turn
left), no pitch or roll. Images come out with row 0 at the top and column 0 at the left: the
projection flips ``y`` so OpenGL's bottom-up read-back needs no copy.

Speed notes: llvmpipe uses one rasteriser thread per CPU core by default; the ``LP_NUM_THREADS``
environment variable (set before the first context is made) changes that. This module never
sets it. On a 2-core machine (26k triangles) one thread renders 160x120 as fast as two (~450
frames/s) and 640x480 at ~80 instead of ~115 frames/s, so processes that render in parallel
(one env per core) do best with ``LP_NUM_THREADS=1``. Create renderers inside worker
processes, never before a ``fork``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from importlib import resources
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fsenav.core.errors import FsenavError
from fsenav.core.geometry import CameraIntrinsics, forward_xz
from fsenav.core.observations import CameraConfig
from fsenav.sim.scene import Lighting, Scene, SceneMesh

SYSTEM_PACKAGES = "libegl1 libegl-mesa0 libgl1-mesa-dri"
"""Debian packages that provide headless EGL + OpenGL (Mesa)."""


class RendererUnavailableError(FsenavError):
    """No headless OpenGL 3.3 context could be created (EGL or Mesa missing)."""


@dataclass(frozen=True)
class RendererConfig:
    """Image size and camera of a :class:`Renderer` (Habitat ObjectNav defaults).

    The renderer reads the camera's size, field of view and height; depth comes out in metres,
    unclipped (the env applies the camera's depth range and encoding).
    """

    camera: CameraConfig = field(default_factory=CameraConfig)
    """Image size, field of view and height of the optical centre above the floor."""
    near_m: float = 0.05
    """Near clipping distance along the optical axis, metres; closer surfaces are not drawn."""
    far_m: float = 50.0
    """Far clipping distance along the optical axis, metres; farther surfaces read as depth 0."""
    cull_back_faces: bool = True
    """Skip triangles seen from behind (off: they are drawn, lit as their front side)."""
    frustum_culling: bool = True
    """Skip 2 m ground-plane chunks of the mesh that lie outside the view (same image, faster)."""

    def __post_init__(self) -> None:
        if not 0.0 < self.near_m < self.far_m:
            raise ValueError(f"need 0 < near_m < far_m, got {self.near_m}, {self.far_m}")

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The pinhole camera these settings describe."""
        return self.camera.intrinsics


@dataclass
class RenderedFrame:
    """One rendered view; row 0 is the top of the image, column 0 its left.

    Attributes:
        rgb: (H, W, 3) uint8 colour, gamma-encoded.
        depth_m: (H, W) float32 distance along the optical axis, metres; 0.0 where nothing was
            hit (or beyond ``far_m``). Not clipped or normalised (the env does that).
        instance_id: (H, W) int32 :attr:`~fsenav.sim.scene.SceneMesh.instance_ids` of the
            visible surface; 0 for structure and for nothing.
    """

    rgb: NDArray[np.uint8]
    depth_m: NDArray[np.float32]
    instance_id: NDArray[np.int32]


# --------------------------------------------------------------------------------------------
# Camera matrices (pure numpy; row-major, column vectors)


def camera_axes(heading_rad: float) -> tuple[NDArray[np.float64], ...]:
    """World-frame unit vectors ``(right, up, forward)`` of a level camera with this heading."""
    fx, fz = forward_xz(heading_rad)
    forward = np.array([fx, 0.0, fz])
    up = np.array([0.0, 1.0, 0.0])
    right = np.cross(forward, up)
    return right, up, forward


def view_matrix(eye_xyz: NDArray[np.float64], heading_rad: float) -> NDArray[np.float64]:
    """(4, 4) world -> OpenGL camera frame (``x`` right, ``y`` up, looking along ``-z``)."""
    right, up, forward = camera_axes(heading_rad)
    back = -forward
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, up, back
    view[:3, 3] = -view[:3, :3] @ eye_xyz
    return view


def projection_matrix(config: RendererConfig) -> NDArray[np.float64]:
    """(4, 4) OpenGL camera frame -> clip space, with ``y`` flipped so row 0 is the image top."""
    k = config.intrinsics
    near, far = config.near_m, config.far_m
    proj = np.zeros((4, 4))
    proj[0, 0] = 2.0 * k.fx_px / k.width_px
    proj[1, 1] = -2.0 * k.fy_px / k.height_px
    proj[2, 2] = -(far + near) / (far - near)
    proj[2, 3] = -2.0 * far * near / (far - near)
    proj[3, 2] = -1.0
    return proj


# --------------------------------------------------------------------------------------------
# Coarse frustum culling: triangles sorted into ground-plane chunks


def frustum_planes(view_proj: NDArray[np.float64]) -> NDArray[np.float64]:
    """(6, 4) frustum planes ``(a, b, c, d)`` of a clip matrix; inside: ``ax + by + cz + d >= 0``.

    Rows of the clip matrix combine into the left, right, bottom, top, near and far planes
    (a point is inside when ``-w <= x, y, z <= w`` in clip space).
    """
    m = view_proj
    return np.stack([m[3] + m[0], m[3] - m[0], m[3] + m[1], m[3] - m[1], m[3] + m[2], m[3] - m[2]])


@dataclass(frozen=True)
class _Chunks:
    """A mesh's triangles sorted by ground-plane chunk, with each chunk's bounding box.

    Attributes:
        faces: (F, 3) int32 the mesh's faces, reordered so each chunk's are contiguous.
        starts: (C,) index of each chunk's first face in ``faces``.
        counts: (C,) number of faces in each chunk.
        box_min: (C, 3) chunk bounding-box minimum, world metres.
        box_max: (C, 3) chunk bounding-box maximum.
    """

    faces: NDArray[np.int32]
    starts: NDArray[np.int64]
    counts: NDArray[np.int64]
    box_min: NDArray[np.float64]
    box_max: NDArray[np.float64]

    @staticmethod
    def build(mesh: SceneMesh, chunk_m: float = 2.0) -> _Chunks:
        """Group triangles by the ``chunk_m`` square cell their centroid lies in."""
        tri = mesh.positions[mesh.faces].astype(np.float64)  # (F, 3 corners, 3)
        cell = np.floor(tri.mean(axis=1)[:, [0, 2]] / chunk_m).astype(np.int64)
        cell -= cell.min(axis=0)
        key = cell[:, 0] * (int(cell[:, 1].max()) + 1) + cell[:, 1]
        order = np.argsort(key, kind="stable")
        key, tri = key[order], tri[order]
        starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
        counts = np.diff(np.r_[starts, len(key)])
        return _Chunks(
            faces=np.ascontiguousarray(mesh.faces[order], dtype=np.int32),
            starts=starts,
            counts=counts,
            box_min=np.minimum.reduceat(tri.min(axis=1), starts, axis=0),
            box_max=np.maximum.reduceat(tri.max(axis=1), starts, axis=0),
        )

    def visible_ranges(self, view_proj: NDArray[np.float64]) -> list[tuple[int, int]]:
        """``(first_face, face_count)`` runs of chunks whose box meets the view frustum."""
        planes = frustum_planes(view_proj)
        # The box corner farthest along each plane's normal; outside if even it is behind.
        far_corner = np.where(
            planes[None, :, :3] >= 0, self.box_max[:, None], self.box_min[:, None]
        )
        inside = np.einsum("cpk,pk->cp", far_corner, planes[:, :3]) + planes[:, 3] >= 0
        visible = np.flatnonzero(inside.all(axis=1))
        if visible.size == 0:
            return []
        breaks = np.flatnonzero(np.diff(visible) != 1)
        run_first = visible[np.r_[0, breaks + 1]]
        run_last = visible[np.r_[breaks, visible.size - 1]]
        first = self.starts[run_first]
        end = self.starts[run_last] + self.counts[run_last]
        return [(int(a), int(b - a)) for a, b in zip(first, end, strict=True)]


# --------------------------------------------------------------------------------------------
# The renderer

_VERTEX_FORMAT = "3f 3f 3f 3f 2f 1i"
_VERTEX_ATTRIBUTES = ("in_pos", "in_normal", "in_color", "in_color2", "in_pattern", "in_instance")


def _shader_source(name: str) -> str:
    return resources.files("fsenav.sim").joinpath("shaders", name).read_text(encoding="utf-8")


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _create_context() -> Any:
    """A standalone EGL OpenGL >= 3.3 context, or :class:`RendererUnavailableError`."""
    hint = f"install the Debian packages {SYSTEM_PACKAGES} (apt-get install {SYSTEM_PACKAGES})"
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a hard dependency
        raise RendererUnavailableError(
            f"headless rendering needs the Python package moderngl ({_one_line(exc)}); "
            "pip install moderngl"
        ) from None
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=330)  # type: ignore[arg-type]
    except Exception as exc:
        raise RendererUnavailableError(
            f"no headless OpenGL 3.3 context via EGL ({_one_line(exc)}); {hint}"
        ) from None
    return ctx


def _interleave(mesh: SceneMesh) -> NDArray[np.float32]:
    """(V, 15) float32 vertex records matching :data:`_VERTEX_FORMAT` (the id bit-cast)."""
    ids = np.ascontiguousarray(mesh.instance_ids, dtype=np.int32).view(np.float32)
    return np.concatenate(
        [
            np.asarray(mesh.positions, np.float32),
            np.asarray(mesh.normals, np.float32),
            np.asarray(mesh.colors, np.float32),
            np.asarray(mesh.colors2, np.float32),
            np.asarray(mesh.pattern, np.float32),
            ids[:, None],
        ],
        axis=1,
    )


def _fill_direction(key_to_light: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit vector towards a fill light opposite the key light in azimuth, from higher up."""
    fill = np.array([-key_to_light[0], 1.0, -key_to_light[2]])
    return fill / np.linalg.norm(fill)


class Renderer:
    """Draws one :class:`~fsenav.sim.scene.Scene` at a time from an agent's camera.

    Example::

        with Renderer(RendererConfig(CameraConfig(width_px=160, height_px=120))) as renderer:
            renderer.load_scene(scene)
            frame = renderer.render((1.0, 0.0, 2.0), heading_rad=0.0)

    Args:
        config: image size and camera.

    Raises:
        RendererUnavailableError: no headless EGL/OpenGL 3.3 context can be created.
    """

    def __init__(self, config: RendererConfig = RendererConfig()) -> None:
        self._ctx = _create_context()  # and makes it current
        self._gl_renderer = str(self._ctx.info.get("GL_RENDERER", "unknown"))
        self._config = config
        self._program = self._ctx.program(
            vertex_shader=_shader_source("scene.vert.glsl"),
            fragment_shader=_shader_source("scene.frag.glsl"),
        )
        self._vbo: Any = None
        self._ibo: Any = None
        self._vao: Any = None
        self._chunks: _Chunks | None = None
        self._fbo: Any = None
        self._attachments: list[Any] = []
        self._scene: Scene | None = None
        self._closed = False
        self._set_lighting(Lighting(), wall_height_m=2.7)
        self.set_resolution(config.camera.width_px, config.camera.height_px)

    # -- configuration ------------------------------------------------------------------------

    @property
    def config(self) -> RendererConfig:
        """The current image size and camera."""
        return self._config

    @property
    def gl_renderer(self) -> str:
        """The OpenGL implementation's name, e.g. ``llvmpipe (LLVM 15.0.6, 256 bits)``."""
        return self._gl_renderer

    def set_resolution(self, width_px: int, height_px: int) -> None:
        """Change the image size (the field of view stays); reallocates the framebuffer."""
        with self._ctx:  # another renderer's context may be current
            camera = self._config.camera.with_size(width_px, height_px)
            self._config = replace(self._config, camera=camera)
            self._release_framebuffer()
            size = (width_px, height_px)
            self._attachments = [
                self._ctx.renderbuffer(size, components=4, dtype="f1"),
                self._ctx.renderbuffer(size, components=1, dtype="f4"),
                self._ctx.renderbuffer(size, components=1, dtype="i4"),
            ]
            depth_buffer = self._ctx.depth_renderbuffer(size)
            self._fbo = self._ctx.framebuffer(
                color_attachments=self._attachments, depth_attachment=depth_buffer
            )
            self._attachments.append(depth_buffer)
            self._proj = projection_matrix(self._config)

    # -- scene ----------------------------------------------------------------------------------

    def load_scene(self, scene: Scene) -> None:
        """Upload ``scene``'s mesh and lighting, replacing any previous scene."""
        with self._ctx:  # another renderer's context may be current
            self._release_scene()
            mesh = scene.mesh
            self._scene = scene
            self._set_lighting(scene.lighting, scene.wall_height_m)
            if mesh.num_triangles == 0:
                return
            self._chunks = _Chunks.build(mesh)
            self._vbo = self._ctx.buffer(_interleave(mesh).tobytes())
            self._ibo = self._ctx.buffer(self._chunks.faces.tobytes())
            self._vao = self._ctx.vertex_array(
                self._program,
                [(self._vbo, _VERTEX_FORMAT, *_VERTEX_ATTRIBUTES)],
                index_buffer=self._ibo,
                index_element_size=4,
            )

    def _set_lighting(self, lighting: Lighting, wall_height_m: float) -> None:
        to_light = -np.asarray(lighting.direction, np.float64)
        norm = float(np.linalg.norm(to_light))
        to_light = to_light / norm if norm > 0 else np.array([0.0, 1.0, 0.0])
        key = np.asarray(lighting.color, np.float64) * lighting.intensity
        self._set_uniform("u_key_dir", to_light)
        self._set_uniform("u_key_color", key)
        self._set_uniform("u_fill_dir", _fill_direction(to_light))
        self._set_uniform("u_fill_color", 0.3 * key)
        self._set_uniform("u_ambient", float(lighting.ambient))
        self._set_uniform("u_ceiling_m", float(max(wall_height_m, 0.1)))

    def _set_uniform(self, name: str, value: float | NDArray[np.float64]) -> None:
        if name not in self._program:
            return  # optimised away by the shader compiler
        if isinstance(value, float):
            self._program[name].value = value
        else:
            self._program[name].write(np.asarray(value, np.float32).tobytes())

    # -- drawing --------------------------------------------------------------------------------

    def render(
        self, position_xyz: tuple[float, float, float] | NDArray[np.floating], heading_rad: float
    ) -> RenderedFrame:
        """Render the loaded scene from an agent's camera.

        Args:
            position_xyz: the agent's base (on the floor), world metres; the camera sits
                ``camera_height_m`` above it.
            heading_rad: rotation about ``+y``; 0 looks along ``-z``, positive turns left.

        Returns:
            A new :class:`RenderedFrame` (arrays owned by the caller).
        """
        if self._closed:
            raise RuntimeError("Renderer.render called after close()")
        with self._ctx:  # another renderer's context may be current
            cfg = self._config
            eye = np.asarray(position_xyz, np.float64).reshape(3) + (
                0.0,
                cfg.camera.camera_height_m,
                0.0,
            )
            view_proj = self._proj @ view_matrix(eye, heading_rad)
            self._fbo.use()
            self._fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            if self._vao is not None and self._chunks is not None:
                self._program["u_view_proj"].write(view_proj.T.astype(np.float32).tobytes())
                self._set_uniform("u_eye", eye)
                self._set_uniform("u_forward", camera_axes(heading_rad)[2])
                self._ctx.enable_only(self._ctx.DEPTH_TEST | self._cull_flag())
                self._ctx.front_face = "cw"  # the y flip in the projection mirrors the winding
                for first, count in self._draw_ranges(view_proj):
                    self._vao.render(vertices=3 * count, first=3 * first)
            return self._read_back()

    def _draw_ranges(self, view_proj: NDArray[np.float64]) -> list[tuple[int, int]]:
        assert self._chunks is not None
        if self._config.frustum_culling:
            return self._chunks.visible_ranges(view_proj)
        return [(0, len(self._chunks.faces))]

    def _cull_flag(self) -> int:
        return int(self._ctx.CULL_FACE) if self._config.cull_back_faces else 0

    def _read_back(self) -> RenderedFrame:
        h, w = self._config.camera.height_px, self._config.camera.width_px
        rgb = np.empty((h, w, 3), np.uint8)
        depth = np.empty((h, w), np.float32)
        ids = np.empty((h, w), np.int32)
        self._fbo.read_into(rgb, components=3, attachment=0, dtype="f1")
        self._fbo.read_into(depth, components=1, attachment=1, dtype="f4")
        self._fbo.read_into(ids, components=1, attachment=2, dtype="i4")
        return RenderedFrame(rgb=rgb, depth_m=depth, instance_id=ids)

    # -- lifetime -------------------------------------------------------------------------------

    def _release_scene(self) -> None:
        for obj in (self._vao, self._ibo, self._vbo):
            if obj is not None:
                obj.release()
        self._vao = self._ibo = self._vbo = None
        self._scene = None

    def _release_framebuffer(self) -> None:
        if self._fbo is not None:
            self._fbo.release()
        for rb in self._attachments:
            rb.release()
        self._fbo, self._attachments = None, []

    def close(self) -> None:
        """Free the GPU objects and the context; the renderer cannot be used afterwards."""
        if self._closed:
            return
        with self._ctx:
            self._release_scene()
            self._release_framebuffer()
            self._program.release()
        self._ctx.release()
        self._closed = True

    def __enter__(self) -> Renderer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
