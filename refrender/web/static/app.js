// refrender serve: the original's mouse camera in a browser, a pixel history table and a
// texture viewer of the stored values (docs/explain.md, "refrender serve").
// Dragging adds the pointer's offset times SENSITIVITY to yaw (horizontal) and pitch
// (vertical), as the original adds the cursor's offset to angle X and angle Y: the view
// follows the hand, like dragging a panorama.
"use strict";
const SENSITIVITY = 0.25;          // degrees per CSS pixel of drag
const KEY_STEP = 5, FINE_STEP = 1;  // degrees per arrow key press (with Shift: FINE_STEP)
const MARK_MIN = 7;                 // CSS px: the smallest box the pixel mark is drawn as
const $ = (id) => document.getElementById(id);
const state = {yaw: 0, pitch: 0, frame: 0, size: 256, show: "frame", event: "", playing: false,
               mark: null};         // mark: {box: [x, y, w, h] in image pixels, image: the query it is of}
let info = null, busy = false, again = false, rendered = 0, times = [], eventPass = {};

function query(extra) {
  const p = new URLSearchParams({frame: state.frame, yaw: state.yaw, pitch: state.pitch,
                                 size: state.size, ...extra});
  return p.toString();
}

function imageQuery() {
  if (state.event === "") return query({view: state.show});
  const attachment = state.show.startsWith("gbuffer/") ? state.show.slice(8) : "color";
  return query({event: state.event, attachment});
}

async function fail(response) {
  let message = response.statusText;
  try { message = (await response.json()).error; } catch (e) { /* not JSON */ }
  $("error").textContent = `${response.status}: ${message}`;
}

// The views a drag changes (a window view, no event) come as their raw RGBA8 bytes
// (format=rgba), drawn with putImageData: the exact pixels, with no PNG to encode or decode;
// the G-buffer crosses and an event's targets come as PNG, drawn from createImageBitmap
// without colour conversion (an opaque PNG's pixels as they are). Either way #view is a
// canvas of the image's own size, scaled by CSS (pixelated).
function rawView() { return state.event === "" && /^(frame|final\/|animated\/)/.test(state.show); }

function fit(canvas, w, h) {
  if (canvas.width !== w) canvas.width = w;
  if (canvas.height !== h) canvas.height = h;
}

async function draw(response, raw, size) {
  const canvas = $("view");
  if (raw) {
    const pixels = new ImageData(new Uint8ClampedArray(await response.arrayBuffer()), size, size);
    fit(canvas, size, size);
    canvas.getContext("2d").putImageData(pixels, 0, 0);
    canvas.dataset.drawn = "1";
    return;
  }
  const bitmap = await createImageBitmap(await response.blob(), {colorSpaceConversion: "none",
                                                                  premultiplyAlpha: "none"});
  fit(canvas, bitmap.width, bitmap.height);
  const context = canvas.getContext("2d");
  context.clearRect(0, 0, bitmap.width, bitmap.height);
  context.drawImage(bitmap, 0, 0);
  bitmap.close();
  canvas.dataset.drawn = "1";
}

// One request at a time, for the latest camera: a change while one is under way marks `again`,
// and the next request (of the state then) goes when this image is drawn, so a drag never
// queues stale views. The counter is the mean time of the last 10 answered images.
async function render() {
  if (busy) { again = true; return; }
  busy = true; again = false;
  const start = performance.now();
  try {
    const raw = rawView(), size = state.size;
    const response = await fetch("api/image?" + imageQuery() + (raw ? "&format=rgba" : ""));
    if (!response.ok) { await fail(response); state.playing = false; showPlay(); return; }
    await draw(response, raw, size);
    rendered += 1;
    showMark();
    loadTexels();
    times.push(performance.now() - start); if (times.length > 10) times.shift();
    $("error").textContent = "";
    showStatus();
  } finally {
    busy = false;
  }
  if (state.playing && !again) {
    state.frame = Math.min(state.frame + 1, Number($("frame").max));
    $("frame").value = state.frame;
    again = true;
  }
  if (again) render();
}

function showStatus() {
  const ms = times.reduce((a, b) => a + b, 0) / Math.max(times.length, 1);
  const s = $("status");
  s.textContent = `yaw ${state.yaw.toFixed(1)}°  pitch ${state.pitch.toFixed(1)}°  frame ${state.frame}  ` +
                  `${state.size} px  ${(1000 / ms).toFixed(1)} images/s`;
  for (const k of ["yaw", "pitch", "frame", "size"]) document.body.dataset[k] = state[k];
  document.body.dataset.rendered = rendered;
  $("frame-out").textContent = state.frame;
}

