"""Render the original's figure checklist (docs/original.md section 6) into docs/gallery/.

    python tools/gallery.py [--size 256] [--out docs/gallery]

Writes one PNG per figure and docs/gallery.md listing them with what each shows.
Everything is rendered by refrender itself from the default config (with the
overrides each figure names), so the gallery is as deterministic as the goldens; the
last figures show the original's future work that refrender builds, from
examples/extended.cfg (docs/original.md section 7).
Every image is opaque, as a window or `refrender render` shows it: a frame's RGB
(its alpha is no opacity), a texture with alpha drawn the way the scene draws it
(the green patches mixed over the sand, a bubble or a seaweed strand blended over black).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from refrender.scene.shaders import final as SF
from refrender.scene.config import load_config
from refrender.scene.golden_cases import EXTENDED_CONFIG
from refrender.scene.gbuffer_export import previews
from refrender.scene.output import save_png, window_image
from refrender.scene.render import Scene

PITCH_DOWN = -20.0  # a view over the bottom
PITCH_UP = 35.0  # a view of the surface and the rays


def _texture_image(asset) -> np.ndarray:
    """A 2D texture asset (row 0 = t 0) as an upright image."""
    return np.ascontiguousarray(asset.data[0][::-1])


def _over_black(rgba: np.ndarray) -> np.ndarray:
    """An RGBA8 texture blended SRC_ALPHA, ONE_MINUS_SRC_ALPHA over black: rgb * alpha."""
    alpha = rgba[..., 3:].astype(np.uint32)
    return ((rgba[..., :3] * alpha + 127) // 255).astype(np.uint8)


def _mixed(base: np.ndarray, over: np.ndarray) -> np.ndarray:
    """mix(base, vec4(over.rgb, 1), over.a), as the sand's shader mixes the green patches in."""
    a = over[..., 3:].astype(np.float32) / np.float32(255)
    rgb = base[..., :3] * (np.float32(1) - a) + over[..., :3] * a
    return np.clip(np.rint(rgb), 0, 255).astype(np.uint8)


