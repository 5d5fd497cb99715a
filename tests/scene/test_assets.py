"""The asset bundle (issue 3, deliverables 2-3): every texture and buffer as the contract
says, determinism across builds, processes and thread counts, stream independence,
and the export (PNGs, npz + JSON, atomic writes, the CLI)."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from refrender import raster as gl
from refrender.cli import main
from refrender.errors import UserError
from refrender.scene.generate.assets import (build_assets, export_assets, load_bundle, stand_in_assets,
                                            stand_in_textures)
from refrender.scene.config import Config, load_config

ROOT = Path(__file__).resolve().parents[2]
SMALL = dict(textureWHD=16, texSize=32, sandGrid=24, rocksNum=8, sClustersNum=3, swNum=4, bGenNum=5,
             raysNum=40, swTexSize=32, sHeight=30.0, sWidth=4.0, bubbleTexSize=16, rayTexSize=8)
FILTERS = {gl.LINEAR, gl.NEAREST}


@pytest.fixture(scope="module")
def small():
    return build_assets(Config().replace(**SMALL))


@pytest.fixture(scope="module")
def default():
    return build_assets(Config())


def digests(assets):
    return {e["kind"] + ":" + e["name"]: e["sha256"] for e in assets.manifest()["arrays"]}


def test_every_texture_as_the_contract_says(default):
    cfg = default.config
    t = default.textures
    assert set(t) == {"sand", "green", "rock", "seaweed", "bubble", "ray", "snow", "fish", "caustics", "rock_offsets"}
    for name, tex in t.items():
        assert tex.name == name and tex.min_filter in FILTERS and tex.mag_filter in FILTERS
        assert tex.data.ndim == 4 and tex.data.flags.c_contiguous
        want = (np.float32, gl.RGBA32F) if name == "rock_offsets" else (np.uint8, gl.RGBA8)
        assert (tex.data.dtype, tex.internal_format) == want and tex.data.shape[3] == 4
        assert tex.target == {"caustics": gl.TEXTURE_3D, "fish": gl.TEXTURE_2D_ARRAY}.get(name, gl.TEXTURE_2D)
        if tex.target == gl.TEXTURE_2D:
            assert tex.data.shape[0] == 1
    for name in ("sand", "green"):  # the original's REPEAT, LINEAR
        assert (t[name].wrap_s, t[name].wrap_t, t[name].min_filter) == (gl.REPEAT, gl.REPEAT, gl.LINEAR)
    assert t["caustics"].data.shape == (cfg.textureWHD,) * 3 + (4,)
    assert {t["caustics"].wrap_s, t["caustics"].wrap_t, t["caustics"].wrap_r} == {gl.REPEAT}
    assert t["bubble"].wrap_s == t["bubble"].wrap_t == gl.CLAMP_TO_EDGE
    assert t["ray"].wrap_s == t["ray"].wrap_t == gl.CLAMP_TO_BORDER and t["ray"].border_color[3] == 0.0
    assert t["snow"].wrap_s == t["snow"].wrap_t == gl.CLAMP_TO_EDGE and t["snow"].min_filter == gl.LINEAR
    offsets = t["rock_offsets"]
    assert offsets.data.shape == (1, 1, cfg.rocksNum, 4)
    assert (offsets.min_filter, offsets.mag_filter, offsets.wrap_s) == (gl.NEAREST, gl.NEAREST, gl.CLAMP_TO_EDGE)


def test_every_buffer_as_the_contract_says(default):
    cfg = default.config
    b = default.buffers
    shapes = {
        "sea_vertices": (8, 8), "sea_indices": (36,), "full_screen_quad": (6, 2),
        "sand_vertices": ((cfg.sandGrid + 1) ** 2, 8), "sand_indices": (6 * cfg.sandGrid ** 2,),
        "rock_vertices": ((cfg.rockGrid + 1) ** 2, 8), "rock_indices": (6 * cfg.rockGrid ** 2,),
        "seaweed_vertices": (12 * cfg.sClustersNum * cfg.swNum, 6),
        "seaweed_indices": (18 * cfg.sClustersNum * cfg.swNum,),
        "bubble_generators": (cfg.bGenNum, 3), "bubble_start": (cfg.bubblesPerGen, 9), "ray_start": (cfg.raysNum, 8),
        "snow_start": (cfg.snowCount, 5), "fish_start": (cfg.fishCount, 7), "fish_quad": (6, 4),
    }
    assert set(b) == set(shapes)
    for name, shape in shapes.items():
        assert b[name].shape == shape, name
        assert b[name].dtype == (np.uint32 if name.endswith("indices") else np.float32), name
    for mesh in ("sea", "sand", "rock", "seaweed"):
        assert b[f"{mesh}_indices"].max() < len(b[f"{mesh}_vertices"])


def test_seaweed_triangles_are_in_blending_order(default):
    """seaweed_indices is the draw order: far to near by the squared distance of each
    triangle's mean position (docs/scene.md), every triangle of every bundle once."""
    b = default.buffers
    tris = b["seaweed_indices"].reshape(-1, 3)
    centre = b["seaweed_vertices"][tris, 0:3].astype(np.float64).mean(axis=1)
    d = (centre ** 2).sum(axis=1)
    assert (np.diff(d) <= 0).all()
    per_bundle = 6  # three crossed quads: two triangles each
    assert len(tris) == per_bundle * default.config.sClustersNum * default.config.swNum
    assert len({tuple(sorted(t)) for t in tris.tolist()}) == len(tris)


