"""The OpenGL twin: the same draws as refrender.raster, through real OpenGL (the `gl` extra:
moderngl on an EGL context; Mesa llvmpipe headless here, any GL 4.3 driver elsewhere).

Drives Mesa llvmpipe headless (EGL, GL 4.3 core or later) through moderngl, with
the same call shapes as `refrender.raster` (docs/architecture.md) so that a test
or benchmark can issue one draw to both and compare the read-backs:

    twin = GLTwin()
    fb = twin.framebuffer(64, 64, colors=[gl.RGBA8], depth=gl.DEPTH_COMPONENT24)
    fb.clear(color=(0, 0, 0, 0), depth=1.0)
    prog = twin.program(vertex=VS_GLSL, fragment=FS_GLSL)
    twin.draw_arrays(fb, gl.State(depth_test=True), prog, gl.TRIANGLES, 0, n,
                     attribs=attribs)
    fb.color[0], fb.depth          # numpy, row 0 = window y 0 (bottom), as refrender

Conventions for the GLSL side (so the twin needs no per-test glue):
- attribs: float32 (n_vertices, k). Columns are cut into vec4 chunks: columns
  4i..4i+3 feed `layout(location = i) in vecN ...` (the last chunk may be shorter).
- instance_attribs (GL 4.3 §10.3.4, §10.5): array j (at most 4 columns) feeds the location after
  the attribs' chunks plus j, with glVertexAttribDivisor(location, divisor[j]); base_instance
  draws through glMulti*Indirect's baseInstance (moderngl's render has no base instance).
- uniforms: an ndarray is written, as raw float32 bytes, to the uniform named `u`
  (declare e.g. `uniform float u[8];` or `uniform mat4 u;`); a dict writes
  each named uniform the same way.
- textures: a tuple of twin textures; entry i is bound to unit i (declare
  `layout(binding = i) uniform samplerCube ...`).
- state: any object with gl.State's attributes (normally a gl.State itself);
  enum values are GL's own, so they go straight to glDepthFunc, glBlendFunc ...

GL 4.3 state applied per draw: §13.6.1 glViewport / glDepthRange, §14.6.1
glCullFace / glFrontFace, §13.4 glProvokingVertex, §17.3.6 glDepthFunc /
glDepthMask, §17.3.8 glEnablei(GL_BLEND, i) / glBlendFunc / glBlendEquation,
§17.4.1 glDrawBuffers, §14.4 glEnable(GL_PROGRAM_POINT_SIZE) / glPointSize /
glPointParameteri(GL_POINT_SPRITE_COORD_ORIGIN). Framebuffer objects (§9.2, cube faces via
glFramebufferTexture2D §9.2.8) are built by hand, since moderngl cannot attach
a cube-map face.

DEPTH_COMPONENT24 is read back with glReadPixels(DEPTH_COMPONENT, UNSIGNED_INT):
Mesa returns k << 8 | k >> 16 for the stored k, so `k = value >> 8` is exact.
(Reading as float and rounding RNE(z * (2^24 - 1)) is exact too on Mesa 22.3:
measured over all 2^24 values; see docs/crosscheck.md.)
"""

import ctypes

import numpy as np

from refrender.raster import constants as C
from refrender.raster import formats