function showPlay() { $("play").textContent = state.playing ? "Pause" : "Play"; }

function wrapYaw(y) { return ((y + 180) % 360 + 360) % 360 - 180; }
function hundredths(v) { return Math.round(v * 100) / 100; }   // what the query sends, exactly

function setupDrag() {
  const stage = $("view");
  let drag = null;
  stage.addEventListener("pointerdown", (e) => {
    stage.setPointerCapture(e.pointerId);
    drag = {x: e.clientX, y: e.clientY, yaw: state.yaw, pitch: state.pitch, moved: false};
  });
  stage.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (Math.abs(dx) + Math.abs(dy) > 3) drag.moved = true;
    if (!drag.moved) return;
    state.yaw = hundredths(wrapYaw(drag.yaw + dx * SENSITIVITY));
    state.pitch = hundredths(Math.max(-90, Math.min(90, drag.pitch + dy * SENSITIVITY)));
    render();
  });
  stage.addEventListener("pointerup", (e) => {
    if (drag && !drag.moved) explain(e);
    drag = null;
  });
}

async function explain(e) {
  const view = $("view"), box = view.getBoundingClientRect();
  const n = view.dataset.drawn ? view.width : 0;
  if (!n || !state.show.match(/^(frame|final\/|animated\/)/) || state.event !== "") {
    $("history-summary").textContent = "Pixel histories are of the window: show the frame, a term or an object.";
    return;
  }
  const col = Math.min(n - 1, Math.floor((e.clientX - box.left) / box.width * n));
  const row = Math.min(n - 1, Math.floor((e.clientY - box.top) / box.height * n));
  const x = col, y = n - 1 - row;                 // window coordinates: y = 0 at the bottom
  $("history-summary").textContent = `explaining pixel (${x}, ${y})…`;
  state.mark = {box: [col, row, 1, 1], image: imageQuery()};
  showMark();
  const response = await fetch("api/history?" + query({x, y}));
  if (!response.ok) { await fail(response); return; }
  const data = await response.json();
  const h = $("history");
  h.textContent = data.text;
  h.dataset.x = x; h.dataset.y = y;
  h.dataset.color = JSON.stringify(data.history.output.color);
  showRows(data, x, y);
}

function swatch(rgba) {
  const cell = document.createElement("td");
  if (!rgba) return cell;
  const chip = document.createElement("span");
  chip.className = "swatch";
  chip.style.background = `rgb(${rgba[0]}, ${rgba[1]}, ${rgba[2]})`;
  cell.append(chip, rgba.join(","));
  cell.dataset.rgba = JSON.stringify(rgba);
  return cell;
}

function textCell(text) {
  const cell = document.createElement("td");
  cell.textContent = text ?? "";
  return cell;
}

function drawName(r) {
  if (r.event === null) return "stored";
  if (r.object === null) return `${r.pass}: clear`;
  const prim = r.primitive === null ? "" : ` primitive ${r.primitive}` + (r.instance ? ` instance ${r.instance}` : "");
  return `${r.pass}: ${r.object}${prim}`;
}

function showRows(data, x, y) {
  const p = data.history.pixel;
  $("history-summary").textContent = `Pixel (${x}, ${y}) of the ${p.size} × ${p.size} window, frame ${p.frame}, ` +
    `yaw ${p.yaw}, pitch ${p.pitch}: its cube face's clear and ${data.rows.length - 2} fragments, in the order ` +
    "the GL commands ran, then the value stored. Click a row to see the targets " +
    "after that event (the pixel, or its G-buffer texel, is outlined).";
  const body = $("history-table").tBodies[0];
  body.replaceChildren();
  for (const r of data.rows) {
    const tr = document.createElement("tr");
    const depth = r.depth_after === null ? "" : `; depth ${r.depth_before ?? "–"} → ${r.depth_after}`;
    const draw = textCell(drawName(r)), target = document.createElement("div");
    target.className = "target"; target.textContent = r.target; draw.appendChild(target);
    tr.append(textCell(r.event ?? ""), draw, textCell(r.test + depth), textCell(r.outcome),
              swatch(r.source), swatch(r.before), swatch(r.after));
    tr.tabIndex = 0;
    tr.dataset.event = r.event ?? "";
    tr.title = r.call || "the value stored at the end of the frame";
    tr.onclick = () => showEvent(r, tr);
    tr.onkeydown = (k) => { if (k.key === "Enter") showEvent(r, tr); };
    body.appendChild(tr);
  }
  $("history-table").hidden = false;
}

