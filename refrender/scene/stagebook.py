"""The stage book: every pass and buffer of one frame as captioned images, in the order the
pipeline runs, and an index.html that walks through them (docs/explain.md, "The stage book").
Static files only: the page opens from disk.

    pages = stage_pages(scene, Shot(frame, yaw, pitch, size), progress)   # [(section, [Figure])]
    write_stage_book(folder, pages, info)
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from refrender.htmlpage import esc, figure, img as img_tag, page
from refrender.scene.frame.driver import Shot
from refrender.scene.output import save_png
from refrender.scene.stage_images import event_view, gbuffer_view, render_view
from refrender.scene.stages import of_kind

NAME = re.compile(r"[0-9]{2}-[a-z0-9-]+\.png|index\.html|stages\.json|events\.json")
MARKER = "stages.json"


@dataclass
class Figure:
    file: str
    title: str
    caption: str
    image: np.ndarray


def face_slug(face: str) -> str:
    return {"+": "p", "-": "n"}[face[0]] + face[1].lower()


def stage_pages(scene, shot: Shot, advance=lambda note: None) -> list[tuple[str, str, list]]:
    """(section title, section text, figures) in pipeline order."""
    events = scene.events(shot.frame)
    arrays = scene.gbuffer(shot.size).arrays()
    static = []
    for a in (stage.attachment for stage in of_kind("gbuffer")):
        img, how = gbuffer_view(arrays, a)
        static.append(Figure(f"01-static-{a}.png", f"G-buffer {a}", how, img))
    advance("G-buffer")
    by_draw = []
    for e in events:
        if e["pass"] != "static" or e["kind"] != "draw":
            continue
        for a in ("color", "depth"):
            img, how = event_view(scene, e["event"], a, shot)
            by_draw.append(Figure(f"02-event-{e['event']:02d}-{e['object']}-{face_slug(e['face'])}-{a}.png",
                                  f"event {e['event']}: {e['object']} on face {e['face']}, {a}",
                                  f"{e['call']}; {how}", img))
        advance(f"event {e['event']}")
    terms = []
    for stage in of_kind("final"):
        name = stage.item
        img, how = render_view(scene, stage.name, shot)
        terms.append(Figure(f"03-term-{name}.png", f"final pass: {name}", how, img))
    advance("final pass")
    objects = []
    for stage in of_kind("animated"):
        name = stage.item
        img, how = render_view(scene, stage.name, shot)
        objects.append(Figure(f"04-object-{name}.png", name, how, img))
    for e in events:
        if e["pass"] == "animated":
            img, how = event_view(scene, e["event"], "color", shot)
            objects.append(Figure(f"05-event-{e['event']:02d}-{e['object']}.png",
                                  f"event {e['event']}: after {e['object']}", f"{e['call']}; {how}", img))
    advance("animated pass")
    img, how = render_view(scene, "frame", shot)
    return [("1. Static pass: the cube-map G-buffer",
             "Sea, sand and rocks are rendered once into the six faces of a cube map around the viewer "
             "(depth test LEQUAL). Each attachment is shown as an unfolded cube, faces labelled with their GL names.",
             static),
            ("2. The G-buffer, draw by draw",
             "Per face: glClear, then sea, sand and rocks. Each image is the attachment as it stood after one draw; "
             "faces not rendered yet are left blank.", by_draw),
            ("3. Final pass: the lighting terms",
             "One full-screen quad: per pixel, ComputeVector gives the view direction, the G-buffer is read in that "
             "direction and shaded. Each image switches some terms on (the terms uniform).", terms),
            ("4. Animated pass", "Seaweed, bubbles and sun rays, blended (SRC_ALPHA, ONE_MINUS_SRC_ALPHA) over the "
             "final pass: each object alone, then the window after each draw.", objects),
            ("5. The frame", "What refrender render writes for these settings.",
             [Figure("06-frame.png", "the frame", how, img)])]


# the stage book's own rules, after the shell's (refrender/htmlpage.py): image widths (a
# small stage at least 256 px wide, the draw-by-draw images two to a line), the events table
CSS = """
img.small { width: 256px; } img.half, figure.half { width: 400px; }
figcaption { max-width: 520px; }
#events td, #events th { border: 1px solid #ccc; padding: 2px 6px; }
"""


def figure_id(f: Figure) -> str:
    """The anchor of a figure in index.html: f- and its file name without .png (an id that
    starts with a letter is also a CSS selector)."""
    return "f-" + f.file.removesuffix(".png")


def contents_html(pages, events: list) -> str:
    """The table of contents: every section, and under it a link to each of its figures."""
    parts = ["<nav class=contents aria-label=contents><h2>Contents</h2><ul>",
             f'<li><a href="#events">Events</a>: the frame\'s {len(events)} GL commands</li>']
    for k, (title, _, figures) in enumerate(pages, 1):
        links = "".join(f'<li><a href="#{esc(figure_id(f))}">{esc(f.title)}</a></li>' for f in figures)
        parts.append(f'<li><a href="#s{k}">{esc(title)}</a><ul>{links}</ul></li>')
    return "".join(parts) + "</ul></nav>"


def _figure_html(f: Figure) -> str:
    half = f.file.startswith("02-")
    cls = "small" if f.image.shape[1] < 256 else ("half" if half else "")
    h, w = f.image.shape[:2]
    return figure(img_tag(f.file, f.title, cls, width=w, height=h),
                  f"<b>{esc(f.title)}</b>: {esc(f.caption)}", "half" if half else "", figure_id(f))


def page_html(pages, info: dict, events: list) -> str:
    parts = ["<h1>refrender stage book</h1>",
             f"<p>Frame {info['frame']}, yaw {info['yaw']:g}, pitch {info['pitch']:g}, {info['size']} x "
             f"{info['size']} px. Every pass and buffer in the order the pipeline runs.</p>",
             contents_html(pages, events),
             f"<details id=events><summary>Events: the frame's {len(events)} GL commands in submission order</summary>"
             "<table><tr><th>#</th><th>pass</th><th>object</th><th>face</th><th>call</th>"
             "<th>depth</th><th>blend</th></tr>"]
    for e in events:
        s = e.get("state", {})
        depth = f"{s['depth_func']}, mask {'on' if s['depth_mask'] else 'off'}" if s.get("depth_test") else "off"
        blend = f"{s['blend_src']}, {s['blend_dst']}" if s.get("blend") else "off"
        if e["kind"] != "draw":
            depth = blend = ""
        parts.append(f"<tr><td>{e['event']}</td><td>{e['pass']}</td><td>{esc(str(e['object'] or ''))}</td>"
                     f"<td>{esc(e['face'] or '')}</td><td><code>{esc(e['call'])}</code></td>"
                     f"<td>{esc(depth)}</td><td>{esc(blend)}</td></tr>")
    parts.append("</table></details>")
    for k, (title, text, figures) in enumerate(pages, 1):
        parts.append(f"<section id=s{k}><h2>{esc(title)}</h2><p>{esc(text)}</p><div class=figures>"
                     + "".join(_figure_html(f) for f in figures) + "</div></section>")
    return page("refrender stage book", "\n".join(parts), extra_css=CSS)


def write_stage_book(folder: Path, pages, info: dict, events: list) -> list[Path]:
    written = [save_png(folder / f.file, f.image) for _, _, figures in pages for f in figures]
    listing = [{"file": f.file, "section": title, "title": f.title, "caption": f.caption}
               for title, _, figures in pages for f in figures]
    for name, text in ((MARKER, json.dumps({**info, "images": listing}, indent=1)),
                       ("events.json", json.dumps(events, indent=1)),
                       ("index.html", page_html(pages, info, events))):
        (folder / name).write_text(text + ("\n" if not text.endswith("\n") else ""), encoding="utf-8")
        written.append(folder / name)
    return written
