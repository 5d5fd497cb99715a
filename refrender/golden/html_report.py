"""results/golden/report.html: every failed case's images side by side (GOLDEN.md §4.7).

One self-contained page (inline CSS, no script, no network) that links the
artifacts by relative path, so the whole results/golden folder can be downloaded
from CI and opened as it is. Per case: expected, actual (hover the expected image
to flip to the actual one), diff x16 and mask, zoomed with pixelated rendering,
the key numbers from stats.json and the command that accepts the case.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

STYLE = """
body { font: 14px system-ui, sans-serif; margin: 1em 2em; background: #f4f4f4; }
section { background: white; margin: 1em 0; padding: .5em 1em; border-left: 6px solid #c22; }
section.missing { border-color: #d90; }
figure { display: inline-block; margin: 0 1em 0 0; vertical-align: top; }
figcaption { font-size: 12px; color: #555; }
img { image-rendering: pixelated; width: 256px; background: repeating-conic-gradient(#ccc 0 25%, #fff 0 50%) 0 0 / 16px 16px; }
.flip { position: relative; display: inline-block; }
.flip img + img { position: absolute; left: 0; top: 0; opacity: 0; }
.flip:hover img + img { opacity: 1; }
code { background: #eee; padding: 1px 4px; }
"""


def _numbers(stats: dict) -> str:
    image = stats.get("image") or {}
    parts = [f"verdict: {stats['verdict']}"]
    if "differing_pixels" in image:
        # stats.json has sorted keys: put the channels back in RGBA order.
        maxes = " ".join(f"{c}={image['max_abs_diff'][c]}" for c in "RGBA" if c in image["max_abs_diff"])
        parts.append(f"{image['differing_pixels']} pixels differ ({image['differing_percent']} %), "
                     f"max |Δ| {maxes}")
    for name, array in (stats.get("arrays") or {}).items():
        if array.get("differing_values"):
            parts.append(f"array {name}: {array['differing_values']} values differ by bits")
    parts += stats.get("problems", [])
    return "<br>".join(html.escape(p) for p in parts)


def _figure(rel: str, name: str, caption: str) -> str:
    return f'<figure><img src="{html.escape(rel)}/{name}" alt="{name}"><figcaption>{caption}</figcaption></figure>'


def _section(results_dir: Path, stats_path: Path) -> str:
    stats = json.loads(stats_path.read_text(encoding="utf-8"))
    rel = stats_path.parent.relative_to(results_dir).as_posix()
    files = set(stats.get("files", []))
    figures = []
    if {"expected.png", "actual.png"} <= files:
        figures.append(f'<figure><span class="flip"><img src="{rel}/expected.png" alt="expected">'
                       f'<img src="{rel}/actual.png" alt="actual"></span>'
                       "<figcaption>expected (hover: actual)</figcaption></figure>")
    for name, caption in (("actual.png", "actual"), ("diff.png", "|Δ| ×16"), ("mask.png", "mask")):
        if name in files:
            figures.append(_figure(rel, name, caption))
    case = html.escape(stats["case"])
    return (f'<section class="{html.escape(stats["verdict"])}"><h2>{case}</h2>'
            f'<p>{html.escape(str(stats.get("test")))}<br>{_numbers(stats)}</p>{"".join(figures)}'
            f"<p>accept: <code>python -m refrender.golden accept {case}</code></p></section>")


def write_html_report(results_dir) -> Path | None:
    """Write report.html for every case that has artifacts; None when there are none."""
    results_dir = Path(results_dir)
    out = results_dir / "report.html"
    stats_files = sorted(results_dir.glob("*/*/stats.json"))
    if not stats_files:
        out.unlink(missing_ok=True)  # a stale page would show cases that pass now
        return None
    body = "".join(_section(results_dir, path) for path in stats_files)
    page = (f"<!doctype html><html><head><meta charset=\"utf-8\"><title>refrender golden failures</title>"
            f"<style>{STYLE}</style></head><body><h1>{len(stats_files)} golden case(s) with artifacts</h1>"
            f"<p>green = exact, dark green = within threshold, yellow = passed by position deviation "
            f"or fuzzy search, red = failed.</p>{body}</body></html>\n")
    out.write_text(page, encoding="utf-8")
    return out
