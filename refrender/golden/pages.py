"""HTML building blocks shared by the run summary (summary.py) and the review page
(review.py): one self-contained style, no script, no network.

Every page links its images by relative path, so the results folder can be taken
from CI as it is and opened offline. A case's figures: the two images stacked
with a flip control (a checkbox, so it works from the keyboard: Tab to it, Space
flips; hovering flips too), the second image alone, |Δ| x16, the mask, and the
pixels around the first difference magnified; every image links its full-size
file.
Images are zoomed with pixelated rendering and shrink to the page on narrow
screens.
"""

from __future__ import annotations

import html
import re

STYLE = """
body { font: 15px/1.4 system-ui, sans-serif; margin: 0 auto; padding: .5em 1em; max-width: 80em;
       background: #f4f4f4; color: #111; }
h1 { font-size: 1.4em; } h2 { font-size: 1.1em; overflow-wrap: anywhere; margin: .3em 0; }
section { background: white; margin: 1em 0; padding: .5em 1em; border-left: 6px solid #888; }
section.failed, section.missing, section.mismatch, section.corrupt { border-color: #c22; }
section.passed-within-tolerance { border-color: #d90; }
section.created, section.rewritten, section.removed { border-color: #26c; }
section.passed, section.accepted { border-color: #2a2; }
.banner { background: #fde8e8; border: 2px solid #c22; padding: .5em 1em; }
.banner.ok { background: #e8f6e8; border-color: #2a2; }
.banner.none { background: #eef0f4; border-color: #667; }
code, .cmd { background: #eee; padding: 1px 4px; overflow-wrap: anywhere; }
.cmd { display: block; white-space: pre-wrap; padding: .4em; margin: .3em 0; font-family: monospace; }
p, li { overflow-wrap: anywhere; }
.figures { display: flex; flex-wrap: wrap; gap: .5em 1em; align-items: flex-start; }
figure { margin: 0; max-width: 100%; }
figcaption { font-size: 13px; color: #444; }
img { image-rendering: pixelated; width: 256px; max-width: 100%; height: auto; display: block;
      background: repeating-conic-gradient(#ccc 0 25%, #fff 0 50%) 0 0 / 16px 16px; }
img.crop { width: 192px; }
.stack { position: relative; display: block; width: 256px; max-width: 100%; }
.stack img { width: 100%; }
.stack img.over { position: absolute; left: 0; top: 0; height: 100%; opacity: 0; }
.flip:has(input:checked) img.over, .stack:hover img.over { opacity: 1; }
.flip:has(input:focus-visible) .stack { outline: 3px solid #06c; outline-offset: 2px; }
.state { position: absolute; left: 0; bottom: 0; background: rgba(0,0,0,.65); color: white;
         font-size: 12px; padding: 0 4px; }
.state::before { content: attr(data-off); }
.flip:has(input:checked) .state::before, .stack:hover .state::before { content: attr(data-on); }
h3 { font-size: 1em; margin: .6em 0 .2em; }
ul.cases { padding-left: 1.2em; }
"""

def esc(value) -> str:
    return html.escape(str(value))


def page(title: str, body: str) -> str:
    return ("<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{esc(title)}</title><style>{STYLE}</style></head><body>{body}</body></html>\n")


def _linked(src: str, alt: str, css: str = "") -> str:
    cls = f' class="{css}"' if css else ""
    return f'<a href="{esc(src)}"><img src="{esc(src)}" alt="{esc(alt)}"{cls}></a>'


def _figure(src: str, alt: str, caption: str, css: str = "") -> str:
    return f"<figure>{_linked(src, alt, css)}<figcaption>{esc(caption)}</figcaption></figure>"


def flip(rel: str, before: str, after: str) -> str:
    """expected.png under actual.png; ticking the box (Tab to it, Space) or hovering shows actual."""
    box = "flip-" + re.sub(r"[^A-Za-z0-9_-]", "_", rel)  # one case folder per page: unique
    return (f'<figure class="flip"><span class="stack"><img src="{esc(rel)}/expected.png" alt="{esc(before)}">'
            f'<img class="over" src="{esc(rel)}/actual.png" alt="{esc(after)}">'
            f'<span class="state" data-off="{esc(before)}" data-on="{esc(after)}"></span></span>'
            f'<figcaption><input type="checkbox" id="{box}"><label for="{box}">flip to {esc(after)} '
            f'(Space; or hover)</label><br>full size: <a href="{esc(rel)}/expected.png">{esc(before)}</a>'
            f"</figcaption></figure>")


def case_figures(rel: str, stats: dict, before: str = "expected", after: str = "actual") -> str:
    """The figures of one case folder (rel: its path from the page), from its stats.json."""
    files = set(stats.get("files", []))
    figures = []
    if {"expected.png", "actual.png"} <= files:
        figures.append(flip(rel, before, after))  # shows the expected image: not repeated alone
    elif "expected.png" in files:
        figures.append(_figure(f"{rel}/expected.png", before, f"{before} (click: full size)"))
    for name, caption in (("actual.png", after), ("diff.png", "|Δ| ×16"),
                          ("diff_alpha.png", "alpha |Δ| ×16"), ("mask.png", "mask")):
        if name in files:
            figures.append(_figure(f"{rel}/{name}", caption, f"{caption} (click: full size)"))
    out = f'<div class="figures">{"".join(figures)}</div>'
    crop = stats.get("crop")
    if crop:
        out += (f"<h3>Around the first difference: {crop['width']}×{crop['height']} px from x={crop['x']}, "
                f"row {crop['row_from_top']}, magnified</h3><div class=\"figures\">" + "".join(
                    _figure(f"{rel}/crop.{name}.png", f"{caption} around the first difference", caption, "crop")
                    for name, caption in (("expected", before), ("actual", after), ("mask", "mask"))) + "</div>")
    links = " · ".join(f'<a href="{esc(rel)}/{esc(n)}">{esc(n)}</a>' for n in stats.get("files", [])
                       if not n.endswith(".png"))
    return out + (f"<p>files: {links}</p>" if links else "")


def image_numbers(stats: dict | None) -> list[str]:
    """The key numbers of an image comparison's stats, as lines of text."""
    if not stats:
        return []
    if "shape_mismatch" in stats:
        m = stats["shape_mismatch"]
        return [f"shape {m['actual']}, the golden's {m['expected']}"]
    maxes = " ".join(f"{c}={stats['max_abs_diff'][c]}" for c in "RGBA" if c in stats["max_abs_diff"])
    lines = [f"{stats['differing_pixels']} pixels differ ({stats['differing_percent']} %), max |Δ| {maxes}"]
    first = stats.get("first_difference")
    if first:
        lines.append(f"first at x={first['x']}, row {first['row_from_top']} from the top: "
                     f"{first['expected']} → {first['actual']}")
    return lines


def array_numbers(arrays: dict) -> list[str]:
    return [f"array {name}: {a['differing_values']} values differ by bits" for name, a in sorted(arrays.items())
            if a.get("differing_values")]


def lines_html(lines) -> str:
    return "<br>".join(esc(line) for line in lines)
