"""Helpers of the llvmpipe cross-checks: the OpenGL twin (refrender.port.twin, re-exported
here under its old name) plus the simplest program for both pipelines and a comparison
that prints its figures."""

import numba
import numpy as np

from refrender.port.twin import (GLTwin, GLUnavailable, PreparedVertexArray, TwinFramebuffer,  # noqa: F401
                                 TwinTexture)

# ---- the simplest program, for both pipelines: clip position + one colour per vertex
@numba.njit(cache=True)
def pass_through_vs(attribs, vertex_id, instance_id, uniforms, textures, out):
    """gl_Position = attribs[0:4], colour output = attribs[4:8]."""
    for i in range(8):
        out[i] = attribs[vertex_id, i]


@numba.njit(cache=True)
def colour_fs(frag_coord, inputs, front_facing, uniforms, textures, out):
    """Fragment colour = the interpolated colour."""
    for i in range(4):
        out[0, i] = inputs[i]
    return True


def pass_through_glsl(qualifier="smooth"):
    """(vertex, fragment) GLSL twins of pass_through_vs / colour_fs, with the colour's
    interpolation qualifier (smooth, flat or noperspective)."""
    vertex = f"""#version 430
layout(location = 0) in vec4 position;
layout(location = 1) in vec4 colour;
{qualifier} out vec4 v_colour;
void main() {{ gl_Position = position; v_colour = colour; }}
"""
    fragment = f"""#version 430
{qualifier} in vec4 v_colour;
layout(location = 0) out vec4 frag;
void main() {{ frag = v_colour; }}
"""
    return vertex, fragment


def compare(name, ours, theirs, tolerance=0):
    """Print and return how closely refrender's array `ours` matches GL's `theirs`.

    Returns (exact, total, worst, within): exact = elements equal bit for bit,
    worst = the largest absolute difference, within = elements with
    |difference| <= tolerance. Elements are pixels (all channels equal) when the
    arrays are (h, w, channels) images, else single values.
    """
    ours, theirs = np.asarray(ours), np.asarray(theirs)
    if ours.shape != theirs.shape:
        raise ValueError(f"{name}: shapes differ, {ours.shape} vs {theirs.shape}")
    diff = np.abs(ours.astype(np.float64) - theirs.astype(np.float64))
    diff[np.isnan(ours.astype(np.float64)) & np.isnan(theirs.astype(np.float64))] = 0.0
    diff[np.isnan(diff)] = np.inf
    per_element = diff.max(axis=-1) if ours.ndim == 3 else diff
    total = per_element.size
    exact = int(np.count_nonzero(per_element == 0))
    within = int(np.count_nonzero(per_element <= tolerance))
    worst = float(per_element.max()) if total else 0.0
    print(f"{name}: {exact}/{total} identical ({100.0 * exact / max(total, 1):.2f}%), "
          f"{within}/{total} within {tolerance}, worst difference {worst:g}")
    return exact, total, worst, within