# GL enums not in refrender.raster.constants (glcorearb.h values).
GL_DEPTH_TEST = 0x0B71
GL_CULL_FACE = 0x0B44
GL_BLEND = 0x0BE2
GL_DITHER = 0x0BD0
GL_SCISSOR_TEST = 0x0C11
GL_FRAMEBUFFER = 0x8D40
GL_COLOR_ATTACHMENT0 = 0x8CE0
GL_DEPTH_ATTACHMENT = 0x8D00
GL_DEPTH_COMPONENT = 0x1902
GL_FLOAT = 0x1406
GL_RGBA = 0x1908
GL_UNSIGNED_BYTE = 0x1401
GL_FRAMEBUFFER_COMPLETE = 0x8CD5
GL_TEXTURE_CUBE_MAP_POSITIVE_X = 0x8515
GL_TEXTURE_MIN_FILTER = 0x2801
GL_TEXTURE_MAG_FILTER = 0x2800
GL_TEXTURE_WRAP_S = 0x2802
GL_TEXTURE_WRAP_T = 0x2803
GL_TEXTURE_WRAP_R = 0x8072
GL_TEXTURE_BORDER_COLOR = 0x1004
GL_TEXTURE_MAX_LEVEL = 0x813D
GL_TEXTURE_CUBE_MAP_SEAMLESS = 0x884F
GL_TEXTURE_COMPARE_MODE = 0x884C
GL_TEXTURE_COMPARE_FUNC = 0x884D
GL_TEXTURE0 = 0x84C0
GL_UNSIGNED_INT = 0x1405
GL_FRAMEBUFFER_SRGB = C.FRAMEBUFFER_SRGB


class GLUnavailable(RuntimeError):
    """No OpenGL 4.3 context could be created (no EGL, no Mesa, no moderngl)."""


class _GL:
    """The few raw GL entry points moderngl does not expose, via eglGetProcAddress."""

    _SIGNATURES = {
        "glEnable": (ctypes.c_uint,),
        "glDisable": (ctypes.c_uint,),
        "glEnablei": (ctypes.c_uint, ctypes.c_uint),
        "glDisablei": (ctypes.c_uint, ctypes.c_uint),
        "glViewport": (ctypes.c_int,) * 4,
        "glDepthRange": (ctypes.c_double, ctypes.c_double),
        "glDepthFunc": (ctypes.c_uint,),
        "glDepthMask": (ctypes.c_ubyte,),
        "glCullFace": (ctypes.c_uint,),
        "glFrontFace": (ctypes.c_uint,),
        "glProvokingVertex": (ctypes.c_uint,),
        "glBlendFunc": (ctypes.c_uint, ctypes.c_uint),
        "glBlendEquation": (ctypes.c_uint,),
        "glColorMask": (ctypes.c_ubyte,) * 4,
        "glPointSize": (ctypes.c_float,),
        "glPointParameteri": (ctypes.c_uint, ctypes.c_int),
        "glGenFramebuffers": (ctypes.c_int, ctypes.POINTER(ctypes.c_uint)),
        "glDeleteFramebuffers": (ctypes.c_int, ctypes.POINTER(ctypes.c_uint)),
        "glBindFramebuffer": (ctypes.c_uint, ctypes.c_uint),
        "glFramebufferTexture2D": (ctypes.c_uint, ctypes.c_uint, ctypes.c_uint,
                                   ctypes.c_uint, ctypes.c_int),
        "glDrawBuffers": (ctypes.c_int, ctypes.POINTER(ctypes.c_uint)),
        "glBindTexture": (ctypes.c_uint, ctypes.c_uint),
        "glActiveTexture": (ctypes.c_uint,),
        "glTexParameteri": (ctypes.c_uint, ctypes.c_uint, ctypes.c_int),
        "glTexParameterfv": (ctypes.c_uint, ctypes.c_uint, ctypes.POINTER(ctypes.c_float)),
        "glGenTextures": (ctypes.c_int, ctypes.POINTER(ctypes.c_uint)),
        "glDeleteTextures": (ctypes.c_int, ctypes.POINTER(ctypes.c_uint)),
        "glTexImage2D": (ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                         ctypes.c_int, ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p),
        "glTexImage3D": (ctypes.c_uint, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int,
                         ctypes.c_int, ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p),
    }

    def __init__(self):
        egl = ctypes.CDLL("libEGL.so.1")
        egl.eglGetProcAddress.restype = ctypes.c_void_p
        egl.eglGetProcAddress.argtypes = [ctypes.c_char_p]
        for name, args in self._SIGNATURES.items():
            address = egl.eglGetProcAddress(name.encode())
            if not address:
                raise GLUnavailable(f"eglGetProcAddress({name}) returned NULL")
            setattr(self, name, ctypes.CFUNCTYPE(None, *args)(address))
        check = ctypes.CFUNCTYPE(ctypes.c_uint, ctypes.c_uint)
        self.glCheckFramebufferStatus = check(egl.eglGetProcAddress(b"glCheckFramebufferStatus"))


