// refrender's scene ported to WebGL2 / GLSL ES 3.00: every stage of the exchange layout
// (docs/porting.md, "The WebGL2 port"), from the public formats only: the asset bundle
// (assets.json + assets.npz, docs/assets.md) and one frame's inputs (frame_K.json +
// frame_K.npz, docs/porting.md "Per-frame inputs").
//
//   import { loadBundle, loadInputs, loadShaders, renderRun } from "./port.js";
//   const bundle = await loadBundle("bundle/");            // fetches assets.json, assets.npz
//   const inputs = await loadInputs("inputs/", 10);        // frame_00010.json, frame_00010.npz
//   const shaders = await loadShaders("shaders/");         // the ES 3.00 files, by name
//   const out = await renderRun(gl, bundle, inputs, 48, stageNames(), { shaders });
//   // out["gbuffer/posx/color"]: Uint8Array, out["frame"]: Uint8Array (upright) ...
//
// renderRun returns {stage name: TypedArray} in the exchange layout's orientation: cube
// faces as read back (row 0 = t = 0), window images upright (row 0 = top). Colour stages
// are Uint8Array (N * N * 4), positions Float32Array (N * N * 4). WebGL2 cannot read a
// depth buffer, so each depth stage is a Float32Array (N * N) of what texelFetch of the
// face's DEPTH_COMPONENT24 texture returns, and two more entries hold a calibration of
// that conversion: "calibration/depth24_k" (Uint32Array of DEPTH24 integers k, uploaded
// into a DEPTH_COMPONENT24 texture) and "calibration/depth24_value" (Float32Array, what
// texelFetch returns for each). The integer of each depth texel is then the calibrated k
// whose value has the same bits, else round(value * (2^24 - 1)) in float64: see
// depth24_from_float in refrender/port/webgl/driver.py.
//
// Nothing here touches the page: it runs in the headless harness (harness.html) and in
// any page that has a WebGL2 context.

export const FACES = ["posx", "negx", "posy", "negy", "posz", "negz"];
export const ATTACHMENTS = ["color", "normal", "position", "depth"];
export const FINAL_STAGES = ["albedo", "lit", "caustics", "surface", "fog", "all"];
export const ANIMATED_OBJECTS = ["seaweed", "bubbles", "rays", "fish", "snow"];

// The GLSL ES 3.00 files of each program, libraries first (the files of shaders/). ES 3.00
// has no geometry shader: bubble.vert and ray.vert do what the GLSL 4.30 port's vertex and
// geometry shaders do, for an instanced 4-vertex TRIANGLE_STRIP per point. Snow is drawn as
// POINTS (no geometry shader: gl_PointSize and gl_PointCoord).
export const PROGRAM_FILES = {
  sea: { vertex: ["terrain.vert"], fragment: ["gbuffer.glsl", "sea.frag"] },
  sand: { vertex: ["terrain.vert"], fragment: ["gbuffer.glsl", "sand.frag"] },
  rock: { vertex: ["rock.vert"], fragment: ["gbuffer.glsl", "rock.frag"] },
  final: { vertex: ["final.vert"], fragment: ["fog.glsl", "final.frag"] },
  seaweed: { vertex: ["seaweed.vert"], fragment: ["fog.glsl", "occlusion.glsl", "animated.glsl", "seaweed.frag"] },
  bubble: { vertex: ["bubble.vert"], fragment: ["fog.glsl", "occlusion.glsl", "animated.glsl", "bubble.frag"] },
  ray: { vertex: ["ray.vert"], fragment: ["fog.glsl", "occlusion.glsl", "animated.glsl", "border.glsl", "ray.frag"] },
  fish: { vertex: ["fish.vert"], fragment: ["fog.glsl", "occlusion.glsl", "fish.frag"] },
  snow: { vertex: ["snow.vert"], fragment: ["fog.glsl", "occlusion.glsl", "animated.glsl", "snow.frag"] },
};
export const DEPTH_FILES = ["depth.frag"];

export function shaderFiles() {
  const names = new Set(DEPTH_FILES);
  for (const p of Object.values(PROGRAM_FILES)) for (const files of Object.values(p)) files.forEach((f) => names.add(f));
  return [...names].sort();
}

// Every stage name in the layout's order (as refrender.port.layout.stages()).
export function stageNames() {
  const out = [];
  for (const face of FACES) for (const a of ATTACHMENTS) out.push(`gbuffer/${face}/${a}`);
  for (const s of FINAL_STAGES) out.push(`final/${s}`);
  for (const o of ANIMATED_OBJECTS) out.push(`animated/${o}`);
  out.push("frame");
  return out;
}

export class PortError extends Error {}

// ------------------------------------------------------------------ npz (zip + npy) reading

