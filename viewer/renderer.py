"""The scene renderer: sky, floor with grid, lit skeleton and its shadow.

Programs, buffers and vertex arrays are made once in the constructor. Per
frame, :meth:`Renderer.update_pose` writes the instance buffers and
:meth:`Renderer.render` issues a fixed list of draw calls: one instanced draw
for all bones and one for all joints (twice: shadow map and colour pass), one
for the marker spheres (IK targets and effectors, colour pass only), the
floor, and last the background where nothing else was drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .camera import OrbitCamera, look_at
from .figure import BONE_COLOR, END_RADIUS_RATIO, JOINT_COLOR
from .meshes import cylinder, sphere

if TYPE_CHECKING:
    from .state import DisplayOptions

MAX_BONES = 256
MAX_MARKERS = 32
SHADOW_MAP_SIZE = 1024
DEFAULT_SAMPLES = 4
SOFTWARE_RASTERIZERS = ("llvmpipe", "softpipe", "swrast", "swiftshader")
LIGHT_DIRECTION = np.array([-0.6, 1.1, 0.45]) / np.linalg.norm([-0.6, 1.1, 0.45])
FLOOR_MARGIN = 6.0
BONE_FLOATS = 10  # start (3), end (3), radius (1), colour (3)
JOINT_FLOATS = 7  # centre (3), radius (1), colour (3)
FLOOR_CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]], dtype="f4")


def default_samples(ctx: moderngl.Context) -> int:
    """Multisampling to use by default: 4x on a GPU, none on a software rasterizer.

    On Mesa llvmpipe 4x MSAA more than doubles the frame time at 1280x720.
    """
    renderer = ctx.info.get("GL_RENDERER", "").lower()
    if any(name in renderer for name in SOFTWARE_RASTERIZERS):
        return 0
    return min(DEFAULT_SAMPLES, ctx.max_samples)


def orthographic(half_width: float, near: float, far: float) -> np.ndarray:
    """Symmetric orthographic projection of a square box, shape (4, 4)."""
    projection = np.eye(4)
    projection[0, 0] = projection[1, 1] = 1.0 / half_width
    projection[2, 2] = -2.0 / (far - near)
    projection[2, 3] = -(far + near) / (far - near)
    return projection


def gl_matrix(matrix: np.ndarray) -> bytes:
    """A row-major (4, 4) matrix as the column-major float32 bytes GLSL reads."""
    return np.ascontiguousarray(matrix.T, dtype="f4").tobytes()


class Renderer:
    """Draws the scene into an offscreen target (multisampled if enabled), then resolves it.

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
        source = {p.name: p.read_text() for p in Path(shader_dir).glob("*.*")}
        lighting = source["lighting.frag"]

        def program(vertex: str, fragment: str) -> moderngl.Program:
            # GLSL has no #include: the shaded passes are appended to the shared lighting code.
            frag = source[fragment]
            if fragment in ("lit.frag", "floor.frag", "background.frag"):
                frag = lighting + "\n" + frag
            return ctx.program(vertex_shader=source[vertex], fragment_shader=frag)

        self.bone_program = program("bone.vert", "lit.frag")
        self.joint_program = program("joint.vert", "lit.frag")
        self.bone_depth_program = program("bone.vert", "depth.frag")
        self.joint_depth_program = program("joint.vert", "depth.frag")
        self.floor_program = program("floor.vert", "floor.frag")
        self.background_program = program("background.vert", "background.frag")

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
        self.bone_depth_vao = mesh_vao(
            self.bone_depth_program, cylinder_vbo, cylinder_ibo, bone_layout
        )
        self.joint_depth_vao = mesh_vao(
            self.joint_depth_program, sphere_vbo, sphere_ibo, joint_layout
        )
        floor_vbo = ctx.buffer(FLOOR_CORNERS.tobytes())
        self.floor_vao = ctx.vertex_array(self.floor_program, [(floor_vbo, "2f", "in_corner")])
        self.background_vao = ctx.vertex_array(self.background_program, [])
        for prog in (self.bone_program, self.bone_depth_program):
            prog["u_end_radius_ratio"].value = END_RADIUS_RATIO

        self.shadow_map = ctx.depth_texture((SHADOW_MAP_SIZE, SHADOW_MAP_SIZE))
        self.shadow_map.compare_func = "<="
        self.shadow_map.repeat_x = self.shadow_map.repeat_y = False
        self.shadow_fbo = ctx.framebuffer(depth_attachment=self.shadow_map)

        self.bone_count = 0
        self.marker_count = 0
        self.floor_height = 0.0
        self._bounds = np.array([[-1.0, 0.0, -1.0], [1.0, 2.0, 1.0]])
        self.size = (0, 0)
        self.scene_fbo: moderngl.Framebuffer | None = None
        self.resize(size)

    def resize(self, size: tuple[int, int]) -> None:
        """Reallocate the multisampled colour and depth targets for ``size`` pixels."""
        size = (max(int(size[0]), 1), max(int(size[1]), 1))
        if size == self.size:
            return
        if self.scene_fbo is not None:
            for attachment in (*self.scene_fbo.color_attachments, self.scene_fbo.depth_attachment):
                attachment.release()
            self.scene_fbo.release()
        color = self.ctx.renderbuffer(size, 4, samples=self.samples)
        depth = self.ctx.depth_renderbuffer(size, samples=self.samples)
        self.scene_fbo = self.ctx.framebuffer(color_attachments=[color], depth_attachment=depth)
        self.size = size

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

    def light_view_projection(self) -> np.ndarray:
        """World to light clip space fitted around the skeleton and its shadow, (4, 4)."""
        low, high = self._bounds
        centre = (low + high) / 2.0
        centre[1] = (self.floor_height + high[1]) / 2.0
        radius = max(float(np.linalg.norm(high - low)) / 2.0, 0.5) + (high[1] - low[1])
        eye = centre + LIGHT_DIRECTION * radius * 2.0
        view = look_at(eye, centre, np.array([0.0, 0.0, 1.0]))
        return orthographic(radius, radius * 0.5, radius * 3.5) @ view

    def render(
        self,
        camera: OrbitCamera,
        target: moderngl.Framebuffer,
        options: DisplayOptions,
    ) -> None:
        """Draw the scene and resolve it into ``target`` (same size as :attr:`size`).

        ``target`` is left bound, so overlays (ImGui) can be drawn on top.

        Parameters
        ----------
        camera : OrbitCamera
            The viewpoint.
        target : moderngl.Framebuffer
            Where the final image goes (``ctx.screen`` or an offscreen framebuffer).
        options : DisplayOptions
            What to draw.
        """
        ctx = self.ctx
        ctx.scissor = None
        view_projection = gl_matrix(camera.view_projection(self.size[0] / self.size[1]))
        light = gl_matrix(self.light_view_projection())
        count = self.bone_count

        self.shadow_fbo.use()
        self.shadow_fbo.clear(depth=1.0)
        if options.shadows and count:
            ctx.enable_only(moderngl.DEPTH_TEST)
            self.bone_depth_program["u_view_projection"].write(light)
            self.bone_depth_vao.render(instances=count)
            if options.joints:
                self.joint_depth_program["u_view_projection"].write(light)
                self.joint_depth_vao.render(instances=count)

        self.scene_fbo.use()
        self.scene_fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.shadow_map.use(location=0)
        eye = tuple(float(v) for v in camera.eye())
        shadow_strength = 1.0 if options.shadows else 0.0
        for prog in (self.bone_program, self.joint_program, self.floor_program):
            prog["u_view_projection"].write(view_projection)
            prog["u_light_view_projection"].write(light)
            prog["u_light_direction"].value = tuple(LIGHT_DIRECTION)
            prog["u_shadow_map"].value = 0
            prog["u_shadow_strength"].value = shadow_strength
        for prog in (self.bone_program, self.joint_program):
            prog["u_eye"].value = eye

        ctx.enable_only(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        if count:
            self.bone_vao.render(instances=count)
            if options.joints:
                self.joint_vao.render(instances=count)
        if self.marker_count:
            self.marker_vao.render(instances=self.marker_count)

        ctx.enable_only(moderngl.DEPTH_TEST)
        centre = (self._bounds[0] + self._bounds[1]) / 2.0
        extent = float(np.linalg.norm(self._bounds[1] - self._bounds[0])) + FLOOR_MARGIN
        self.floor_program["u_floor_center"].value = (float(centre[0]), float(centre[2]))
        self.floor_program["u_floor_extent"].value = extent
        self.floor_program["u_floor_height"].value = self.floor_height
        self.floor_program["u_grid_strength"].value = 1.0 if options.grid else 0.0
        self.floor_program["u_viewport_height"].value = float(self.size[1])
        self.floor_vao.render()
        self.background_vao.render(mode=moderngl.TRIANGLES, vertices=3)

        ctx.enable_only(moderngl.NOTHING)
        ctx.copy_framebuffer(target, self.scene_fbo)
        target.use()