def _moderngl_spelling(fmt):
    """moderngl's (components, dtype, extra keywords) of a registry Format (raster/formats.py):
    the one table both pipelines take their formats from."""
    components, dtype = fmt.moderngl
    extra = {} if fmt.moderngl_internal is None else {"internal_format": fmt.moderngl_internal}
    return components, dtype, extra


def _color_format(entry):
    fmt = formats.BY_ENUM.get(entry)
    if fmt not in formats.COLOR_FORMATS:
        raise ValueError(f"gltwin: colour format {entry!r} not supported ({formats.names(formats.COLOR_FORMATS)})")
    return fmt


class _DepthTexture:
    """A 2D depth texture made with glTexImage2D (moderngl uploads depth as floats, which would
    round DEPTH_COMPONENT24's k): what TwinTexture.tex needs (glo, use, release)."""

    def __init__(self, raw, fmt, storage):
        _, height, width, _ = storage.shape
        self.raw = raw
        name = ctypes.c_uint(0)
        raw.glGenTextures(1, ctypes.byref(name))
        self.glo = name.value
        raw.glBindTexture(C.TEXTURE_2D, self.glo)
        if fmt.gl_enum == C.DEPTH_COMPONENT24:
            # GL_UNSIGNED_INT depth u means u / (2^32 - 1); Mesa's conversion to 24 bits rounds
            # k << 8 | k >> 16 (exactly k / (2^24 - 1)) down to k - 1 for 0.3% of k (measured on
            # 22.3.6); k << 8 | 0x80, half a step above, stores k for every k measured
            k = np.ascontiguousarray(storage[0, :, :, 0], dtype=np.uint32)
            data = np.ascontiguousarray((k << np.uint32(8)) | np.uint32(0x80))
            raw.glTexImage2D(C.TEXTURE_2D, 0, fmt.gl_enum, width, height, 0, GL_DEPTH_COMPONENT,
                             GL_UNSIGNED_INT, data.ctypes.data)
        else:
            data = np.ascontiguousarray(storage[0, :, :, 0], dtype=np.float32)
            raw.glTexImage2D(C.TEXTURE_2D, 0, fmt.gl_enum, width, height, 0, GL_DEPTH_COMPONENT,
                             GL_FLOAT, data.ctypes.data)
        raw.glBindTexture(C.TEXTURE_2D, 0)

    def use(self, location=0):
        self.raw.glActiveTexture(GL_TEXTURE0 + location)
        self.raw.glBindTexture(C.TEXTURE_2D, self.glo)

    def release(self):
        name = ctypes.c_uint(self.glo)
        self.raw.glDeleteTextures(1, ctypes.byref(name))


