// refrender serve: the original's mouse camera in a browser (docs/explain.md).
// Dragging adds the pointer's offset times SENSITIVITY to yaw (horizontal) and pitch
// (vertical), as the original adds the cursor's offset to angle X and angle Y: the view
// follows the hand, like dragging a panorama.
"use strict";
const SENSITIVITY = 0.25;          // degrees per CSS pixel of drag
const $ = (id) => document.getElementById(id);
const state = {yaw: 0, pitch: 0, frame: 0, size: 256, show: "frame", event: "", playing: false};
let info = null, busy = false, again = false, rendered = 0, times = [];

function query(extra) {
  const p = new URLSearchParams({frame: state.frame, yaw: state.yaw, pitch: state.pitch,
                                 size: state.size, ...extra});
  return p.toString();
}

function imageQuery() {
  if (state.event === "") return query({view: state.show});
  const attachment = state.show.startsWith("gbuffer.") ? state.show.slice(8) : "color";
  return query({event: state.event, attachment});
}

async function fail(response) {
  let message = response.statusText;
  try { message = (await response.json()).error; } catch (e) { /* not JSON */ }
  $("error").textContent = `${response.status}: ${message}`;
}

async function render() {
  if (busy) { again = true; return; }
  busy = true; again = false;
  const start = performance.now();
  try {
    const response = await fetch("api/image?" + imageQuery());
    if (!response.ok) { await fail(response); state.playing = false; showPlay(); return; }
    const url = URL.createObjectURL(await response.blob());
    const img = $("view");
    await new Promise((done) => { img.onload = done; img.src = url; });
    URL.revokeObjectURL(img.dataset.url || "");
    img.dataset.url = url;
    rendered += 1;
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
  const img = $("view"), box = img.getBoundingClientRect();
  const n = img.naturalWidth;
  if (!n || !state.show.match(/^(frame|term\.|object\.)/) || state.event !== "") {
    $("history").textContent = "Pixel histories are of the window: show the frame, a term or an object.";
    return;
  }
  const col = Math.min(n - 1, Math.floor((e.clientX - box.left) / box.width * n));
  const row = Math.min(n - 1, Math.floor((e.clientY - box.top) / box.height * n));
  const x = col, y = n - 1 - row;                 // window coordinates: y = 0 at the bottom
  $("history").textContent = `explaining pixel (${x}, ${y})…`;
  const response = await fetch("api/history?" + query({x, y}));
  if (!response.ok) { await fail(response); return; }
  const data = await response.json();
  const h = $("history");
  h.textContent = data.text;
  h.dataset.x = x; h.dataset.y = y;
  h.dataset.color = JSON.stringify(data.history.output.color);
}

async function loadEvents() {
  const response = await fetch("api/events?frame=" + state.frame);
  if (!response.ok) return;
  const select = $("event");
  for (const e of await response.json()) {
    const o = document.createElement("option");
    o.value = e.event;
    o.textContent = `${e.event}: ${e.kind === "clear" ? "clear" : e.object}${e.face ? " " + e.face : ""}`;
    select.appendChild(o);
  }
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
  await loadEvents();
  render();
}

start();
