"""Every pass and buffer of a frame as an image for people (the stage book, refrender serve):
labelled cube crosses of the G-buffer, each final-pass term, each animated object.

Views are the stages of refrender/scene/stages.py, by name:
    gbuffer/color /normal /position /depth   cube crosses, faces labelled +X .. -Z
    final/albedo /lit /caustics /surface /fog /all   the final pass, terms switched
    animated/seaweed /bubbles /rays          one animated object over the final pass
    frame                                    the whole frame
"""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from refrender.errors import UserError
from refrender.raster import formats
from refrender.scene.frame.driver import Shot
from refrender.scene.frame.events import event_at
from refrender.scene.frame.passes import GBUFFER_ATTACHMENTS
from refrender.scene.output import CROSS_CELLS, cube_cross
from refrender.scene.stages import BY_NAME, FACE_LABELS, STAGES, stage

ATTACHMENTS = GBUFFER_ATTACHMENTS
VIEWS = tuple(s.name for s in STAGES)
BACKGROUND = (38, 40, 48)   # outside the cross: not a colour any face can show
CELL_MIN = 128              # crosses are magnified (nearest) to at least this many px per face
LABEL_MIN = 48              # a smaller face would be mostly label


def depth_range(depth: np.ndarray, position: np.ndarray) -> tuple[int, int]:
    """(lo, hi) DEPTH24 values of the object texels (position.w > 0); the sea cube and cleared
    texels lie beyond hi. Without objects, the range of every written texel."""
    objects = depth[position[..., 3] > 0]
    values = objects if objects.size else depth[depth < 2 ** 24 - 1]
    if not values.size:
        return 0, 2 ** 24 - 1
    lo, hi = int(values.min()), int(values.max())
    return lo, max(hi, lo + 1)


def position_scale(position: np.ndarray) -> float:
    """max |xyz| over the object texels (w > 0), else over all: the position preview's scale
    (the sea cube, at 1000, would leave every object a flat grey)."""
    objects = position[position[..., 3] > 0][:, :3]
    values = objects if objects.size else position[..., :3]
    return float(np.abs(values).max()) if values.size else 1.0