async function inflateRaw(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate-raw"));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

const DTYPES = { "<f4": Float32Array, "<u4": Uint32Array, "|u1": Uint8Array, "<i4": Int32Array };

// One NPY v1/v2/v3 file (numpy.lib.format) -> {dtype, shape, data}.
export function readNpy(bytes, name = "array") {
  const magic = [0x93, 0x4e, 0x55, 0x4d, 0x50, 0x59];
  if (bytes.length < 10 || magic.some((b, i) => bytes[i] !== b)) throw new PortError(`${name}: not an NPY file`);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const major = bytes[6];
  const headerLength = major === 1 ? view.getUint16(8, true) : view.getUint32(8, true);
  const start = major === 1 ? 10 : 12;
  const header = new TextDecoder("latin1").decode(bytes.subarray(start, start + headerLength));
  const descr = /'descr':\s*'([^']+)'/.exec(header);
  const fortran = /'fortran_order':\s*(True|False)/.exec(header);
  const shape = /'shape':\s*\(([^)]*)\)/.exec(header);
  if (!descr || !fortran || !shape) throw new PortError(`${name}: NPY header not understood: ${header}`);
  if (fortran[1] === "True") throw new PortError(`${name}: Fortran-order NPY data is not supported`);
  const Type = DTYPES[descr[1]];
  if (!Type) throw new PortError(`${name}: dtype ${descr[1]} is not one of ${Object.keys(DTYPES).join(", ")}`);
  const dims = shape[1].split(",").map((s) => s.trim()).filter((s) => s !== "").map(Number);
  const count = dims.reduce((a, b) => a * b, 1);
  const body = bytes.slice(start + headerLength, start + headerLength + count * Type.BYTES_PER_ELEMENT);
  if (body.length !== count * Type.BYTES_PER_ELEMENT) throw new PortError(`${name}: NPY data is truncated`);
  return { dtype: descr[1], shape: dims, data: new Type(body.buffer) };
}

// An .npz (a zip of .npy members, stored or deflated) -> {key: {dtype, shape, data}}.
export async function readNpz(buffer, name = "npz") {
  const bytes = new Uint8Array(buffer);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let eocd = -1;
  for (let i = bytes.length - 22; i >= Math.max(0, bytes.length - 22 - 65535); i--) {
    if (view.getUint32(i, true) === 0x06054b50) { eocd = i; break; }
  }
  if (eocd < 0) throw new PortError(`${name}: not a zip file`);
  const entries = view.getUint16(eocd + 10, true);
  let at = view.getUint32(eocd + 16, true);
  const out = {};
  for (let e = 0; e < entries; e++) {
    if (view.getUint32(at, true) !== 0x02014b50) throw new PortError(`${name}: bad zip central directory`);
    const method = view.getUint16(at + 10, true);
    const size = view.getUint32(at + 20, true);
    const nameLength = view.getUint16(at + 28, true);
    const extraLength = view.getUint16(at + 30, true);
    const commentLength = view.getUint16(at + 32, true);
    const local = view.getUint32(at + 42, true);
    const member = new TextDecoder().decode(bytes.subarray(at + 46, at + 46 + nameLength));
    at += 46 + nameLength + extraLength + commentLength;
    const dataStart = local + 30 + view.getUint16(local + 26, true) + view.getUint16(local + 28, true);
    const raw = bytes.subarray(dataStart, dataStart + size);
    let data;
    if (method === 0) data = raw;
    else if (method === 8) data = await inflateRaw(raw);
    else throw new PortError(`${name}: member ${member} uses zip method ${method} (only stored and deflate)`);
    out[member.replace(/\.npy$/, "")] = readNpy(data, `${name}:${member}`);
  }
  return out;
}

async function fetchOk(url, kind) {
  const response = await fetch(url);
  if (!response.ok) throw new PortError(`${url}: HTTP ${response.status} (${kind})`);
  return response;
}

// The bundle at base (a URL ending in /): {manifest, arrays}.
export async function loadBundle(base) {
  const manifest = await (await fetchOk(base + "assets.json", "the bundle's manifest")).json();
  const arrays = await readNpz(await (await fetchOk(base + "assets.npz", "the bundle's arrays")).arrayBuffer(),
                               "assets.npz");
  return { manifest, arrays };
}

// One frame's inputs at base: {doc, arrays}.
export async function loadInputs(base, frame) {
  const stem = `frame_${String(frame).padStart(5, "0")}`;
  const doc = await (await fetchOk(`${base}${stem}.json`, "the frame's uniforms")).json();
  const arrays = await readNpz(await (await fetchOk(`${base}${stem}.npz`, "the frame's buffers")).arrayBuffer(),
                               `${stem}.npz`);
  return { doc, arrays };
}

// The ES 3.00 files at base: {name: text}.
export async function loadShaders(base) {
  const out = {};
  for (const name of shaderFiles()) out[name] = await (await fetchOk(base + name, "an ES 3.00 shader file")).text();
  return out;
}