class TwinTexture:
    """A GL texture made from the same numpy storage as a gl.Texture.

    storage: (layers, height, width, channels) of a texture format's dtype (raster/formats.py);
    layers = 1 (2D), depth (3D, 2D array) or 6 (cube, face order +X, -X, +Y, -Y, +Z, -Z);
    row 0 = t = 0, uploaded first, as GL does (§8.4.4). internal_format: the format's GL enum;
    None takes the first texture format of the storage's layout (uint8 x 4 is RGBA8, uint32 x 1
    DEPTH_COMPONENT24). Depth formats: TEXTURE_2D only (_DepthTexture).
    """

    def __init__(self, twin, target, storage, internal_format=None):
        ctx = twin.ctx
        storage = np.ascontiguousarray(storage)
        layers, height, width, comps = storage.shape
        if internal_format is None:
            fmt = formats.layout_default(storage.dtype, comps, formats.TEXTURE_FORMATS)
        else:
            fmt = formats.BY_ENUM.get(internal_format)
        if fmt not in formats.TEXTURE_FORMATS or np.dtype(fmt.dtype) != storage.dtype or fmt.channels != comps:
            raise ValueError(f"gltwin: texture storage {storage.dtype} x {comps} is not a texture format "
                             f"({formats.names(formats.TEXTURE_FORMATS)})")
        self.format = fmt
        self.target = target
        self.twin = twin
        comps, dtype, extra = (1, None, {}) if fmt.kind == "depth" else _moderngl_spelling(fmt)
        if fmt.kind == "depth":
            if target != C.TEXTURE_2D:
                raise ValueError("gltwin: depth textures are TEXTURE_2D")
            self.tex = _DepthTexture(twin.raw, fmt, storage)
        elif target == C.TEXTURE_2D:
            self.tex = ctx.texture((width, height), comps, storage[0].tobytes(), dtype=dtype, **extra)
        elif target == C.TEXTURE_3D:     # moderngl's texture3d takes no internal_format: set it by hand
            self.tex = ctx.texture3d((width, height, layers), comps, storage.tobytes(), dtype=dtype)
            if extra:
                if fmt.dtype != np.uint8 or fmt.channels != 4:
                    raise ValueError(f"gltwin: 3D textures of {fmt.name} are not supported")
                raw = twin.raw
                raw.glBindTexture(C.TEXTURE_3D, self.tex.glo)
                raw.glTexImage3D(C.TEXTURE_3D, 0, extra["internal_format"], width, height, layers, 0,
                                 GL_RGBA, GL_UNSIGNED_BYTE, storage.ctypes.data)
                raw.glBindTexture(C.TEXTURE_3D, 0)
        elif target == C.TEXTURE_2D_ARRAY:   # moderngl's texture_array takes no internal_format either
            if extra:
                raise ValueError(f"gltwin: 2D array textures of {fmt.name} are not supported")
            self.tex = ctx.texture_array((width, height, layers), comps, storage.tobytes(), dtype=dtype)
        elif target == C.TEXTURE_CUBE_MAP:
            if layers != 6 or width != height:
                raise ValueError("gltwin: a cube map needs 6 square faces")
            self.tex = ctx.texture_cube((width, height), comps, storage.tobytes(), dtype=dtype, **extra)
        else:
            raise ValueError(f"gltwin: texture target {target:#x} not supported")
        self.size = (width, height)
        # GL's initial parameters (§8.21), not moderngl's (which sets LINEAR): with one
        # level the default NEAREST_MIPMAP_LINEAR makes the texture incomplete, exactly
        # as a gl.Texture left at its defaults.
        self.set_parameters()

    def set_parameters(self, min_filter=C.NEAREST_MIPMAP_LINEAR, mag_filter=C.LINEAR,
                       wrap_s=C.REPEAT, wrap_t=C.REPEAT, wrap_r=C.REPEAT,
                       border_color=(0.0, 0.0, 0.0, 0.0), compare_mode=C.NONE, compare_func=C.LEQUAL):
        """glTexParameter with gl.Texture.set_parameters' keywords (§8.10, §8.23.1)."""
        raw = self.twin.raw
        raw.glBindTexture(self.target, self.tex.glo)
        for pname, value in ((GL_TEXTURE_MIN_FILTER, min_filter), (GL_TEXTURE_MAG_FILTER, mag_filter),
                             (GL_TEXTURE_WRAP_S, wrap_s), (GL_TEXTURE_WRAP_T, wrap_t),
                             (GL_TEXTURE_WRAP_R, wrap_r), (GL_TEXTURE_COMPARE_MODE, compare_mode),
                             (GL_TEXTURE_COMPARE_FUNC, compare_func)):
            raw.glTexParameteri(self.target, pname, int(value))
        raw.glTexParameterfv(self.target, GL_TEXTURE_BORDER_COLOR,
                             (ctypes.c_float * 4)(*[float(c) for c in border_color]))
        raw.glBindTexture(self.target, 0)
        return self


