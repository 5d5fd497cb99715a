"""Cross-check of triangle coverage against Mesa llvmpipe (GL 4.3 §14.6.1, §13.5).

2,688 seeded random triangles, drawn by refrender and by real OpenGL into a
64x64 RGBA8 target, must cover IDENTICAL pixels. Each draw packs 32 triangles:
triangle j writes the single bit (j % 8) of channel j // 8, as a flat colour
2^b / 255 with additive blending (ONE, ONE), so every pixel's byte values are
the exact set of triangles covering it; any one-pixel difference in any
triangle shows, and a pixel hit twice by one clipped triangle (a fill-rule
crack or double hit between its fan pieces) carries into the next bit.

The triangle kinds follow issue 2: ordinary, slivers, sub-pixel, huge (clipped
at x/y), crossing the near plane and w <= 0, vertices exactly on pixel centres,
vertices on snap ties (x_w - 0.5 an odd multiple of 2^-9, half way between two
1/256 steps, where llvmpipe's round-to-nearest-even decides), pairs sharing
an edge through pixel centres, and clip coordinates of extreme magnitude.
"""

import numpy as np
import pytest

import gltwin
from refrender import raster as gl

pytestmark = pytest.mark.llvmpipe

SIZE = 64
SEED = 20261214
PER_DRAW = 32            # 4 channels x 8 bits
KINDS = (("random", 384), ("sliver", 320), ("subpixel", 320), ("huge", 224),
         ("near_w", 352), ("pixel_centre", 320), ("snap_tie", 320), ("shared_edge", 320),
         ("extreme", 128))


# ---------------------------------------------------------------- triangles
def _clip_from_window(xw, yw, z_ndc, w):
    """Clip coordinates whose viewport transform lands exactly on (xw, yw).

    For x_w a multiple of 2^-9 and w a power of two every step is exact in
    float32: x_d = (x_w - 32) / 32, x_c = x_d * w, and llvmpipe's x_c * (1/w)
    * 32 + 32 (or refrender's division) gives x_w back with no rounding.
    """
    half = SIZE / 2
    xd, yd = (xw - half) / half, (yw - half) / half
    return np.stack([xd * w, yd * w, z_ndc * w, w], axis=-1)


def _random_window(rng, n, lo=-8.0, hi=SIZE + 8.0):
    return rng.uniform(lo, hi, size=(n, 3)), rng.uniform(lo, hi, size=(n, 3))


def random_triangles(seed=SEED):
    """(n, 3, 4) float32 clip positions and the kind of each triangle."""
    rng = np.random.default_rng(seed)
    out, kinds = [], []
    for kind, n in KINDS:
        z = rng.uniform(-0.9, 0.9, size=(n, 3))
        if kind == "random":
            xw, yw = _random_window(rng, n)
            w = rng.uniform(0.25, 4.0, size=(n, 3))
            tri = _clip_from_window(xw, yw, z, w)
        elif kind == "sliver":
            a = rng.uniform(-4, SIZE + 4, size=(n, 2))
            b = rng.uniform(-4, SIZE + 4, size=(n, 2))
            t = rng.uniform(0.0, 1.0, size=(n, 1))
            normal = np.stack([-(b - a)[:, 1], (b - a)[:, 0]], axis=1)
            normal /= np.linalg.norm(normal, axis=1, keepdims=True) + 1e-30
            offset = rng.choice([0.0, 1 / 512, 1 / 256, 0.01, 0.1, 0.6], size=(n, 1))
            c = a + t * (b - a) + offset * normal
            pts = np.stack([a, b, c], axis=1)
            tri = _clip_from_window(pts[..., 0], pts[..., 1], z, np.ones((n, 3)))
        elif kind == "subpixel":
            centre = rng.uniform(0, SIZE, size=(n, 1, 2))
            pts = centre + rng.uniform(-0.75, 0.75, size=(n, 3, 2))
            tri = _clip_from_window(pts[..., 0], pts[..., 1], z, np.ones((n, 3)))
        elif kind == "huge":
            scale = rng.choice([4.0, 50.0, 1000.0, 1e5], size=(n, 1))
            xw = SIZE / 2 + rng.uniform(-1, 1, size=(n, 3)) * scale * SIZE
            yw = SIZE / 2 + rng.uniform(-1, 1, size=(n, 3)) * scale * SIZE
            tri = _clip_from_window(xw, yw, z, np.ones((n, 3)))
        elif kind == "near_w":
            tri = _perspective_triangles(rng, n)
        elif kind == "pixel_centre":
            xw = rng.integers(-4, SIZE + 4, size=(n, 3)) + 0.5
            yw = rng.integers(-4, SIZE + 4, size=(n, 3)) + 0.5
            w = rng.choice([0.5, 1.0, 2.0, 4.0], size=(n, 3))
            tri = _clip_from_window(xw, yw, z, w)
        elif kind == "snap_tie":
            xw = 0.5 + (2 * rng.integers(-2048, (SIZE + 4) * 256, size=(n, 3)) + 1) / 512
            yw = 0.5 + (2 * rng.integers(-2048, (SIZE + 4) * 256, size=(n, 3)) + 1) / 512
            # a quarter of them: one coordinate on a tie, the other on a pixel centre
            centre = rng.random(size=(n, 3)) < 0.25
            yw = np.where(centre, np.floor(yw) + 0.5, yw)
            w = rng.choice([1.0, 2.0], size=(n, 3))
            tri = _clip_from_window(xw, yw, z, w)
        elif kind == "shared_edge":
            tri = _shared_edge_pairs(rng, n)
        elif kind == "extreme":
            tri = _extreme_magnitudes(rng, n)
        out.append(tri.astype(np.float32))
        kinds += [kind] * n
    return np.concatenate(out), np.array(kinds)