def test_sea_cube_winding(default):
    """Every sea-cube triangle is counter-clockwise seen from outside the cube, so clockwise
    (a back face) seen from the viewer at the origin: harmless, since culling is off, but it
    fixes the vertex order the rasterizer's set-up sees (docs/assets.md)."""
    v = default.buffers["sea_vertices"][:, :3].astype(np.float64)
    for a, b_, c in default.buffers["sea_indices"].reshape(-1, 3):
        normal = np.cross(v[b_] - v[a], v[c] - v[a])
        assert normal @ (-v[a]) < 0          # the normal points away from the origin


def test_stand_in_textures_give_kernels_the_real_textures_types(small):
    """The compile helper (refrender/precompile.py) compiles against these: a kernel compiled
    for another type would be of no use to the command, which would compile its own."""
    from numba import typeof

    from refrender.scene.render import upload_texture

    stand_ins = stand_in_textures(small.config)
    assert set(stand_ins) == set(small.textures) - {"rock_offsets"}
    for name, fake in stand_ins.items():
        real = small.textures[name]
        assert fake.data.shape == (1, 1, 1, 4) and not fake.data.any()
        assert (fake.target, fake.internal_format, fake.min_filter, fake.mag_filter, fake.wrap_s, fake.wrap_t,
                fake.wrap_r, fake.border_color, fake.meaning) == (
                real.target, real.internal_format, real.min_filter, real.mag_filter, real.wrap_s, real.wrap_t,
                real.wrap_r, real.border_color, real.meaning), name
        assert typeof(upload_texture(fake).handle()) == typeof(upload_texture(real).handle()), name


def test_stand_in_assets_give_every_draw_the_real_types(small):
    """The compile pool's helpers draw every program over these: each texture and buffer a
    draw reads has the real one's type (numba's typeof: dtype, rank, layout), and the rocks'
    offsets are as many texels as the draw fetches (one per instance)."""
    from numba import typeof

    from refrender.scene.render import upload_texture

    fake = stand_in_assets(small.config)
    assert set(fake.textures) == set(small.textures) and set(fake.buffers) == set(small.buffers)
    for name, real in small.textures.items():
        assert typeof(upload_texture(fake.textures[name]).handle()) == typeof(upload_texture(real).handle()), name
    for name, real in small.buffers.items():
        assert typeof(fake.buffers[name]) == typeof(real), name
    assert fake.textures["rock_offsets"].data.shape == (1, 1, small.config.rocksNum, 4)


def test_two_builds_are_byte_identical(small):
    again = build_assets(Config().replace(**SMALL))
    for name, tex in small.textures.items():
        assert tex.data.tobytes() == again.textures[name].data.tobytes(), name
    for name, array in small.buffers.items():
        assert array.tobytes() == again.buffers[name].tobytes(), name