class TwinFramebuffer:
    """A GL framebuffer object shaped like gl.Framebuffer (§9.2).

    colors: colour formats of the registry (raster/formats.py) or (TwinTexture cube, face) pairs
    to render into a cube face; depth: DEPTH_COMPONENT24, DEPTH_COMPONENT32F or None.
    """

    def __init__(self, twin, width, height, colors=(C.RGBA8,), depth=C.DEPTH_COMPONENT24):
        ctx, raw = twin.ctx, twin.raw
        self.twin, self.width, self.height = twin, width, height
        self._keep = []          # moderngl objects that must outlive the FBO
        self._color_formats = []
        fbo = ctypes.c_uint(0)
        raw.glGenFramebuffers(1, ctypes.byref(fbo))
        raw.glBindFramebuffer(GL_FRAMEBUFFER, fbo.value)
        for i, entry in enumerate(colors):
            if isinstance(entry, tuple):
                cube, face = entry
                if cube.target != C.TEXTURE_CUBE_MAP or cube.size != (width, height):
                    raise ValueError("gltwin: a face attachment needs a cube map of the fb's size")
                target, glo = GL_TEXTURE_CUBE_MAP_POSITIVE_X + int(face), cube.tex.glo
                fmt = cube.format
            else:
                fmt = _color_format(entry)
                comps, dtype, extra = _moderngl_spelling(fmt)
                tex = ctx.texture((width, height), comps, dtype=dtype, **extra)
                tex.filter = (C.NEAREST, C.NEAREST)   # a render target needs no mipmaps
                self._keep.append(tex)
                target, glo = C.TEXTURE_2D, tex.glo
            self._color_formats.append(fmt)
            raw.glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + i, target, glo, 0)
        self._depth_texture = None
        if depth == C.DEPTH_COMPONENT24:
            dtex = ctx.depth_texture((width, height))   # moderngl: GL_DEPTH_COMPONENT24
            self._keep.append(dtex)
            raw.glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, C.TEXTURE_2D, dtex.glo, 0)
        elif depth == C.DEPTH_COMPONENT32F:              # moderngl has no float depth textures
            name = ctypes.c_uint(0)
            raw.glGenTextures(1, ctypes.byref(name))
            raw.glBindTexture(C.TEXTURE_2D, name.value)
            raw.glTexImage2D(C.TEXTURE_2D, 0, C.DEPTH_COMPONENT32F, width, height, 0,
                             GL_DEPTH_COMPONENT, GL_FLOAT, None)
            raw.glTexParameteri(C.TEXTURE_2D, GL_TEXTURE_MIN_FILTER, C.NEAREST)
            raw.glTexParameteri(C.TEXTURE_2D, GL_TEXTURE_MAG_FILTER, C.NEAREST)
            raw.glBindTexture(C.TEXTURE_2D, 0)
            self._depth_texture = name
            raw.glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, C.TEXTURE_2D, name.value, 0)
        elif depth is not None:
            raise ValueError("gltwin: depth buffers are DEPTH_COMPONENT24 or DEPTH_COMPONENT32F")
        self.depth_format = depth
        status = raw.glCheckFramebufferStatus(GL_FRAMEBUFFER)
        if status != GL_FRAMEBUFFER_COMPLETE:
            raise RuntimeError(f"gltwin: framebuffer incomplete ({status:#x})")
        self.n_colors = len(colors)
        self.has_depth = depth is not None
        self.glo = fbo.value
        self.fbo = ctx.detect_framebuffer(fbo.value)

    def bind(self):
        """Bind for drawing with every colour attachment as a draw buffer (§17.4.1)."""
        raw = self.twin.raw
        raw.glBindFramebuffer(GL_FRAMEBUFFER, self.glo)
        bufs = (ctypes.c_uint * max(self.n_colors, 1))(
            *[GL_COLOR_ATTACHMENT0 + i for i in range(self.n_colors)])
        raw.glDrawBuffers(self.n_colors, bufs)

    def clear(self, color=(0.0, 0.0, 0.0, 0.0), depth=1.0, buffers=None, framebuffer_srgb=False):
        """glClear of every colour buffer and the depth buffer (§17.4.3), with GL_FRAMEBUFFER_SRGB
        enabled or not (§17.3.9: it applies to clears of sRGB attachments too)."""
        raw = self.twin.raw
        self.bind()
        (raw.glEnable if framebuffer_srgb else raw.glDisable)(GL_FRAMEBUFFER_SRGB)
        raw.glDisable(GL_SCISSOR_TEST)
        raw.glColorMask(1, 1, 1, 1)
        raw.glDepthMask(1)
        raw.glViewport(0, 0, self.width, self.height)
        self.fbo.clear(*[float(c) for c in color], depth=float(depth))

    def read_color(self, i=0):
        """Attachment i as (height, width, channels) of its format's dtype (as refrender's array),
        row 0 = bottom; the stored values (an sRGB attachment's encoded bytes)."""
        fmt = self._color_formats[i]
        comps, dtype, _ = _moderngl_spelling(fmt)
        data = self.fbo.read(components=comps, attachment=i, dtype=dtype)
        return np.frombuffer(data, fmt.dtype).reshape(self.height, self.width, comps).copy()

    @property
    def color(self):
        return [self.read_color(i) for i in range(self.n_colors)]

    @property
    def depth(self):
        """Like refrender's fb.depth: DEPTH24 as uint32 k (value k / (2^24 - 1)), DEPTH32F as
        float32 (glReadPixels with GL_FLOAT returns the stored values of a float buffer). The
        viewport is given: moderngl sizes a framebuffer without colour attachments (0, 0)."""
        full = (0, 0, self.width, self.height)
        if self.depth_format == C.DEPTH_COMPONENT32F:
            data = self.fbo.read(viewport=full, components=1, attachment=-1, dtype="f4")
            return np.frombuffer(data, np.float32).reshape(self.height, self.width).copy()
        data = self.fbo.read(viewport=full, components=1, attachment=-1, dtype="u4")
        return np.frombuffer(data, np.uint32).reshape(self.height, self.width) >> np.uint32(8)

    def read_depth(self):
        if self.depth_format == C.DEPTH_COMPONENT32F:
            return self.depth.astype(np.float64)
        return self.depth.astype(np.float64) / float(2 ** 24 - 1)


