"""The one page shell of refrender's HTML pages: the golden harness's run summary and
review page (golden/summary.py, golden/review.py), the stage book of `refrender stages`
(scene/stagebook.py) and the compare report of `refrender compare` (port/report.py).

Each page used to write its own doctype, head and stylesheet, and they drifted apart:
two had no viewport (a phone showed them zoomed out), one framed its images in a grey
too light to part a white depth image from the white page, one did not frame them at
all. Here they are written once: ``page`` gives the whole document, with one stylesheet
(``CSS``) and the page's own rules after it, and the pieces the pages share: escaping,
an image (linked or embedded), a figure with its caption.

Every page stays one static file that opens offline: no network, no external
stylesheet, images linked by relative path or embedded as data: URLs. Standard library
only: this is the ground floor, below every page that uses it (tests/test_layering.py).

    page("title", "<h1>...</h1>", extra_css=".mine { ... }", script="...")
    figure(img("a.png", "what it shows", link=True), esc("a caption"))
"""

from __future__ import annotations

import base64
import html

# everything before the title: a test checks that every page begins with it
PREAMBLE = ('<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">')

CSS = """
:root { --n: 256; --zoom: 1; }
body { font: 15px/1.4 system-ui, sans-serif; margin: 0 auto; padding: .5em 1em; max-width: 80em;
       background: #f4f4f4; color: #111; }
h1 { font-size: 1.4em; } h2 { font-size: 1.1em; overflow-wrap: anywhere; margin: .3em 0; }
h3 { font-size: 1em; margin: .6em 0 .2em; }
p, li { overflow-wrap: anywhere; }
/* a card: white on the grey page, its left edge coloured by the page (a verdict, a change) */
header, section { background: white; margin: 1em 0; padding: .5em 1em; border-left: 6px solid #888; }
code, pre { background: #eee; padding: 1px 4px; overflow-wrap: anywhere; font-size: 13px; }
pre { padding: .5em; overflow-x: auto; overflow-wrap: normal; }
button { font: inherit; }
button:focus-visible, input:focus-visible, a:focus-visible { outline: 3px solid #06c; outline-offset: 2px; }
/* a table wider than a phone scrolls inside its card instead of widening the page */
table { border-collapse: collapse; font-size: 13px; display: block; max-width: 100%; overflow-x: auto; }
th, td { padding: 1px 6px; text-align: left; vertical-align: top; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
/* images: texels as squares at any zoom; a mid-grey frame shows on the white card and
   against black or white pixels; the checkerboard shows through transparent ones */
img { display: block; max-width: 100%; height: auto; border: 1px solid #777; image-rendering: pixelated;
      background: repeating-conic-gradient(#ccc 0 25%, #fff 0 50%) 0 0 / 16px 16px; }
figure { margin: 0; max-width: 100%; }
figcaption { font-size: 13px; color: #444; }
.figures { display: flex; flex-wrap: wrap; gap: .5em 1em; align-items: flex-start; }
/* the fixed image grid: every image --n px square at --zoom, one column width for all (the
   image and its frame), so the columns line up from row to row; captions above, images
   on one top edge */
.row { display: grid; gap: 1em;
       grid-template-columns: repeat(auto-fill, max(calc(var(--n) * var(--zoom) * 1px + 2px), 12em)); }
.row figure { display: flex; flex-direction: column; }
.row figcaption { flex: 1 0 auto; padding-bottom: 2px; }
img.z { width: calc(var(--n) * var(--zoom) * 1px); }
/* a table of contents: sections one a line, their entries run on in a smaller line */
nav.contents ul { margin: .2em 0; list-style: none; padding-left: 1em; }
nav.contents ul ul { font-size: 13px; }
nav.contents ul ul li { display: inline; }
nav.contents ul ul li:not(:last-child)::after { content: " · "; }
"""


def esc(value) -> str:
    """Any value as HTML text (quotes too: safe in an attribute)."""
    return html.escape(str(value))


def page(title: str, body: str, extra_css: str = "", script: str = "") -> str:
    """The whole document: the shell's head (``title`` escaped here), ``CSS`` then the
    page's own ``extra_css``, ``body`` (HTML) and, last in the body, ``script``."""
    tail = f"<script>{script}</script>" if script else ""
    return (f"{PREAMBLE}<title>{esc(title)}</title><style>{CSS}{extra_css}</style></head>"
            f"<body>{body}{tail}</body></html>\n")


def data_url(png: bytes) -> str:
    """PNG bytes as a data: URL, for a page that must stay one file."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def img(src: str | bytes | None, alt: str, cls: str = "", ident: str = "", width: int | None = None,
        height: int | None = None, link: bool = False) -> str:
    """An <img> of a linked file (``src`` a relative path), embedded PNG bytes, or none yet
    (None: a script sets it). width and height (the attributes) reserve its box before it
    loads; ``link`` wraps it in a link to the full-size file."""
    source = data_url(src) if isinstance(src, bytes) else src
    attrs = "".join(f' {name}="{esc(value)}"' for name, value in
                    (("class", cls), ("id", ident), ("src", source), ("alt", alt), ("width", width),
                     ("height", height)) if value not in (None, ""))
    tag = f"<img{attrs}>"
    return f'<a href="{esc(source)}">{tag}</a>' if link and isinstance(src, str) else tag


def figure(content: str, caption: str, cls: str = "", ident: str = "", caption_first: bool = False) -> str:
    """A <figure>: ``content`` and ``caption`` are HTML (escape text with ``esc``); the
    caption goes under it, or above (``caption_first``, as in the fixed grid)."""
    attrs = (f' id="{esc(ident)}"' if ident else "") + (f' class="{esc(cls)}"' if cls else "")
    caption = f"<figcaption>{caption}</figcaption>"
    inner = caption + content if caption_first else content + caption
    return f"<figure{attrs}>{inner}</figure>"
