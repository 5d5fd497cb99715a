"""The web app's requests and answers, independent of the HTTP server (docs/explain.md).

    app = App(cfg)
    status, content_type, body = app.handle("GET", "/api/image?view=frame&yaw=30")

Every answer is (status, content type, bytes): 200 with the content, 400 for a malformed or
out-of-range parameter, 404 for a path the app does not have, 405 for a method the path does
not take (App.allow says which it does), 500 (one line) when something fails inside; a failing
request never stops the app. Only the files of STATIC are served, by exact name, so no path
reaches the file system. HEAD is answered as GET (the server leaves the body out).

Numbers in a query are ASCII: an integer is an optional minus and 1 to 20 digits 0-9, a number
also takes a decimal point and an exponent (`-12.5`, `1e2`); a plus sign, spaces,
underscores, other scripts' digits (`３２`), `nan` and `inf` are malformed (400).

The caches live within a budget of bytes (App.cache, an LRU by bytes, CACHE_MIB by default):
the scene's G-buffers, one per size, are its only per-size or per-view state (encoded images
and histories are not kept), so the largest size served is the one whose G-buffer fits.

A POST route (App.add_post_route) takes a body of at most its `max_body` bytes; the server
(refrender.web.server) checks Host, Origin and the body's framing before the app sees it.
"""

from __future__ import annotations

import ctypes
import json
import math
import re
import threading
from collections import OrderedDict
from collections.abc import Callable, MutableMapping
from dataclasses import dataclass
from importlib import resources
from urllib.parse import parse_qs, urlsplit

import numpy as np

from refrender.errors import UserError, one_line, shown
from refrender.scene.config import BY_NAME
from refrender.scene.output import png_bytes
from refrender.web.httperror import HttpError

STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8"),
          "/validate": ("validate.html", "text/html; charset=utf-8"),      # refrender.web.validate's page
          "/validate.js": ("validate.js", "text/javascript; charset=utf-8"),
          "/validate.css": ("validate.css", "text/css; charset=utf-8")}
MAX_SIZE = BY_NAME["winSize"].hi
CACHE_MIB = 256   # the default budget of App.cache (refrender serve --cache-mib)
INTEGER = re.compile(r"-?[0-9]{1,20}")                                # [0-9]: ASCII digits only
NUMBER = re.compile(r"-?(?:[0-9]{1,20}(?:\.[0-9]{0,20})?|\.[0-9]{1,20})(?:[eE][-+]?[0-9]{1,3})?")
IMAGE_FORMATS = ("png", "rgba")   # /api/image's format: a PNG, or the raw RGBA8 bytes of a window view


def ascii_int(text: str) -> int:
    """int(text) for INTEGER's ASCII form only (Python's int() also takes '３２', '3_2', ' 32', '+32')."""
    if not INTEGER.fullmatch(text):
        raise ValueError(text)
    return int(text)


def ascii_float(text: str) -> float:
    """float(text) for NUMBER's ASCII form only (no nan, inf, underscores, spaces or '+')."""
    if not NUMBER.fullmatch(text):
        raise ValueError(text)
    return float(text)


PARAMS = {  # name: (parse, default); the ranges are checked in App._params
    "view": (str, "frame"), "attachment": (str, "color"), "frame": (ascii_int, 0), "yaw": (ascii_float, 0.0),
    "pitch": (ascii_float, 0.0), "size": (ascii_int, None), "event": (ascii_int, None), "x": (ascii_int, None),
    "y": (ascii_int, None), "face": (ascii_int, None), "format": (str, "png")}
ROUTE_PARAMS = {"/api/image": ("view", "attachment", "frame", "yaw", "pitch", "size", "event", "format"),
                "/api/history": ("x", "y", "frame", "yaw", "pitch", "size"), "/api/events": ("frame",),
                "/api/texels": ("view", "face", "event", "frame", "yaw", "pitch", "size"), "/api/info": ()}


def png(image) -> bytes:
    """The app's PNGs: stored without zlib compression (level 0), half the time of level 1; the
    page is on loopback, where bytes are cheap and time is not."""
    return png_bytes(image, compress_level=0)


