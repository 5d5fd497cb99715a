"""Meshes and layouts of the static and animated objects (docs/original.md sections 4 and 5).

- Sand: a (sandGrid+1)^2 vertex grid over [-sandExtent, sandExtent]^2 at y = -sDepth +
  spHeighConst * fbm_norm(x / sandNoiseScale, z / sandNoiseScale) (eq. 1, 2).
- Rock template: a grid over the unit square mapped onto the unit disc, then onto a
  hemisphere (polar angle = disc radius * pi/2) of radius rockSize and height
  rpHeighConst, displaced radially by max(0.2, 1 + n), n = fbm_norm of 3D noise with
  the rp* parameters at the hemisphere point (world units). The rim is at y = 0, so
  the mesh has no edge or hole above its base.
- Reef (reefHeight > 0; off by default): the sand's heights plus reefHeight times ridges of
  their own noise (reef_ridges) at reefScale world units a noise cell.
- Rock spire (rockSpire > 0; off by default): the template's heights times
  1 + rockSpire * dome^4 (dome = the hemisphere's height, 1 at the top): a second shape.
- Rock instances: (x, y, z, scale); world = scale * template + (x, y, z). Discs of
  radius scale * footprint (the template's largest horizontal reach) do not overlap;
  y puts the lowest rim point exactly on the sand (all other rim points are in it),
  so rocks neither float nor get buried.
- Seaweed: bundles of three crossed quads 60 degrees apart around a vertical axis,
  swNum bundles per cluster, clusters inside the fog distance, bundles clear of the
  rocks; the bottom edge rests on the sand at its lowest corner (like the rocks).
- Bubble generators on the bottom at y = -bDepth.

Vertex rows: position xyz, normal xyz, uv (sand, rock); seaweed: position xyz, uv,
top. Triangles are counter-clockwise seen from above (+y). The sand surface used
for placement is the triangulated one that is drawn (sand_height_at), not the noise.
Heights are computed in float64 and stored float32.
"""

from __future__ import annotations

import math

import numpy as np

from refrender.errors import UserError
from refrender.scene.generate.noise import fbm2_grid, fbm3_points

PLACE_MIN = 0.1  # objects are placed at distances [PLACE_MIN, PLACE_MAX] * srFog from the origin
PLACE_MAX = 0.9
ROCK_SCALE = (0.6, 1.4)  # per-instance uniform scale range
ROCK_GAP = 1.0  # extra clearance between rock footprints, world units
ROCK_MIN_BUMP = 0.2  # the noise never pulls the rock surface in below this fraction
PLACE_TRIES = 2000
SPIRE_POWER = 4  # rockSpire stretches a rock's height by 1 + rockSpire * dome^4: the top most, the flanks little
FLOAT32_MAX = float(np.finfo(np.float32).max)


def config_where(cfg) -> str:
    """"FILE: " for messages about a config read from a file, "" for one built in code."""
    return f"{cfg.source}: " if getattr(cfg, "source", None) else ""


def _check_finite(cfg, values: np.ndarray, what: str, keywords: str) -> None:
    """Heights beyond float32 range (extreme noise settings) cannot be drawn: say which keywords."""
    if not (np.abs(values) <= FLOAT32_MAX).all():  # also False for NaN
        raise UserError(f"{config_where(cfg)}the {what} mesh has heights beyond float32 range; "
                        f"expected smaller values of {keywords}")


def grid_indices(n: int) -> np.ndarray:
    """Triangles of an (n+1) x (n+1) vertex grid, vertex (i, j) = j * (n+1) + i with i
    along +x and j along +z: (v00, v01, v10) and (v10, v01, v11), CCW seen from +y."""
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    v00 = (j * (n + 1) + i).ravel()
    v10 = v00 + 1
    v01 = v00 + (n + 1)
    v11 = v01 + 1
    return np.stack([v00, v01, v10, v10, v01, v11], axis=1).ravel().astype(np.uint32)


def vertex_normals(positions: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Unit vertex normals: the area-weighted sum of the adjacent triangles' normals."""
    p = positions.astype(np.float64)
    tri = indices.reshape(-1, 3).astype(np.int64)
    face = np.cross(p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]])
    acc = np.zeros_like(p)
    for corner in range(3):
        np.add.at(acc, tri[:, corner], face)
    length = np.sqrt((acc * acc).sum(axis=1))
    return acc / np.where(length > 0.0, length, 1.0)[:, None]


def _vertex_rows(pos: np.ndarray, indices: np.ndarray, uv: np.ndarray) -> np.ndarray:
    return np.concatenate([pos, vertex_normals(pos, indices), uv], axis=1).astype(np.float32)


