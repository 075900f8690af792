"""The scene renderer: sky, floor with grid, lit skeleton and its shadow.

Programs, buffers and vertex arrays are made once in the constructor. Per
frame, :meth:`Renderer.update_pose` writes the instance buffers and
:meth:`Renderer.render` runs a fixed list of passes (:class:`FramePasses`):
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
        return FramePasses(self, camera, target, options, visible).steps()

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


class FramePasses:
    """One frame of a :class:`Renderer`: what every pass needs, and one method per pass.

    Made by :meth:`Renderer.passes` for one camera, target and set of display
    options; :meth:`steps` lists the passes to run, in order. Making it plans
    the backdrop (drawn, cached now, or copied from the cache).
    """

    def __init__(
        self,
        renderer: Renderer,
        camera: OrbitCamera,
        target: moderngl.Framebuffer,
        options: DisplayOptions,
        visible: tuple[int, int, int, int] | None,
    ):
        self.renderer, self.ctx = renderer, renderer.ctx
        self.camera, self.target, self.options, self.visible = camera, target, options, visible
        self.width, self.height = renderer.size
        self.matrix = gl_matrix(camera.view_projection(self.width / self.height))
        self.count = renderer.bone_count
        self.light = tuple(float(v) for v in LIGHT_DIRECTION)
        centre_x, centre_z, extent = renderer.floor_placement()
        self.floor_settings = {
            "u_floor_center": (centre_x, centre_z),
            "u_floor_extent": extent,
            "u_floor_height": renderer.floor_height,
            "u_grid_strength": 1.0 if options.grid else 0.0,
            "u_viewport_height": float(self.height),
        }
        self.drawn_into = target if renderer.scene_fbo is None else renderer.scene_fbo
        self.backdrop = renderer.backdrop
        self.plan = self.backdrop.plan(
            (self.matrix, tuple(self.floor_settings.items()), visible, renderer.size)
        )

    def steps(self) -> list[tuple[str, Callable[[], None]]]:
        """The passes to run this frame, in order, as (name, draw) pairs."""
        renderer, plan, count = self.renderer, self.plan, self.count
        steps = [("clear depth", self.clear_depth)]
        if plan == "cache":
            steps.append(("sky and floor, cached", self.cache_backdrop))
        if plan != "draw":
            steps.append(("sky and floor from the cache", self.copy_backdrop))
        if count:
            steps.append(("bones", self.bones))
            if self.options.joints:
                steps.append(("joints", self.joints))
        if renderer.marker_count:
            steps.append(("markers", self.markers))
        if plan == "draw":
            steps.append(("floor", self.floor))
        if count and self.options.shadows:
            steps.append(("shadow", self.shadow))
        if plan == "draw":
            steps.append(("sky", self.sky))
        if renderer.scene_fbo is not None:
            steps.append(("MSAA resolve", self.resolve))
        steps.append(("scissor off", self.unscissor))
        return steps

    def clear_depth(self, framebuffer: moderngl.Framebuffer | None = None) -> None:
        """Clear the depth of the visible part (of the scene's framebuffer by default)."""
        framebuffer = self.drawn_into if framebuffer is None else framebuffer
        ctx, visible = self.ctx, self.visible
        framebuffer.scissor = visible
        framebuffer.color_mask = (False, False, False, False)
        framebuffer.use()
        framebuffer.clear(depth=1.0, viewport=visible)
        framebuffer.color_mask = (True, True, True, True)
        framebuffer.use()
        ctx.viewport = (0, 0, self.width, self.height)
        ctx.scissor = visible

    def floor_uniforms(self, prog: moderngl.Program) -> None:
        """The view projection and the floor's placement, for a program drawing on the floor."""
        prog["u_view_projection"].write(self.matrix)
        for name, value in self.floor_settings.items():
            uniform = prog.get(name, None)  # the depth-only program has fewer
            if uniform is not None:
                uniform.value = value

    def floor(self) -> None:
        """The floor with its grid."""
        renderer = self.renderer
        self.ctx.enable_only(moderngl.DEPTH_TEST)
        self.floor_uniforms(renderer.floor_program)
        renderer.floor_program["u_light_direction"].value = self.light
        renderer.floor_vao.render()

    def sky(self) -> None:
        """The sky, where nothing else was drawn."""
        self.ctx.enable_only(moderngl.DEPTH_TEST)
        self.renderer.sky_vao.render(mode=moderngl.TRIANGLES, vertices=3)

    def cache_backdrop(self) -> None:
        """Draw the sky and floor into the backdrop's cache."""
        self.clear_depth(self.backdrop.framebuffer)
        self.floor()
        self.sky()
        self.clear_depth(self.drawn_into)

    def copy_backdrop(self) -> None:
        """The sky and floor from the cache, and the floor's depth by a depth-only draw."""
        ctx, drawn_into, renderer = self.ctx, self.drawn_into, self.renderer
        ctx.enable_only(moderngl.NOTHING)
        ctx.copy_framebuffer(drawn_into, self.backdrop.colors)
        drawn_into.color_mask = (False, False, False, False)
        drawn_into.use()
        ctx.enable_only(moderngl.DEPTH_TEST)
        self.floor_uniforms(renderer.floor_depth_program)
        renderer.floor_depth_vao.render()
        drawn_into.color_mask = (True, True, True, True)
        drawn_into.use()

    def lit(self, vao: moderngl.VertexArray, instances: int) -> None:
        """Draw ``instances`` lit instances of ``vao``."""
        self.ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        prog = vao.program
        prog["u_view_projection"].write(self.matrix)
        prog["u_light_direction"].value = self.light
        prog["u_eye"].value = tuple(float(v) for v in self.camera.eye())
        vao.render(instances=instances)

    def bones(self) -> None:
        """All bones, one instanced draw."""
        self.lit(self.renderer.bone_vao, self.count)

    def joints(self) -> None:
        """All joint spheres, one instanced draw."""
        self.lit(self.renderer.joint_vao, self.count)

    def markers(self) -> None:
        """The marker spheres (IK targets and effectors)."""
        self.lit(self.renderer.marker_vao, self.renderer.marker_count)

    def shadow(self) -> None:
        """The bones and joints once more, squashed along the light onto the floor."""
        ctx, renderer, drawn_into = self.ctx, self.renderer, self.drawn_into
        # Only the light-facing triangles: seen from above the floor they keep
        # their counter-clockwise winding, so back-face culling drops the rest.
        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
        ctx.blend_equation = moderngl.MIN
        ctx.polygon_offset = SHADOW_DEPTH_OFFSET
        drawn_into.depth_mask = False
        vaos = [renderer.bone_shadow_vao]
        if self.options.joints:
            vaos.append(renderer.joint_shadow_vao)
        for vao in vaos:
            self.floor_uniforms(vao.program)
            vao.program["u_light_direction"].value = self.light
            vao.render(instances=self.count)
        drawn_into.depth_mask = True
        ctx.polygon_offset = (0.0, 0.0)
        ctx.blend_equation = moderngl.FUNC_ADD

    def resolve(self) -> None:
        """The multisampled image into the target (with MSAA)."""
        self.ctx.enable_only(moderngl.NOTHING)
        self.ctx.copy_framebuffer(self.target, self.renderer.scene_fbo)
        self.target.use()

    def unscissor(self) -> None:
        """Drawing reaches the whole target again (for the panels drawn on top)."""
        self.drawn_into.scissor = None
        self.ctx.scissor = None