def depth_grey(depth: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """Grey (k - lo) / (hi - lo), clamped: black = nearest object, white = farthest and beyond."""
    t = (depth.astype(np.float64) - lo) / (hi - lo)
    return np.rint(np.clip(t, 0.0, 1.0) * 255).astype(np.uint8)


def attachment_faces(arrays: dict, name: str, depth_lo_hi=None) -> tuple[np.ndarray, str]:
    """(6, N, N, 3) uint8 faces of one attachment, and how the values are shown. Depth uses
    depth_lo_hi, else the range of these arrays (depth_range)."""
    a = arrays[name]
    if name in ("color", "normal"):
        return a[..., :3], "RGBA8 as stored (alpha not shown)" + ("; normal = n * 0.5 + 0.5" if name == "normal" else "")
    if name == "position":
        scale = position_scale(a) or 1.0
        rgb = np.clip(a[..., :3] / np.float32(scale) * np.float32(0.5) + np.float32(0.5), 0, 1)
        faces = np.where(a[..., 3:4] > 0, np.rint(rgb * 255), 0).astype(np.uint8)
        return faces, f"xyz / {scale:.4g} * 0.5 + 0.5 as RGB; black where w = 0 (the open sea)"
    lo, hi = depth_lo_hi or depth_range(a, arrays["position"])
    grey = depth_grey(a, lo, hi)[..., None].repeat(3, axis=-1)
    return grey, (f"DEPTH24 k shown as grey (k - lo) / (hi - lo): black = lo = {lo / (2 ** 24 - 1):.6f} (the nearest "
                  f"object), white = hi = {hi / (2 ** 24 - 1):.6f} (the farthest object) and beyond (the sea cube, 1.0)")


def cross_zoom(n: int, cell_min: int = CELL_MIN) -> int:
    """How many image pixels a texel of an n x n face takes in labelled_cross (>= 1)."""
    return max(1, -(-cell_min // n))


def cross_box(n: int, face: int, i: int, j: int, cell_min: int = CELL_MIN) -> tuple[int, int, int, int]:
    """(x, y, w, h): the image pixels of texel (i, j) (row j = t) of `face` in labelled_cross."""
    zoom = cross_zoom(n, cell_min)
    r, c = CROSS_CELLS[face]
    return (c * n + i) * zoom, (r * n + j) * zoom, zoom, zoom


def labelled_cross(faces: np.ndarray, pending=(), cell_min: int = CELL_MIN) -> np.ndarray:
    """The unfolded cube (output.cube_cross), magnified (nearest) to >= cell_min px a face, each
    face labelled with its GL name at its top-left corner where a face has LABEL_MIN px or more;
    faces in `pending` (not rendered yet) are left as background and say so."""
    n = faces.shape[1]
    zoom = cross_zoom(n, cell_min)
    cross = cube_cross(faces)
    shown = np.ones(faces.shape[:3] + (1,), np.uint8)
    shown[list(pending)] = 0
    mask = cube_cross(shown)[..., 0] > 0
    cross = np.where(mask[..., None], cross, np.array(BACKGROUND, np.uint8))
    cross = cross.repeat(zoom, axis=0).repeat(zoom, axis=1)
    img = Image.fromarray(np.ascontiguousarray(cross), "RGB")
    cell = n * zoom
    if cell < LABEL_MIN:
        return np.asarray(img)
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    for face, (r, c) in CROSS_CELLS.items():
        x, y = c * cell + 3, r * cell + 3
        label = FACE_LABELS[face] + (" not drawn yet" if face in pending else "")
        box = draw.textbbox((x, y), label, font=font)
        draw.rectangle((box[0] - 2, box[1] - 2, box[2] + 2, box[3] + 2), fill=(0, 0, 0))
        draw.text((x, y), label, fill=(255, 255, 255), font=font)
    return np.asarray(img)


def gbuffer_view(arrays: dict, name: str, pending=(), depth_lo_hi=None,
                 cell_min=CELL_MIN) -> tuple[np.ndarray, str]:
    faces, how = attachment_faces(arrays, name, depth_lo_hi)
    return labelled_cross(faces, pending, cell_min), how


def render_view(scene, view: str, shot: Shot = Shot()) -> tuple[np.ndarray, str]:
    """(image (h, w, 3) uint8, how it is shown) of one view (module doc); the G-buffer comes
    from the scene's cache, so a new camera angle re-runs only the final and animated passes.
    Window images are RGB: a window shows no alpha (blending leaves it below 255 in places)."""
    s = stage(view, "view")
    if s.kind == "gbuffer":
        return gbuffer_view(scene.gbuffer(shot.size).arrays(), s.attachment)
    image, how = window_view(scene, view, shot)
    return image[..., :3], how


def window_view(scene, view: str, shot: Shot = Shot()) -> tuple[np.ndarray, str]:
    """(RGBA8 image, row 0 = top, the stage's text) of a window stage (not gbuffer/*)."""
    s = BY_NAME[view]
    return scene.render(*shot, s.terms, objects=s.objects), s.text


# The stored format of texels() by the stage's format (a row of refrender/raster/formats.py)
STAGE_FORMATS = {"unorm8": formats.RGBA8, "float32": formats.RGBA32F, "depth24": formats.DEPTH_COMPONENT24}


def texel_format(view: str) -> tuple[str, str, int]:
    """(GL internal format, numpy little-endian dtype string, channels) of texels(view)."""
    fmt = STAGE_FORMATS[stage(view, "view").fmt]
    return fmt.name, "<" + np.dtype(fmt.dtype).str[1:], fmt.channels


def texels(scene, view: str, face=None, event=None, shot: Shot = Shot()) -> np.ndarray:
    """The stored values of a view, unconverted: for gbuffer/* one face (N, N, C) (row 0 = t 0)
    of the G-buffer (after `event` where it is a static one, else the complete G-buffer), as
    stored (RGBA8 bytes, RGBA32F floats, DEPTH24 integers as uint32); for a window view the
    RGBA8 window (row 0 = top), after `event` where one is given. The dtype is
    texel_format(view)'s, little-endian, so .tobytes() is the documented byte layout."""
    s = stage(view, "view")
    _, dtype, channels = texel_format(view)
    static = event is not None and event_at(scene.events(shot.frame), event)["pass"] == "static"
    if s.kind == "gbuffer":
        if face is None or not 0 <= face < 6:
            raise UserError(f"view {view}: give a face, 0 to 5 ({', '.join(FACE_LABELS)})")
        arrays = scene.after_event(event, *shot) if static else scene.gbuffer(shot.size).arrays()
        a = arrays[s.attachment][face]
    else:
        if face is not None:
            raise UserError(f"face {face}: the window ({view}) has no faces; give a face with a gbuffer/* view")
        if event is None:
            a = window_view(scene, view, shot)[0]
        elif static or view != "frame":
            raise UserError(f"event {event} with view {view}: the targets after an event are the G-buffer's "
                            "(gbuffer/* views) for a static event, the window (view=frame) for the others")
        else:
            a = scene.after_event(event, *shot)["frame"]
    return np.ascontiguousarray(a.reshape(a.shape[:2] + (channels,)), dtype=dtype)


def event_view(scene, event: int, attachment: str = "color", shot: Shot = Shot()):
    """(image, how) of the targets after event `event`: a static event shows the G-buffer
    attachment (a labelled cross; depth with the complete G-buffer's range, so that the
    images of successive events compare), a later one the window."""
    if attachment not in ATTACHMENTS:
        raise UserError(f"attachment {attachment!r}: expected one of {', '.join(ATTACHMENTS)}")
    out = scene.after_event(event, *shot)
    if "frame" in out:
        return out["frame"][..., :3], "the window after this event"
    face = FACE_LABELS.index(scene.events(shot.frame)[event]["face"])
    whole = scene.gbuffer(shot.size).arrays()      # one depth range for every event: the whole G-buffer's
    return gbuffer_view(out, attachment, range(face + 1, 6), depth_range(whole["depth"], whole["position"]))