def _slices(asset, n: int = 4, tile: int = 128) -> np.ndarray:
    """The alpha of n slices of a 3D texture side by side, as grey, each shown tile x tile
    (nearest texel, so a 32^3 and a 128^3 texture compare at the same scale)."""
    d, h, w = asset.data.shape[:3]
    rows = np.arange(tile) * h // tile
    cols = np.arange(tile) * w // tile
    tiles = [asset.data[k * d // n, ::-1, :, 3][rows][:, cols] for k in range(n)]
    return np.concatenate(tiles, axis=1)


def build(size: int, out: Path) -> list[tuple[str, str]]:
    out.mkdir(parents=True, exist_ok=True)
    cfg = load_config().replace(winSize=size)
    rows = []

    def put(name, image, caption):
        if image.ndim == 3 and image.shape[2] == 4:  # a frame: what a window shows
            image = window_image(image)
        save_png(out / f"{name}.png", image)
        rows.append((name, caption))
        print(f"{out / name}.png", file=sys.stderr)

    scene = Scene(cfg)
    for name, img in previews(scene.gbuffer().arrays()).items():
        if name != "depth":
            put(f"gbuffer-{name}", img, f"G-buffer {name} texture, unfolded cube (texture layout of each face)")
    t = scene.assets.textures
    sand = _texture_image(t["sand"])
    put("texture-sand-green", np.concatenate([sand[..., :3], _mixed(sand, _texture_image(t["green"]))], axis=1),
        "sand texture and the green patches mixed over it (alpha = Perlin noise)")
    put("texture-rock", _texture_image(t["rock"])[..., :3], "three-layer rock texture: brown, grey, green")
    put("texture-bubble", _over_black(_texture_image(t["bubble"])), "bubble disc, eq. 25")
    put("texture-seaweed", _over_black(_texture_image(t["seaweed"])), "seaweed strands traced by particles")
    put("lit-fog", scene.render(0, 0.0, PITCH_DOWN, terms=SF.LIGHT | SF.FOG, objects=()),
        "sand + rocks + lighting + fog")
    put("caustics-rays-surface", scene.render(40, 0.0, PITCH_UP, objects=("rays",)),
        "caustics + sun rays + water surface")
    put("seaweed", scene.render(0, 0.0, PITCH_DOWN, objects=("seaweed",)), "seaweed bundles (crossed quads)")
    put("bubbles", scene.render(60, 0.0, -5.0, objects=("bubbles",)), "bubbles rising from the generators")
    put("scene", scene.render(60, 0.0, -10.0), "the whole scene with the sample config")
    for n in (40, 200):
        s = Scene(cfg.replace(raysNum=n))
        put(f"rays-{n}", s.render(40, 0.0, PITCH_UP, objects=("rays",)), f"{n} sun rays")
    for whd in (32, 128):
        s = Scene(cfg.replace(textureWHD=whd, pointsNum=70), assets=None)
        put(f"caustics-{whd}", _slices(s.assets.textures["caustics"]),
            f"caustics texture, textureWHD {whd}, 70 generators (four slices)")
    for label, (o, p, f, a, h) in (("soft", (4, 1.4, 1.0, 0.8, 1.0)), ("sample", (4, 2.9, 1.8, 0.8, 1.5))):
        s = Scene(cfg.replace(spOctaves=o, spPersist=p, spFreq=f, spAmpl=a, spHeighConst=h))
        put(f"terrain-{label}", s.render(0, 0.0, PITCH_DOWN, terms=SF.LIGHT, objects=()),
            f"terrain with octaves {o}, persistence {p}, frequency {f}, amplitude {a}, height {h}")
    # Beyond the original (docs/original.md section 7): examples/extended.cfg beside the default
    extended = load_config(EXTENDED).replace(winSize=size)
    ext = Scene(extended)
    put("extended-scene", np.concatenate([scene.render(60, 0.0, -10.0), ext.render(60, 0.0, -10.0)], axis=1),
        "beyond the original: the default scene (left) and examples/extended.cfg (right), frame 60")
    put("extended-floor", ext.render(0, 0.0, PITCH_DOWN, terms=SF.LIGHT | SF.FOG, objects=()),
        "a reef's ridges on the sand and spire rocks (reefHeight, rockSpire), lit and fogged")
    drift = Scene(cfg.replace(currentSpeed=extended.currentSpeed, swCurrentBend=extended.swCurrentBend))
    put("extended-currents", np.concatenate([scene.render(200, 0.0, -5.0, objects=("bubbles", "seaweed")),
                                             drift.render(200, 0.0, -5.0, objects=("bubbles", "seaweed"))], axis=1),
        "bubbles and seaweed at frame 200 without a current (left) and with currentSpeed "
        f"{extended.currentSpeed:g} (right)")
    put("extended-snow", np.concatenate([ext.render(0, 0.0, -10.0, objects=("snow",)),
                                         ext.render(100, 0.0, -10.0, objects=("snow",))], axis=1),
        f"marine snow alone over the final pass (snowCount {extended.snowCount}: GL_POINTS with gl_PointSize and "
        "gl_PointCoord) at frame 0 (left) and frame 100 (right): the flakes have sunk")
    put("extended-fish", np.concatenate([ext.render(k, 0.0, -5.0, objects=("fish",)) for k in (0, 4)], axis=1),
        f"fish alone over the final pass (fishCount {extended.fishCount}: instanced billboards, per-instance "
        "attributes with glVertexAttribDivisor 1, the fins a sampler2DArray's layers) at frames 0 and 4")
    return rows


EXTENDED = Path(__file__).resolve().parents[1] / EXTENDED_CONFIG


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--out", default="docs/gallery")
    args = p.parse_args(argv)
    out = Path(args.out)
    rows = build(args.size, out)
    lines = ["# Gallery: the original's figures, rendered by refrender", "",
             f"Made by `python tools/gallery.py --size {args.size}` from the default config "
             "(docs/original.md section 6 lists the figures); the last five show the parts of the "
             "original's future work that refrender builds, from examples/extended.cfg (docs/original.md "
             "section 7), all of them off in the default config.", ""]
    for name, caption in rows:
        lines += [f"## {caption}", "", f"![{caption}](gallery/{name}.png)", ""]
    (out.parent / "gallery.md").write_text("\n".join(lines), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
