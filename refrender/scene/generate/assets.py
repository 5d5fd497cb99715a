"""Every generated buffer and texture of the scene, and the bundle a GPU port loads.

``build_assets(cfg)`` runs every generator (docs/original.md sections 3-5) and returns the
arrays exactly as the renderer uploads them; ``export_assets(assets, outdir)`` writes
them as PNGs for people plus one bundle, ``assets.npz`` + ``assets.json``
(docs/assets.md is the layout).

Randomness: one ``cfg.seed``; each generator draws from its own child Generator,
``SeedSequence(seed, spawn_key=(STREAMS.index(name),))`` (what ``SeedSequence.spawn``
makes), so changing one setting (say rocksNum) does not reshuffle unrelated assets.
New streams are appended to STREAMS, never inserted, so old assets keep their bytes.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from refrender import raster as gl
from refrender.errors import UserError
from refrender.scene.generate import geometry, particles, textures, voronoi
from refrender.scene.generate.noise import make_permutation

BUNDLE_VERSION = 2
# The final pass's full-screen quad: two counter-clockwise triangles in clip space.
FULL_SCREEN_QUAD = np.array([[-1, -1], [1, -1], [1, 1], [-1, -1], [1, 1], [-1, 1]], np.float32)
# A fish billboard: two counter-clockwise triangles, corner (x, y) in [-1, 1]^2 and uv.
FISH_QUAD = np.array([[-1, -1, 0, 0], [1, -1, 1, 0], [1, 1, 1, 1], [-1, -1, 0, 0], [1, 1, 1, 1], [-1, 1, 0, 1]],
                     np.float32)

STREAMS = (
    "sand_height", "rock_mesh", "rock_offsets", "sand_tex_tone", "sand_tex_grain",
    "green_tex_patch", "green_tex_shade", "rock_tex_brown", "rock_tex_grey", "rock_tex_green",
    "seaweed_tex", "caustics", "seaweed_layout", "bubble_generators", "bubble_start", "ray_start", "reef",
    "snow", "fish",
)


def stream(seed: int, name: str) -> np.random.Generator:
    """The child Generator of one generator (module doc)."""
    return np.random.default_rng(np.random.SeedSequence(int(seed), spawn_key=(STREAMS.index(name),)))


def perm(seed: int, name: str) -> np.ndarray:
    """The noise permutation of one generator."""
    return make_permutation(stream(seed, name))


def sand_surface(cfg) -> geometry.SandSurface:
    """The sand as drawn, reef included: every user (the assets, the placement checks, the
    port's sand footprint) builds it here, from its two streams."""
    return geometry.SandSurface(cfg, perm(cfg.seed, "sand_height"), perm(cfg.seed, "reef"))


@dataclass(frozen=True)
class TextureAsset:
    """One texture as uploaded: data (layers, height, width, channels), row j = 0 is t = 0.
    Target, format, filters and wraps are GL enums (refrender.raster's constants); the
    bundle's assets.json names them."""
    name: str
    target: int  # TEXTURE_2D | TEXTURE_3D
    internal_format: int  # RGBA8 | RGBA32F
    data: np.ndarray
    min_filter: int
    mag_filter: int
    wrap_s: int
    wrap_t: int
    wrap_r: int
    border_color: tuple = (0.0, 0.0, 0.0, 0.0)
    meaning: str = ""


@dataclass
class Assets:
    config: object
    textures: dict = field(default_factory=dict)  # name -> TextureAsset
    buffers: dict = field(default_factory=dict)  # name -> ndarray

    def manifest(self) -> dict:
        """The JSON-able description of every array (the bundle's assets.json)."""
        items = []
        for tex in self.textures.values():
            name = gl.enum_name
            items.append({
                "name": tex.name, "kind": "texture", "target": TARGET_NAMES[tex.target],
                "internal_format": name(tex.internal_format, "format"), **_array_info(tex.data),
                "upload_format": "RGBA", "upload_type": GL_TYPE[tex.data.dtype.str],
                "layout": "layers, height, width, channels; row 0 is t = 0",
                "min_filter": name(tex.min_filter, "filter"), "mag_filter": name(tex.mag_filter, "filter"),
                "wrap_s": name(tex.wrap_s, "wrap"), "wrap_t": name(tex.wrap_t, "wrap"),
                "wrap_r": name(tex.wrap_r, "wrap"),
                "border_color": [float(c) for c in tex.border_color], "meaning": tex.meaning,
            })
        for name, array in self.buffers.items():
            entry = {"name": name, "kind": "buffer", **_array_info(array), "gl_type": GL_TYPE[array.dtype.str],
                     "meaning": BUFFER_MEANING[name]}
            if name in BUFFER_COLUMNS:  # tightly packed rows: stride = 4 bytes * columns
                entry["columns"] = list(BUFFER_COLUMNS[name])
                entry["stride_bytes"] = 4 * len(BUFFER_COLUMNS[name])
            items.append(entry)
        return {
            "format": "refrender-assets", "version": BUNDLE_VERSION,
            "config_digest": self.config.digest(),
            "config": {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.config.items()},
            "arrays": items,
        }


def _array_info(array: np.ndarray) -> dict:
    data = np.ascontiguousarray(array)
    return {"dtype": data.dtype.str, "shape": list(data.shape),
            "sha256": hashlib.sha256(data.tobytes()).hexdigest()}


TARGET_NAMES = {gl.TEXTURE_2D: "2D", gl.TEXTURE_3D: "3D", gl.TEXTURE_2D_ARRAY: "2D_ARRAY"}   # assets.json's names (docs/assets.md)
GL_TYPE = {"|u1": "UNSIGNED_BYTE", "<u4": "UNSIGNED_INT", "<f4": "FLOAT"}  # glTexImage / attribute types
VERTEX8 = ("position_x", "position_y", "position_z", "normal_x", "normal_y", "normal_z", "u", "v")
BUFFER_COLUMNS = {
    "sea_vertices": VERTEX8,
    "sand_vertices": VERTEX8,
    "rock_vertices": VERTEX8,
    "seaweed_vertices": ("position_x", "position_y", "position_z", "u", "v", "top"),
    "full_screen_quad": ("x", "y"),
    "bubble_generators": ("x", "y", "z"),
    "bubble_start": particles.BUBBLE_COLUMNS,
    "ray_start": particles.RAY_COLUMNS,
    "snow_start": particles.SNOW_COLUMNS,
    "fish_start": particles.FISH_COLUMNS,
    "fish_quad": ("corner_x", "corner_y", "u", "v"),
}
BUFFER_MEANING = {
    "sea_vertices": "the sea cube's 8 corners, world space (normal and uv are 0)",
    "sea_indices": "the sea cube's 12 triangles (GL_TRIANGLES), counter-clockwise seen from "
                   "outside (back faces for the viewer; culling is off)",
    "sand_vertices": "sand grid vertices, world space",
    "sand_indices": "sand triangles (GL_TRIANGLES), counter-clockwise seen from +y",
    "rock_vertices": "rock template mesh, object space; world = scale * p + offset (rock_offsets)",
    "rock_indices": "rock template triangles (GL_TRIANGLES), counter-clockwise seen from +y",
    "seaweed_vertices": "every seaweed bundle's quads, world space; top = 1 on the swaying vertices",
    "seaweed_indices": "seaweed triangles (GL_TRIANGLES) in draw order, far to near (docs/scene.md); "
                       "draw without culling",
    "full_screen_quad": "the final pass's two triangles in clip space (GL_TRIANGLES, no indices)",
    "bubble_generators": "world position of each bubble generator (one instance each)",
    "bubble_start": "bubble particle set at frame 0, offsets relative to the generator",
    "ray_start": "sun-ray particles at frame 0",
    "snow_start": "marine snow flakes at time 0 (none unless snowCount > 0): position, sink and size factors",
    "fish_start": "the fish's swimming circles (none unless fishCount > 0): centre, radius, start angle, "
                  "direction, fin-pose phase",
    "fish_quad": "a fish billboard's two triangles (GL_TRIANGLES, no indices): corner in [-1, 1]^2, uv",
}


def _texture(name, target, data, filt, wraps, meaning, fmt=gl.RGBA8, border=(0.0, 0.0, 0.0, 0.0)):
    if data.ndim == 3:
        data = data[None]
    return TextureAsset(name, target, fmt, np.ascontiguousarray(data), filt, filt,
                        wraps[0], wraps[1], wraps[2], tuple(float(b) for b in border), meaning)


def _texture_recipes(cfg) -> list:
    """(name, target, filter, wraps, meaning, border, generator) of every RGBA8 texture but
    rock_offsets (build_assets makes that one); a generator runs only when called."""
    seed, size = cfg.seed, cfg.texSize
    rep, clamp = (gl.REPEAT,) * 3, (gl.CLAMP_TO_EDGE,) * 3
    sw_height = max(cfg.swTexSize, int(np.ceil(cfg.sHeight)))
    none = (0.0, 0.0, 0.0, 0.0)
    return [
        ("sand", gl.TEXTURE_2D, gl.LINEAR, rep, "sand colour, opaque", none,
         lambda: textures.sand_texture(size, perm(seed, "sand_tex_tone"), perm(seed, "sand_tex_grain"))),
        ("green", gl.TEXTURE_2D, gl.LINEAR, rep, "dark green; alpha = patch coverage mixed over the sand", none,
         lambda: textures.green_texture(size, perm(seed, "green_tex_patch"), perm(seed, "green_tex_shade"))),
        ("rock", gl.TEXTURE_2D, gl.LINEAR, rep, "rock: brown, grey and green layers already mixed, opaque", none,
         lambda: textures.rock_texture(size, perm(seed, "rock_tex_brown"), perm(seed, "rock_tex_grey"),
                                       perm(seed, "rock_tex_green"))),
        ("seaweed", gl.TEXTURE_2D, gl.LINEAR, clamp, "seaweed strands on transparent; u across a quad, v up", none,
         lambda: textures.seaweed_texture(stream(seed, "seaweed_tex"), cfg.swTexSize, sw_height, cfg.swObj,
                                          cfg.sWidth, cfg.sHeight)),
        ("bubble", gl.TEXTURE_2D, gl.LINEAR, clamp, "bubble disc, eq. 25 alpha", none,
         lambda: textures.bubble_texture(cfg.bubbleTexSize)),
        ("ray", gl.TEXTURE_2D, gl.LINEAR, (gl.CLAMP_TO_BORDER,) * 3, "sun-ray strip: s across the ray, t along it",
         textures.RAY_COLOR + (0.0,), lambda: textures.ray_texture(cfg.rayTexSize, cfg.rayTexSize)),
        ("snow", gl.TEXTURE_2D, gl.LINEAR, clamp, "marine-snow flake: a soft disc, across a point sprite "
         "(gl_PointCoord)", none, lambda: textures.snow_texture()),
        ("fish", gl.TEXTURE_2D_ARRAY, gl.LINEAR, clamp, "a fish from the side, head toward +s; layer k = fin pose k",
         none, lambda: textures.fish_texture()),
        ("caustics", gl.TEXTURE_3D, gl.LINEAR, rep,
         "Voronoi caustic intensity in alpha (RGB white); sample at P * stretch", none,
         lambda: voronoi.caustics_texture(stream(seed, "caustics"), cfg.textureWHD, cfg.pointsNum)),
    ]


def build_textures(cfg) -> dict:
    """Every texture, by name (docs/assets.md)."""
    out = [_texture(name, target, make(), filt, wraps, meaning, border=border)
           for name, target, filt, wraps, meaning, border, make in _texture_recipes(cfg)]
    return {t.name: t for t in out}


def stand_in_textures(cfg) -> dict:
    """build_textures' textures as 1-texel zeros, generating nothing: the same targets, formats
    and parameters, so a kernel compiled against them has the types of the real ones
    (refrender/precompile.py compiles that way, without the generators)."""
    out = [_texture(name, target, np.zeros((1, 1, 1, 4), np.uint8), filt, wraps, meaning, border=border)
           for name, target, filt, wraps, meaning, border, _ in _texture_recipes(cfg)]
    return {t.name: t for t in out}


STAND_IN_SEAWEED_AT = (0.0, -0.5, -3.0)   # a stand-in bundle's foot, in front of the yaw-0 view


def stand_in_assets(cfg) -> Assets:
    """Assets for compiling every program without the generators: stand_in_textures, a
    rock_offsets of rocksNum texels (each at the origin, scale 1, as many as the rocks' draw
    fetches), the sea cube as the mesh of the sea, the sand and the rocks, one seaweed
    bundle in front of the viewer, and the real particle buffers (numpy, milliseconds). The
    arrays have the real ones' dtypes and ranks, so the kernels compiled against them are the
    real ones (refrender/precompile.py draws each program over these)."""
    textures = stand_in_textures(cfg)
    offsets = np.zeros((1, max(1, cfg.rocksNum), 4), np.float32)
    offsets[..., 3] = 1.0
    textures["rock_offsets"] = _texture("rock_offsets", gl.TEXTURE_2D, offsets, gl.NEAREST, (gl.CLAMP_TO_EDGE,) * 3,
                                        "stand-in: every rock at the origin, scale 1", fmt=gl.RGBA32F)
    cube, cube_indices = geometry.sea_cube()
    bundle, bundle_indices = geometry.seaweed_bundle(1.0, 1.0, 0.0)
    bundle[:, :3] += STAND_IN_SEAWEED_AT
    buffers = {f"{name}_{part}": array for name in ("sea", "sand", "rock")
               for part, array in (("vertices", cube), ("indices", cube_indices))}
    buffers.update(seaweed_vertices=bundle.astype(np.float32), seaweed_indices=bundle_indices.astype(np.uint32),
                   full_screen_quad=FULL_SCREEN_QUAD, fish_quad=FISH_QUAD, **particle_buffers(cfg))
    return Assets(config=cfg, textures=textures, buffers=buffers)


def build_assets(cfg) -> Assets:
    """Every texture and buffer of the scene for ``cfg`` (a refrender.scene.config.Config)."""
    if cfg.rayLifeMin > cfg.rayLifeMax:
        raise UserError(f"{geometry.config_where(cfg)}rayLifeMin={cfg.rayLifeMin} is larger than "
                        f"rayLifeMax={cfg.rayLifeMax}; expected rayLifeMin <= rayLifeMax")
    seed = cfg.seed
    assets = Assets(config=cfg, textures=build_textures(cfg))
    sand = sand_surface(cfg)
    b = assets.buffers
    b["sea_vertices"], b["sea_indices"] = geometry.sea_cube()
    b["sand_vertices"], b["sand_indices"] = sand.mesh(cfg.sandTexRepeat)
    b["rock_vertices"], b["rock_indices"] = geometry.rock_template(cfg, perm(seed, "rock_mesh"))
    offsets = geometry.rock_offsets(cfg, stream(seed, "rock_offsets"), sand, b["rock_vertices"])
    texels = np.zeros((1, max(1, len(offsets)), 4), np.float32)  # GL has no 0-wide texture
    texels[0, :len(offsets)] = offsets
    assets.textures["rock_offsets"] = _texture(
        "rock_offsets", gl.TEXTURE_2D, texels, gl.NEAREST, (gl.CLAMP_TO_EDGE,) * 3,
        "texel (gl_InstanceID, 0): xyz = rock offset, w = uniform scale", fmt=gl.RGBA32F)
    b["seaweed_vertices"], layout_order = geometry.seaweed_layout(
        cfg, stream(seed, "seaweed_layout"), sand, offsets, geometry.rock_footprint(b["rock_vertices"]))
    b["seaweed_indices"] = geometry.back_to_front(layout_order, b["seaweed_vertices"])
    b["full_screen_quad"] = FULL_SCREEN_QUAD
    b["fish_quad"] = FISH_QUAD
    b.update(particle_buffers(cfg))
    return assets


def particle_buffers(cfg) -> dict:
    """The buffers the bubbles' and rays' draws read besides each frame's particles: the
    bubble generators and the particle sets at frame 0 (numpy, milliseconds; the compile
    helper, refrender/precompile.py, builds only these)."""
    return {"bubble_generators": geometry.bubble_generators(cfg, stream(cfg.seed, "bubble_generators")),
            **particle_starts(cfg)}


def particle_starts(cfg) -> dict:
    """The particle sets at frame 0, all that the animation reads of the assets: for a process
    that simulates without rendering (a distributed render's client), in milliseconds."""
    return {"bubble_start": particles.bubble_start(cfg, stream(cfg.seed, "bubble_start")),
            "ray_start": particles.ray_start(cfg, stream(cfg.seed, "ray_start")),
            "snow_start": particles.snow_start(cfg, stream(cfg.seed, "snow")),
            "fish_start": particles.fish_start(cfg, stream(cfg.seed, "fish"))}


# ----------------------------------------------------------------- export

def _npz_bytes(arrays: dict) -> bytes:
    """An .npz (np.load-able) with fixed zip timestamps, so equal arrays give equal bytes."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name, array in arrays.items():
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            body = io.BytesIO()
            np.lib.format.write_array(body, np.ascontiguousarray(array), allow_pickle=False)
            zf.writestr(info, body.getvalue())
    return buf.getvalue()


def _png_bytes(tex: TextureAsset) -> bytes:
    """A picture of the texture: upright (t = 0 at the bottom), 3D as a mosaic of its slices
    (slice 0 top left, left to right), RGBA8 as is, RGBA32F scaled per channel to 0..255."""
    from refrender.pngfile import png_bytes

    data = tex.data
    if data.dtype != np.uint8:
        lo = data.min(axis=(0, 1, 2))
        span = np.where(data.max(axis=(0, 1, 2)) > lo, data.max(axis=(0, 1, 2)) - lo, 1.0)
        data = np.floor((data - lo) / span * 255.0 + 0.5).astype(np.uint8)
        data[..., 3] = 255
    layers, h, w, _ = data.shape
    cols = int(np.ceil(np.sqrt(layers)))
    rows = int(np.ceil(layers / cols))
    mosaic = np.zeros((rows * h, cols * w, 4), np.uint8)
    for k in range(layers):
        r, c = divmod(k, cols)
        mosaic[r * h:(r + 1) * h, c * w:(c + 1) * w] = data[k, ::-1]
    if tex.target == gl.TEXTURE_3D:  # the Voronoi is in alpha over white: show alpha as grey
        mosaic = np.repeat(mosaic[..., 3:4], 3, axis=2)
    return png_bytes(mosaic)


def bundle_files(assets: Assets) -> dict:
    """file name -> bytes of everything export_assets writes."""
    arrays = {f"texture_{n}": t.data for n, t in assets.textures.items()}
    arrays.update({f"buffer_{n}": a for n, a in assets.buffers.items()})
    from refrender.provenance import provenance
    from refrender.scene.frame.passes import draw_table, program_table

    manifest = assets.manifest()
    for entry in manifest["arrays"]:
        entry["npz_key"] = f"{entry['kind']}_{entry['name']}"
    manifest["draws"] = draw_table(assets.config)
    manifest["programs"] = program_table()
    manifest["provenance"] = {k: v for k, v in provenance().items()}
    files = {f"{n}.png": _png_bytes(t) for n, t in assets.textures.items()}
    files["assets.npz"] = _npz_bytes(arrays)
    files["assets.json"] = (json.dumps(manifest, indent=2) + "\n").encode("utf-8")
    return files


def export_assets(assets: Assets, outdir) -> list[Path]:
    """Write the PNGs and the bundle into outdir (created if needed). Every file is made in
    memory first and written as a temporary file renamed into place, so an error leaves
    no partial file. Returns the paths written."""
    from refrender.atomicfile import umask

    files = bundle_files(assets)
    out = Path(outdir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"{out}: cannot create the output folder: {exc.strerror}") from None
    temps = []
    try:
        for name, data in files.items():
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=out)
            temps.append((tmp, out / name))
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            os.chmod(tmp, 0o666 & ~umask())  # mkstemp makes it private: follow the umask, as every output
        for tmp, final in temps:
            os.replace(tmp, final)
    except OSError as exc:
        for tmp, _ in temps:
            if os.path.exists(tmp):
                os.unlink(tmp)
        raise UserError(f"{out}: cannot write the assets: {exc.strerror}") from None
    return [final for _, final in temps]


def load_bundle(outdir) -> tuple[dict, dict]:
    """(manifest, {npz_key: array}) of a written bundle, checking every sha256."""
    out = Path(outdir)
    manifest = json.loads((out / "assets.json").read_text(encoding="utf-8"))
    with np.load(out / "assets.npz", allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    for entry in manifest["arrays"]:
        digest = hashlib.sha256(np.ascontiguousarray(arrays[entry["npz_key"]]).tobytes()).hexdigest()
        if digest != entry["sha256"]:
            raise UserError(f"{out / 'assets.npz'}: {entry['npz_key']}: sha256 does not match assets.json")
    return manifest, arrays