// --------------------------------------------------------------------------- GL info

export function glInfo(gl) {
  const debug = gl.getExtension("WEBGL_debug_renderer_info");
  return {
    GL_RENDERER: debug ? gl.getParameter(debug.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
    GL_VERSION: gl.getParameter(gl.VERSION),
    GL_VENDOR: debug ? gl.getParameter(debug.UNMASKED_VENDOR_WEBGL) : gl.getParameter(gl.VENDOR),
    GL_SUBPIXEL_BITS: gl.getParameter(gl.SUBPIXEL_BITS),
  };
}

// --------------------------------------------------------------------------- shaders

const HEADER = ["#version 300 es", "precision highp float;", "precision highp int;", "precision highp sampler2D;",
                "precision highp sampler3D;", "precision highp samplerCube;", "precision highp sampler2DArray;"];

function declarations(iface, stage, arraySizes) {
  const lines = [];
  // built-ins (gl_PointSize) are never declared
  const varyings = (iface.geometry_out && iface.geometry_out.length ? iface.geometry_out : iface.vertex_out)
    .filter((v) => !v.name.startsWith("gl_"));
  if (stage === "vertex") {
    [...iface.attributes, ...(iface.instance_attributes || [])].forEach(
      (a, i) => lines.push(`layout(location = ${i}) in ${a.type} ${a.name};`));
    varyings.forEach((v) => lines.push(`${v.qualifier} out ${v.type} ${v.name};`));
  } else {
    varyings.forEach((v) => lines.push(`${v.qualifier} in ${v.type} ${v.name};`));
    iface.outputs.forEach((o, i) => lines.push(`layout(location = ${i}) out ${o.type} ${o.name};`));
  }
  for (const u of iface.uniforms) {
    const n = u.count === null ? `[${Math.max(arraySizes[u.name] || 1, 1)}]` : (u.count > 1 ? `[${u.count}]` : "");
    lines.push(`uniform ${u.type} ${u.name}${n};`);
  }
  for (const s of iface.samplers) lines.push(`uniform ${s.type} ${s.name};`);   // units set from JS
  return lines;
}

// The complete ES 3.00 source of one stage, and where each file starts (for the log).
export function composeSource(program, stage, iface, shaders, arraySizes = {}) {
  const lines = [...HEADER, `// refrender WebGL2 port, program '${program}', ${stage} shader`];
  if (iface) lines.push(...declarations(iface, stage, arraySizes));
  const starts = [];
  const files = iface ? PROGRAM_FILES[program][stage] : DEPTH_FILES;
  for (const name of files) {
    if (!(name in shaders)) throw new PortError(`${name}: no such ES 3.00 shader file`);
    lines.push(`// ---- ${name}`);
    starts.push([lines.length, name]);
    lines.push(...shaders[name].replace(/\n$/, "").split("\n"));
  }
  return { source: lines.join("\n"), starts };
}

function compileError(program, stage, composed, log) {
  const locate = (n) => {
    for (let i = composed.starts.length - 1; i >= 0; i--) {
      const [first, name] = composed.starts[i];
      if (n > first) return `${name}:${n - first}`;
    }
    return `(declarations generated from the program's interface):${n}`;
  };
  const out = [];
  for (const m of log.matchAll(/^\s*ERROR:\s*\d+:(\d+):\s*(.*)$/gm)) out.push(`${locate(Number(m[1]))}: error: ${m[2].trim()}`);
  const detail = out.length ? out.join("; ") : log.trim().split("\n").pop();
  return new PortError(`program '${program}', ${stage} shader does not compile on this WebGL: ${detail}`);
}

function buildProgram(gl, name, composedVertex, composedFragment) {
  const prog = gl.createProgram();
  const shaders = [];
  for (const [type, stage, composed] of [[gl.VERTEX_SHADER, "vertex", composedVertex],
                                         [gl.FRAGMENT_SHADER, "fragment", composedFragment]]) {
    const sh = gl.createShader(type);
    gl.shaderSource(sh, composed.source);
    gl.compileShader(sh);
    if (!gl.getShaderParameter(sh, gl.COMPILE_STATUS)) throw compileError(name, stage, composed, gl.getShaderInfoLog(sh) || "");
    gl.attachShader(prog, sh);
    shaders.push(sh);
  }
  gl.linkProgram(prog);
  if (!gl.getProgramParameter(prog, gl.LINK_STATUS)) {
    throw new PortError(`program '${name}' does not link on this WebGL: ${(gl.getProgramInfoLog(prog) || "").trim()}`);
  }
  shaders.forEach((sh) => gl.deleteShader(sh));
  return prog;
}

// --------------------------------------------------------------------------- the port

const FLOATS = { float: 1, vec2: 2, vec3: 3, vec4: 4 };
const CLAMP_TO_BORDER = "CLAMP_TO_BORDER";

class Port {
  constructor(gl, bundle, inputs, shaders, size) {
    this.gl = gl;
    this.manifest = bundle.manifest;
    this.arrays = bundle.arrays;
    this.inputs = inputs;
    this.shaders = shaders;
    this.n = size;
    this.entries = Object.fromEntries(this.manifest.arrays.map((a) => [a.name, a]));
    this.programs = {};
    this.textures = {};
    this.buffers = {};
    if (!gl.getExtension("EXT_color_buffer_float")) {
      throw new PortError("this WebGL2 has no EXT_color_buffer_float: the G-buffer's RGBA32F positions cannot be rendered");
    }
    // GL state the reference port sets beyond the draw table (refrender/port/twin.py): no
    // dithering. TEXTURE_CUBE_MAP_SEAMLESS cannot be switched off in ES 3.0 (always on):
    // harmless, the G-buffer cube maps are sampled with NEAREST (docs/porting.md).
    gl.disable(gl.DITHER);
    gl.disable(gl.SCISSOR_TEST);
    gl.disable(gl.STENCIL_TEST);
    gl.disable(gl.SAMPLE_ALPHA_TO_COVERAGE);
    gl.disable(gl.SAMPLE_COVERAGE);
    gl.disable(gl.POLYGON_OFFSET_FILL);
    gl.colorMask(true, true, true, true);
    gl.depthRange(0, 1);
    gl.pixelStorei(gl.UNPACK_ALIGNMENT, 1);
    gl.pixelStorei(gl.PACK_ALIGNMENT, 1);
    gl.pixelStorei(gl.UNPACK_FLIP_Y_WEBGL, false);
    gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
    const generators = inputs.doc.uniforms.animated.bubbles.generators;
    this.arraySizes = { generators: generators ? generators.count : 1 };
    for (const name of Object.keys(PROGRAM_FILES)) this.program(name);
    this.depthProgram = buildProgram(gl, "depth read-back",
      composeSource("final", "vertex", this.manifest.programs.final, shaders),
      composeSource("depth", "fragment", null, shaders));
  }

  array(key, what) {
    const a = this.arrays[key];
    if (!a) throw new PortError(`assets.npz: no member ${key} (${what})`);
    return a;
  }

  program(name) {
    if (!this.programs[name]) {
      const iface = this.manifest.programs[name];
      if (!iface) throw new PortError(`assets.json: no program '${name}'`);
      const gl = this.gl;
      this.programs[name] = buildProgram(gl, name, composeSource(name, "vertex", iface, this.shaders, this.arraySizes),
                                         composeSource(name, "fragment", iface, this.shaders, this.arraySizes));
    }
    return this.programs[name];
  }

  texture(name) {
    if (this.textures[name]) return this.textures[name];
    const gl = this.gl;
    const entry = this.entries[name];
    if (!entry || entry.kind !== "texture") throw new PortError(`assets.json: no texture '${name}'`);
    const a = this.array(entry.npz_key, `texture ${name}`);
    const [layers, h, w] = entry.shape;
    const fmt = { RGBA8: [gl.RGBA8, gl.UNSIGNED_BYTE], RGBA32F: [gl.RGBA32F, gl.FLOAT] }[entry.internal_format];
    if (!fmt) throw new PortError(`assets.json: texture ${name}: internal format ${entry.internal_format} is not RGBA8 or RGBA32F`);
    const target = { "3D": gl.TEXTURE_3D, "2D_ARRAY": gl.TEXTURE_2D_ARRAY }[entry.target] || gl.TEXTURE_2D;
    const tex = gl.createTexture();
    gl.bindTexture(target, tex);
    if (target !== gl.TEXTURE_2D) gl.texImage3D(target, 0, fmt[0], w, h, layers, 0, gl.RGBA, fmt[1], a.data);
    else gl.texImage2D(target, 0, fmt[0], w, h, 0, gl.RGBA, fmt[1], a.data);
    gl.texParameteri(target, gl.TEXTURE_MIN_FILTER, gl[entry.min_filter]);
    gl.texParameteri(target, gl.TEXTURE_MAG_FILTER, gl[entry.mag_filter]);
    let border = null;
    for (const [pname, key] of [[gl.TEXTURE_WRAP_S, "wrap_s"], [gl.TEXTURE_WRAP_T, "wrap_t"], [gl.TEXTURE_WRAP_R, "wrap_r"]]) {
      if (entry[key] === CLAMP_TO_BORDER) {
        // WebGL2 has no CLAMP_TO_BORDER: the program's shader emulates it with texelFetch
        // (border.glsl), for which the wrap mode set here does not matter.
        border = new Float32Array(entry.border_color.map((c) => Math.min(Math.max(c, 0), 1)));
        gl.texParameteri(target, pname, gl.CLAMP_TO_EDGE);
      } else {
        gl.texParameteri(target, pname, gl[entry[key]]);
      }
    }
    this.textures[name] = { tex, target, border, name };
    return this.textures[name];
  }

  vertexBuffer(key, rows, repeat = 1) {
    const id = `${key}*${repeat}`;
    if (!this.buffers[id]) {
      const gl = this.gl;
      let data = rows.data;
      if (repeat > 1) {
        data = new Float32Array(rows.data.length * repeat);
        for (let r = 0; r < repeat; r++) data.set(rows.data, r * rows.data.length);
      }
      const buf = gl.createBuffer();
      gl.bindBuffer(gl.ARRAY_BUFFER, buf);
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      this.buffers[id] = buf;
    }
    return this.buffers[id];
  }

  indexBuffer(key, indices) {
    if (!this.buffers[key]) {
      const gl = this.gl;
      const buf = gl.createBuffer();
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, buf);
      gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, indices.data, gl.STATIC_DRAW);
      this.buffers[key] = buf;
    }
    return this.buffers[key];
  }

  applyState(state) {
    const gl = this.gl;
    (state.depth_test ? gl.enable : gl.disable).call(gl, gl.DEPTH_TEST);
    gl.depthFunc(gl[state.depth_func]);
    gl.depthMask(!!state.depth_mask);
    (state.cull_face ? gl.enable : gl.disable).call(gl, gl.CULL_FACE);
    gl.cullFace(gl[state.cull_mode]);
    gl.frontFace(gl[state.front_face]);
    (state.blend ? gl.enable : gl.disable).call(gl, gl.BLEND);
    gl.blendFunc(gl[state.blend_src], gl[state.blend_dst]);
    gl.blendEquation(gl[state.blend_equation]);
    if (state.provoking_vertex !== "LAST_VERTEX_CONVENTION") {
      throw new PortError(`a draw asks for ${state.provoking_vertex}: OpenGL ES 3.0 always uses the last vertex`);
    }
    if (state.point_sprite_coord_origin && state.point_sprite_coord_origin !== "UPPER_LEFT") {
      throw new PortError(`a draw asks for ${state.point_sprite_coord_origin}: OpenGL ES 3.0's gl_PointCoord is always UPPER_LEFT`);
    }
  }

  setUniforms(prog, values, overrides = {}) {
    const gl = this.gl;
    for (const [name, u] of Object.entries(values)) {
      const loc = gl.getUniformLocation(prog, name);
      if (loc === null) continue;    // not used by this program's shaders
      const data = name in overrides ? [overrides[name]] : u.data;
      if (u.type === "int") gl.uniform1iv(loc, new Int32Array(data));
      else if (u.type === "mat4") gl.uniformMatrix4fv(loc, false, new Float32Array(data));
      else gl[`uniform${FLOATS[u.type]}fv`](loc, new Float32Array(data));
    }
  }

  bindTextures(name, prog, iface, textures, gbuffer) {
    const gl = this.gl;
    iface.samplers.forEach((s, unit) => {
      const ref = textures[unit];
      let t;
      if (ref.startsWith("gbuffer:")) t = { tex: gbuffer[ref.slice(8)], target: gl.TEXTURE_CUBE_MAP, border: null };
      else t = this.texture(ref);
      gl.activeTexture(gl.TEXTURE0 + unit);
      gl.bindTexture(t.target, t.tex);
      const loc = gl.getUniformLocation(prog, s.name);
      if (loc !== null) gl.uniform1i(loc, unit);
      if (t.border) {
        const bloc = gl.getUniformLocation(prog, `${s.name}Border`);
        if (bloc === null) {
          throw new PortError(`texture '${ref}' is CLAMP_TO_BORDER, which WebGL2 lacks, but program '${name}' does `
                              + `not emulate it (no uniform ${s.name}Border: see border.glsl)`);
        }
        gl.uniform4fv(bloc, t.border);
      }
    });
  }

  // One row of the bundle's draw table.
  draw(d, uniforms, gbuffer, overrides = {}) {
    const gl = this.gl;
    const iface = this.manifest.programs[d.program];
    const prog = this.program(d.program);
    const frame = this.inputs.arrays;
    let rows;
    if (d.vertices.startsWith("frame:")) {
      rows = frame[d.vertices.slice(6)];
      if (!rows) throw new PortError(`the frame's npz has no ${d.vertices.slice(6)} buffer`);
    } else {
      rows = this.array(this.entries[d.vertices].npz_key, `buffer ${d.vertices}`);
    }
    const nRows = rows.shape[0];
    const instances = d.instances;
    if (nRows === 0 || instances === 0) return;
    if (d.mode !== "POINTS" && d.mode !== "TRIANGLES") throw new PortError(`draw ${d.object}: mode ${d.mode} is not TRIANGLES or POINTS`);
    // POINTS that the GLSL 4.30 port expands in a geometry shader become quads here (points);
    // the others (snow) are drawn as GL points, the size from gl_PointSize (sprites)
    const points = d.mode === "POINTS" && iface.geometry_max_vertices > 0;
    const sprites = d.mode === "POINTS" && !points;
    gl.useProgram(prog);
    this.applyState(d.state);
    this.setUniforms(prog, uniforms, overrides);
    if (points) {
      const loc = gl.getUniformLocation(prog, "pointsPerInstance");
      if (loc !== null) gl.uniform1i(loc, nRows);
    }
    this.bindTextures(d.program, prog, iface, d.textures, gbuffer);
    const key = d.vertices.startsWith("frame:") ? `${d.vertices}@${this.inputs.doc.frame}` : d.vertices;
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    // points become instanced quads: one instance per point of each GS instance, in the GS
    // path's primitive order (the rows repeated once per instance, bubble.vert)
    gl.bindBuffer(gl.ARRAY_BUFFER, this.vertexBuffer(key, rows, points ? instances : 1));
    const stride = (rows.shape[1] || 1) * 4;
    let offset = 0;
    iface.attributes.forEach((a, i) => {
      const k = FLOATS[a.type];
      gl.enableVertexAttribArray(i);
      gl.vertexAttribPointer(i, k, gl.FLOAT, false, stride, offset * 4);
      gl.vertexAttribDivisor(i, points ? 1 : 0);
      offset += k;
    });
    if (d.instance_vertices) {
      // per-instance attributes (fish): the frame's rows, one per instance, glVertexAttribDivisor 1,
      // at the locations after the per-vertex ones (as the program's declarations place them)
      const inst = frame[d.instance_vertices.slice(6)];
      if (!inst) throw new PortError(`the frame's npz has no ${d.instance_vertices.slice(6)} buffer`);
      gl.bindBuffer(gl.ARRAY_BUFFER, this.vertexBuffer(`${d.instance_vertices}@${this.inputs.doc.frame}`, inst));
      const instanceStride = (inst.shape[1] || 1) * 4;
      let at = 0;
      iface.instance_attributes.forEach((a, j) => {
        const loc = iface.attributes.length + j;
        const k = FLOATS[a.type];
        gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, k, gl.FLOAT, false, instanceStride, at * 4);
        gl.vertexAttribDivisor(loc, 1);
        at += k;
      });
    }
    if (points) {
      gl.drawArraysInstanced(gl.TRIANGLE_STRIP, 0, 4, nRows * instances);
    } else if (sprites) {
      gl.drawArraysInstanced(gl.POINTS, 0, nRows, instances);
    } else if (d.indices) {
      const indices = this.array(this.entries[d.indices].npz_key, `buffer ${d.indices}`);
      if (indices.data.length === 0) { gl.bindVertexArray(null); gl.deleteVertexArray(vao); return; }
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, this.indexBuffer(d.indices, indices));
      gl.drawElementsInstanced(gl.TRIANGLES, indices.data.length, gl.UNSIGNED_INT, 0, instances);
    } else {
      gl.drawArraysInstanced(gl.TRIANGLES, 0, nRows, instances);
    }
    gl.bindVertexArray(null);
    gl.deleteVertexArray(vao);
  }

  cube(internal) {
    const gl = this.gl;
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_CUBE_MAP, tex);
    gl.texStorage2D(gl.TEXTURE_CUBE_MAP, 1, internal, this.n, this.n);
    gl.texParameteri(gl.TEXTURE_CUBE_MAP, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_CUBE_MAP, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    for (const p of [gl.TEXTURE_WRAP_S, gl.TEXTURE_WRAP_T, gl.TEXTURE_WRAP_R]) gl.texParameteri(gl.TEXTURE_CUBE_MAP, p, gl.CLAMP_TO_EDGE);
    return tex;
  }

  target2d(internal, w, h) {
    const gl = this.gl;
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texStorage2D(gl.TEXTURE_2D, 1, internal, w, h);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    return tex;
  }

  framebuffer(colors, depth) {
    const gl = this.gl;
    const fb = gl.createFramebuffer();
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    colors.forEach(([target, tex], i) => gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0 + i, target, tex, 0));
    if (depth) gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.DEPTH_ATTACHMENT, gl.TEXTURE_2D, depth, 0);
    const status = gl.checkFramebufferStatus(gl.FRAMEBUFFER);
    if (status !== gl.FRAMEBUFFER_COMPLETE) throw new PortError(`framebuffer incomplete (0x${status.toString(16)})`);
    gl.drawBuffers(colors.map((_, i) => gl.COLOR_ATTACHMENT0 + i));
    return fb;
  }

  readColor(fb, i, w, h, float) {
    const gl = this.gl;
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, fb);
    gl.readBuffer(gl.COLOR_ATTACHMENT0 + i);
    const out = float ? new Float32Array(w * h * 4) : new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, float ? gl.FLOAT : gl.UNSIGNED_BYTE, out);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    return out;
  }

  // What texelFetch returns for each texel of a DEPTH_COMPONENT24 texture (w x h), one float each.
  depthValues(depthTex, w, h) {
    const gl = this.gl;
    const target = this.target2d(gl.RGBA32F, w, h);
    const fb = this.framebuffer([[gl.TEXTURE_2D, target]], null);
    gl.viewport(0, 0, w, h);
    gl.disable(gl.DEPTH_TEST);
    gl.disable(gl.BLEND);
    gl.clearBufferfv(gl.COLOR, 0, [0, 0, 0, 0]);
    gl.useProgram(this.depthProgram);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, depthTex);
    gl.uniform1i(gl.getUniformLocation(this.depthProgram, "depthTex"), 0);
    const quad = this.array(this.entries.full_screen_quad.npz_key, "the full-screen quad");
    const vao = gl.createVertexArray();
    gl.bindVertexArray(vao);
    gl.bindBuffer(gl.ARRAY_BUFFER, this.vertexBuffer("full_screen_quad", quad));
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, quad.shape[1] * 4, 0);
    gl.drawArrays(gl.TRIANGLES, 0, quad.shape[0]);
    gl.bindVertexArray(null);
    gl.deleteVertexArray(vao);
    const rgba = this.readColor(fb, 0, w, h, true);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.deleteFramebuffer(fb);
    gl.deleteTexture(target);
    const out = new Float32Array(w * h);
    for (let i = 0; i < w * h; i++) out[i] = rgba[4 * i];
    return out;
  }

  // The G-buffer: three cube maps rendered face by face, each face with its own
  // DEPTH_COMPONENT24 texture. read: the stage names of the faces to read back.
  staticPass(read, out) {
    const gl = this.gl;
    const n = this.n;
    const cubes = { color: this.cube(gl.RGBA8), normal: this.cube(gl.RGBA8), position: this.cube(gl.RGBA32F) };
    const draws = this.manifest.draws.filter((d) => d.pass === "static");
    const depths = [];
    FACES.forEach((face, f) => {
      const depth = this.target2d(gl.DEPTH_COMPONENT24, n, n);
      const target = gl.TEXTURE_CUBE_MAP_POSITIVE_X + f;
      const fb = this.framebuffer([[target, cubes.color], [target, cubes.normal], [target, cubes.position]], depth);
      gl.viewport(0, 0, n, n);
      gl.depthMask(true);
      for (let i = 0; i < 3; i++) gl.clearBufferfv(gl.COLOR, i, [0, 0, 0, 0]);
      gl.clearBufferfv(gl.DEPTH, 0, [1.0]);
      const uniforms = this.inputs.doc.uniforms.static[face];
      for (const d of draws) this.draw(d, uniforms, cubes);
      ["color", "normal", "position"].forEach((a, i) => {
        const name = `gbuffer/${face}/${a}`;
        if (read.has(name)) out[name] = this.readColor(fb, i, n, n, a === "position");
      });
      gl.bindFramebuffer(gl.FRAMEBUFFER, null);
      gl.deleteFramebuffer(fb);
      if (read.has(`gbuffer/${face}/depth`)) out[`gbuffer/${face}/depth`] = this.depthValues(depth, n, n);
      depths.push(depth);
    });
    depths.forEach((t) => gl.deleteTexture(t));
    return cubes;
  }

  // texelFetch of known DEPTH24 integers around those the faces' values suggest (each value
  // v gives round(v * (2^24 - 1)) - 2 ... + 2): the conversion this GL's sampler does.
  depthCalibration(out) {
    const gl = this.gl;
    const wanted = new Set();
    for (const [name, values] of Object.entries(out)) {
      if (!name.endsWith("/depth")) continue;
      for (const v of values) {
        const k0 = Math.round(v * 16777215);
        for (let d = -2; d <= 2; d++) if (k0 + d >= 0 && k0 + d <= 16777215) wanted.add(k0 + d);
      }
    }
    if (!wanted.size) return;
    const ks = Uint32Array.from([...wanted]).sort();
    const w = Math.min(ks.length, 2048);
    const h = Math.ceil(ks.length / w);
    // the UNSIGNED_INT upload of k / (2^24 - 1): m = round(k (2^32 - 1) / (2^24 - 1)) =
    // 256 k + round(255 k / (2^24 - 1)), whose top 24 bits are k (as truncating or rounding
    // to 24 bits gives)
    const upload = new Uint32Array(w * h);
    for (let i = 0; i < ks.length; i++) upload[i] = ks[i] * 256 + Math.round((255 * ks[i]) / 16777215);
    const tex = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, tex);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.DEPTH_COMPONENT24, w, h, 0, gl.DEPTH_COMPONENT, gl.UNSIGNED_INT, upload);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, gl.NEAREST);
    gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, gl.NEAREST);
    const values = this.depthValues(tex, w, h).slice(0, ks.length);
    gl.deleteTexture(tex);
    out["calibration/depth24_k"] = ks;
    out["calibration/depth24_value"] = values;
  }

  windowStage(name, cubes, fb) {
    const gl = this.gl;
    const n = this.n;
    const doc = this.inputs.doc;
    let terms = 15;
    let objects = [];
    if (name.startsWith("final/")) {
      if (!(name in doc.final_terms)) throw new PortError(`the frame's json has no final_terms for ${name}`);
      terms = doc.final_terms[name];
    } else if (name.startsWith("animated/")) {
      objects = [name.slice(9)];
    } else if (name === "frame") {
      objects = ANIMATED_OBJECTS;
    } else {
      throw new PortError(`no such stage: ${name}`);
    }
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.viewport(0, 0, n, n);
    gl.clearBufferfv(gl.COLOR, 0, [0, 0, 0, 0]);
    for (const d of this.manifest.draws.filter((x) => x.pass === "final")) {
      this.draw(d, doc.uniforms.final, cubes, { terms });
    }
    for (const d of this.manifest.draws.filter((x) => x.pass === "animated")) {
      if (objects.includes(d.object)) this.draw(d, doc.uniforms.animated[d.object], cubes);
    }
    const pixels = this.readColor(fb, 0, n, n, false);
    // upright: glReadPixels returns the bottom row first
    const upright = new Uint8Array(pixels.length);
    const row = n * 4;
    for (let y = 0; y < n; y++) upright.set(pixels.subarray(y * row, (y + 1) * row), (n - 1 - y) * row);
    return upright;
  }
}

