"""The first steps of a pixel's history: the view direction, the cube face, the texel.

Every value is computed by the functions the final pass itself runs (the numba shader
helpers, called from Python with float32 arguments), so it is the value the pass used.
"""

from __future__ import annotations

import numpy as np

from refrender.raster.sampling import cube_face_st, nearest_cube_texel
from refrender.scene.shaders import final as SF
from refrender.scene.stages import FACE_LABELS, FACES
from refrender.scene.shaders.glsl import F1, F2

f32 = np.float32
# GL 4.3 §8.13, table 8.18: the face targets in GL order, by their labels (+X .. -Z)
FACE_NAMES = FACE_LABELS
FACE_TARGETS = tuple(f"TEXTURE_CUBE_MAP_{f.gl}" for f in FACES)
# table 8.18: (s_c, t_c) of each face as (sign, axis) pairs, m_a = the major axis
FACE_ST = {0: ("-z", "-y"), 1: ("+z", "-y"), 2: ("+x", "+z"), 3: ("+x", "-z"), 4: ("+x", "-y"), 5: ("-x", "-y")}


def floats(values) -> list[float]:
    """float32 values as exact Python floats (for JSON)."""
    return [float(f32(v)) for v in values]


def direction_step(u: np.ndarray, x: int, y: int) -> dict:
    """ComputeVector at the pixel centre (docs/scene.md, "Final pass"), through SF.compute_vector."""
    fx, fy = f32(x) + f32(0.5), f32(y) + f32(0.5)
    ind = (-F1 + F2 * fx / u[SF.U_SIZE], -F1 + F2 * fy / u[SF.U_SIZE + 1])
    d = tuple(f32(c) for c in SF.compute_vector(u, fx, fy))
    m = SF.U_MV
    return {"rule": "ComputeVector: Ind = -1 + 2 * gl_FragCoord.xy / size; "
                    "dir = normalize(-mv[2].xyz + mv[0].xyz * Ind.x + mv[1].xyz * Ind.y) (docs/scene.md, Final pass)",
            "frag_coord": [float(fx), float(fy)], "ind": floats(ind),
            "mv_right": floats(u[m:m + 3]), "mv_up": floats(u[m + 4:m + 7]), "mv_back": floats(u[m + 8:m + 11]),
            "result": floats(d)}


def face_step(d) -> dict:
    """Table 8.18 (GL 4.3 §8.13): the face is the direction's major axis (ties to Z, then Y, then X)."""
    x, y, z = (f32(c) for c in d)
    face, s, t = cube_face_st(x, y, z)
    face = int(face)
    axis = {0: "x", 1: "x", 2: "y", 3: "y", 4: "z", 5: "z"}[face]
    comps = {"x": x, "y": y, "z": z}
    sc, tc = (f32(comps[spec[1]]) * (f32(-1) if spec[0] == "-" else F1) for spec in FACE_ST[face])
    return {"rule": "GL 4.3 §8.13, table 8.18: the face of the major axis (largest |component|, "
                    "ties to z, then y, then x), + or - by its sign; s = s_c * (0.5 / |m_a|) + 0.5, same for t",
            "abs": floats((abs(x), abs(y), abs(z))), "major_axis": ("-" if comps[axis] < 0 else "+") + axis,
            "face": FACE_NAMES[face], "face_index": face, "target": FACE_TARGETS[face],
            "s_c": float(sc), "t_c": float(tc), "m_a": float(abs(comps[axis])),
            "s_c_is": FACE_ST[face][0], "t_c_is": FACE_ST[face][1], "s": float(f32(s)), "t": float(f32(t))}


def texel_step(d, size: int, face: dict) -> dict:
    """§8.14.2 NEAREST with CLAMP_TO_EDGE (table 8.19): i = clamp(floor(s * N)), j = clamp(floor(t * N))."""
    f, i, j = (int(v) for v in nearest_cube_texel(f32(d[0]), f32(d[1]), f32(d[2]), size))
    assert f == face["face_index"]
    return {"rule": "GL 4.3 §8.14.2 NEAREST, CLAMP_TO_EDGE (table 8.19): i = floor(s * N), j = floor(t * N), "
                    "clamped to 0..N-1", "size": size, "s_times_n": float(f32(face["s"]) * f32(size)),
            "t_times_n": float(f32(face["t"]) * f32(size)), "i": i, "j": j, "face": face["face"]}
