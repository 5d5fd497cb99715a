"""GL enums used by the emulated pipeline, with OpenGL's own names and values.

Values are those of the GL 4.3 core headers (glcorearb.h), so a GL twin of a
test can pass the same numbers to real OpenGL.
"""

# Primitive modes (§10.1)
POINTS = 0x0000
TRIANGLES = 0x0004
TRIANGLE_STRIP = 0x0005
TRIANGLE_FAN = 0x0006

# Depth functions (§17.3.6)
NEVER = 0x0200
LESS = 0x0201
EQUAL = 0x0202
LEQUAL = 0x0203
GREATER = 0x0204
NOTEQUAL = 0x0205
GEQUAL = 0x0206
ALWAYS = 0x0207

# Blend factors (table 17.2) and equations (table 17.1)
ZERO = 0
ONE = 1
SRC_COLOR = 0x0300
ONE_MINUS_SRC_COLOR = 0x0301
SRC_ALPHA = 0x0302
ONE_MINUS_SRC_ALPHA = 0x0303
DST_ALPHA = 0x0304
ONE_MINUS_DST_ALPHA = 0x0305
DST_COLOR = 0x0306
ONE_MINUS_DST_COLOR = 0x0307
FUNC_ADD = 0x8006
FUNC_SUBTRACT = 0x800A
FUNC_REVERSE_SUBTRACT = 0x800B
MIN = 0x8007
MAX = 0x8008

# Faces and winding (§14.6.1)
FRONT = 0x0404
BACK = 0x0405
FRONT_AND_BACK = 0x0408
CW = 0x0900
CCW = 0x0901

# Provoking vertex (§13.4)
FIRST_VERTEX_CONVENTION = 0x8E4D
LAST_VERTEX_CONVENTION = 0x8E4E

# Points (§14.4): glEnable(PROGRAM_POINT_SIZE) and POINT_SPRITE_COORD_ORIGIN's values (§14.4.1)
PROGRAM_POINT_SIZE = 0x8642
POINT_SPRITE_COORD_ORIGIN = 0x8CA0
LOWER_LEFT = 0x8CA1
UPPER_LEFT = 0x8CA2

# Interpolation qualifiers (GLSL 4.30 §4.5); not GL enums, refrender's own
SMOOTH = 0
FLAT = 1
NOPERSPECTIVE = 2

# Internal formats (table 8.12, 8.13)
RGBA8 = 0x8058
RGBA32F = 0x8814
R8 = 0x8229
RG8 = 0x822B
R32F = 0x822E
SRGB8_ALPHA8 = 0x8C43
DEPTH_COMPONENT24 = 0x81A6
DEPTH_COMPONENT32F = 0x8CAC

# glEnable(FRAMEBUFFER_SRGB): linear -> sRGB conversion of writes to sRGB attachments (§17.3.9)
FRAMEBUFFER_SRGB = 0x8DB9

# Texture targets (§8.1)
TEXTURE_2D = 0x0DE1
TEXTURE_3D = 0x806F
TEXTURE_CUBE_MAP = 0x8513
TEXTURE_2D_ARRAY = 0x8C1A

# Depth texture comparison (§8.23.1): TEXTURE_COMPARE_MODE values (the funcs are the depth
# functions above)
NONE = 0
COMPARE_REF_TO_TEXTURE = 0x884E

# Texture filters (§8.14, §8.15) and wrap modes (table 8.19)
NEAREST = 0x2600
LINEAR = 0x2601
NEAREST_MIPMAP_NEAREST = 0x2700
LINEAR_MIPMAP_NEAREST = 0x2701
NEAREST_MIPMAP_LINEAR = 0x2702
LINEAR_MIPMAP_LINEAR = 0x2703
REPEAT = 0x2901
CLAMP_TO_EDGE = 0x812F
CLAMP_TO_BORDER = 0x812D
MIRRORED_REPEAT = 0x8370

# Cube-map faces, in GL's order (table 9.3): layer i of a cube texture is face i
CUBE_FACES = ("POSITIVE_X", "NEGATIVE_X", "POSITIVE_Y", "NEGATIVE_Y", "POSITIVE_Z", "NEGATIVE_Z")

# Names by kind, for messages and for files that name GL state (the asset bundle's draws)
ENUM_NAMES = {
    "mode": ("POINTS", "TRIANGLES", "TRIANGLE_STRIP", "TRIANGLE_FAN"),
    "depth_func": ("NEVER", "LESS", "EQUAL", "LEQUAL", "GREATER", "NOTEQUAL", "GEQUAL", "ALWAYS"),
    "blend_factor": ("ZERO", "ONE", "SRC_COLOR", "ONE_MINUS_SRC_COLOR", "SRC_ALPHA", "ONE_MINUS_SRC_ALPHA",
                     "DST_ALPHA", "ONE_MINUS_DST_ALPHA", "DST_COLOR", "ONE_MINUS_DST_COLOR"),
    "blend_equation": ("FUNC_ADD", "FUNC_SUBTRACT", "FUNC_REVERSE_SUBTRACT", "MIN", "MAX"),
    "face": ("FRONT", "BACK", "FRONT_AND_BACK"),
    "winding": ("CW", "CCW"),
    "provoking_vertex": ("FIRST_VERTEX_CONVENTION", "LAST_VERTEX_CONVENTION"),
    "point_sprite_coord_origin": ("LOWER_LEFT", "UPPER_LEFT"),
    "format": ("RGBA8", "RGBA32F", "R8", "R32F", "RG8", "SRGB8_ALPHA8", "DEPTH_COMPONENT24", "DEPTH_COMPONENT32F"),
    "target": ("TEXTURE_2D", "TEXTURE_3D", "TEXTURE_CUBE_MAP", "TEXTURE_2D_ARRAY"),
    "compare_mode": ("NONE", "COMPARE_REF_TO_TEXTURE"),
    "filter": ("NEAREST", "LINEAR", "NEAREST_MIPMAP_NEAREST", "LINEAR_MIPMAP_NEAREST", "NEAREST_MIPMAP_LINEAR",
               "LINEAR_MIPMAP_LINEAR"),
    "wrap": ("REPEAT", "CLAMP_TO_EDGE", "CLAMP_TO_BORDER", "MIRRORED_REPEAT"),
}


def enum_name(value, kind=None) -> str:
    """GL's name of an enum value (of one kind, where values overlap: ONE = 1 = FLAT), or its
    hex/repr when it is none of them."""
    names = ENUM_NAMES[kind] if kind else [n for group in ENUM_NAMES.values() for n in group]
    for name in names:
        if globals()[name] == value and type(value) is int:
            return name
    return hex(value) if isinstance(value, int) else repr(value)