class SandSurface:
    """The sand grid's heights and the height of the drawn (triangulated) surface anywhere."""

    def __init__(self, cfg, perm: np.ndarray, reef_perm: np.ndarray):
        """perm, reef_perm: the permutations of the streams sand_height and reef (assets.sand_surface)."""
        self.n = cfg.sandGrid
        self.extent = cfg.sandExtent
        self.coords = np.linspace(-self.extent, self.extent, self.n + 1)
        u = self.coords / cfg.sandNoiseScale
        noise = fbm2_grid(u, u, perm, cfg.spOctaves, cfg.spPersist, cfg.spFreq,
                          cfg.spAmpl, False, True)
        # heights[j, i]: row j along z, column i along x; stored as it is uploaded (float32).
        heights = -cfg.sDepth + cfg.spHeighConst * noise
        if cfg.reefHeight > 0.0:    # off by default: the original's bottom, bit for bit
            heights = heights + cfg.reefHeight * reef_ridges(self.coords / cfg.reefScale, reef_perm)
        _check_finite(cfg, heights, "sand", "sDepth, spHeighConst, spFreq, spPersist, spAmpl and sandNoiseScale")
        self.heights = heights.astype(np.float32)

    def height_at(self, x, z) -> np.ndarray:
        """Height of the triangulated sand at (x, z), clamped to the terrain's edge."""
        cell = 2.0 * self.extent / self.n
        gx = np.clip((np.asarray(x, np.float64) + self.extent) / cell, 0.0, self.n)
        gz = np.clip((np.asarray(z, np.float64) + self.extent) / cell, 0.0, self.n)
        i = np.minimum(np.floor(gx).astype(np.int64), self.n - 1)
        j = np.minimum(np.floor(gz).astype(np.int64), self.n - 1)
        fx, fz = gx - i, gz - j
        h = self.heights.astype(np.float64)
        h00, h10, h01, h11 = h[j, i], h[j, i + 1], h[j + 1, i], h[j + 1, i + 1]
        lower = h00 + fx * (h10 - h00) + fz * (h01 - h00)  # triangle (v00, v01, v10)
        upper = h11 + (1.0 - fx) * (h01 - h11) + (1.0 - fz) * (h10 - h11)  # (v10, v01, v11)
        return np.where(fx + fz <= 1.0, lower, upper)

    def mesh(self, tex_repeat: float) -> tuple[np.ndarray, np.ndarray]:
        """(vertices float32 (N, 8), indices uint32): one uv mapping over the whole bottom."""
        x, z = np.meshgrid(self.coords, self.coords)
        pos = np.stack([x.ravel(), self.heights.astype(np.float64).ravel(), z.ravel()], axis=1)
        t = (self.coords + self.extent) / (2.0 * self.extent) * tex_repeat
        us, vs = np.meshgrid(t, t)
        indices = grid_indices(self.n)
        return _vertex_rows(pos, indices, np.stack([us.ravel(), vs.ravel()], axis=1)), indices


REEF_OCTAVES = 2   # the reef's noise: two octaves, the second at twice the frequency
REEF_WIDTH = 0.25  # a ridge is where |noise| < REEF_WIDTH (its crest where the noise is 0)


def reef_ridges(u: np.ndarray, perm: np.ndarray) -> np.ndarray:
    """The reef's height profile on the grid (u[i], u[j]), in [0, 1]: (1 - min(1, |n| /
    REEF_WIDTH))^2 with n the normalised fbm2 of REEF_OCTAVES octaves (persistence 0.5):
    narrow ridges along the noise's zero lines, a network like a reef's, flat sand between."""
    n = fbm2_grid(u, u, perm, REEF_OCTAVES, 0.5, 1.0, 1.0, False, True)
    return (1.0 - np.minimum(1.0, np.abs(n) / REEF_WIDTH)) ** 2