function showEvent(r, tr) {
  for (const other of tr.parentNode.children) other.classList.toggle("chosen", other === tr);
  state.event = String(r.image.event);
  $("event").value = state.event;
  if (eventPass[r.image.event] === "static") {
    if (!state.show.startsWith("gbuffer/")) state.show = "gbuffer/" + r.image.attachment;
  } else if (!state.show.match(/^(frame|final\/|animated\/)/)) {
    state.show = "frame";
  }
  $("show").value = state.show;
  state.mark = {box: r.image.mark, image: imageQuery()};
  pinTexel(r.texel, r.image.attachment);
  render();
}

function showMark() {
  const view = $("view"), mark = $("mark");
  if (!state.mark || state.mark.image !== imageQuery() || !view.dataset.drawn) { mark.hidden = true; return; }
  // the image's content box inside the canvas' box (object-fit: contain centres it)
  const nw = view.width, nh = view.height, w = view.clientWidth, h = view.clientHeight;
  const scale = Math.min(w / nw, h / nh), ox = (w - nw * scale) / 2, oy = (h - nh * scale) / 2;
  const [x, y, bw, bh] = state.mark.box;
  const mw = Math.max(bw * scale, MARK_MIN), mh = Math.max(bh * scale, MARK_MIN);
  Object.assign(mark.style, {left: `${ox + (x + bw / 2) * scale - mw / 2}px`, top: `${oy + (y + bh / 2) * scale - mh / 2}px`,
                             width: `${mw}px`, height: `${mh}px`});
  mark.dataset.box = JSON.stringify(state.mark.box);
  mark.hidden = false;
}

async function loadEvents() {
  const response = await fetch("api/events?frame=" + state.frame);
  if (!response.ok) return;
  const select = $("event");
  for (const e of await response.json()) {
    eventPass[e.event] = e.pass;
    const o = document.createElement("option");
    o.value = e.event;
    o.textContent = `${e.event}: ${e.kind === "clear" ? "clear" : e.object}${e.face ? " " + e.face : ""}`;
    select.appendChild(o);
  }
}

// --- the texture viewer: the stored values of a G-buffer face or a window image ------------
// /api/texels sends them unconverted (little-endian: RGBA8 bytes, RGBA32F floats, DEPTH24 in a
// uint32); the canvas shows value v as grey or colour (v - black) / (white - black), and the
// readout under the pointer is the stored value itself, never the displayed colour.
const DEPTH24_MAX = 2 ** 24 - 1;
const FACE_NAMES = ["+X", "-X", "+Y", "-Y", "+Z", "-Z"];   // GL's face order, /api/texels' face=0..5
const tex = {query: null, data: null, n: 0, format: null, view: null, face: null};

function texQuery() {
  const view = $("tex-source").value, p = {view, size: state.size};
  const gbuffer = view.startsWith("gbuffer/");
  if (gbuffer) p.face = $("tex-face").value;
  else Object.assign(p, {frame: state.frame, yaw: state.yaw, pitch: state.pitch});
  // the targets after the chosen event: the G-buffer's for a static event, the window's (frame) else
  if (state.event !== "" && (gbuffer || (view === "frame" && eventPass[state.event] !== "static"))) p.event = state.event;
  return new URLSearchParams(p).toString();
}

async function loadTexels() {
  const q = texQuery();
  if (q === tex.query) return;
  tex.query = q;
  const response = await fetch("api/texels?" + q);
  if (!response.ok) { if (q === tex.query) await fail(response); return; }
  const bytes = await response.arrayBuffer();
  if (q !== tex.query) return;                       // a newer request was made meanwhile
  const params = new URLSearchParams(q), view = params.get("view"), f = info.texel_formats[view];
  const Type = {"<u1": Uint8Array, "<f4": Float32Array, "<u4": Uint32Array}[f.dtype];
  Object.assign(tex, {data: new Type(bytes), format: f, view, face: params.has("face") ? Number(params.get("face")) : null});
  tex.n = Math.round(Math.sqrt(tex.data.length / f.channels));
  $("tex-about").textContent = `${view}${tex.face === null ? "" : " face " + FACE_NAMES[tex.face]}, ` +
    `${tex.n} × ${tex.n} ${f.format}` + (params.has("event") ? `, after event ${params.get("event")}` : ", complete") +
    (view === "gbuffer/depth" ? "; shown as k / (2^24 − 1)" : "");
  if (tex.levelsOf !== view) fitLevels();
  drawTexels();
  showPin();
}

