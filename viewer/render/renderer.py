"""The scene renderer: sky, floor with grid, lit skeleton and its shadow.

Programs, buffers and vertex arrays are made once in the constructor. Per
frame, :meth:`Renderer.update_pose` writes the instance buffers and
:meth:`Renderer.render` runs a fixed list of passes (:meth:`Renderer.passes`):
one instanced draw for all bones, one for all joints, one for the marker
spheres (IK targets and effectors), the floor, the shadow as the bones and
joints once more squashed along the light onto the floor, the sky where
nothing else was drawn, and with MSAA the resolve into the target. While the
view holds still the sky and floor come from a cached image instead
(:mod:`viewer.render.backdrop`), with the floor's depth put back by a depth-only draw.

On a software rasterizer (Mesa llvmpipe) every pixel the fragment shaders run
on costs CPU time, so each pixel is shaded about once: only depth is cleared
(the sky fills every pixel left), the shadow is exact for the flat floor and
touches only the pixels in shadow, and without MSAA the scene is drawn
straight into the target.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from ..model.camera import OrbitCamera
from ..model.figure import BONE_COLOR, END_RADIUS_RATIO, JOINT_COLOR
from .backdrop import Backdrop
from .meshes import cylinder, sphere
from .shader_source import expand

if TYPE_CHECKING:
    from ..model.state import DisplayOptions

MAX_BONES = 256
MAX_MARKERS = 32
DEFAULT_SAMPLES = 4
SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "swiftshader")
LIGHT_DIRECTION = np.array([-0.6, 1.1, 0.45]) / np.linalg.norm([-0.6, 1.1, 0.45])
FLOOR_MARGIN = 6.0
FLOOR_CENTRE_STEP = 0.05  # metres: the floor's centre moves in steps this small
FLOOR_EXTENT_STEP = 0.5  # metres: its half-size grows and shrinks in these steps
BONE_FLOATS = 10  # start (3), end (3), radius (1), colour (3)
JOINT_FLOATS = 7  # centre (3), radius (1), colour (3)
FLOOR_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]], dtype="f4")
SHADOW_DEPTH_OFFSET = (-1.0, -4.0)  # glPolygonOffset factor, units: the shadow over the floor


def default_samples(ctx: moderngl.Context) -> int:
    """Multisampling to use by default: 4x on a GPU, none on a software rasterizer.

    On Mesa llvmpipe 4x MSAA more than doubles the frame time at 1280x720.
    """
    renderer = ctx.info.get("GL_RENDERER", "").lower()
    if any(name in renderer for name in SOFTWARE_RASTERIZERS):
        return 0
    return min(DEFAULT_SAMPLES, ctx.max_samples)


def gl_matrix(matrix: np.ndarray) -> bytes:
    """A row-major (4, 4) matrix as the column-major float32 bytes GLSL reads."""
    return np.ascontiguousarray(matrix.T, dtype="f4").tobytes()


class Renderer:
    """Draws the scene into a target framebuffer, through a multisampled one with MSAA.

    Parameters
    ----------
    ctx : moderngl.Context
        An OpenGL 3.3+ context (a window's or a standalone EGL one).
    shader_dir : Path
        Directory with the ``*.vert`` and ``*.frag`` sources.
    size : tuple of int
        Framebuffer width and height in pixels.
    samples : int, optional
        MSAA samples per pixel (0 for none); :func:`default_samples` if omitted.
    """

    def __init__(
        self,
        ctx: moderngl.Context,
        shader_dir: Path,
        size: tuple[int, int],
        samples: int | None = None,
    ):
        self.ctx = ctx
        wanted = default_samples(ctx) if samples is None else samples
        self.samples = min(max(wanted, 0), ctx.max_samples)
        shader_dir = Path(shader_dir)

        def program(vertex: str, fragment: str) -> moderngl.Program:
            return ctx.program(
                vertex_shader=expand(shader_dir / vertex),
                fragment_shader=expand(shader_dir / fragment),
            )

        self.bone_program = program("bone.vert", "lit.frag")
        self.joint_program = program("joint.vert", "lit.frag")
        self.bone_shadow_program = program("bone_shadow.vert", "shadow.frag")
        self.joint_shadow_program = program("joint_shadow.vert", "shadow.frag")
        self.floor_program = program("floor.vert", "floor.frag")
        self.sky_program = program("sky.vert", "sky.frag")
        self.floor_depth_program = program("floor.vert", "depth_only.frag")

        cylinder_vertices, cylinder_indices = cylinder()
        sphere_vertices, sphere_indices = sphere()
        self._bone_data = np.zeros((MAX_BONES, BONE_FLOATS), dtype="f4")
        self._joint_data = np.zeros((MAX_BONES, JOINT_FLOATS), dtype="f4")
        self.bone_instances = ctx.buffer(reserve=self._bone_data.nbytes, dynamic=True)
        self.joint_instances = ctx.buffer(reserve=self._joint_data.nbytes, dynamic=True)
        self._marker_data = np.zeros((MAX_MARKERS, JOINT_FLOATS), dtype="f4")
        self.marker_instances = ctx.buffer(reserve=self._marker_data.nbytes, dynamic=True)
        cylinder_vbo = ctx.buffer(cylinder_vertices.tobytes())
        cylinder_ibo = ctx.buffer(cylinder_indices.tobytes())
        sphere_vbo = ctx.buffer(sphere_vertices.tobytes())
        sphere_ibo = ctx.buffer(sphere_indices.tobytes())
        bone_layout = (
            self.bone_instances,
            "3f 3f 1f 3f/i",
            "in_start",
            "in_end",
            "in_radius",
            "in_color",
        )
        joint_layout = (self.joint_instances, "3f 1f 3f/i", "in_center", "in_radius", "in_color")
        marker_layout = (self.marker_instances, "3f 1f 3f/i", "in_center", "in_radius", "in_color")

        def mesh_vao(prog, vbo, ibo, instances):
            content = [(vbo, "3f 3f", "in_position", "in_normal"), instances]
            return ctx.vertex_array(prog, content, ibo, index_element_size=4, skip_errors=True)

        self.bone_vao = mesh_vao(self.bone_program, cylinder_vbo, cylinder_ibo, bone_layout)
        self.joint_vao = mesh_vao(self.joint_program, sphere_vbo, sphere_ibo, joint_layout)
        self.marker_vao = mesh_vao(self.joint_program, sphere_vbo, sphere_ibo, marker_layout)
        self.bone_shadow_vao = mesh_vao(
            self.bone_shadow_program, cylinder_vbo, cylinder_ibo, bone_layout
        )
        self.joint_shadow_vao = mesh_vao(
            self.joint_shadow_program, sphere_vbo, sphere_ibo, joint_layout
        )
        floor_vbo = ctx.buffer(FLOOR_CORNERS.tobytes())
        self.floor_vao = ctx.vertex_array(self.floor_program, [(floor_vbo, "2f", "in_corner")])
        self.floor_depth_vao = ctx.vertex_array(
            self.floor_depth_program, [(floor_vbo, "2f", "in_corner")]
        )
        self.sky_vao = ctx.vertex_array(self.sky_program, [])
        for prog in (self.bone_program, self.bone_shadow_program):
            prog["u_end_radius_ratio"].value = END_RADIUS_RATIO

        self.bone_count = 0
        self.marker_count = 0
        self.floor_height = 0.0
        self._bounds = np.array([[-1.0, 0.0, -1.0], [1.0, 2.0, 1.0]])
        self._root = np.zeros(3)
        self.size = (0, 0)
        self.scene_fbo: moderngl.Framebuffer | None = None
        self.backdrop: Backdrop | None = None
        self.resize(size)

    def resize(self, size: tuple[int, int]) -> None:
        """Draw ``size`` pixels from now on (reallocating the multisampled target with MSAA)."""
        size = (max(int(size[0]), 1), max(int(size[1]), 1))
        if size == self.size:
            return
        self.size = size
        if self.backdrop is not None:
            self.backdrop.release()
        self.backdrop = Backdrop(self.ctx, size, self.samples)
        if not self.samples:
            return
        if self.scene_fbo is not None:
            for attachment in (*self.scene_fbo.color_attachments, self.scene_fbo.depth_attachment):
                attachment.release()
            self.scene_fbo.release()
        color = self.ctx.renderbuffer(size, 4, samples=self.samples)
        depth = self.ctx.depth_renderbuffer(size, samples=self.samples)
        self.scene_fbo = self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)

    def update_pose(
        self,
        start: np.ndarray,
        end: np.ndarray,
        bone_radius: np.ndarray,
        joint_radius: np.ndarray,
        floor_height: float,
        bone_color: np.ndarray | None = None,
    ) -> None:
        """Write this frame's bones and joints into the instance buffers.

        Parameters
        ----------
        start, end : ndarray, shape (B, 3)
            Bone start and end points in metres, y up (the root's start == end);
            bones past ``MAX_BONES`` are not drawn.
        bone_radius : ndarray, shape (B,)
            Bone radius at its start, metres.
        joint_radius : ndarray, shape (B,)
            Radius of the sphere at each bone's end, metres.
        floor_height : float
            y of the floor plane, metres.
        bone_color : ndarray, shape (B, 3), optional
            Linear RGB per bone; ``BONE_COLOR`` for all by default.
        """
        count = min(len(start), MAX_BONES)
        bones, joints = self._bone_data[:count], self._joint_data[:count]
        bones[:, 0:3] = start[:count]
        bones[:, 3:6] = end[:count]
        bones[:, 6] = bone_radius[:count]
        bones[:, 7:10] = BONE_COLOR if bone_color is None else bone_color[:count]
        joints[:, 0:3] = end[:count]
        joints[:, 3] = joint_radius[:count]
        joints[:, 4:7] = JOINT_COLOR
        self.bone_instances.write(bones.tobytes())
        self.joint_instances.write(joints.tobytes())
        self.bone_count = count
        self.floor_height = floor_height
        if count:
            self._bounds = np.array([end[:count].min(axis=0), end[:count].max(axis=0)])
            self._root = np.array(end[0], dtype=float)

    def update_markers(self, centre: np.ndarray, radius: np.ndarray, color: np.ndarray) -> None:
        """Write the marker spheres (IK targets, effectors) drawn on top of the skeleton.

        Parameters
        ----------
        centre : ndarray, shape (N, 3)
            Sphere centres, metres; markers past ``MAX_MARKERS`` are not drawn.
        radius : ndarray, shape (N,)
            Metres.
        color : ndarray, shape (N, 3)
            Linear RGB.
        """
        count = min(len(centre), MAX_MARKERS)
        markers = self._marker_data[:count]
        markers[:, 0:3] = centre[:count]
        markers[:, 3] = radius[:count]
        markers[:, 4:7] = color[:count]
        self.marker_instances.write(markers.tobytes())
        self.marker_count = count

    def floor_placement(self) -> tuple[float, float, float]:
        """The floor square's centre x, z and half-size, metres, for the pose last written.

        Centred under the root and reaching ``FLOOR_MARGIN`` past the
        character, both in steps (``FLOOR_CENTRE_STEP``, ``FLOOR_EXTENT_STEP``)
        too small to see in the floor's fade: a hand dragged about leaves the
        floor, and so the cached backdrop, as it was, and the same pose always
        gets the same floor.
        """
        size = float(np.linalg.norm(self._bounds[1] - self._bounds[0]))
        extent = np.ceil((size + FLOOR_MARGIN) / FLOOR_EXTENT_STEP) * FLOOR_EXTENT_STEP
        x, z = np.round(self._root[[0, 2]] / FLOOR_CENTRE_STEP) * FLOOR_CENTRE_STEP
        return float(x), float(z), float(extent)

    def passes(
        self,
        camera: OrbitCamera,
        target: moderngl.Framebuffer,
        options: DisplayOptions,
        visible: tuple[int, int, int, int] | None = None,
    ) -> list[tuple[str, Callable[[], None]]]:
        """The steps of :meth:`render` in order, each as a (name, draw) pair.

        Running every ``draw()`` in turn is :meth:`render`; the render benchmark
        times them one by one. ``visible`` is as for :meth:`render`. Asking for
        the steps decides whether the backdrop comes from its cache
        (:class:`~viewer.render.backdrop.Backdrop`), so every step must then be run.
        """
        ctx = self.ctx
        width, height = self.size
        view_projection = camera.view_projection(width / height)
        matrix = gl_matrix(view_projection)
        count = self.bone_count
        light = tuple(float(v) for v in LIGHT_DIRECTION)
        centre_x, centre_z, extent = self.floor_placement()
        floor = {
            "u_floor_center": (centre_x, centre_z),
            "u_floor_extent": extent,
            "u_floor_height": self.floor_height,
            "u_grid_strength": 1.0 if options.grid else 0.0,
            "u_viewport_height": float(height),
        }
        drawn_into = target if self.scene_fbo is None else self.scene_fbo
        backdrop = self.backdrop
        plan = backdrop.plan((matrix, tuple(floor.items()), visible, self.size))

        def clear(framebuffer: moderngl.Framebuffer = drawn_into) -> None:
            framebuffer.scissor = visible
            framebuffer.color_mask = (False, False, False, False)
            framebuffer.use()
            framebuffer.clear(depth=1.0, viewport=visible)
            framebuffer.color_mask = (True, True, True, True)
            framebuffer.use()
            ctx.viewport = (0, 0, width, height)
            ctx.scissor = visible

        def floor_uniforms(prog: moderngl.Program) -> None:
            prog["u_view_projection"].write(matrix)
            for name, value in floor.items():
                uniform = prog.get(name, None)  # the depth-only program has fewer
                if uniform is not None:
                    uniform.value = value

        def floor_pass() -> None:
            ctx.enable_only(moderngl.DEPTH_TEST)
            floor_uniforms(self.floor_program)
            self.floor_program["u_light_direction"].value = light
            self.floor_vao.render()

        def sky() -> None:
            ctx.enable_only(moderngl.DEPTH_TEST)
            self.sky_vao.render(mode=moderngl.TRIANGLES, vertices=3)

        def cache_backdrop() -> None:
            clear(backdrop.framebuffer)
            floor_pass()
            sky()
            clear(drawn_into)

        def copy_backdrop() -> None:
            ctx.enable_only(moderngl.NOTHING)
            ctx.copy_framebuffer(drawn_into, backdrop.colors)
            drawn_into.color_mask = (False, False, False, False)
            drawn_into.use()
            ctx.enable_only(moderngl.DEPTH_TEST)
            floor_uniforms(self.floor_depth_program)
            self.floor_depth_vao.render()
            drawn_into.color_mask = (True, True, True, True)
            drawn_into.use()

        def lit(vao: moderngl.VertexArray, instances: int) -> Callable[[], None]:
            def draw() -> None:
                ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
                prog = vao.program
                prog["u_view_projection"].write(matrix)
                prog["u_light_direction"].value = light
                prog["u_eye"].value = tuple(float(v) for v in camera.eye())
                vao.render(instances=instances)

            return draw

        def shadow() -> None:
            # Only the light-facing triangles: seen from above the floor they keep
            # their counter-clockwise winding, so back-face culling drops the rest.
            ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            ctx.blend_equation = moderngl.MIN
            ctx.polygon_offset = SHADOW_DEPTH_OFFSET
            drawn_into.depth_mask = False
            vaos = [self.bone_shadow_vao] + ([self.joint_shadow_vao] if options.joints else [])
            for vao in vaos:
                floor_uniforms(vao.program)
                vao.program["u_light_direction"].value = light
                vao.render(instances=count)
            drawn_into.depth_mask = True
            ctx.polygon_offset = (0.0, 0.0)
            ctx.blend_equation = moderngl.FUNC_ADD

        def unscissor() -> None:
            drawn_into.scissor = None
            ctx.scissor = None

        def resolve() -> None:
            ctx.enable_only(moderngl.NOTHING)
            ctx.copy_framebuffer(target, self.scene_fbo)
            target.use()

        steps = [("clear depth", clear)]
        if plan == "cache":
            steps.append(("sky and floor, cached", cache_backdrop))
        if plan != "draw":
            steps.append(("sky and floor from the cache", copy_backdrop))
        if count:
            steps.append(("bones", lit(self.bone_vao, count)))
            if options.joints:
                steps.append(("joints", lit(self.joint_vao, count)))
        if self.marker_count:
            steps.append(("markers", lit(self.marker_vao, self.marker_count)))
        if plan == "draw":
            steps.append(("floor", floor_pass))
        if count and options.shadows:
            steps.append(("shadow", shadow))
        if plan == "draw":
            steps.append(("sky", sky))
        if self.scene_fbo is not None:
            steps.append(("MSAA resolve", resolve))
        steps.append(("scissor off", unscissor))
        return steps

    def render(
        self,
        camera: OrbitCamera,
        target: moderngl.Framebuffer,
        options: DisplayOptions,
        visible: tuple[int, int, int, int] | None = None,
    ) -> None:
        """Draw the scene into ``target`` (same size as :attr:`size`).

        ``target`` is left bound, so overlays (ImGui) can be drawn on top.

        Parameters
        ----------
        camera : OrbitCamera
            The viewpoint.
        target : moderngl.Framebuffer
            Where the final image goes (``ctx.screen`` or an offscreen
            framebuffer); without MSAA it needs a depth buffer, which a
            window's default framebuffer has.
        options : DisplayOptions
            What to draw.
        visible : tuple of int, optional
            ``(x, y, width, height)`` in pixels from the bottom left: only
            this part is drawn (the rest is under opaque panels); the whole
            target if omitted. The projection is the whole target's either way.
        """
        for _name, draw in self.passes(camera, target, options, visible):
            draw()
