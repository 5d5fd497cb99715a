"""HTML building blocks shared by the run summary (summary.py) and the review page
(review.py), on the one page shell (refrender/htmlpage.py): no script, no network.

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

import re

from refrender import htmlpage
from refrender.htmlpage import esc, figure, img

# the golden pages' own rules, after the shell's (refrender/htmlpage.py): card colours by
# outcome, the banner, the command boxes and the flip control
STYLE = """
section.failed, section.missing, section.mismatch, section.corrupt { border-color: #c22; }
section.passed-within-tolerance { border-color: #d90; }
section.created, section.rewritten, section.removed { border-color: #26c; }
section.passed, section.accepted { border-color: #2a2; }
.banner { background: #fde8e8; border: 2px solid #c22; padding: .5em 1em; }
.banner.ok { background: #e8f6e8; border-color: #2a2; }
.banner.none { background: #eef0f4; border-color: #667; }
.cmd { display: block; white-space: pre-wrap; padding: .4em; margin: .3em 0; font-family: monospace;
       background: #eee; overflow-wrap: anywhere; }
img { width: 256px; }
img.crop { width: 192px; }
/* the stacked pair takes its images' frame inside its width: 256 px of pixels, as beside it */
.stack { position: relative; display: block; width: 258px; max-width: 100%; }
.stack img { width: 100%; box-sizing: border-box; }
.stack img.over { position: absolute; left: 0; top: 0; height: 100%; opacity: 0; }
.flip:has(input:checked) img.over, .stack:hover img.over { opacity: 1; }
.flip:has(input:focus-visible) .stack { outline: 3px solid #06c; outline-offset: 2px; }
.state { position: absolute; left: 0; bottom: 0; background: rgba(0,0,0,.65); color: white;
         font-size: 12px; padding: 0 4px; }
.state::before { content: attr(data-off); }
.flip:has(input:checked) .state::before, .stack:hover .state::before { content: attr(data-on); }
ul.cases { padding-left: 1.2em; }
"""


def page(title: str, body: str) -> str:
    """A golden page: the shell with the golden pages' own rules."""
    return htmlpage.page(title, body, extra_css=STYLE)


def _figure(src: str, alt: str, caption: str, css: str = "") -> str:
    return figure(img(src, alt, css, link=True), esc(caption))


def flip(rel: str, before: str, after: str) -> str:
    """expected.png under actual.png; ticking the box (Tab to it, Space) or hovering shows actual."""
    box = "flip-" + re.sub(r"[^A-Za-z0-9_-]", "_", rel)  # one case folder per page: unique
    stack = (f'<span class="stack">{img(f"{rel}/expected.png", before)}{img(f"{rel}/actual.png", after, "over")}'
             f'<span class="state" data-off="{esc(before)}" data-on="{esc(after)}"></span></span>')
    return figure(stack, f'<input type="checkbox" id="{box}"><label for="{box}">flip to {esc(after)} '
                         f'(Space; or hover)</label><br>full size: <a href="{esc(rel)}/expected.png">{esc(before)}</a>',
                  cls="flip")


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
