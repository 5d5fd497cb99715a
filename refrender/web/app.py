"""The web app's requests and answers, independent of the HTTP server (docs/explain.md).

    app = App(cfg)
    status, content_type, body = app.handle("GET", "/api/image?view=frame&yaw=30")

Every answer is (status, content type, bytes): 200 with the content, 400 for a malformed or
out-of-range parameter, 404 for a path the app does not have, 405 for a method other than
GET, 500 (one line) when something fails inside; a failing request never stops the app.
Only the files of STATIC are served, by exact name, so no path reaches the file system.
"""

from __future__ import annotations

import json
import math
import threading
from importlib import resources
from urllib.parse import parse_qs, urlsplit

from refrender.errors import UserError, one_line
from refrender.scene.config import BY_NAME
from refrender.scene.output import png_bytes

STATIC = {"/": ("index.html", "text/html; charset=utf-8"), "/app.js": ("app.js", "text/javascript; charset=utf-8"),
          "/style.css": ("style.css", "text/css; charset=utf-8")}
MAX_SIZE = BY_NAME["winSize"].hi
PARAMS = {  # name: (parse, default); the ranges are checked in App._params
    "view": (str, "frame"), "attachment": (str, "color"), "frame": (int, 0), "yaw": (float, 0.0),
    "pitch": (float, 0.0), "size": (int, None), "event": (int, None), "x": (int, None), "y": (int, None)}
ROUTE_PARAMS = {"/api/image": ("view", "attachment", "frame", "yaw", "pitch", "size", "event"),
                "/api/history": ("x", "y", "frame", "yaw", "pitch", "size"), "/api/events": ("frame",),
                "/api/info": ()}


class HttpError(Exception):
    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def png(image) -> bytes:
    """The app's PNGs: stored without zlib compression (level 0), half the time of level 1; the
    page is on loopback, where bytes are cheap and time is not."""
    return png_bytes(image, compress_level=0)


class App:
    def __init__(self, cfg, max_size: int = MAX_SIZE, scene=None):
        from refrender.scene.render import Scene

        self.cfg = cfg
        self.max_size = min(int(max_size), MAX_SIZE)
        self.default_size = min(cfg.winSize, 256, self.max_size)
        self.scene = scene or Scene(cfg)
        self.lock = threading.Lock()   # one render at a time: the scene's caches are not shared safely

    def handle(self, method: str, target: str) -> tuple[int, str, bytes]:
        try:
            if method != "GET":
                raise HttpError(405, f"method {method}: only GET is served")
            url = urlsplit(target)
            if url.path in STATIC:
                name, kind = STATIC[url.path]
                return 200, kind, resources.files(__package__).joinpath("static", name).read_bytes()
            if url.path not in ROUTE_PARAMS:
                raise HttpError(404, f"{url.path[:200]}: no such page (try / or /api/info)")
            params = self._params(url.path, url.query)
            with self.lock:
                return getattr(self, "api_" + url.path.rsplit("/", 1)[1])(**params)
        except HttpError as exc:
            return exc.status, "application/json", _error(str(exc))
        except UserError as exc:
            return 400, "application/json", _error(one_line(str(exc)))
        except Exception as exc:  # noqa: BLE001 (the server stays up; the reason goes back in one line)
            return 500, "application/json", _error(f"internal error: {type(exc).__name__}: {one_line(str(exc))}")

    def _params(self, route: str, query: str) -> dict:
        try:
            raw = parse_qs(query, keep_blank_values=True, strict_parsing=bool(query), max_num_fields=20)
        except ValueError as exc:
            raise HttpError(400, f"query {query[:100]!r}: malformed ({exc})") from None
        allowed = ROUTE_PARAMS[route]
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
                raise HttpError(400, f"{name}={values[0][:40]!r}: expected {'an integer' if parse is int else 'a number'}")
        for name in allowed:
            out.setdefault(name, PARAMS[name][1])
        self._check(out)
        return out

    def _check(self, p: dict) -> None:
        from refrender.commands._common import PITCH_MAX, YAW_MAX
        from refrender.scene.config.limits import check_frame

        for name, limit in (("yaw", YAW_MAX), ("pitch", PITCH_MAX)):
            if name in p and not (math.isfinite(p[name]) and -limit <= p[name] <= limit):
                raise HttpError(400, f"{name}={p[name]:g}: expected degrees from -{limit:g} to {limit:g}")
        if "size" in p:
            p["size"] = self.default_size if p["size"] is None else p["size"]
            if not 1 <= p["size"] <= self.max_size:
                raise HttpError(400, f"size={p['size']}: expected 1 to {self.max_size} pixels (the server's limit)")
        if "frame" in p:
            if p["frame"] < 0:
                raise HttpError(400, f"frame={p['frame']}: expected a frame number >= 0")
            check_frame(self.cfg, p["frame"], f"frame={p['frame']}")
        for name in ("x", "y"):
            if name in p and p[name] is None:
                raise HttpError(400, f"parameter {name}: required (a pixel in window coordinates)")

    # --- routes -----------------------------------------------------------------------------

    def api_info(self) -> tuple[int, str, bytes]:
        from refrender.scene.config.limits import max_frame
        from refrender.scene.stage_images import ATTACHMENTS, VIEWS

        return _json({"views": list(VIEWS), "attachments": list(ATTACHMENTS), "size": self.default_size,
                      "max_size": self.max_size, "max_frame": max_frame(self.cfg),
                      "fps": 1.0 / self.cfg.timeStep, "config_size": self.cfg.winSize})

    def api_image(self, view, attachment, frame, yaw, pitch, size, event) -> tuple[int, str, bytes]:
        from refrender.scene.stage_images import event_view, render_view

        if event is None:
            image, how = render_view(self.scene, view, frame, yaw, pitch, size)
        else:
            image, how = event_view(self.scene, event, attachment, frame, yaw, pitch, size)
        return 200, "image/png", png(image)

    def api_history(self, x, y, frame, yaw, pitch, size) -> tuple[int, str, bytes]:
        from refrender.scene.history.text import history_text

        h = self.scene.pixel_history(x, y, frame, yaw, pitch, size)
        return _json({"history": h, "text": history_text(h)})

    def api_events(self, frame) -> tuple[int, str, bytes]:
        return _json(self.scene.events(frame))


def _json(value) -> tuple[int, str, bytes]:
    return 200, "application/json", json.dumps(value).encode("utf-8")


def _error(message: str) -> bytes:
    return json.dumps({"error": message}).encode("utf-8")
