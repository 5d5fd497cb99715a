"""A program's interface, declared once (GL 4.3 §7.3.1 program interfaces; GLSL 4.30
§4.3.4 inputs, §4.3.5 uniforms, §4.3.6 outputs, §4.5 interpolation qualifiers).

As the dEQP reference renderer's shaders declare their varyings
(``VertexVaryingInfo``), a program built on refrender.raster can declare what
crosses each stage boundary, by name and GLSL type:

    FINAL = Interface(
        attributes=[Var("position", "vec2")],
        uniforms=[Var("mv", "mat4"), Var("size", "vec2"), Var("terms", "int")],
        samplers=[Var("gColor", "samplerCube"), Var("caustics", "sampler3D")],
        outputs=[Var("fragColor", "vec4")])

Everything that the emulator and a GLSL twin need is derived from it, never
written twice:
- the float offset of each uniform in the shader's uniform array
  (``FINAL.uniform("size")``) and the packing of a dict of values into that array
  (``FINAL.pack_uniforms({...})``): uniforms are laid out in declaration order,
  tightly (a vec3 takes 3 floats, a mat4 16, column-major as glUniformMatrix4fv);
  an ``int`` travels as the float32 of its value (exact, checked to |v| < 2^24);
- the offset of each varying in a stage's ``out`` / ``inputs`` rows
  (``IFACE.varying("vNormal")``), the float counts ``n_vs_out`` / ``n_gs_out`` and the
  per-float interpolation tuple that ``Program`` takes;
- each attribute's first column in the attribute rows, and each per-instance attribute's
  (``instance_attributes``, GL 4.3 §10.3.4 / §10.5: fetched per instance, the divisor being
  the draw's) in the vertex shader's per-instance row (``IFACE.instance_attribute("off")``);
- the texture unit of each sampler (its index in the draw's ``textures`` tuple and
  its ``layout(binding = i)``);
- the GLSL declarations of every stage (``glsl_declarations("fragment")``), with
  the same names, types, qualifiers, locations and bindings.

Built-in variables (GLSL 4.30 §7.1) are declared by their GLSL names and never appear in
the GLSL declarations: ``Var("gl_PointSize", "float")`` among ``vertex_out`` is the float the
vertex shader writes as the point size (PROGRAM_POINT_SIZE, GL 4.3 §14.4; it travels on
as a fragment input the shader may ignore), and ``fragment_in=[Var("gl_PointCoord", "vec2")]``
gives the fragment shader gl_PointCoord as its two inputs after the varyings
(``IFACE.varying("gl_PointCoord")``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from refrender.errors import UserError
from refrender.raster import constants as C

FLOATS = {"float": 1, "int": 1, "vec2": 2, "vec3": 3, "vec4": 4, "mat4": 16}
SAMPLERS = ("sampler2D", "sampler3D", "samplerCube", "sampler2DArray")
QUALIFIER_GLSL = {C.SMOOTH: "smooth", C.FLAT: "flat", C.NOPERSPECTIVE: "noperspective"}
INT_EXACT = 2 ** 24
FRAGMENT_BUILTINS = {"gl_PointCoord": "vec2"}     # the fragment_in a program may declare


@dataclass(frozen=True)
class Var:
    """One declared variable: a GLSL name and type, an interpolation qualifier (varyings),
    an array length (uniforms; None = set when the program is built, last uniform only)."""
    name: str
    type: str
    qualifier: int = C.SMOOTH
    count: int | None = 1
    comment: str = ""

    @property
    def floats(self) -> int:
        return FLOATS[self.type]


def _offsets(variables, what):
    table, at = {}, 0
    for i, v in enumerate(variables):
        if v.type not in FLOATS:
            raise UserError(f"raster Interface: {what} {v.name!r} has type {v.type!r}; expected one "
                            f"of {', '.join(FLOATS)}")
        if v.name in table:
            raise UserError(f"raster Interface: {what} {v.name!r} is declared twice")
        if v.count is None and i != len(variables) - 1:
            raise UserError(f"raster Interface: {what} {v.name!r} has a run-time length; only the "
                            "last one may")
        table[v.name] = at
        at += v.floats * (v.count or 0)
    return table, at


class Interface:
    """The declared interface of one program (module doc)."""

    def __init__(self, attributes=(), uniforms=(), samplers=(), vertex_out=(), geometry_out=(),
                 outputs=(), geometry_max_vertices=0, fragment_in=(), instance_attributes=()):
        self.attributes = tuple(attributes)
        self.instance_attributes = tuple(instance_attributes)
        self.uniforms = tuple(uniforms)
        self.samplers = tuple(samplers)
        self.vertex_out = tuple(vertex_out)
        self.geometry_out = tuple(geometry_out)
        self.outputs = tuple(outputs)
        self.geometry_max_vertices = int(geometry_max_vertices)
        self._attribute, self.n_attribute_floats = _offsets(self.attributes, "attribute")
        self._instance_attribute, self.n_instance_floats = _offsets(self.instance_attributes,
                                                                    "instance attribute")
        both = {a.name for a in self.attributes} & set(self._instance_attribute)
        if both:
            raise UserError(f"raster Interface: {sorted(both)} declared as attribute and instance attribute")
        self._uniform, self.n_uniform_floats = _offsets(self.uniforms, "uniform")
        self._vertex_out, self.n_vs_out = _offsets(self.vertex_out, "vertex output")
        self._geometry_out, self.n_gs_out = _offsets(self.geometry_out, "geometry output")
        for s in self.samplers:
            if s.type not in SAMPLERS:
                raise UserError(f"raster Interface: sampler {s.name!r} has type {s.type!r}; expected "
                                f"one of {', '.join(SAMPLERS)}")
        for o in self.outputs:
            if o.type != "vec4":
                raise UserError(f"raster Interface: output {o.name!r} must be a vec4")
        self.fragment_in = tuple(fragment_in)
        for b in self.fragment_in:
            if FRAGMENT_BUILTINS.get(b.name) != b.type:
                raise UserError(f"raster Interface: fragment_in {b.name!r} ({b.type}); the built-in inputs "
                                f"are {', '.join(f'{n} ({t})' for n, t in FRAGMENT_BUILTINS.items())}")
        if any(v.name == "gl_PointSize" and v.type != "float" for v in self.vertex_out):
            raise UserError("raster Interface: vertex output 'gl_PointSize' must be a float")

    # --- built-ins (GLSL 4.30 §7.1) -----------------------------------------------------
    @property
    def point_size_output(self) -> int:
        """Index of gl_PointSize among the vertex shader's outputs (after gl_Position), or -1."""
        return self._vertex_out.get("gl_PointSize", -1)

    @property
    def reads_point_coord(self) -> bool:
        """Whether the fragment shader reads gl_PointCoord (its two inputs after the varyings)."""
        return any(b.name == "gl_PointCoord" for b in self.fragment_in)

    # --- offsets ------------------------------------------------------------------------
    def uniform(self, name: str) -> int:
        """Offset of uniform ``name`` in the uniform array."""
        return self._uniform[name]

    def attribute(self, name: str) -> int:
        """First column of attribute ``name`` in an attribute row."""
        return self._attribute[name]

    def instance_attribute(self, name: str) -> int:
        """First column of per-instance attribute ``name`` in the vertex shader's per-instance row."""
        return self._instance_attribute[name]

    def varying(self, name: str) -> int:
        """Offset of varying ``name`` among the fragment shader's inputs (the geometry
        shader's outputs when there is one, else the vertex shader's), after gl_Position
        in a vertex row (add 4 for the `out` array of the stage that writes it)."""
        table = self._geometry_out if self.geometry_out else self._vertex_out
        if name == "gl_PointCoord" and self.reads_point_coord:
            return self.n_gs_out if self.geometry_out else self.n_vs_out
        return table[name]

    def fragment_inputs(self, values) -> dict:
        """The fragment shader's inputs (one fragment's floats, in `varying` order) by name:
        {name: tuple of its floats} (a float is a 1-tuple)."""
        last = self.geometry_out if self.geometry_out else self.vertex_out
        table = self._geometry_out if self.geometry_out else self._vertex_out
        return {v.name: tuple(values[table[v.name]:table[v.name] + v.floats * v.count]) for v in last}

    def vertex_output(self, name: str) -> int:
        """Offset of vertex output ``name`` after gl_Position (the GS reads it at 4 + this)."""
        return self._vertex_out[name]

    def unit(self, name: str) -> int:
        """Texture unit (index in the draw's ``textures`` tuple) of sampler ``name``."""
        return [s.name for s in self.samplers].index(name)

    @property
    def interpolation(self) -> tuple:
        """One qualifier per fragment-input float, as Program takes it."""
        last = self.geometry_out if self.geometry_out else self.vertex_out
        return tuple(q for v in last for q in (v.qualifier,) * (v.floats * v.count))

    @property
    def n_outputs(self) -> int:
        return max(len(self.outputs), 1)

    # --- uniform packing ----------------------------------------------------------------
    def pack_uniforms(self, values: dict) -> np.ndarray:
        """The float32 uniform array of ``values`` (name -> scalar, sequence or matrix).

        Every declared uniform must be given; a mat4 is a 4x4 (row-major numpy, column
        vectors) and is stored column-major. A run-time-length array takes its length from
        its value."""
        missing = [u.name for u in self.uniforms if u.name not in values]
        unknown = sorted(set(values) - {u.name for u in self.uniforms})
        if missing or unknown:
            raise UserError(f"raster Interface.pack_uniforms: missing {missing}, unknown {unknown}")
        parts = []
        for u in self.uniforms:
            value = np.asarray(values[u.name], np.float64)
            if u.type == "mat4":
                value = np.asarray(values[u.name], np.float32).reshape(-1, 4, 4).transpose(0, 2, 1)
            flat = np.asarray(value, np.float32).reshape(-1)
            if u.type == "int" and (np.any(np.abs(value) >= INT_EXACT) or np.any(value != np.round(value))):
                raise UserError(f"raster Interface.pack_uniforms: int uniform {u.name}={values[u.name]!r} "
                                f"must be a whole number below 2^24 in magnitude")
            expected = u.floats * u.count if u.count is not None else None
            if (expected is not None and flat.size != expected) or \
                    (expected is None and flat.size % u.floats):
                raise UserError(f"raster Interface.pack_uniforms: {u.name} has {flat.size} floats; "
                                f"expected {expected or f'a multiple of {u.floats}'} ({u.type})")
            parts.append(flat)
        return np.concatenate(parts) if parts else np.zeros(1, np.float32)

    # --- GLSL --------------------------------------------------------------------------
    def glsl_declarations(self, stage: str, array_sizes=None) -> str:
        """The declarations a GLSL 4.30 twin of ``stage`` ('vertex', 'geometry', 'fragment')
        starts with: its inputs, outputs, the uniforms and samplers (every stage sees all of
        them). ``array_sizes`` gives the length of run-time-length uniform arrays."""
        array_sizes = array_sizes or {}
        lines = []
        if stage == "vertex":
            # per-instance attributes are ordinary inputs: the divisor is API state (§10.3.4)
            lines += [f"layout(location = {i}) in {a.type} {a.name};"
                      for i, a in enumerate(self.attributes + self.instance_attributes)]
            lines += [_varying("out", v) for v in self.vertex_out]
        elif stage == "geometry":
            lines += ["layout(points) in;",
                      f"layout(triangle_strip, max_vertices = {self.geometry_max_vertices}) out;"]
            lines += [_varying("in", v, "[]") for v in self.vertex_out]
            lines += [_varying("out", v) for v in self.geometry_out]
        elif stage == "fragment":
            lines += [_varying("in", v) for v in (self.geometry_out or self.vertex_out)]
            lines += [f"layout(location = {i}) out vec4 {o.name};" for i, o in enumerate(self.outputs)]
        else:
            raise ValueError(f"stage {stage!r}")
        for u in self.uniforms:
            n = u.count if u.count is not None else array_sizes[u.name]
            suffix = f"[{n}]" if u.count != 1 else ""
            lines.append(f"uniform {u.type} {u.name}{suffix};" + (f"  // {u.comment}" if u.comment else ""))
        lines += [f"layout(binding = {i}) uniform {s.type} {s.name};" + (f"  // {s.comment}" if s.comment else "")
                  for i, s in enumerate(self.samplers)]
        return "\n".join(lines) + "\n"


def _varying(direction, v, suffix=""):
    if v.name.startswith("gl_"):
        return f"// {v.name}: built-in"
    qualifier = QUALIFIER_GLSL[v.qualifier]
    text = f"{qualifier} {direction} {v.type} {v.name}{suffix};"
    return text + (f"  // {v.comment}" if v.comment else "")
