"""The stages of a frame: one catalogue, one spelling (docs/scene.md, "Stages").

A stage is one buffer that a frame's passes leave behind, named as the exchange layout of
ports names it (docs/porting.md, a public format):

    gbuffer/<attachment>    the static pass's cube-map G-buffer (six faces): color normal position depth
    final/<term>            the final pass with some of its terms on: albedo lit caustics surface fog all
    animated/<object>       one animated object blended over the final pass: seaweed bubbles rays
    frame                   the whole frame

Everything that lists stages takes them from here: the keys of ``Scene.stages``, the views
of the stage book and of serve (refrender/scene/stage_images.py), the golden suite
(refrender/scene/golden_cases.py) and the exchange layout (refrender/port/layout.py, which
adds the face to a G-buffer stage's name, gbuffer/posx/color, and the file suffix). The
terms come from the table beside the final shader (refrender.scene.shaders.final.TERMS), the
attachments and objects from the draw table (refrender.scene.frame.passes), the faces from
GL's order (refrender.raster.constants.CUBE_FACES, GL 4.3 core §8.13, Table 8.18): a new
term or animated object is a stage everywhere without another list to edit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from refrender.errors import UserError
from refrender.raster.constants import CUBE_FACES
from refrender.scene.frame.passes import ANIMATED_OBJECTS, GBUFFER_ATTACHMENTS
from refrender.scene.shaders import final as SF


@dataclass(frozen=True)
class Face:
    """One cube face, in GL's order (index = the face's layer, TEXTURE_CUBE_MAP_<gl> - POSITIVE_X)."""
    index: int
    gl: str       # POSITIVE_X: GL's name
    label: str    # +X: what pages and messages show
    folder: str   # posx: the exchange layout's folder


FACES = tuple(Face(i, gl, ("+" if gl.startswith("POSITIVE") else "-") + gl[-1],
                   ("pos" if gl.startswith("POSITIVE") else "neg") + gl[-1].lower())
              for i, gl in enumerate(CUBE_FACES))
FACE_LABELS = tuple(f.label for f in FACES)      # "+X" .. "-Z"
FACE_FOLDERS = tuple(f.folder for f in FACES)    # "posx" .. "negz"

# Each attachment's stored format (docs/scene.md, "G-buffer"): unorm8 RGBA8 bytes, float32
# RGBA32F, depth24 the DEPTH24 integers; and what the attachment holds.
ATTACHMENTS = {"color": ("unorm8", "albedo RGB, alpha 1"), "normal": ("unorm8", "the normal n as n * 0.5 + 0.5"),
               "position": ("float32", "world xyz, w = 1 on objects and 0 on the open sea"),
               "depth": ("depth24", "window depth, DEPTH24")}
assert tuple(ATTACHMENTS) == GBUFFER_ATTACHMENTS


@dataclass(frozen=True)
class Stage:
    """One stage (module doc). ``face`` is set only on one face of a G-buffer stage
    (``on_face``); ``terms`` is the final pass's `terms` uniform, ``objects`` the animated
    draws blended over it."""
    name: str
    kind: str                     # "gbuffer", "final", "animated" or "frame"
    fmt: str                      # "unorm8", "float32" or "depth24"
    text: str                     # what the stage shows, in a few words
    attachment: str | None = None
    terms: int = SF.ALL_TERMS
    objects: tuple = ()
    face: int | None = None

    @property
    def item(self) -> str:
        """The name within its kind: color, lit, bubbles ("" for frame)."""
        return self.name.rpartition("/")[2] if "/" in self.name else ""

    @property
    def is_face(self) -> bool:
        return self.face is not None

    def on_face(self, face: int) -> "Stage":
        """This G-buffer stage on one face: gbuffer/<face folder>/<attachment>."""
        assert self.kind == "gbuffer" and self.face is None
        return replace(self, name=f"gbuffer/{FACES[face].folder}/{self.attachment}", face=face)

    def shape(self, size: int) -> tuple:
        """The array of one image (a face, or the window) at ``size``: depth is 2D."""
        return (size, size) if self.fmt == "depth24" else (size, size, 4)

    def where(self, x: int, row: int, size: int) -> str:
        """Words for the value at column x, row `row` of the stored array."""
        if self.is_face:
            return f"face {FACES[self.face].label} texel (s index {x}, t index {row})"
        return f"pixel x={x}, row {row} from the top (GL window y={size - 1 - row})"


STAGES = tuple(
    [Stage(f"gbuffer/{a}", "gbuffer", fmt, text, attachment=a) for a, (fmt, text) in ATTACHMENTS.items()]
    + [Stage(f"final/{name}", "final", "unorm8", text, terms=bits) for name, bits, text in SF.TERMS]
    + [Stage(f"animated/{obj}", "animated", "unorm8", f"{obj} alone, blended over the final pass", objects=(obj,))
       for obj in ANIMATED_OBJECTS]
    + [Stage("frame", "frame", "unorm8", "the frame: the final pass with every animated object blended on top",
             objects=ANIMATED_OBJECTS)])
BY_NAME = {s.name: s for s in STAGES}


def stage(name: str, what: str = "stage") -> Stage:
    """The stage of that name; a UserError listing the names otherwise."""
    try:
        return BY_NAME[name]
    except (KeyError, TypeError):
        raise UserError(f"{what} {name!r}: expected one of {', '.join(BY_NAME)}") from None


def of_kind(kind: str) -> tuple:
    return tuple(s for s in STAGES if s.kind == kind)