// Render the stages (names of the exchange layout) of one frame at size x size.
// options.shaders: {file name: ES 3.00 text} (loadShaders); options.onProgress(note).
export async function renderRun(gl, bundle, inputs, size, stages, options = {}) {
  if (!options.shaders) throw new PortError("renderRun needs options.shaders (loadShaders)");
  const progress = options.onProgress || (() => {});
  const known = new Set(stageNames());
  for (const s of stages) if (!known.has(s)) throw new PortError(`no such stage: ${s}`);
  if (inputs.doc.size !== size) throw new PortError(`the frame's inputs are for ${inputs.doc.size} px, not ${size}`);
  const port = new Port(gl, bundle, inputs, options.shaders, size);
  const out = {};
  const cubes = port.staticPass(new Set(stages), out);
  port.depthCalibration(out);
  progress("static pass");
  const windowStages = stages.filter((s) => !s.startsWith("gbuffer/"));
  if (windowStages.length) {
    const target = port.target2d(gl.RGBA8, size, size);
    const fb = port.framebuffer([[gl.TEXTURE_2D, target]], null);
    for (const s of windowStages) {
      out[s] = port.windowStage(s, cubes, fb);
      progress(s);
    }
  }
  const error = gl.getError();
  if (error !== gl.NO_ERROR) throw new PortError(`WebGL reported error 0x${error.toString(16)} during the run`);
  return out;
}

