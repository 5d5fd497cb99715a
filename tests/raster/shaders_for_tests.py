"""Shaders and helpers shared by the raster conformance tests.

A handful of generic shaders keeps the suite's JIT time down: each distinct
fragment shader (and framebuffer layout) compiles the tile kernel once per process.
Vertices are given directly in clip space: attribs row = (x_c, y_c, z_c, w_c,
outputs...), so every expected value can be worked out by hand from the spec.
"""

import numpy as np
from numba import njit

from refrender import raster as gl
from refrender.raster.engine.masks import all_, any_, floor, not_, select, sqrt

F0 = np.float32(0.0)
F1 = np.float32(1.0)
F05 = np.float32(0.5)


@njit(cache=True)
def vs_clip(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = attribs[id][0:4]; outputs = the rest of the row."""
    a = attribs[vertex_id]
    for c in range(out.shape[0]):
        out[c] = a[c]


@njit(cache=True)
def vs_instanced(attribs, vertex_id, instance_id, uniforms, textures, out):
    """Like vs_clip, but x_c moves by uniforms[0] per instance and outputs 0..3 are
    the instance's colour uniforms[4 + 4 i: 8 + 4 i]."""
    a = attribs[vertex_id]
    for c in range(4):
        out[c] = a[c]
    out[0] += uniforms[0] * np.float32(instance_id)
    for c in range(4):
        out[4 + c] = uniforms[4 + 4 * instance_id + c]


@njit(cache=True)
def fs_inputs(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Every output = inputs[0:4] (missing inputs read 1)."""
    for o in range(out.shape[0]):
        for c in range(4):
            out[o, c] = inputs[c] if c < inputs.shape[0] else F1
    return True


@njit(cache=True)
def fs_uniforms(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Every output = uniforms[0:4]."""
    for o in range(out.shape[0]):
        for c in range(4):
            out[o, c] = uniforms[c]
    return True


@njit(cache=True)
def fs_builtins(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Output 0 = gl_FragCoord; output 1 = (gl_FrontFacing, inputs[0], inputs[1], inputs[2])."""
    for c in range(4):
        out[0, c] = frag_coord[c]
    out[1, 0] = F1 if front_facing else F0
    for c in range(3):
        out[1, 1 + c] = inputs[c] if c < inputs.shape[0] else F0
    return True


@njit(cache=True)
def fs_discard(frag_coord, inputs, front_facing, uniforms, textures, out):
    """inputs[0:4] as colour, discarding fragments whose inputs[0] < 0.5."""
    for c in range(4):
        out[0, c] = inputs[c]
    return inputs[0] >= np.float32(0.5)


@njit(cache=True)
def fs_textures(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Output 0 = a cube lookup (direction inputs[0:3]) plus a 3D lookup at inputs[0:3];
    output 1 = a 2D lookup at inputs[0:2] in textures[2] (any filter, any format)."""
    c = gl.texture_cube(textures[0], inputs[0] - F05, inputs[1] - F05, inputs[2] - F05)
    v = gl.texture_3d(textures[1], inputs[0], inputs[1], inputs[2])
    for k in range(4):
        out[0, k] = c[k] * F05 + v[k] * F05
    t = gl.texture_2d(textures[2], inputs[0] * np.float32(3.0), inputs[1])
    for k in range(4):
        out[1, k] = t[k]
    return True


@njit(cache=True)
def fs_lanes_mix(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Everything a lanes shader may use (raster/engine/lanes.py): inputs, gl_FragCoord, a uniform,
    cube / 3D / 2D lookups, two outputs, and discard of back faces (return front_facing)."""
    x, y, z = inputs[0], inputs[1], inputs[2]
    k = uniforms[0]
    c = gl.texture_cube(textures[0], x - F05, y * k - F05, -(z + F05))
    v = gl.texture_3d(textures[1], x * np.float32(2.0), y, frag_coord[2])
    t = gl.texture_2d(textures[2], frag_coord[0] / np.float32(37.0), frag_coord[1] / np.float32(29.0))
    for j in range(4):
        out[0, j] = c[j] * F05 + v[j] * F05
        out[1, j] = t[j] - inputs[3] / (frag_coord[3] + F1)
    return front_facing


@njit(cache=True)
def fs_value_branch(frag_coord, inputs, front_facing, uniforms, textures, out):
    """A branch on a value: fine one fragment at a time, not lanes-capable."""
    if inputs[0] > F05:
        out[0, 0] = F1
    return True


def program(n_vs_out, fragment=fs_inputs, n_outputs=1, interpolation=None, vertex=vs_clip, lanes=False):
    return gl.Program(vertex=vertex, fragment=fragment, n_vs_out=n_vs_out, n_outputs=n_outputs,
                      interpolation=interpolation, lanes=lanes)


def window_to_clip(xw, yw, size, z=0.0, w=1.0):
    """Clip coordinates of window position (xw, yw) in a size x size viewport at
    origin, float32 (§13.6.1 inverted; exact when xw, yw have few fraction bits)."""
    half = np.float32(size) / np.float32(2)
    xd = (np.float32(xw) - half) / half
    yd = (np.float32(yw) - half) / half
    w = np.float32(w)
    return np.array([xd * w, yd * w, np.float32(z) * w, w], np.float32)


def count_fb(size):
    """A float framebuffer for counting fragments with ONE + ONE blending."""
    fb = gl.Framebuffer(size, size, colors=[gl.RGBA32F], depth=None)
    fb.clear(color=(0.0, 0.0, 0.0, 0.0))
    return fb


COUNT_STATE = dict(blend=True, blend_src=gl.ONE, blend_dst=gl.ONE)
ONES = np.ones(4, np.float32)


@njit(cache=True, error_model="numpy")
def fs_masked_branch(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Branches on values in the form lanes take (engine/masks.py): a select, an early exit that
    no lane needs (any_), and a discard per fragment (the returned mask). The same source runs
    one fragment at a time."""
    x, y = inputs[0], inputs[1]
    bright = x > F05
    r = select(bright, x * x, F1 - x)
    g = select(bright | (y != y), sqrt(abs(y)), floor(y * np.float32(4.0)) / np.float32(4.0))
    if any_(not_(bright)):
        g = select(bright, g, g * F05)
    kept = (x + y) < np.float32(1.6)
    if not all_(kept):
        kept = kept | (y < np.float32(0.1))
    out[0, 0], out[0, 1], out[0, 2], out[0, 3] = r, g, y, F1
    return kept


# --- points (GL 4.3 §14.4): one program for the conformance test and the llvmpipe cross-check
# attribs row = clip position (4), colour (4), gl_PointSize (1)
POINT_IFACE = gl.Interface(
    attributes=[gl.Var("position", "vec4"), gl.Var("colour", "vec4"), gl.Var("size", "float")],
    vertex_out=[gl.Var("v_colour", "vec4"), gl.Var("gl_PointSize", "float")],
    fragment_in=[gl.Var("gl_PointCoord", "vec2")],
    outputs=[gl.Var("frag", "vec4"), gl.Var("coord", "vec4")])
POINT_COORD = POINT_IFACE.varying("gl_PointCoord")


@njit(cache=True)
def vs_point(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = position, v_colour = colour, gl_PointSize = size."""
    for c in range(9):
        out[c] = attribs[vertex_id, c]


@njit(cache=True)
def fs_point(frag_coord, inputs, front_facing, uniforms, textures, out):
    """frag = v_colour; coord = (gl_PointCoord, v_colour.a, gl_FragCoord.w)."""
    for c in range(4):
        out[0, c] = inputs[c]
    out[1, 0], out[1, 1] = inputs[POINT_COORD], inputs[POINT_COORD + 1]
    out[1, 2], out[1, 3] = inputs[3], frag_coord[3]
    return True


POINT_GLSL_VS = "#version 430\n" + POINT_IFACE.glsl_declarations("vertex") + """
void main() { gl_Position = position; v_colour = colour; gl_PointSize = size; }
"""
POINT_GLSL_FS = "#version 430\n" + POINT_IFACE.glsl_declarations("fragment") + """
void main() { frag = v_colour; coord = vec4(gl_PointCoord, v_colour.a, gl_FragCoord.w); }
"""


def point_program():
    return gl.Program(vertex=vs_point, fragment=fs_point, interface=POINT_IFACE)


# --- instanced attributes (GL 4.3 §10.3.4, §10.5): the conformance test and the llvmpipe cross-check
F2 = np.float32(2.0)


@njit(cache=True, error_model="numpy")
def vs_fetch_table(attribs, instance_in, vertex_id, instance_id, uniforms, textures, out):
    """A one-pixel point at window pixel (vertex_id, instance_id) of a uniforms[0] x uniforms[1]
    viewport, outputs (instance_in[0], instance_in[last], attribs[vertex_id][0], gl_InstanceID):
    the image is the table of what each vertex of each instance fetched."""
    out[0] = (F2 * np.float32(vertex_id) + F1) / uniforms[0] - F1
    out[1] = (F2 * np.float32(instance_id) + F1) / uniforms[1] - F1
    out[2], out[3] = F0, F1
    out[4], out[5] = instance_in[0], instance_in[instance_in.shape[0] - 1]
    out[6], out[7] = attribs[vertex_id, 0], np.float32(instance_id)


def fetch_table_program(n_instance_in):
    return gl.Program(vertex=vs_fetch_table, fragment=fs_inputs, n_vs_out=4, interpolation=(gl.FLAT,) * 4,
                      n_instance_in=n_instance_in)


# attribs row = clip position (4), colour (4); the instance row = offset (2), colour (4)
INSTANCE_IFACE = gl.Interface(
    attributes=[gl.Var("position", "vec4"), gl.Var("colour", "vec4")],
    instance_attributes=[gl.Var("off", "vec2"), gl.Var("tint", "vec4")],
    vertex_out=[gl.Var("v_colour", "vec4")],
    outputs=[gl.Var("frag", "vec4")])
OFF, TINT = INSTANCE_IFACE.instance_attribute("off"), INSTANCE_IFACE.instance_attribute("tint")


@njit(cache=True)
def place_instance(a, row, out):
    """gl_Position = vec4(position.xy + off, position.zw); v_colour = tint * colour."""
    out[0], out[1], out[2], out[3] = a[0] + row[OFF], a[1] + row[OFF + 1], a[2], a[3]
    for c in range(4):
        out[4 + c] = row[TINT + c] * a[4 + c]


@njit(cache=True)
def vs_offset_tint(attribs, instance_in, vertex_id, instance_id, uniforms, textures, out):
    """INSTANCE_IFACE's vertex shader: off and tint are per-instance attributes."""
    place_instance(attribs[vertex_id], instance_in, out)


@njit(cache=True)
def vs_offset_tint_uniform(attribs, vertex_id, instance_id, uniforms, textures, out):
    """The same with off and tint from a uniform array indexed by gl_InstanceID (the bubble
    shader's route): uniforms[6 i: 6 i + 6] is instance i's row."""
    place_instance(attribs[vertex_id], uniforms[6 * instance_id: 6 * instance_id + 6], out)


INSTANCE_GLSL_VS = "#version 430\n" + INSTANCE_IFACE.glsl_declarations("vertex") + """
void main() { gl_Position = vec4(position.xy + off, position.zw); v_colour = tint * colour; }
"""
INSTANCE_GLSL_FS = "#version 430\n" + INSTANCE_IFACE.glsl_declarations("fragment") + """
void main() { frag = v_colour; }
"""