function texValue(k, c) {         // the value the levels apply to: depth as k / (2^24 - 1)
  const v = tex.data[k * tex.format.channels + c];
  return tex.format.channels === 1 ? v / DEPTH24_MAX : v;
}

function channels() {
  if (tex.format.channels === 1) return [0];
  return [0, 1, 2, 3].filter((c) => $("ch-" + c).checked);
}

function fitLevels() {
  // RGBA8: the bytes as they are (0 to 255). Positions and depth: the range of the object texels
  // (position w > 0, depth below the cleared 1.0), else of all, so the far sea does not flatten them.
  tex.levelsOf = tex.view;
  let lo = 0, hi = 255;
  if (tex.format.dtype !== "<u1") {
    lo = Infinity; hi = -Infinity;
    const chosen = channels().filter((c) => c < 3 || tex.format.channels === 1), count = tex.n * tex.n;
    for (const pass of [true, false]) {
      for (let k = 0; k < count; k++) {
        if (pass && !onObject(k)) continue;
        for (const c of chosen) { const v = texValue(k, c); if (v < lo) lo = v; if (v > hi) hi = v; }
      }
      if (lo <= hi) break;
    }
    if (!(lo <= hi)) { lo = 0; hi = 1; }
    if (lo === hi) hi = lo + 1;
  }
  $("tex-lo").value = lo; $("tex-hi").value = hi;
}

function onObject(k) {
  return tex.format.channels === 1 ? tex.data[k] < DEPTH24_MAX : tex.data[k * 4 + 3] > 0;
}

function drawTexels() {
  if (!tex.data) return;
  const n = tex.n, canvas = $("tex"), zoom = Number($("tex-zoom").value);
  canvas.width = n; canvas.height = n;
  canvas.style.width = canvas.style.height = `${n * zoom}px`;
  const lo = Number($("tex-lo").value), hi = Number($("tex-hi").value), span = hi - lo || 1;
  const chosen = channels(), grey = chosen.length === 1;
  const out = new ImageData(n, n), px = out.data;
  for (let k = 0; k < n * n; k++) {
    for (let c = 0; c < 3; c++) {
      const from = grey ? chosen[0] : c;
      const shown = grey || chosen.includes(c);
      const t = shown ? (texValue(k, from) - lo) / span : 0;
      px[4 * k + c] = Math.round(Math.min(1, Math.max(0, t)) * 255);
    }
    px[4 * k + 3] = 255;
  }
  canvas.getContext("2d").putImageData(out, 0, 0);
  canvas.dataset.query = tex.query;                  // the query of the data drawn (loadTexels)
}

function float32Bits(v) {
  const b = new DataView(new ArrayBuffer(4));
  b.setFloat32(0, v, true);
  return "0x" + b.getUint32(0, true).toString(16).padStart(8, "0");
}

function showTexel(e) {
  if (!tex.data) return;
  const box = $("tex").getBoundingClientRect(), n = tex.n;
  const i = Math.min(n - 1, Math.floor((e.clientX - box.left) / box.width * n));
  const j = Math.min(n - 1, Math.floor((e.clientY - box.top) / box.height * n));
  if (i >= 0 && j >= 0) readTexel(i, j);
}

function readTexel(i, j) {          // the stored value of texel (i, j) (row j of the data), printed
  const n = tex.n, c = tex.format.channels, values = Array.from(tex.data.slice((j * n + i) * c, (j * n + i + 1) * c));
  const where = tex.face === null ? `window pixel (${i}, ${n - 1 - j}) (image row ${j})`
                                  : `face ${FACE_NAMES[tex.face]} texel (${i}, ${j})`;
  let what;
  if (tex.format.dtype === "<u1") what = `${tex.format.format} bytes (${values.join(", ")})`;
  else if (c === 1) what = `DEPTH24 k = ${values[0]}, depth k / (2^24 − 1) = ${values[0] / DEPTH24_MAX}`;
  else what = `${tex.format.format} (${values.map(String).join(", ")}), float32 bits (${values.map(float32Bits).join(", ")})`;
  const out = $("texel");
  out.textContent = `${where}: ${what}`;
  Object.assign(out.dataset, {view: tex.view, face: tex.face ?? "", i, j, values: JSON.stringify(values)});
}