// The read-back as one binary message (what the harness POSTs): a little-endian uint32
// header length, the UTF-8 JSON header {gl, entries: [{name, dtype, length}]}, each
// entry's bytes in order (offsets multiples of 4).
export function packResult(out, info) {
  const dtype = (a) => (a instanceof Float32Array ? "<f4" : a instanceof Uint32Array ? "<u4" : "|u1");
  const names = Object.keys(out);
  const entries = names.map((name) => ({ name, dtype: dtype(out[name]), length: out[name].length }));
  let header = new TextEncoder().encode(JSON.stringify({ gl: info, entries }));
  const pad = (4 - ((4 + header.length) % 4)) % 4;
  const padded = new Uint8Array(header.length + pad).fill(32);
  padded.set(header);
  header = padded;
  const total = 4 + header.length + names.reduce((s, n) => s + out[n].byteLength + ((4 - (out[n].byteLength % 4)) % 4), 0);
  const bytes = new Uint8Array(total);
  new DataView(bytes.buffer).setUint32(0, header.length, true);
  bytes.set(header, 4);
  let at = 4 + header.length;
  for (const n of names) {
    bytes.set(new Uint8Array(out[n].buffer, out[n].byteOffset, out[n].byteLength), at);
    at += out[n].byteLength + ((4 - (out[n].byteLength % 4)) % 4);
  }
  return bytes;
}