def _perspective_triangles(rng, n):
    """Eye-space triangles through a 90-degree perspective (near 0.1, far 10).

    About a third of the vertices lie behind the eye (w_c = -z_e <= 0, one of them
    exactly w = 0) or in front of the near plane, so clipping must cut them
    without dividing by w.
    """
    near, far = 0.1, 10.0
    proj = np.array([[1, 0, 0, 0], [0, 1, 0, 0],
                     [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
                     [0, 0, -1, 0]])
    eye = np.empty((n, 3, 4))
    eye[..., 2] = rng.uniform(-6.0, 1.5, size=(n, 3))
    spread = np.maximum(-eye[..., 2], 0.3)[..., None]
    eye[..., 0:2] = rng.uniform(-1.3, 1.3, size=(n, 3, 2)) * spread
    eye[..., 3] = 1.0
    eye[: n // 16, 0, 2] = 0.0        # w_c exactly 0
    return eye @ proj.T


def _shared_edge_pairs(rng, n):
    """Quads split along a diagonal whose ends lie on pixel centres or snap ties.

    The two halves share the edge, so each pixel on it must be drawn by exactly
    one half (§14.6.1); half of the pairs are fans of 4 triangles around a vertex
    on a pixel centre instead of pairs.
    """
    tris = []
    while len(tris) < n:
        if rng.random() < 0.5:
            p = (rng.integers(0, SIZE, size=(2, 2)) + 0.5).astype(np.float64)
            q = rng.uniform(-4, SIZE + 4, size=(2, 2))
            tris += [[p[0], p[1], q[0]], [p[1], p[0], q[1]]]
        else:
            c = rng.integers(0, SIZE, size=2) + 0.5
            r = rng.uniform(2, 20, size=4)
            ang = np.sort(rng.uniform(0, 2 * np.pi, size=4))
            ring = c + np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
            ring = np.round(ring * 512) / 512 if rng.random() < 0.5 else ring
            tris += [[c, ring[k], ring[(k + 1) % 4]] for k in range(4)]
    pts = np.array(tris[:n])
    z = rng.uniform(-0.9, 0.9, size=(n, 3))
    return _clip_from_window(pts[..., 0], pts[..., 1], z, np.ones((n, 3)))


def _extreme_magnitudes(rng, n):
    """Ordinary triangles with one clip coordinate replaced by +-1e30, +-1e-30 or a
    float32 denormal (+-1e-40): huge and tiny magnitudes through clipping and the
    viewport. (Not included: w = +inf and values near FLT_MAX, where llvmpipe's own
    arithmetic overflows and GL leaves the result unspecified, §2.3.4.1.)"""
    xw, yw = _random_window(rng, n)
    tri = _clip_from_window(xw, yw, rng.uniform(-0.9, 0.9, size=(n, 3)),
                            rng.uniform(0.5, 2.0, size=(n, 3)))
    values = rng.choice([1e30, -1e30, 1e-30, -1e-30, 1e-40, -1e-40], size=n)
    tri[np.arange(n), rng.integers(0, 3, n), rng.integers(0, 4, n)] = values
    return tri


def packed_attribs(tris):
    """Per-vertex (clip x, y, z, w, r, g, b, a) rows; triangle j's colour sets one bit."""
    n = len(tris)
    colours = np.zeros((n, 4), np.float32)
    j = np.arange(n) % PER_DRAW
    colours[np.arange(n), j // 8] = (2.0 ** (j % 8)) / 255.0
    rows = np.concatenate([tris, np.repeat(colours[:, None, :], 3, axis=1)], axis=2)
    return rows.reshape(-1, 8).astype(np.float32)


def unpack(images, n):
    """Per-triangle coverage masks (n, SIZE, SIZE) from the packed RGBA8 images."""
    masks = np.zeros((n, SIZE, SIZE), bool)
    for j in range(n):
        img = images[j // PER_DRAW]
        k = j % PER_DRAW
        masks[j] = (img[..., k // 8] >> (k % 8)) & 1
    return masks


# ---------------------------------------------------------------- the two pipelines
# position + flat colour, the same program in both pipelines
GL_VS, GL_FS = gltwin.pass_through_glsl("flat")


def coverage_state(**kw):
    return gl.State(blend=True, blend_src=gl.ONE, blend_dst=gl.ONE, **kw)


def draw_packed(attribs, state, new_fb, program, draw, mode):
    """Draw PER_DRAW triangles per call (TRIANGLES: 96 vertices; strips and fans: 34);
    return the list of RGBA8 images."""
    n_vertices = PER_DRAW * 3 if mode == gl.TRIANGLES else PER_DRAW + 2
    images = []
    for first in range(0, len(attribs), n_vertices):
        fb = new_fb()
        fb.clear(color=(0.0, 0.0, 0.0, 0.0))
        chunk = np.ascontiguousarray(attribs[first:first + n_vertices])
        draw(fb, state, program, mode, 0, len(chunk), attribs=chunk)
        images.append(np.array(fb.color[0]))
    return images


def refrender_images(attribs, state, mode=gl.TRIANGLES):
    prog = gl.Program(vertex=gltwin.pass_through_vs, fragment=gltwin.colour_fs, n_vs_out=4,
                      interpolation=(gl.FLAT,) * 4, n_outputs=1)
    return draw_packed(attribs, state, lambda: gl.Framebuffer(SIZE, SIZE, colors=[gl.RGBA8],
                                                              depth=None),
                       prog, gl.draw_arrays, mode)


def gl_images(twin, attribs, state, mode=gl.TRIANGLES):
    fb = twin.framebuffer(SIZE, SIZE, colors=[gl.RGBA8], depth=None)
    return draw_packed(attribs, state, lambda: fb, twin.program(GL_VS, GL_FS), twin.draw_arrays,
                       mode)


def strip_or_fan(vertices, mode):
    """Attribute rows for strips or fans of PER_DRAW triangles each, and the triangles.

    With the last-vertex convention triangle i of a strip or fan takes its flat colour
    from vertex i + 2 (table 13.2), so vertex i + 2 carries triangle i's bit. The
    returned triangles, for diagnosis, follow §10.1.6 (strip: odd ones (i+1, i, i+2);
    fan: (0, i+1, i+2)).
    """
    per = PER_DRAW + 2
    n_draws = len(vertices) // per
    vertices = vertices[:n_draws * per].reshape(n_draws, per, 4)
    colours = np.zeros((n_draws, per, 4), np.float32)
    k = np.arange(PER_DRAW)
    colours[:, k + 2, k // 8] = (2.0 ** (k % 8)) / 255.0
    rows = np.concatenate([vertices, colours], 2).reshape(-1, 8).astype(np.float32)
    i = np.arange(PER_DRAW)
    if mode == gl.TRIANGLE_STRIP:
        order = np.stack([np.where(i % 2, i + 1, i), np.where(i % 2, i, i + 1), i + 2], 1)
    else:
        order = np.stack([np.zeros_like(i), i + 1, i + 2], 1)
    tris = vertices[:, order].reshape(-1, 3, 4)
    return rows, tris


# ---------------------------------------------------------------- diagnosis
def describe(tri, kind, ours, theirs, viewport=(0, 0, SIZE, SIZE)):
    """One mismatching triangle: window and snapped positions, the differing pixels."""
    clip = tri.astype(np.float64)
    x0, y0, w, h = viewport
    lines = [f"  kind {kind}, clip {tri.tolist()}"]
    if np.all(clip[:, 3] > 0):
        xw = clip[:, 0] / clip[:, 3] * w / 2 + x0 + w / 2
        yw = clip[:, 1] / clip[:, 3] * h / 2 + y0 + h / 2
        snapped = [(int(np.rint((x - 0.5) * 256)), int(np.rint((y - 0.5) * 256)))
                   for x, y in zip(xw, yw)]
        lines.append(f"  window {list(zip(xw.tolist(), yw.tolist()))}, snapped (1/256) {snapped}")
    only_ours = np.argwhere(ours & ~theirs)[:8][:, ::-1].tolist()
    only_gl = np.argwhere(theirs & ~ours)[:8][:, ::-1].tolist()
    lines.append(f"  pixels (x, y) only refrender {only_ours}, only llvmpipe {only_gl}")
    return "\n".join(lines)


def check_identical(label, tris, kinds, ours_images, gl_images_, viewport=(0, 0, SIZE, SIZE)):
    n = len(tris)
    gltwin.compare(f"{label}: packed images", np.stack(ours_images), np.stack(gl_images_))
    ours, theirs = unpack(ours_images, n), unpack(gl_images_, n)
    differ = np.nonzero(np.any(ours != theirs, axis=(1, 2)))[0]
    tests = ours.size
    same = tests - int(np.count_nonzero(ours != theirs))
    print(f"{label}: {same}/{tests} triangle-pixel coverage tests identical, "
          f"{n - len(differ)}/{n} triangles identical, "
          f"{int(theirs.sum())} covered pixels in llvmpipe, {int(ours.sum())} in refrender")
    for kind in dict.fromkeys(kinds):
        bad = int(np.count_nonzero(kinds[differ] == kind))
        print(f"    {kind:13s}: {bad} of {int(np.count_nonzero(kinds == kind))} triangles differ")
    report = "\n".join(describe(tris[j], kinds[j], ours[j], theirs[j], viewport)
                       for j in differ[:6])
    assert len(differ) == 0, f"{label}: {len(differ)} triangles differ, first ones:\n{report}"


def test_random_triangle_coverage_identical(twin):
    tris, kinds = random_triangles()
    assert len(tris) >= 2000
    attribs = packed_attribs(tris)
    state = coverage_state()
    check_identical("coverage", tris, kinds, refrender_images(attribs, state),
                    gl_images(twin, attribs, state))


def test_culled_coverage_identical(twin):
    """Facing from the snapped signed area (eq. 14.8): CW front, back faces culled."""
    tris, kinds = random_triangles(SEED + 1)
    keep = np.arange(len(tris)) % 4 == 0        # a quarter keeps the test quick
    tris, kinds = tris[keep], kinds[keep]
    attribs = packed_attribs(tris)
    state = coverage_state(cull_face=True, cull_mode=gl.BACK, front_face=gl.CW)
    check_identical("culled coverage", tris, kinds, refrender_images(attribs, state),
                    gl_images(twin, attribs, state))


def test_viewport_offset_coverage_identical(twin):
    """A viewport that is offset, not square and partly outside the framebuffer
    (§13.6.1): no fragment outside the framebuffer (§14 intro), same pixels."""
    tris, kinds = random_triangles(SEED + 2)
    keep = np.arange(len(tris)) % 4 == 1
    tris, kinds = tris[keep], kinds[keep]
    attribs = packed_attribs(tris)
    viewport = (-13, 7, 90, 50)
    state = coverage_state(viewport=viewport)
    check_identical("viewport coverage", tris, kinds, refrender_images(attribs, state),
                    gl_images(twin, attribs, state), viewport)


@pytest.mark.parametrize("mode", [gl.TRIANGLE_STRIP, gl.TRIANGLE_FAN])
def test_strip_and_fan_coverage_identical(twin, mode):
    """Strips and fans of 32 triangles over the same vertex kinds (§10.1.6, §10.1.7)."""
    tris, _ = random_triangles(SEED + 3)
    vertices = tris.reshape(-1, 4)[: 20 * (PER_DRAW + 2)]
    rows, strip_tris = strip_or_fan(vertices, mode)
    kinds = np.array(["strip" if mode == gl.TRIANGLE_STRIP else "fan"] * len(strip_tris))
    state = coverage_state()
    check_identical(kinds[0], strip_tris, kinds, refrender_images(rows, state, mode),
                    gl_images(twin, rows, state, mode))
