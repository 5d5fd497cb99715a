// "Validate this GPU" (docs/explain.md): the WebGL2 port (port.js, from this server) renders
// every stage on this page's canvas, the read-back (packResult's message) goes to this server
// by POST /api/validate, which judges it; the page polls the judgement and shows it.
import { PortError, glInfo, loadBundle, loadInputs, loadShaders, packResult, renderRun, stageNames }
  from "./port/port.js";

const $ = (id) => document.getElementById(id);
const query = new URLSearchParams(location.search);
for (const name of ["size", "frame", "yaw", "pitch"]) if (query.has(name)) $(name).value = query.get(name);

const gl = $("canvas").getContext("webgl2", {
  antialias: false, depth: false, stencil: false, alpha: true, premultipliedAlpha: false,
  preserveDrawingBuffer: false, failIfMajorPerformanceCaveat: false });
const info = gl ? glInfo(gl) : null;
if (info) {
  $("gl-renderer").textContent = info.GL_RENDERER;
  $("gl-version").textContent = info.GL_VERSION;
  $("gl-subpixel").textContent = String(info.GL_SUBPIXEL_BITS);
} else {
  $("gl-renderer").textContent = "none: this browser gives no WebGL2 context";
  $("run").disabled = true;
}

function say(text, done = null, steps = null) {
  $("progress").textContent = text;
  $("bar").hidden = steps === null;
  if (steps !== null) { $("bar").max = steps; $("bar").value = done; }
}

// The server's one-line JSON error, or the status line.
async function failure(response, what) {
  let message = `HTTP ${response.status}`;
  try { message = (await response.json()).error || message; } catch (e) { /* not JSON */ }
  return new PortError(`${what}: ${message}`);
}

const percent = (share) => `${(100 * share).toFixed(3)}%`;

function show(result) {
  const pass = result.verdict === "pass";
  const n = result.stages.length;
  $("verdict").textContent = pass ? `PASS: ${n} of ${n} stages within the gpu profile`
    : `FAIL: ${result.failing_stages.length} of ${n} stages outside the gpu profile`;
  $("verdict").className = pass ? "pass" : "fail";
  const identical = n - result.exact_failing_stages.length;
  $("summary").textContent = `${result.size} px, frame ${result.frame}, yaw ${result.yaw}, pitch ${result.pitch}; ` +
    `bit-identical (the exact profile): ${identical} of ${n} stages; judged in ${result.seconds} s.`;
  $("report").href = result.report;
  const body = $("stages").tBodies[0];
  body.replaceChildren(...result.stages.map((s) => {
    const row = document.createElement("tr");
    row.className = s.passed ? "pass" : "fail";
    for (const [text, cls] of [[s.name, ""], [s.passed ? "pass" : "FAIL", ""], [percent(s.identical_share), "num"],
                               [percent(s.within_share), "num"], [String(s.failed), "num"]]) {
      const cell = document.createElement("td");
      cell.textContent = text;
      if (cls) cell.className = cls;
      row.append(cell);
    }
    return row;
  }));
  $("result").hidden = false;
}

async function judged(statusUrl) {
  for (;;) {
    const response = await fetch(statusUrl, { cache: "no-store" });
    if (!response.ok) throw await failure(response, "the judgement");
    const status = await response.json();
    if (status.state === "done") return { ...status };
    if (status.state === "failed") throw new PortError(`the judgement failed: ${status.error}`);
    say(`judging: ${status.note} (${status.done} of ${status.steps})`, status.done, status.steps);
    await new Promise((resolve) => setTimeout(resolve, 300));
  }
}

async function validate(view) {
  const base = `api/validate/view/${view.size}/${view.frame}/${view.yaw}/${view.pitch}/`;
  say("loading the asset bundle, the frame's inputs and the shaders…");
  const [bundle, inputs, shaders] = await Promise.all([loadBundle(base + "bundle/"),
    loadInputs(base + "inputs/", view.frame), loadShaders("port/shaders/")]);
  const stages = stageNames();
  say(`rendering ${stages.length} stages at ${view.size} px on this GPU…`);
  await new Promise((resolve) => requestAnimationFrame(() => setTimeout(resolve, 0)));   // paint the line first
  const out = await renderRun(gl, bundle, inputs, view.size, stages, { shaders });
  const body = packResult(out, { ...info, user_agent: navigator.userAgent });
  say(`uploading the read-back (${(body.length / 1048576).toFixed(1)} MiB) to this server…`);
  const response = await fetch(`api/validate?${new URLSearchParams(view)}`, {
    method: "POST", body, headers: { "Content-Type": "application/octet-stream" } });
  if (response.status !== 202) throw await failure(response, "the upload");
  return judged((await response.json()).status);
}

$("form").addEventListener("submit", async (event) => {
  event.preventDefault();
  const view = { size: Number($("size").value), frame: Number($("frame").value), yaw: Number($("yaw").value),
                 pitch: Number($("pitch").value) };
  $("run").disabled = true;
  $("error").textContent = "";
  $("result").hidden = true;
  const started = performance.now();
  try {
    const result = await validate(view);
    show(result);
    say(`done in ${((performance.now() - started) / 1000).toFixed(1)} s.`);
  } catch (e) {
    $("error").textContent = (e instanceof PortError ? "" : `${e && e.name}: `) + String(e && e.message || e);
    say("stopped.");
  } finally {
    $("run").disabled = false;
  }
});