def test_another_process_with_one_thread_gets_the_same_sha256s(small):
    code = ("import json; from refrender.scene.generate.assets import build_assets; from refrender.scene.config import Config; "
            f"print(json.dumps(build_assets(Config().replace(**{SMALL!r})).manifest()))")
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    other = {e["kind"] + ":" + e["name"]: e["sha256"] for e in json.loads(out)["arrays"]}
    assert other == digests(small)


def test_changing_one_setting_leaves_unrelated_assets_alone(small):
    before = digests(small)
    after = digests(build_assets(Config().replace(**{**SMALL, "rocksNum": 5})))
    changed = {k for k in before if before[k] != after[k]}
    # seaweed keeps clear of rocks, and its draw order follows its positions
    assert changed <= {"texture:rock_offsets", "buffer:seaweed_vertices", "buffer:seaweed_indices"}
    assert "texture:rock_offsets" in changed
    after = digests(build_assets(Config().replace(**{**SMALL, "swObj": 3})))
    assert {k for k in before if before[k] != after[k]} == {"texture:seaweed"}
    after = digests(build_assets(Config().replace(**{**SMALL, "seed": 2})))
    fixed = {"texture:bubble", "texture:ray", "texture:snow", "texture:fish", "buffer:sea_vertices",
             "buffer:full_screen_quad", "buffer:fish_quad", "buffer:fish_start",
             "buffer:sea_indices", "buffer:sand_indices", "buffer:rock_indices",
             "buffer:snow_start"}   # empty: snowCount is 0 (snow is off by default)
    assert {k for k in before if before[k] == after[k]} == fixed  # everything random follows the seed


def test_manifest_describes_every_array(small):
    m = small.manifest()
    json.dumps(m)  # JSON-able
    assert m["config_digest"] == small.config.digest() and m["config"]["rocksNum"] == 8
    by_name = {e["name"]: e for e in m["arrays"]}
    sand = by_name["sand"]
    assert (sand["dtype"], sand["shape"], sand["internal_format"]) == ("|u1", [1, 32, 32, 4], "RGBA8")
    assert sand["sha256"] == hashlib.sha256(small.textures["sand"].data.tobytes()).hexdigest()
    assert by_name["ray_start"]["columns"][:3] == ["x", "y", "z"]
    assert (by_name["sand_vertices"]["stride_bytes"], by_name["sand_vertices"]["gl_type"]) == (32, "FLOAT")
    assert by_name["sand_indices"]["gl_type"] == "UNSIGNED_INT" and sand["upload_type"] == "UNSIGNED_BYTE"
    assert all(e["meaning"] for e in m["arrays"])


def test_export_writes_pngs_and_a_bundle_that_loads_back(small, tmp_path):
    paths = export_assets(small, tmp_path / "out")
    names = sorted(p.name for p in paths)
    assert names == sorted([f"{n}.png" for n in small.textures] + ["assets.npz", "assets.json"])
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]  # no temporaries left
    manifest, arrays = load_bundle(tmp_path / "out")
    for name, tex in small.textures.items():
        assert np.array_equal(arrays[f"texture_{name}"], tex.data)
    for name, array in small.buffers.items():
        assert np.array_equal(arrays[f"buffer_{name}"], array)
    # PNGs are upright: the image's bottom row is texel row 0 (t = 0)
    png = np.asarray(Image.open(tmp_path / "out" / "sand.png"))
    assert np.array_equal(png[-1], small.textures["sand"].data[0, 0])
    mosaic = np.asarray(Image.open(tmp_path / "out" / "caustics.png"))
    assert mosaic.shape[:2] == (64, 64)  # 16 slices of 16 x 16 in a 4 x 4 mosaic
    assert np.array_equal(mosaic[15, :16, 0], small.textures["caustics"].data[0, 0, :, 3])
    # exporting again gives the same bytes (no timestamps in the zip)
    export_assets(small, tmp_path / "again")
    for name in names:
        assert (tmp_path / "out" / name).read_bytes() == (tmp_path / "again" / name).read_bytes(), name


