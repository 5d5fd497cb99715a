"""The comparison report: one self-contained HTML page on the page shell
(refrender/htmlpage.py; images inline as PNG data, no network) and the JSON summary
beside it (docs/porting.md, "The report").

Per stage: refrender, port, difference and mask at full resolution with a zoom, each
framed, on one grid of columns for every stage; a flip view that toggles between refrender
and the port (a button; key F flips every row); rings over each region of failing values
on the difference and the mask; the first failing values listed with both sides' values;
a magnified crop around the first failure (else the first difference), and the figures.
The page starts with the verdict, the profile, the GL of the port, the commands that
reproduce the comparison, the provenance of both sides and a table of every stage's
shares, failing count and largest difference. Every string from run.json is escaped, its
control characters shown as \\xNN.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from refrender import htmlpage
from refrender.errors import escaped
from refrender.pngfile import png_bytes
from refrender.golden.artifacts import DIFF_GAIN, diff_image, mask_image
from refrender.golden.compare import FAILED
from refrender.port.judge import tolerance
from refrender.port.layout import atomic_file_text, stage_file
from refrender.scene.stage_images import depth_grey

CROP = 16          # texels around the first difference
CROP_ZOOM = 8
LISTED = 20        # failing values listed per stage
RINGED = 24        # at most this many regions of failing values are ringed (more: plainly red)


def esc(value, lines: bool = False) -> str:
    """Text for the page from any string (run.json's too): HTML-escaped, every non-printable
    character (controls, line separators, bidi overrides, lone surrogates) written as a
    visible escape (\\x1b, \\ud800); with lines, newlines stay (in a <pre>)."""
    parts = str(value).split("\n") if lines else [str(value)]
    return "\n".join(htmlpage.esc(escaped(part)) for part in parts)


def views(stage, ref: np.ndarray, port: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, str]:
    """(refrender, port, difference) as RGB uint8 images, and what the difference shows."""
    if stage.fmt == "unorm8":
        return ref[..., :3], port[..., :3], diff_image(ref, port, slice(0, 3)), f"RGB |diff| x {DIFF_GAIN}"
    if stage.fmt == "depth24":
        lo, hi = int(ref.min()), int(ref.max())

        def grey(k):
            return np.repeat(depth_grey(k, lo, max(hi, lo + 1))[..., None], 3, axis=2)
        diff = diff_image(ref[..., None], port[..., None], slice(0, 1))
        return grey(ref), grey(port), np.repeat(diff, 3, axis=2), f"|dk| x {DIFF_GAIN} (grey: k from {lo} to {hi})"
    scale = np.float32(np.abs(ref[..., :3]).max() or 1.0)

    def colour(p):
        return np.clip(np.rint((p[..., :3] / scale * 0.5 + 0.5) * 255), 0, 255).astype(np.uint8)
    magnitude = np.spacing(np.abs(ref[..., :3]).max(axis=-1).astype(np.float32)).astype(np.float64)
    ulps = np.abs(ref.astype(np.float64) - port).max(axis=-1) / magnitude
    diff = np.clip(np.log2(1.0 + ulps) * 32.0, 0, 255).astype(np.uint8)
    return colour(ref), colour(port), np.repeat(diff[..., None], 3, axis=2), \
        f"32 log2(1 + |diff| in ulps of the magnitude); colour: xyz / {float(scale):g} * 0.5 + 0.5"


def _crop_box(result, size):
    first = result.figures["first_failure"] or result.figures["first_difference"]
    if first is None:
        return None
    n = min(CROP, size)
    x0 = min(max(first["x"] - n // 2, 0), size - n)
    y0 = min(max(first["row"] - n // 2, 0), size - n)
    return slice(y0, y0 + n), slice(x0, x0 + n), first


def _img(rgb, alt, size, cls="z", ident="", zoom=None):
    """An <img> of ``rgb`` embedded (None: the flip view's, set by the script) at the page's
    zoom (class z: width = --n x --zoom) or at a fixed zoom."""
    width = size * zoom if zoom else size
    return htmlpage.img(None if rgb is None else png_bytes(rgb), escaped(alt), cls, ident, width, width)


def _figure(caption, img) -> str:
    return htmlpage.figure(img, caption, caption_first=True)


def _max_diff(f, fmt=".4g") -> str:
    """The largest |difference| per channel (and in ulps for positions), as the terminal shows it."""
    diff = ", ".join(f"{k} {v:{fmt}}" if isinstance(v, float) else f"{k} {v}" for k, v in f["max_abs_diff"].items())
    return diff + (f"; {f['max_ulps']} ulp" if "max_ulps" in f else "")


def _figures_html(result) -> str:
    f = result.figures
    c = f["counts"]
    rows = [("bit-identical", f"{100 * f['identical_share']:.3f}% ({c['exact']} of {f['values']})"),
            ("within the profile", f"{100 * f['within_share']:.3f}% (within {c['within']}, by the raster rule "
                                   f"{c['lenient']}, failed {c['failed']})"),
            ("max |difference|", _max_diff(f))]
    for key, label in (("first_failure", "first failure"), ("first_difference", "first difference")):
        if f[key]:
            rows.append((label, f"{f[key]['where']}: refrender {f[key]['refrender']}, port {f[key]['port']}"))
    return "<table class=fig>" + "".join(f"<tr><th>{esc(a)}</th><td>{esc(b)}</td></tr>" for a, b in rows) + "</table>"


def _value(stage, v: np.ndarray) -> str:
    """One value's channels as written: integers, or float32 at their shortest round trip."""
    return " ".join(str(np.float32(c)) if stage.fmt == "float32" else str(int(c)) for c in np.atleast_1d(v))


def _failures_html(result, ref, port, profile) -> str:
    """The first LISTED failing values: place, both sides, |difference| and the profile's bound."""
    stage, size = result.stage, ref.shape[0]
    hits = np.argwhere(result.mask == FAILED)
    if not len(hits):
        return ""
    bound = np.broadcast_to(tolerance(stage, ref, profile), ref.shape[:2] + (1,))
    ranges = {(f["row"], f["x"]): (f["low"], f["high"]) for f in result.figures.get("failures", ())}
    rows = []
    for row, x in hits[:LISTED]:
        r, p = ref[row, x], port[row, x]
        d = np.abs(np.atleast_1d(p).astype(np.float64) - np.atleast_1d(r))
        if stage.fmt == "float32":
            magnitude = np.abs(r[:3]).max()
            ulp = float(np.spacing(magnitude))
            diff = " ".join(f"{v:.3g}" for v in d) + f" (max {d[:3].max() / ulp:.4g} ulp)"
            allowed = f"{float(bound[row, x, 0]):.3g} ({profile.ulps} ulp of {float(magnitude):.6g})"
        else:
            diff, allowed = " ".join(str(int(v)) for v in d), str(int(bound[row, x, 0]))
        low, high = ranges.get((int(row), int(x)), (None, None))
        span = "" if low is None else " ".join(f"[{lo:.10g}, {hi:.10g}]" for lo, hi in zip(low, high))
        rows.append(f"<tr><td>{esc(stage.where(int(x), int(row), size))}</td><td>{esc(_value(stage, r))}</td>"
                    f"<td>{esc(_value(stage, p))}</td><td>{esc(diff)}</td><td>{esc(allowed)}</td>"
                    f"<td>{esc(span)}</td></tr>")
    more = f"the first {LISTED} of {len(hits)}" if len(hits) > LISTED else f"all {len(hits)}"
    return (f"<details class=failures open><summary>failing values: {more}</summary><table class=failures>"
            "<tr><th>where</th><th>refrender</th><th>port</th><th>|difference|</th><th>tolerance</th>"
            "<th>allowed range</th></tr>"
            + "".join(rows) + "</table><p class=note>tolerance: the profile's bound per channel around "
            "refrender's value; allowed range: per channel, the envelope with the tolerance "
            "(docs/porting.md, \"The envelope\"), for the first values the judge lists.</p></details>")


def _rings(result) -> tuple[str, str]:
    """The SVG overlay of the difference and the mask (a ring around each region of failing
    values, 8-connected, padded at display scale: for the few that are hard to find; beyond
    RINGED regions the mask is plainly red and rings would hide it) and the caption's note."""
    from scipy import ndimage

    failed = result.mask == FAILED
    if not failed.any():
        return "", ""
    labels, count = ndimage.label(failed, structure=np.ones((3, 3), bool))
    if count > RINGED:
        return "", f"; {count} failing regions (not ringed)"
    boxes = ndimage.find_objects(labels)
    n = failed.shape[0]
    rects = "".join(f'<rect style="--x:{c.start};--y:{r.start};--w:{c.stop - c.start};--h:{r.stop - r.start}"/>'
                    for r, c in boxes)
    # a black ring under a magenta one: one of the two shows on any pixel (<use> clones would
    # not take the page's geometry rules in Chromium, so the rectangles are written twice)
    svg = (f'<svg class=rings viewBox="0 0 {n} {n}" preserveAspectRatio=none aria-hidden=true>'
           f'<g class=under>{rects}</g><g class=over>{rects}</g></svg>')
    return svg, f"; rings: {count} failing region{'s' if count != 1 else ''}"


def _crop_html(result, name, images) -> str:
    box = _crop_box(result, result.mask.shape[0])
    if box is None:
        return ""
    rows, cols, first = box
    what = "failure" if result.figures["first_failure"] else "difference"
    figures = "".join(_figure(label, _img(np.ascontiguousarray(a[rows, cols]), f"{name} {label} crop",
                                          cols.stop - cols.start, "crop", zoom=CROP_ZOOM))
                      for label, a in images)
    return (f"<div class=crop><p>around the first {what}: {esc(first['where'])} (crop x {cols.start}.."
            f"{cols.stop - 1}, rows {rows.start}..{rows.stop - 1}, x{CROP_ZOOM})</p>{figures}</div>")


def _stage_html(result, ref, port, i, profile) -> str:
    stage, size = result.stage, ref.shape[0]
    r, p, d, what = views(stage, ref, port)
    m = mask_image(result.mask)
    rings, note = _rings(result)
    flip = (f'<button type=button class=flip aria-pressed=false data-a="r{i}" data-b="p{i}" data-target="f{i}">'
            f'flip: showing <b>refrender</b></button>')
    cells = [_figure("refrender", _img(r, f"{stage.name} refrender", size, ident=f"r{i}")),
             _figure("port", _img(p, f"{stage.name} port", size, ident=f"p{i}")),
             _figure(f"difference: {esc(what)}", "<span class=view>" + _img(d, f"{stage.name} difference",
                                                                             size, "z diff") + rings + "</span>"),
             _figure("mask" + note, "<span class=view>" + _img(m, f"{stage.name} mask", size, "z mask")
                     + rings + "</span>"),
             # the flip view takes its pixels from the two images above by id: no copy in the file
             _figure(flip, _img(None, f"{stage.name} flip view", size, "z flipview", ident=f"f{i}"))]
    crop = _crop_html(result, stage.name, (("refrender", r), ("port", p), ("difference", d), ("mask", m)))
    verdict = "pass" if result.passed else "fail"
    return (f'<section class="{verdict}" id="s{i}"><h2>{esc(stage.name)} <span class=badge>{verdict.upper()}'
            f'</span> <small>{esc(stage_file(stage))}</small></h2>{_figures_html(result)}'
            f'<div class=row>{"".join(cells)}</div>{_failures_html(result, ref, port, profile)}{crop}</section>')


# the report's own rules, after the shell's (refrender/htmlpage.py): the whole window's
# width (the grid grows with the zoom), verdict colours, the rings, the crop and the tables
STYLE = """
/* --pad: the rings' gap around a region, 8 screen pixels at any zoom (whole pixels: crisp) */
:root { --n: NSIZE; --pad: calc(8px / var(--zoom)); }
body { max-width: none; padding: .5em 2em; }
header, section { border-color: #2a2; }
header.fail, section.fail { border-color: #c22; }
body.failonly section.pass { display: none; }
.badge { font-size: 12px; padding: 1px 6px; border-radius: 3px; background: #2a2; color: white; }
section.fail .badge { background: #c22; }
.view { position: relative; display: block; width: max-content; }
svg.rings { position: absolute; left: 1px; top: 1px; width: calc(100% - 2px); height: calc(100% - 2px);
            overflow: visible; pointer-events: none; }
svg.rings rect { fill: none; vector-effect: non-scaling-stroke;
                 x: calc(var(--x) * 1px - var(--pad)); y: calc(var(--y) * 1px - var(--pad));
                 width: calc(var(--w) * 1px + 2 * var(--pad)); height: calc(var(--h) * 1px + 2 * var(--pad)); }
svg.rings g.under { stroke: black; stroke-width: 4px; }
svg.rings g.over { stroke: #f0f; stroke-width: 2px; }
.crop figure { display: inline-block; margin-right: 1em; vertical-align: top; }
table.fig th { font-weight: normal; color: #555; padding-right: 1em; white-space: nowrap; }
table.stages tr.fail td { color: #c22; }
table.stages td, table.failures td { white-space: nowrap; }
.failures { margin: .5em 0; }
.note { font-size: 12px; color: #555; }
"""

SCRIPT = """
const root = document.documentElement;
let zoom = ZOOM0;
function setZoom(z) {
  zoom = Math.max(1, Math.min(32, z));
  root.style.setProperty('--zoom', zoom);
  document.getElementById('zoomval').textContent = zoom + 'x';
}
function flip(button) {
  const on = button.getAttribute('aria-pressed') !== 'true';
  button.setAttribute('aria-pressed', on ? 'true' : 'false');
  document.getElementById(button.dataset.target).src =
    document.getElementById(on ? button.dataset.b : button.dataset.a).src;
  button.querySelector('b').textContent = on ? 'port' : 'refrender';
}
function flipAll() { document.querySelectorAll('button.flip').forEach(flip); }
document.querySelectorAll('button.flip').forEach(function (b) {
  document.getElementById(b.dataset.target).src = document.getElementById(b.dataset.a).src;
  b.addEventListener('click', function () { flip(b); });
});
document.getElementById('zin').addEventListener('click', function () { setZoom(zoom * 2); });
document.getElementById('zout').addEventListener('click', function () { setZoom(zoom / 2); });
document.getElementById('flipall').addEventListener('click', flipAll);
document.getElementById('failonly').addEventListener('change', function (e) {
  document.body.classList.toggle('failonly', e.target.checked);
});
document.addEventListener('keydown', function (e) {
  if (e.altKey || e.ctrlKey || e.metaKey) return;
  if (e.key === 'f' || e.key === 'F') flipAll();
  else if (e.key === '+' || e.key === '=') setZoom(zoom * 2);
  else if (e.key === '-') setZoom(zoom / 2);
});
setZoom(zoom);
"""


def _pre(value) -> str:
    text = value if isinstance(value, str) else json.dumps(value, indent=1, sort_keys=True)
    return f"<pre>{esc(text, lines=True)}</pre>"


def _header(outcome, summary) -> str:
    from refrender.scene.config import format_config

    run, prof = outcome.run, outcome.profile
    n, bad = len(outcome.results), outcome.failing()
    verdict = (f"PASS: {n} of {n} stages within profile '{prof.name}'" if not bad else
               f"FAIL: {len(bad)} of {n} stages outside profile '{prof.name}'")
    gl = run.meta["gl"]
    cmds = summary["commands"]
    lines = [f"<h1>refrender compare: {esc(verdict)}</h1>",
             f"<p>Port: {esc(str(run.meta.get('port', 'unnamed')))} on <b>{esc(gl['GL_RENDERER'])}"
             f"</b> ({esc(gl['GL_VERSION'])}); {run.size} px, frame {run.frame}, yaw {run.yaw:g}, "
             f"pitch {run.pitch:g}; folder <code>{esc(str(run.folder))}</code>.</p>",
             f"<p>Profile <b>{esc(prof.name)}</b> ({esc(prof.source)}): {esc(prof.summary)}"
             + (f" Its envelope, for {gl.get('GL_SUBPIXEL_BITS') or f'{prof.subpixel_bits} (assumed)'} sub-pixel "
                f"bits: a vertex may lie up to {outcome.snap_distance_px:.4g} px from refrender's, and each value "
                f"must lie within the tolerance of the range refrender's renders under that freedom span "
                f"(docs/porting.md, \"The envelope\")." if outcome.snap_distance_px else "")
             + "</p>",
             "<h3>Reproduce</h3>", _pre("\n".join(c for c in (cmds.get("port"), cmds["compare"]) if c)),
             "<details><summary>the run's config (save as a file for --config)</summary>"
             + _pre(format_config(run.cfg, comments=False)) + "</details>",
             "<details><summary>profile bounds and their reasons</summary>" + _pre(prof.describe()) + "</details>",
             "<details><summary>provenance: refrender</summary>" + _pre(summary["refrender"]) + "</details>",
             "<details><summary>provenance: the port (run.json)</summary>"
             + _pre({"gl": gl, "port": run.meta.get("port"), "provenance": run.meta.get("provenance")}) + "</details>",
             '<p class=controls>zoom <button type=button id=zout aria-label="zoom out">-</button> '
             '<span id=zoomval aria-live=polite></span> <button type=button id=zin aria-label="zoom in">+</button> '
             '<button type=button id=flipall>flip every row (F)</button> '
             '<label><input type=checkbox id=failonly> failing stages only</label> '
             '<small>keys: F flips, + and - zoom</small></p>']
    rows = "".join(f'<tr class={"pass" if r.passed else "fail"}><td><a href="#s{i}">{esc(r.stage.name)}</a></td>'
                   f'<td>{"pass" if r.passed else "FAIL"}</td><td class=num>{100 * r.figures["identical_share"]:.3f}%'
                   f'</td><td class=num>{100 * r.figures["within_share"]:.3f}%</td><td class=num>'
                   f'{r.figures["counts"]["failed"]}</td><td>{esc(_max_diff(r.figures, ".3g"))}</td></tr>'
                   for i, r in enumerate(outcome.results))
    lines.append("<table class=stages><tr><th>stage</th><th>verdict</th><th>bit-identical</th><th>within</th>"
                 "<th>failing</th><th>max |difference| per channel</th></tr>" + rows + "</table>")
    return f'<header class="{"fail" if bad else "pass"}">' + "".join(lines) + "</header>"


def render_html(outcome, summary) -> str:
    size = outcome.run.size
    sections = [_stage_html(r, outcome.reference[r.stage.name], outcome.run.arrays[r.stage.name], i, outcome.profile)
                for i, r in enumerate(outcome.results)]
    zoom = 1 << max(0, min(3, (256 // size).bit_length() - 1))   # a power of two: whole pixels on screen
    return htmlpage.page(f"refrender compare: {escaped(str(outcome.run.folder))}",
                         _header(outcome, summary) + "".join(sections),
                         extra_css=STYLE.replace("NSIZE", str(size)), script=SCRIPT.replace("ZOOM0", str(zoom)))


def write_report(path, outcome) -> tuple[Path, Path]:
    """OUT.html and OUT.json (the summary), each written whole or not at all."""
    path = Path(path)
    summary = outcome.summary()
    json_path = path.with_suffix(".json")
    atomic_file_text(path, render_html(outcome, summary))
    atomic_file_text(json_path, json.dumps(summary, indent=1, sort_keys=True) + "\n")
    return path, json_path