def rgba(image) -> bytes:
    """An (h, w, 3) uint8 image as its RGBA8 bytes, alpha 255, row 0 = top: the pixels of its
    PNG exactly, as the page's ImageData takes them (no decoding; /api/image?format=rgba)."""
    h, w = image.shape[:2]
    out = np.empty((h, w, 4), np.uint8)
    out[..., :3] = image
    out[..., 3] = 255
    return out.tobytes()


class ByteLRU(MutableMapping):
    """A mapping whose values' bytes (`nbytes(value)`) stay within `budget`: storing a value
    first drops the least recently used ones (a read counts as a use) until it fits. A value
    larger than the whole budget is kept alone. Not locked: its user serialises access."""

    def __init__(self, budget: int, nbytes: Callable[[object], int]):
        self.budget, self.nbytes, self.bytes = int(budget), nbytes, 0
        self._items: OrderedDict = OrderedDict()   # key -> (value, bytes), least recent first

    def __getitem__(self, key):
        value, _ = self._items[key]
        self._items.move_to_end(key)
        return value

    def __setitem__(self, key, value) -> None:
        self.pop(key, None)
        n = int(self.nbytes(value))
        self.make_room(n)
        self._items[key] = (value, n)
        self.bytes += n

    def __delitem__(self, key) -> None:
        self.bytes -= self._items.pop(key)[1]

    def __iter__(self):
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def make_room(self, n: int) -> None:
        """Drop the least recently used values until `n` more bytes fit (or nothing is left)."""
        while self._items and self.bytes + n > self.budget:
            del self[next(iter(self._items))]


def trim_heap() -> bool:
    """Give the free pages inside malloc's heap back to the system (glibc's malloc_trim(0));
    False where the C library has none. glibc serves a block from mmap, returned when freed,
    only above a threshold it raises to the size of each large block freed (up to 32 MiB):
    below it an evicted G-buffer's arrays stay in the heap, fragmented, and without a trim
    the RSS crept past the cache's budget sweep after sweep."""
    try:
        return bool(ctypes.CDLL(None).malloc_trim(0))
    except (OSError, AttributeError, TypeError):   # TypeError: Windows' CDLL takes no None
        return False


def gbuffer_nbytes(gbuffer) -> int:
    return sum(a.nbytes for a in gbuffer.arrays().values())


def gbuffer_bytes(size: int) -> int:
    """What a size-N G-buffer holds: six N x N faces of every attachment (passes.GBuffer)."""
    from refrender.scene.frame.passes import GBuffer

    return gbuffer_nbytes(GBuffer(1)) * size * size


@dataclass(frozen=True)
class PostRoute:
    """The hook for a route that takes a body (none exists yet; a page that sends a GPU port's
    read-back will be one). The server (refrender.web.server) answers 411 without a
    Content-Length, 413 above `max_body` bytes (before reading any), 501 for a
    Transfer-Encoding and 403 for another origin; else it reads the whole body and the app
    calls handler(query, body) under its lock, whose (status, content type, bytes) is the
    answer. HttpError and UserError become 4xx JSON as for the GET routes."""

    max_body: int
    handler: Callable[[str, bytes], tuple[int, str, bytes]]