def rock_template(cfg, perm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The rock template mesh (vertices float32 (N, 8), indices uint32); see module doc."""
    n = cfg.rockGrid
    g = np.linspace(-1.0, 1.0, n + 1)
    u, v = np.meshgrid(g, g)  # u along +x (column i), v along +z (row j)
    # Square -> disc (elliptical grid mapping): the square's edge lands on the unit circle.
    dx = u * np.sqrt(1.0 - v * v / 2.0)
    dz = v * np.sqrt(1.0 - u * u / 2.0)
    rho = np.sqrt(dx * dx + dz * dz)
    # Disc -> hemisphere by polar angle theta = rho * pi / 2, so grid lines (and the
    # texture) are evenly spaced along the surface instead of crowding on the flanks.
    theta = (rho * (math.pi / 2.0)).ravel()
    ring = np.array([math.sin(t) for t in theta]).reshape(rho.shape)
    dome = np.array([math.cos(t) for t in theta]).reshape(rho.shape)
    scale = np.where(rho > 0.0, ring / np.where(rho > 0.0, rho, 1.0), 1.0)
    hx, hz = dx * scale, dz * scale  # unit hemisphere point (hx, dome, hz)
    radius = cfg.rockSize
    noise = fbm3_points((radius * hx).ravel(), (radius * dome).ravel(), (radius * hz).ravel(), perm,
                        cfg.rpOctaves, cfg.rpPersist, cfg.rpFreq, cfg.rpAmpl,
                        True).reshape(rho.shape)
    bump = np.maximum(ROCK_MIN_BUMP, 1.0 + noise)  # radial displacement: lumps, an uneven outline
    edge = (np.abs(u) == 1.0) | (np.abs(v) == 1.0)
    x = radius * hx * bump
    z = radius * hz * bump
    y = np.where(edge, 0.0, cfg.rpHeighConst * dome * bump)  # the rim sits exactly at the base
    if cfg.rockSpire > 0.0:   # the second shape: the top drawn up into a spire (off by default)
        y = y * (1.0 + cfg.rockSpire * dome ** SPIRE_POWER)
    pos = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    _check_finite(cfg, pos, "rock", "rockSize, rpHeighConst, rpFreq, rpPersist and rpAmpl")
    uv = np.stack([(u.ravel() + 1.0) / 2.0, (v.ravel() + 1.0) / 2.0], axis=1)
    indices = grid_indices(n)
    return _vertex_rows(pos, indices, uv), indices


def rock_footprint(template: np.ndarray) -> float:
    """Largest horizontal distance of the template from its axis (its footprint's radius)."""
    return float(np.hypot(template[:, 0].astype(np.float64), template[:, 2].astype(np.float64)).max())


def rock_rim(template: np.ndarray, grid: int) -> np.ndarray:
    """(x, z) of the template's rim vertices (the grid's boundary)."""
    xz = template[:, [0, 2]].reshape(grid + 1, grid + 1, 2)
    edge = np.zeros((grid + 1, grid + 1), dtype=bool)
    edge[0, :] = edge[-1, :] = edge[:, 0] = edge[:, -1] = True
    return xz[edge].astype(np.float64)


def _polar(rng: np.random.Generator, r_min: float, r_max: float) -> tuple[float, float]:
    """A point uniform by area in the annulus r_min <= r <= r_max around the origin."""
    r = math.sqrt(rng.uniform(r_min * r_min, r_max * r_max))
    a = rng.uniform(0.0, 2.0 * math.pi)
    return r * math.cos(a), r * math.sin(a)


def rock_offsets(cfg, rng: np.random.Generator, sand: SandSurface, template: np.ndarray) -> np.ndarray:
    """rocksNum rows (x, y, z, scale), float32; see module doc. Raises UserError when the
    rocks cannot be placed without overlapping."""
    radius = rock_footprint(template)
    r_min = PLACE_MIN * cfg.srFog + ROCK_SCALE[1] * radius
    r_max = max(r_min, PLACE_MAX * cfg.srFog)
    rim = rock_rim(template, cfg.rockGrid)
    rows = []
    for _ in range(cfg.rocksNum):
        for _try in range(PLACE_TRIES):
            x, z = _polar(rng, r_min, r_max)
            s = rng.uniform(*ROCK_SCALE)
            if all(math.hypot(x - ox, z - oz) >= (s + os) * radius + ROCK_GAP for ox, _, oz, os in rows):
                break
        else:
            raise UserError(
                f"{config_where(cfg)}rocksNum={cfg.rocksNum}: only {len(rows)} rocks of radius up to "
                f"{ROCK_SCALE[1] * radius:g} fit without overlapping within {r_max:g} of the viewer "
                f"(0.9 * srFog); lower rocksNum or rockSize, or raise srFog")
        ground = sand.height_at(x + s * rim[:, 0], z + s * rim[:, 1])
        rows.append((x, float(ground.min()), z, s))  # template rim is at y = 0
    return np.array(rows, dtype=np.float32).reshape(-1, 4)


def seaweed_bundle(height: float, width: float, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """One bundle around the origin: three quads 60 degrees apart, rows (x, y, z, u, v, top)
    float64 (12, 6), and its 18 indices. Bottom at y = 0, top at y = height."""
    verts = []
    for q in range(3):
        a = angle + q * math.pi / 3.0
        cx, cz = 0.5 * width * math.cos(a), 0.5 * width * math.sin(a)
        verts += [(-cx, 0.0, -cz, 0.0, 0.0, 0.0), (cx, 0.0, cz, 1.0, 0.0, 0.0),
                  (cx, height, cz, 1.0, 1.0, 1.0), (-cx, height, -cz, 0.0, 1.0, 1.0)]
    quad = np.array([0, 1, 2, 0, 2, 3])
    return np.array(verts), np.concatenate([quad + 4 * q for q in range(3)])


def _clear_of_rocks(x: float, z: float, rocks: np.ndarray, radius: float, margin: float) -> bool:
    """True when (x, z) is outside every rock footprint (scale * radius) by ``margin``."""
    if len(rocks) == 0:
        return True
    gap = np.hypot(rocks[:, 0] - x, rocks[:, 2] - z) - rocks[:, 3] * radius
    return bool(gap.min() >= margin)


def seaweed_layout(cfg, rng: np.random.Generator, sand: SandSurface, rocks: np.ndarray | None = None,
                   rock_radius: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Every seaweed bundle of every cluster: (vertices float32 (N, 6), indices uint32).

    Cluster centres are uniform by area at [0.1, 0.9] * srFog from the viewer (minus the
    cluster radius) and outside the rocks; bundles uniform in a disc of swClusterRadius around their centre, each
    with a random turn and a height of 0.7..1.3 * swQuadHeight. A bundle whose quads would
    reach into a rock (rows x, y, z, scale of ``rocks``; footprint scale * rock_radius) is
    drawn again, up to PLACE_TRIES times (then it stays where the last try put it)."""
    r_cluster = cfg.swClusterRadius
    r_min = PLACE_MIN * cfg.srFog + r_cluster
    r_max = max(r_min, PLACE_MAX * cfg.srFog - r_cluster)
    width = cfg.swQuadWidth
    rocks = np.zeros((0, 4)) if rocks is None else np.asarray(rocks, np.float64)
    verts, indices = [], []
    for _ in range(cfg.sClustersNum):
        for _try in range(PLACE_TRIES):  # a centre outside the rocks leaves room around it
            cx, cz = _polar(rng, r_min, r_max)
            if _clear_of_rocks(cx, cz, rocks, rock_radius, 0.5 * width):
                break
        for _ in range(cfg.swNum):
            for _try in range(PLACE_TRIES):
                dx, dz = _polar(rng, 0.0, r_cluster)
                if _clear_of_rocks(cx + dx, cz + dz, rocks, rock_radius, 0.5 * width):
                    break
            angle = rng.uniform(0.0, math.pi / 3.0)
            height = rng.uniform(0.7, 1.3) * cfg.swQuadHeight
            bundle, idx = seaweed_bundle(height, width, angle)
            bundle[:, 0] += cx + dx
            bundle[:, 2] += cz + dz
            bottom = bundle[:, 5] == 0.0
            base = sand.height_at(bundle[bottom, 0], bundle[bottom, 2]).min()
            bundle[:, 1] += base
            indices.append(idx + 12 * len(verts))
            verts.append(bundle)
    if not verts:
        return np.zeros((0, 6), np.float32), np.zeros(0, np.uint32)
    return np.concatenate(verts).astype(np.float32), np.concatenate(indices).astype(np.uint32)


def bubble_generators(cfg, rng: np.random.Generator) -> np.ndarray:
    """bGenNum world positions (float32 (bGenNum, 3)) at y = -bDepth, uniform by area at
    [0.1, 0.9] * srFog from the viewer."""
    rows = []
    for _ in range(cfg.bGenNum):
        x, z = _polar(rng, PLACE_MIN * cfg.srFog, PLACE_MAX * cfg.srFog)
        rows.append((x, -cfg.bDepth, z))
    return np.array(rows, dtype=np.float32).reshape(-1, 3)


SEA_HALF_SIZE = 1000.0
# The sea cube's faces as corner quads (a, b, c, d), each split into (a, b, c) and (a, c, d);
# corner i is (x, y, z) = (+-h, +-h, +-h) with x from bit 2, y from bit 1, z from bit 0
# (0 = -h). Every triangle is counter-clockwise seen from outside the cube, i.e. a back face
# for the viewer at the centre (culling is off, so it is drawn all the same).
SEA_QUADS = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))


def sea_cube(half: float = SEA_HALF_SIZE) -> tuple[np.ndarray, np.ndarray]:
    """The sea: a cube of half-size `half` around the viewer, in the sand's vertex layout
    (position, normal = 0, uv = 0): (8, 8) float32 corners and (36,) uint32 indices."""
    h = np.float32(half)
    vertices = np.zeros((8, 8), np.float32)
    vertices[:, 0:3] = [[x, y, z] for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    indices = [i for a, b, c, d in SEA_QUADS for i in (a, b, c, a, c, d)]
    return vertices, np.array(indices, np.uint32)


def back_to_front(indices: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Triangles reordered far to near from the origin, the blending order of transparent
    seaweed: the key is the float64 squared distance of the mean of each triangle's three
    (unswayed) positions, sorted descending and stable (equal keys keep their order)."""
    tris = indices.reshape(-1, 3)
    centre = vertices[tris, 0:3].astype(np.float64).mean(axis=1)
    order = np.argsort(-(centre ** 2).sum(axis=1), kind="stable")
    return np.ascontiguousarray(tris[order].reshape(-1))