def test_export_error_leaves_nothing(small, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(UserError, match="cannot create the output folder"):
        export_assets(small, blocker / "out")
    assert list(tmp_path.iterdir()) == [blocker]


def test_cli_writes_the_bundle(tmp_path, capsys):
    cfg = tmp_path / "small.cfg"
    cfg.write_text("".join(f"{k}={v}\n" for k, v in SMALL.items()))
    assert main(["assets", "-o", str(tmp_path / "out"), "--config", str(cfg)]) == 0
    assert "wrote 12 files" in capsys.readouterr().out     # assets.json, assets.npz, a PNG per 2D texture and more
    manifest, _ = load_bundle(tmp_path / "out")
    assert manifest["config"]["textureWHD"] == 16
    bad = tmp_path / "bad.cfg"
    bad.write_text("rocksNum=many\n")
    assert main(["assets", "-o", str(tmp_path / "x"), "--config", str(bad)]) == 2
    assert "bad.cfg:1" in capsys.readouterr().err and not (tmp_path / "x").exists()
    crowded = tmp_path / "crowded.cfg"
    crowded.write_text("rocksNum=500\nsandGrid=4\n")
    assert main(["assets", "-o", str(tmp_path / "y"), "--config", str(crowded)]) == 2
    err = capsys.readouterr().err
    assert "crowded.cfg:1: rocksNum=500: only" in err and "Traceback" not in err
    assert not (tmp_path / "y").exists()


def test_the_snow_texture_is_the_documented_soft_disc(default):
    """docs/assets.md: 16 x 16, alpha = 0.85 (1 - q)^2 inside the disc (q = r^2 / (size / 2)^2 at
    the texel centre), 0 outside, colour (0.9, 0.95, 1): each byte RNE(value * 255)."""
    data = default.textures["snow"].data[0]
    assert data.shape == (16, 16, 4)
    for j, i in ((7, 7), (0, 0), (7, 0), (3, 12)):
        x, y = i + 0.5 - 8.0, j + 0.5 - 8.0
        q = (x * x + y * y) / 64.0
        alpha = 0.85 * (1.0 - q) ** 2 if q < 1.0 else 0.0
        assert tuple(data[j, i]) == (round(0.9 * 255), round(0.95 * 255), 255, round(alpha * 255)), (i, j)


def test_snow_flakes_fill_the_cube_around_the_viewer():
    from refrender.scene.generate.assets import particle_starts

    cfg = load_config().replace(snowCount=500, snowRadius=7.0)
    flakes = particle_starts(cfg)["snow_start"]
    assert flakes.shape == (500, 5) and flakes.dtype == np.float32
    assert np.abs(flakes[:, :3]).max() <= 7.0 and np.abs(flakes[:, :3]).max() > 6.5
    assert flakes[:, 3:].min() >= 0.5 and flakes[:, 3:].max() < 1.5
    # its own stream: turning snow on changes no other asset
    other = particle_starts(cfg.replace(snowCount=0))
    assert all(np.array_equal(other[k], particle_starts(cfg)[k]) for k in ("bubble_start", "ray_start"))


def test_the_fish_texture_array_has_a_pose_per_layer(default):
    """docs/assets.md: 4 layers of 64 x 32, opaque inside the body and the tail, alpha 0 outside;
    the layers differ only where the tail bends (the body is the same in every layer)."""
    tex = default.textures["fish"]
    assert tex.target == gl.TEXTURE_2D_ARRAY and tex.data.shape == (4, 32, 64, 4)
    alpha = tex.data[..., 3]
    assert set(np.unique(alpha).tolist()) == {0, 255}
    x = (np.arange(64) + 0.5) / 64 * 2 - 1
    y = (np.arange(32) + 0.5) / 32 * 2 - 1
    body = ((x[None, :] - 0.1) / 0.62) ** 2 + (y[:, None] / 0.42) ** 2 < 1.0
    assert (alpha[:, body] == 255).all()
    assert not np.array_equal(alpha[0], alpha[1]) and np.array_equal(alpha[0][:, 32:], alpha[1][:, 32:])
