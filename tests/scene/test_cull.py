"""The static pass's culling before the vertex shader (scene/frame/cull.py, raster/engine/cull.py),
which is for speed only: it keeps every triangle that clipping keeps, in order, under its own
ids, so the G-buffer and the pixel traces are the whole draws'."""

import numpy as np
import pytest

from refrender.raster.clip import clip_code
from refrender.raster.vertex import as_attribs, as_uniforms, fetch_indices, shade_vertices
from refrender.scene.frame import cull, draws as T, passes


def _textures(scene, draw):
    return passes._textures(scene, draw.textures)


@pytest.mark.parametrize("face", range(6))
def test_every_triangle_clipping_keeps_is_drawn(small_scene, face):
    """The kept primitives include each one not trivially outside one plane, by the clip codes
    of the vertex shader's own float32 output (what clip.clip_and_project drops)."""
    b, cfg = small_scene.assets.buffers, small_scene.cfg
    values = T.face_uniforms(face, cfg)
    for draw in T.draws("static"):
        n, idx, verts = T.instance_count(draw, cfg), b[draw.indices], b[draw.vertices]
        kept = cull.face_primitives(small_scene, draw, verts, idx, n, values["vp"])
        prog = passes.PROGRAMS[draw.program]
        u = as_uniforms(passes.SCENE_PROGRAMS[draw.program].interface.pack_uniforms(values))
        vid, local = fetch_indices(idx)
        out = shade_vertices(prog, as_attribs(verts, int(vid.max())), vid, n, u, _textures(small_scene, draw))
        codes = np.array([clip_code(v) for v in out])
        tris = (local.reshape(-1, 3)[None] + (np.arange(n) * len(vid))[:, None, None]).reshape(-1, 3)
        c = codes[tris]
        needed = np.flatnonzero((c[:, 0] & c[:, 1] & c[:, 2]) == 0)
        if kept is None:
            continue
        assert np.all(np.diff(kept) > 0)
        assert np.isin(needed, kept).all(), (draw.object, face)
        assert len(kept) < len(tris)          # and it does leave some out


def test_culled_pass_is_the_whole_pass(small_scene, monkeypatch):
    culled = passes.gbuffer_pass(small_scene, 48)[0].arrays()
    monkeypatch.setattr(passes, "face_primitives", lambda *a: None)
    whole = passes.gbuffer_pass(small_scene, 48)[0].arrays()
    for k in whole:
        assert np.array_equal(culled[k], whole[k]), k


def test_traces_keep_the_whole_draws_ids(small_scene, monkeypatch):
    """A texel's trace names the primitive and instance that GL would, with culling or without."""
    traces = [passes.gbuffer_pass(small_scene, 48, trace=(face, 20, 10))[1] for face in (0, 2, 3, 4)]
    monkeypatch.setattr(passes, "face_primitives", lambda *a: None)
    whole = [passes.gbuffer_pass(small_scene, 48, trace=(face, 20, 10))[1] for face in (0, 2, 3, 4)]
    assert traces == whole
    assert any(rows for records in whole for _, rows in records)