class App:
    def __init__(self, cfg, max_size: int = MAX_SIZE, scene=None, cache_bytes: int = CACHE_MIB << 20):
        from refrender.scene.render import Scene

        self.cfg = cfg
        self.scene = scene or Scene(cfg)
        # The scene's per-size G-buffers go into the budget: Scene.gbuffer only tests, stores
        # and reads its _gbuffers mapping, so an LRU by bytes can stand in for its dict.
        self.cache = ByteLRU(cache_bytes, gbuffer_nbytes)
        old = self.scene._gbuffers
        for size in list(old):
            self.cache[size] = old[size]
        self.scene._gbuffers = self.cache
        fits = math.isqrt(self.cache.budget // gbuffer_bytes(1))   # the largest G-buffer within the budget
        self.max_size = max(1, min(int(max_size), MAX_SIZE, fits))
        self.default_size = min(cfg.winSize, 256, self.max_size)
        self.post_routes: dict[str, PostRoute] = {}
        self.lock = threading.Lock()   # one render at a time: the scene's caches are not shared safely
        self.get_prefixes: dict[str, Callable[[str, str], tuple[int, str, bytes]]] = {}
        from refrender.web import validate

        validate.install(self)   # /validate's routes (refrender.web.validate)

    def add_get_prefix(self, prefix: str, handler) -> None:
        """Serve GET (and HEAD) of every path under `prefix` by handler(path, query), outside the
        render lock (the handler keeps its own); HttpError and UserError become 4xx JSON."""
        self.get_prefixes[prefix] = handler

    def add_post_route(self, path: str, max_body: int, handler) -> None:
        """Serve POST `path` (PostRoute): a body of at most `max_body` bytes, handler(query, body)."""
        if path in STATIC or path in ROUTE_PARAMS or not path.startswith("/api/"):
            raise ValueError(f"{path}: a POST route is a new path under /api/")
        self.post_routes[path] = PostRoute(int(max_body), handler)

    def post_route(self, path: str) -> PostRoute | None:
        return self.post_routes.get(path)

    def allow(self, path: str) -> str:
        """The methods `path` takes, as the Allow header of a 405 lists them."""
        return "POST" if path in self.post_routes else "GET, HEAD"

    def handle(self, method: str, target: str, body: bytes = b"") -> tuple[int, str, bytes]:
        try:
            url = urlsplit(target)
            if method not in self.allow(url.path).split(", "):
                raise HttpError(405, f"method {shown(method, 20)}: {url.path[:200]} takes {self.allow(url.path)}")
            if url.path in self.post_routes:
                with self.lock:
                    return self.post_routes[url.path].handler(url.query, body)
            if url.path in STATIC:
                name, kind = STATIC[url.path]
                return 200, kind, resources.files(__package__).joinpath("static", name).read_bytes()
            for prefix, handler in self.get_prefixes.items():
                if url.path.startswith(prefix):
                    return handler(url.path, url.query)
            if url.path not in ROUTE_PARAMS:
                raise HttpError(404, f"{url.path[:200]}: no such page (try / or /api/info)")
            params = self._params(url.path, url.query)
            with self.lock:
                if "size" in params and params["size"] not in self.cache:   # a G-buffer to render: room first
                    self.cache.make_room(gbuffer_bytes(params["size"]))
                    trim_heap()
                return getattr(self, "api_" + url.path.rsplit("/", 1)[1])(**params)
        except HttpError as exc:
            return exc.status, "application/json", _error(str(exc))
        except UserError as exc:
            return 400, "application/json", _error(one_line(str(exc)))
        except Exception as exc:  # noqa: BLE001 (the server stays up; the reason goes back in one line)
            return 500, "application/json", _error(f"internal error: {type(exc).__name__}: {one_line(str(exc))}")

    def _params(self, route: str, query: str, allowed: tuple | None = None) -> dict:
        """The parameters of `query` (those of ROUTE_PARAMS[route], or `allowed`), parsed and checked."""
        try:
            raw = parse_qs(query, keep_blank_values=True, strict_parsing=bool(query), max_num_fields=20)
        except ValueError as exc:
            raise HttpError(400, f"query {query[:100]!r}: malformed ({exc})") from None
        allowed = ROUTE_PARAMS[route] if allowed is None else allowed
        out = {}
        for name, values in raw.items():
            if name not in allowed:
                raise HttpError(400, f"parameter {name[:40]!r}: not one of {', '.join(allowed) or 'none'} for {route}")
            if len(values) != 1:
                raise HttpError(400, f"parameter {name}: given {len(values)} times; give it once")
            parse = PARAMS[name][0]
            try:
                out[name] = parse(values[0])
            except ValueError:
                what = "an integer (ASCII digits 0-9, an optional minus)" if parse is ascii_int else \
                    "a number (ASCII, as -12.5 or 1e2)"
                raise HttpError(400, f"{name}={shown(values[0], 40)}: expected {what}")
        for name in allowed:
            out.setdefault(name, PARAMS[name][1])
        self._check(out)
        return out

    def _check(self, p: dict) -> None:
        from refrender.scene.frame.camera import PITCH_MAX, YAW_MAX
        from refrender.scene.config.limits import check_frame

        for name, limit in (("yaw", YAW_MAX), ("pitch", PITCH_MAX)):
            if name in p and not (math.isfinite(p[name]) and -limit <= p[name] <= limit):
                raise HttpError(400, f"{name}={p[name]:g}: expected degrees from -{limit:g} to {limit:g}")
        if "size" in p:
            p["size"] = self.default_size if p["size"] is None else p["size"]
            if not 1 <= p["size"] <= self.max_size:
                raise HttpError(400, f"size={p['size']}: expected 1 to {self.max_size} pixels (the server's limit: "
                                     "--max-size, and a G-buffer within --cache-mib)")
        if "frame" in p:
            if p["frame"] < 0:
                raise HttpError(400, f"frame={p['frame']}: expected a frame number >= 0")
            check_frame(self.cfg, p["frame"], f"frame={p['frame']}")
        if p.get("format", "png") not in IMAGE_FORMATS:
            raise HttpError(400, f"format={shown(p['format'], 20)}: expected {' or '.join(IMAGE_FORMATS)}")
        if p.get("format") == "rgba" and (p["event"] is not None or p["view"].startswith("gbuffer/")):
            raise HttpError(400, "format=rgba: a window view (frame, final/*, animated/*) without event only, "
                                 "size x size pixels; the others are PNG")
        if p.get("face") is not None and not 0 <= p["face"] < 6:
            raise HttpError(400, f"face={p['face']}: expected a cube face 0 to 5 (+X, -X, +Y, -Y, +Z, -Z)")
        for name in ("x", "y"):
            if name in p and p[name] is None:
                raise HttpError(400, f"parameter {name}: required (a pixel in window coordinates)")

    # --- routes -----------------------------------------------------------------------------

    def api_info(self) -> tuple[int, str, bytes]:
        from refrender.scene.config.limits import max_frame
        from refrender.scene.stage_images import ATTACHMENTS, VIEWS, texel_format

        return _json({"views": list(VIEWS), "attachments": list(ATTACHMENTS), "size": self.default_size,
                      "texel_formats": {v: dict(zip(("format", "dtype", "channels"), texel_format(v))) for v in VIEWS},
                      "max_size": self.max_size, "max_frame": max_frame(self.cfg),
                      "fps": 1.0 / self.cfg.timeStep, "config_size": self.cfg.winSize})

    def api_image(self, view, attachment, frame, yaw, pitch, size, event, format) -> tuple[int, str, bytes]:
        """The view as a PNG, or (format=rgba, a window view: _check) its size x size RGBA8 bytes."""
        from refrender.scene.frame.driver import Shot
        from refrender.scene.stage_images import event_view, render_view

        if event is None:
            image, how = render_view(self.scene, view, Shot(frame, yaw, pitch, size))
        else:
            image, how = event_view(self.scene, event, attachment, Shot(frame, yaw, pitch, size))
        if format == "rgba":
            return 200, "application/octet-stream", rgba(image)
        return 200, "image/png", png(image)

    def api_history(self, x, y, frame, yaw, pitch, size) -> tuple[int, str, bytes]:
        from refrender.scene.history.rows import history_rows
        from refrender.scene.history.text import history_text

        h = self.scene.pixel_history(x, y, frame, yaw, pitch, size)
        return _json({"history": h, "text": history_text(h), "rows": history_rows(h, self.scene.events(frame))})

    def api_texels(self, view, face, event, frame, yaw, pitch, size) -> tuple[int, str, bytes]:
        """The stored values of a view (stage_images.texels), little-endian, row after row:
        at most size * size * 16 bytes (RGBA32F), so within --max-size's square."""
        from refrender.scene.frame.driver import Shot
        from refrender.scene.stage_images import texels

        shot = Shot(frame, yaw, pitch, size)
        return 200, "application/octet-stream", texels(self.scene, view, face, event, shot).tobytes()

    def api_events(self, frame) -> tuple[int, str, bytes]:
        return _json(self.scene.events(frame))


def _json(value) -> tuple[int, str, bytes]:
    return 200, "application/json", json.dumps(value).encode("utf-8")


def _error(message: str) -> bytes:
    return json.dumps({"error": one_line(message)}).encode("utf-8")