class GLTwin:
    """An EGL OpenGL (>= 4.3 core) context on Mesa llvmpipe, drawing like gl.draw_*."""

    def __init__(self):
        try:
            import moderngl
            self.ctx = moderngl.create_standalone_context(backend="egl", require=430)
            self.raw = _GL()
        except Exception as exc:  # noqa: BLE001 - any failure means "no GL here"
            raise GLUnavailable(f"no OpenGL 4.3 context through moderngl/EGL: {exc}") from exc
        self.ctx.gc_mode = "auto"
        self.renderer = self.ctx.info["GL_RENDERER"]
        self.version = self.ctx.info["GL_VERSION"]
        self.vendor = self.ctx.info.get("GL_VENDOR")
        self.subpixel_bits = self.ctx.info.get("GL_SUBPIXEL_BITS")
        # GL's initial DITHER is on; Mesa ignores it for 8-bit targets, refrender never
        # dithers (Mesa has no dither code for them): switch it off so nothing depends on it.
        self.raw.glDisable(GL_DITHER)
        self.raw.glDisable(GL_TEXTURE_CUBE_MAP_SEAMLESS)

    # -- objects ---------------------------------------------------------------
    def framebuffer(self, width, height, colors=(C.RGBA8,), depth=C.DEPTH_COMPONENT24):
        return TwinFramebuffer(self, width, height, colors, depth)

    def framebuffer_pair(self, width, height, colors=(C.RGBA8,), depth=None,
                         color=(0.0, 0.0, 0.0, 0.0), clear_depth=1.0, framebuffer_srgb=False):
        """(refrender gl.Framebuffer, its GL twin): same attachments, both cleared (with
        GL_FRAMEBUFFER_SRGB enabled or not)."""
        from refrender.raster import Framebuffer

        pair = (Framebuffer(width, height, colors=list(colors), depth=depth),
                self.framebuffer(width, height, colors, depth))
        for fb in pair:
            fb.clear(color=color, depth=clear_depth, framebuffer_srgb=framebuffer_srgb)
        return pair

    def texture(self, target, storage, internal_format=None, **parameters):
        tex = TwinTexture(self, target, storage, internal_format)
        if parameters:
            tex.set_parameters(**parameters)
        return tex

    def program(self, vertex, fragment, geometry=None):
        return self.ctx.program(vertex_shader=vertex, fragment_shader=fragment,
                                geometry_shader=geometry)

    def finish(self):
        self.ctx.finish()

    # -- draws -----------------------------------------------------------------
    def apply_state(self, fb, state):
        """Set GL's fixed-function state from a gl.State (enums are GL's own)."""
        raw = self.raw
        x, y, w, h = state.viewport if state.viewport is not None else (0, 0, fb.width, fb.height)
        raw.glViewport(int(x), int(y), int(w), int(h))
        raw.glDepthRange(float(state.depth_range[0]), float(state.depth_range[1]))
        (raw.glEnable if state.depth_test else raw.glDisable)(GL_DEPTH_TEST)
        raw.glDepthFunc(state.depth_func)
        raw.glDepthMask(1 if state.depth_mask else 0)
        (raw.glEnable if state.cull_face else raw.glDisable)(GL_CULL_FACE)
        raw.glCullFace(state.cull_mode)
        raw.glFrontFace(state.front_face)
        raw.glProvokingVertex(state.provoking_vertex)
        for i in range(fb.n_colors):
            on = state.blend[i] if isinstance(state.blend, list) and i < len(state.blend) \
                else (state.blend if not isinstance(state.blend, list) else False)
            (raw.glEnablei if on else raw.glDisablei)(GL_BLEND, i)
        raw.glBlendFunc(state.blend_src, state.blend_dst)
        raw.glBlendEquation(state.blend_equation)
        srgb = getattr(state, "framebuffer_srgb", False)
        (raw.glEnable if srgb else raw.glDisable)(GL_FRAMEBUFFER_SRGB)
        (raw.glEnable if getattr(state, "program_point_size", False) else raw.glDisable)(C.PROGRAM_POINT_SIZE)
        raw.glPointSize(float(getattr(state, "point_size", 1.0)))
        raw.glPointParameteri(C.POINT_SPRITE_COORD_ORIGIN, int(getattr(state, "point_sprite_coord_origin",
                                                                       C.UPPER_LEFT)))

    def upload(self, prog, attribs, indices=None):
        """Vertex (and index) buffers made once, for draws that repeat (benchmarks).

        Pass the result as `attribs` to draw_arrays / draw_elements (indices there are
        then ignored in favour of the uploaded ones): the draw then times only GL's work.
        """
        vao, buffers = self._vertex_array(prog, attribs, indices)
        return PreparedVertexArray(vao, buffers)

    def _vertex_array(self, prog, attribs, indices, instancing=(None, 1, 0)):
        ctx = self.ctx
        content, buffers = [], []
        locations = {}
        for name in prog:
            member = prog[name]
            if type(member).__name__ == "Attribute":
                locations[member.location] = name
        if attribs is not None:
            attribs = np.ascontiguousarray(attribs, dtype=np.float32)
            if attribs.ndim != 2:
                raise ValueError("gltwin: attribs must be (n_vertices, k) float32")
            for loc in range(0, (attribs.shape[1] + 3) // 4):
                if loc not in locations:
                    continue
                chunk = np.ascontiguousarray(attribs[:, 4 * loc: 4 * loc + 4])
                buf = ctx.buffer(chunk.tobytes())
                buffers.append(buf)
                content.append((buf, f"{chunk.shape[1]}f", locations[loc]))
        ibo = None
        if indices is not None:
            ibo = ctx.buffer(np.ascontiguousarray(indices, dtype=np.uint32).tobytes())
            buffers.append(ibo)
        vao = ctx.vertex_array(prog, content, index_buffer=ibo, index_element_size=4)
        self._bind_instance_arrays(vao, locations, 0 if attribs is None else (attribs.shape[1] + 3) // 4,
                                   instancing, buffers)
        return vao, buffers

    def _bind_instance_arrays(self, vao, locations, first_location, instancing, buffers):
        """instance_attribs array j at location first_location + j, with its divisor (§10.3.4)."""
        arrays, divisor, _ = instancing
        if arrays is None:
            return
        arrays = [arrays] if isinstance(arrays, np.ndarray) else list(arrays)
        divisors = [divisor] * len(arrays) if np.ndim(divisor) == 0 else list(divisor)
        for j, (array, d) in enumerate(zip(arrays, divisors)):
            array = np.ascontiguousarray(array, dtype=np.float32)
            array = array.reshape(len(array), -1)
            if array.shape[1] > 4:
                raise ValueError("gltwin: an instance_attribs array has at most 4 columns (one location)")
            if first_location + j not in locations:
                continue
            buf = self.ctx.buffer(array.tobytes())
            buffers.append(buf)
            vao.bind(first_location + j, "f", buf, f"{array.shape[1]}f", divisor=int(d))

    def _bind_inputs(self, prog, uniforms, textures):
        if uniforms is not None:
            items = uniforms.items() if isinstance(uniforms, dict) else (("u", uniforms),)
            for name, value in items:
                if name in prog:   # bytes as they are (typed by the caller), else float32
                    prog[name].write(value if isinstance(value, bytes)
                                     else np.ascontiguousarray(value, dtype=np.float32).tobytes())
        for unit, tex in enumerate(textures):
            tex.tex.use(location=unit)

    def draw_arrays(self, fb, state, prog, mode, first, count, attribs=None, uniforms=None,
                    textures=(), instance_count=1, instance_attribs=None, divisor=1, base_instance=0):
        """glDrawArraysInstancedBaseInstance(mode, first, count, instance_count, base_instance)
        (§10.4, §10.5), instance_attribs with glVertexAttribDivisor's divisor (§10.3.4)."""
        self._draw(fb, state, prog, mode, first, count, None, attribs, uniforms, textures,
                   instance_count, (instance_attribs, divisor, base_instance))

    def draw_elements(self, fb, state, prog, mode, indices, attribs=None, uniforms=None,
                      textures=(), instance_count=1, instance_attribs=None, divisor=1, base_instance=0):
        """glDrawElementsInstancedBaseInstance(mode, len(indices), UNSIGNED_INT, ...) (§10.4, §10.5)."""
        self._draw(fb, state, prog, mode, 0, len(indices), indices, attribs, uniforms,
                   textures, instance_count, (instance_attribs, divisor, base_instance))

    def _draw(self, fb, state, prog, mode, first, count, indices, attribs, uniforms,
              textures, instance_count, instancing=(None, 1, 0)):
        fb.bind()
        self.apply_state(fb, state)
        self._bind_inputs(prog, uniforms, textures)
        if isinstance(attribs, PreparedVertexArray):
            attribs.vao.render(mode, vertices=int(count), first=int(first),
                               instances=int(instance_count))
            return
        vao, buffers = self._vertex_array(prog, attribs, indices, instancing)
        base_instance = int(instancing[2])
        if base_instance:   # DrawArraysIndirectCommand / DrawElementsIndirectCommand (§10.4)
            command = ((count, instance_count, first, base_instance) if indices is None
                       else (count, instance_count, 0, 0, base_instance))
            buffers.append(self.ctx.buffer(np.array(command, np.uint32).tobytes()))
            vao.render_indirect(buffers[-1], mode, count=1)
        else:
            vao.render(mode, vertices=int(count), first=int(first), instances=int(instance_count))
        vao.release()
        for buf in buffers:
            buf.release()


class PreparedVertexArray:
    """A vertex array object with its buffers already in GL memory (GLTwin.upload)."""

    def __init__(self, vao, buffers):
        self.vao, self.buffers = vao, buffers