// A static row of the pixel history pins its G-buffer texel: the viewer shows that face, the
// texel outlined, and reads its value (after the row's event, as the main view shows it).
function pinTexel(texel, attachment) {
  tex.pin = texel && {face: texel[0], i: texel[1], j: texel[2]};
  if (!tex.pin) { showPin(); return; }
  const source = $("tex-source");
  if (!source.value.startsWith("gbuffer/")) source.value = "gbuffer/" + attachment;
  $("tex-face").value = tex.pin.face;
  $("tex-face").disabled = false;
  showPin();
}

function showPin() {
  const mark = $("tex-mark"), pin = tex.pin, zoom = Number($("tex-zoom").value);
  const here = pin && tex.data && tex.face === pin.face;
  mark.hidden = !here;
  if (!here) return;
  const size = Math.max(zoom, MARK_MIN), at = (k) => `${(k + 0.5) * zoom - size / 2}px`;
  Object.assign(mark.style, {left: at(pin.i), top: at(pin.j), width: `${size}px`, height: `${size}px`});
  readTexel(pin.i, pin.j);
}

function setupTexels() {
  const source = $("tex-source");
  for (const v of info.views) {
    const o = document.createElement("option"); o.value = o.textContent = v; source.appendChild(o);
  }
  source.value = "gbuffer/color";
  const reload = () => { $("tex-face").disabled = !source.value.startsWith("gbuffer/"); loadTexels(); };
  source.onchange = $("tex-face").onchange = reload;
  for (const c of [0, 1, 2, 3]) $("ch-" + c).onchange = drawTexels;
  $("tex-lo").oninput = $("tex-hi").oninput = drawTexels;
  $("tex-zoom").onchange = () => { drawTexels(); showPin(); };
  $("tex-auto").onclick = () => { fitLevels(); drawTexels(); };
  $("tex").addEventListener("pointermove", showTexel);
  $("tex").addEventListener("pointerdown", showTexel);
}

// --- keys: arrows turn the camera, + and - step through the sizes ----------------------------
function setupKeys() {
  document.addEventListener("keydown", (e) => {
    if (e.target.matches("input, select, textarea") || e.ctrlKey || e.metaKey || e.altKey) return;
    const step = e.shiftKey ? FINE_STEP : KEY_STEP;
    // yaw > 0 turns the view left and pitch > 0 looks up (docs/explain.md)
    const turn = {ArrowLeft: [step, 0], ArrowRight: [-step, 0], ArrowUp: [0, step], ArrowDown: [0, -step]}[e.key];
    if (turn) {
      state.yaw = hundredths(wrapYaw(state.yaw + turn[0]));
      state.pitch = hundredths(Math.max(-90, Math.min(90, state.pitch + turn[1])));
    } else if (["+", "=", "-", "_"].includes(e.key)) {
      const sizes = [...$("size").options].filter((o) => !o.disabled).map((o) => Number(o.value))
        .sort((a, b) => a - b);
      const at = sizes.indexOf(state.size), up = e.key === "+" || e.key === "=";
      const next = sizes[Math.max(0, Math.min(sizes.length - 1, at + (up ? 1 : -1)))];
      if (next === undefined || next === state.size) return;
      state.size = next; $("size").value = next;
    } else {
      return;
    }
    e.preventDefault();
    render();
  });
}

async function start() {
  const response = await fetch("api/info");
  info = await response.json();
  state.size = info.size;
  const show = $("show");
  for (const v of info.views) {
    const o = document.createElement("option"); o.value = o.textContent = v; show.appendChild(o);
  }
  const size = $("size");
  for (const o of size.options) o.disabled = Number(o.value) > info.max_size;
  if (![...size.options].some((o) => Number(o.value) === state.size)) {
    const o = document.createElement("option"); o.textContent = state.size; size.appendChild(o);
  }
  size.value = state.size;
  $("frame").max = Math.min(info.max_frame, 5000);
  show.onchange = () => { state.show = show.value; render(); };
  $("event").onchange = () => { state.event = $("event").value; render(); };
  size.onchange = () => { state.size = Number(size.value); render(); };
  $("frame").oninput = () => { state.frame = Number($("frame").value); render(); };
  $("play").onclick = () => { state.playing = !state.playing; showPlay(); if (state.playing) render(); };
  $("reset").onclick = () => { state.yaw = 0; state.pitch = 0; render(); };
  setupDrag();
  setupTexels();
  setupKeys();
  window.addEventListener("resize", showMark);
  await loadEvents();
  render();
}

start();
