"""The final pass at one pixel, term by term (docs/scene.md, "Final pass").

The shader's arithmetic is re-run operation for operation: every built-in and helper is
the compiled function the shader calls (compute_vector, texture_cube, normalize3, dot3,
caustics_triplanar, smoothstep, mix, fog, ...), called from Python with float32 arguments,
and the glue between them is float32 numpy arithmetic in the shader's order. Python and
the compiled code both round every operation to float32 (IEEE, nothing fused), so the
values are the shader's own; pixel_history checks the result against the fragment colour
the rasterizer recorded ("agrees").
"""

from __future__ import annotations

import numpy as np

from refrender.raster.fragment_ops import float_to_unorm8
from refrender.raster.sampling import texture_3d, texture_cube
from refrender.scene.shaders import final as SF
from refrender.scene.shaders.common import fog
from refrender.scene.shaders.glsl import F0, F05, F1, F2, clamp, dot3, length3, mix, normalize3, smoothstep, vec3_at

f32 = np.float32


def v3(values) -> tuple:
    """A returned tuple as float32 scalars (numba returns float32 as exact Python floats)."""
    return tuple(f32(v) for v in values)


def out(values) -> list[float]:
    return [float(v) for v in values]


def final_step(u: np.ndarray, textures: dict, d, traced) -> dict:
    """Every term with its inputs and the colour after it. textures: handles by sampler name;
    d: the view direction (float32); traced: the final pass's trace records at the pixel."""
    dx, dy, dz = (f32(c) for c in d)
    sea = v3(vec3_at(u, SF.U_SEA))
    albedo = v3(texture_cube(textures["gColor"], dx, dy, dz))
    normal = v3(texture_cube(textures["gNormal"], dx, dy, dz))
    p = v3(texture_cube(textures["gPosition"], dx, dy, dz))
    terms = []
    step = {"rule": "docs/scene.md, Final pass; the G-buffer is read with texture(samplerCube, dir) "
                    "(NEAREST, so the texel above)", "albedo": out(albedo), "encoded_normal": out(normal),
            "position": out(p), "terms": terms}
    if p[3] == F0:
        color = _sea(u, textures, (dx, dy, dz), sea, terms)
    else:
        color = _object(u, textures, albedo, normal, p, sea, terms)
    step["output"] = out((*color, F1))
    step["bytes"] = [int(float_to_unorm8(c)) for c in (*color, F1)]
    (frag,) = traced                 # one full-screen quad: exactly one fragment per pixel
    step["agrees"] = list(frag["color"]) == step["output"]
    return step


def _sea(u, textures, d, sea, terms) -> tuple:
    """p.w == 0: the open sea, and where dir.y > surfaceLimit, the shimmering surface above."""
    dx, dy, dz = d
    terms.append({"term": "sea", "rule": "p.w == 0: no object in this direction, c = seaColor",
                  "values": {"seaColor": out(sea)}, "color": out(sea)})
    limit = u[SF.U_SURFACE_LIMIT]
    if not dy > limit:
        terms.append({"term": "surface", "rule": "dir.y > surfaceLimit is false: the surface is not seen",
                      "values": {"dir.y": float(dy), "surfaceLimit": float(limit)}, "color": out(sea)})
        return sea
    dist = u[SF.U_WATER] / dy
    qx, qz = dx * dist, dz * dist
    st, t = u[SF.U_SURFACE_STRETCH], u[SF.U_TIME]
    shimmer = f32(texture_3d(textures["caustics"], qx * st + t, qz * st, t * F05)[3])
    fade = f32(smoothstep(limit, F1, dy))
    k = shimmer * fade
    sc = v3(vec3_at(u, SF.U_SURFACE_COLOR))
    color = tuple(f32(mix(a, b, k)) for a, b in zip(sea, sc))
    terms.append({"term": "surface", "rule": "dist = waterLevel / dir.y; q = dir.xz * dist; shimmer = "
                  "texture(caustics, (q.x * surfaceStretch + T, q.y * surfaceStretch, T * 0.5)).a; "
                  "c = mix(c, surfaceColor, shimmer * smoothstep(surfaceLimit, 1, dir.y))",
                  "values": {"dist": float(dist), "q": out((qx, qz)), "shimmer": float(shimmer),
                             "smoothstep": float(fade), "k": float(k), "surfaceColor": out(sc)},
                  "color": out(color)})
    return color


def _object(u, textures, albedo, encoded, p, sea, terms) -> tuple:
    """p.w != 0: sand or a rock, lit (eq. 17-20 without specular), caustics, fog."""
    cr, cg, cb = albedo[:3]
    n = v3(normalize3((encoded[0] * F2 - F1, encoded[1] * F2 - F1, encoded[2] * F2 - F1)))
    light, kcol = v3(vec3_at(u, SF.U_LIGHT_DIR)), v3(vec3_at(u, SF.U_LIGHT_COLOR))
    ndl = f32(dot3(n, light))
    lit = ndl > F0
    terms.append({"term": "albedo", "rule": "c = albedo (gColor.rgb)", "values": {}, "color": out((cr, cg, cb))})
    amb = u[SF.U_AMBIENT]
    ambient = (cr * amb, cg * amb, cb * amb)
    terms.append({"term": "ambient", "rule": "c = albedo * ambient (eq. 17)",
                  "values": {"ambient": float(amb)}, "color": out(ambient)})
    diffuse = tuple(c * k * ndl for c, k in zip((cr, cg, cb), kcol))
    color = tuple(a + b for a, b in zip(ambient, diffuse)) if lit else ambient
    terms.append({"term": "diffuse", "rule": "N = normalize(encoded * 2 - 1); where N.L > 0: "
                  "c += albedo * lightColor * N.L (eq. 18-20, no specular)",
                  "values": {"N": out(n), "L": out(light), "N.L": float(ndl), "lit": bool(lit),
                             "lightColor": out(kcol), "diffuse": out(diffuse) if lit else [0.0, 0.0, 0.0]},
                  "color": out(color)})
    if lit:
        c = f32(SF.caustics_triplanar(textures["caustics"], p[0], p[1], p[2], n[0], n[1], n[2],
                                      u[SF.U_STRETCH], u[SF.U_TIME]))
        k = c * u[SF.U_CAUSTICS]
        contribution = tuple(a * kc * k for a, kc in zip((cr, cg, cb), kcol))
        color = tuple(a + b for a, b in zip(color, contribution))
        values = {"sample": float(c), "causticStrength": float(u[SF.U_CAUSTICS]), "k": float(k),
                  "contribution": out(contribution), "T": float(u[SF.U_TIME]), "stretch": float(u[SF.U_STRETCH])}
    else:
        values = {"lit": False}
    terms.append({"term": "caustics", "rule": "where N.L > 0: c += albedo * lightColor * k, k = causticStrength "
                  "* (texture(caustics, P*stretch + (T,0,0)).a |N.x| + (0,T,0) .a |N.y| + (0,0,T) .a |N.z|)",
                  "values": values, "color": out(color)})
    distance = f32(length3(p[:3]))
    fog_distance = u[SF.U_FOG]
    factor = f32(clamp(distance / fog_distance, F0, F1))
    color = v3(fog(*color, distance, fog_distance, *sea))
    terms.append({"term": "fog", "rule": "f = clamp(length(P) / fogDistance, 0, 1); c = mix(c, seaColor, f)",
                  "values": {"distance": float(distance), "fogDistance": float(fog_distance), "factor": float(factor),
                             "seaColor": out(sea)}, "color": out(color)})
    return color
