"""Validate this GPU: the page /validate runs the WebGL2 port (refrender/port/webgl/port.js) on
the browser's own WebGL2 and refrender judges the read-back, as `refrender compare RUN
--profile gpu` judges a run (docs/explain.md, "Validate this GPU"; docs/porting.md, "The
WebGL2 port" and "Comparing").

    install(app)    # App(cfg) does it: the routes below, on refrender.web.app.App

GET  /port/port.js, /port/shaders/NAME        the port's module and its GLSL ES 3.00 files, by exact name
GET  /api/validate/view/SIZE/FRAME/YAW/PITCH/bundle/assets.json (.npz), .../inputs/frame_KKKKK.json (.npz)
                                              the bytes refrender.port.webgl.driver hands its headless page
POST /api/validate?size=&frame=&yaw=&pitch=   the read-back (port.js packResult) -> 202 {"id", "status"}
GET  /api/validate/status/ID                  {"state": "judging" | "done" | "failed", ...} (JSON)
GET  /api/validate/report/ID                  the comparison's HTML report (refrender.port.report)

Sizes are 48, 80 or 128 px only (SIZES: a 128 px comparison takes seconds; 256 px about 30 s on two
cores). A body is checked against its size before it is decoded: it holds every stage's values
(stage_bytes) exactly, plus a header and the depth calibration, each bounded (body_bounds);
larger is 413, smaller or malformed 400. One validation is judged at a time, on a thread of its
own (409 while one runs), so the viewer's images are not held up; the last KEEP results and
reports stay in memory, nothing is written to disk.
"""

from __future__ import annotations

import json
import tempfile
import threading
import time
from collections import OrderedDict
from importlib import resources
from pathlib import Path
from types import SimpleNamespace
from urllib.parse import urlencode

import numpy as np

from refrender.errors import UserError, one_line
from refrender.port import layout
from refrender.web.httperror import HttpError

SIZES = (48, 80, 128)
SIZES_SHOWN = "48, 80 or 128"
KEEP = 4                      # results (and their reports) kept, the most recent
HEADER_MAX = 64 * 1024        # bytes of packResult's JSON header: 36 entries and the GL strings
DEPTH24_MAX = 2 ** 24 - 1
VIEW_PARAMS = ("size", "frame", "yaw", "pitch")
CALIBRATION = ("calibration/depth24_k", "calibration/depth24_value")
PORT_FILES = {"/port/port.js": ("port.js", "text/javascript; charset=utf-8")}
JSON = "application/json"


def stage_bytes(size: int) -> int:
    """The bytes of every stage's values in packResult's message: colour and normal N x N x 4
    bytes, position N x N x 4 float32, depth N x N float32 (the sampler's values) per face,
    and the ten window images of N x N x 4 bytes."""
    per_value = {"unorm8": 4, "float32": 16, "depth24": 4}
    return sum(per_value[s.fmt] for s in layout.stages()) * size * size


def body_bounds(size: int) -> tuple[int, int]:
    """(fewest, most) bytes of a read-back at `size`: the header's length word, at most
    HEADER_MAX of header, every stage (stage_bytes) and 1 to 5 calibrated DEPTH24 integers
    per depth texel (port.js depthCalibration: round(d (2^24 - 1)) - 2 ... + 2), 8 bytes each."""
    texels = 6 * size * size
    return 4 + 2 + stage_bytes(size) + 8, 4 + HEADER_MAX + stage_bytes(size) + 8 * min(5 * texels, DEPTH24_MAX + 1)


def install(app) -> None:
    """Serve the page's routes on `app` (module doc)."""
    v = Validations(app)
    app.validations = v
    app.add_post_route("/api/validate", body_bounds(max(SIZES))[1], v.post)
    app.add_get_prefix("/port/", v.port_file)
    app.add_get_prefix("/api/validate/", v.get)


class Validations:
    """The routes' state: the last view's files, the results, the one judging thread."""

    def __init__(self, app):
        self.app = app
        self.lock = threading.Lock()          # guards everything below
        self.files_lock = threading.Lock()    # one build of a view's files at a time
        self.files_key, self.files = None, {}
        self.results: OrderedDict[int, dict] = OrderedDict()
        self.reports: dict[int, bytes] = {}
        self.next_id, self.running = 1, None

    # --- parameters -------------------------------------------------------------------------

    def view(self, query: str) -> dict:
        """size, frame, yaw, pitch from a query (the app's parsing and ranges), size one of SIZES."""

        given = {name for name, _, _ in (part.partition("=") for part in query.split("&"))}
        if "size" not in given:
            raise HttpError(400, f"parameter size: required ({SIZES_SHOWN} px)")
        p = self.app._params("/api/validate", query, VIEW_PARAMS)
        if p["size"] not in SIZES:
            raise HttpError(400, f"size={p['size']}: expected {SIZES_SHOWN} px (validation's "
                                 "sizes: a larger comparison takes too long to wait for)")
        return p

    def cfg(self, size: int):
        return self.app.cfg.replace(winSize=size)

    # --- GET ----------------------------------------------------------------------------------

    def port_file(self, path: str, query: str) -> tuple[int, str, bytes]:
        """/port/port.js and /port/shaders/NAME: package data of refrender.port.webgl, by exact name."""
        from refrender.port.webgl.driver import shipped_shaders

        here = resources.files("refrender.port.webgl")
        if path in PORT_FILES:
            name, kind = PORT_FILES[path]
            return 200, kind, here.joinpath(name).read_bytes()
        name = path[len("/port/shaders/"):] if path.startswith("/port/shaders/") else None
        if name not in shipped_shaders():
            raise HttpError(404, f"{path[:200]}: no such file of the WebGL2 port (port.js, shaders/NAME)")
        return 200, "text/plain; charset=utf-8", here.joinpath("shaders", name).read_bytes()

    def get(self, path: str, query: str) -> tuple[int, str, bytes]:

        parts = path.split("/")[3:]        # "", "api", "validate", ...
        if len(parts) == 2 and parts[0] in ("status", "report"):
            return self.status(parts[1]) if parts[0] == "status" else self.report(parts[1])
        if len(parts) == 7 and parts[0] == "view":
            return self.view_file(parts[1:5], "/" + "/".join(parts[5:]))
        raise HttpError(404, f"{path[:200]}: no such page (the validation's routes: docs/explain.md)")

    def view_file(self, values, name: str) -> tuple[int, str, bytes]:
        """A file the driver hands its page (bundle/, inputs/) for the view SIZE/FRAME/YAW/PITCH."""
        from refrender.port.webgl.driver import _files, shipped_shaders

        p = self.view(urlencode(dict(zip(VIEW_PARAMS, values))))
        key = (p["size"], p["frame"], p["yaw"], p["pitch"])
        with self.files_lock:
            if self.files_key != key:
                self.files_key, self.files = None, {}
                files = _files(self.cfg(p["size"]), p["frame"], p["yaw"], p["pitch"], shipped_shaders())
                self.files_key = key
                self.files = {k: v for k, v in files.items() if k.startswith(("/bundle/", "/inputs/"))}
            got = self.files.get(name)
        if got is None:
            raise HttpError(404, f"{name[:200]}: not a file of this view (bundle/assets.json, bundle/assets.npz, "
                                 f"inputs/frame_{p['frame']:05d}.json, inputs/frame_{p['frame']:05d}.npz)")
        body, kind = got
        return 200, kind, body

    def status(self, ident: str) -> tuple[int, str, bytes]:
        with self.lock:
            got = self.results.get(_ident(ident))
            got = None if got is None else dict(got)
        if got is None:
            raise _gone(ident, "result")
        return 200, JSON, json.dumps(got).encode("utf-8")

    def report(self, ident: str) -> tuple[int, str, bytes]:
        with self.lock:
            got = self.reports.get(_ident(ident))
        if got is None:
            raise _gone(ident, "report")
        return 200, "text/html; charset=utf-8", got

    # --- POST ---------------------------------------------------------------------------------

    def post(self, query: str, body: bytes) -> tuple[int, str, bytes]:
        """Check and decode the read-back, then judge it on a thread: 202 {"id", "status"}."""

        p = self.view(query)
        size = p["size"]
        lo, hi = body_bounds(size)
        if len(body) > hi:
            raise HttpError(413, f"a body of {len(body)} bytes: a {size} px read-back is at most {hi}")
        if len(body) < lo:
            raise HttpError(400, f"a body of {len(body)} bytes: a {size} px read-back is at least {lo} "
                                 "(port.js packResult's message of every stage)")
        with self.lock:
            if self.running is not None:
                raise HttpError(409, f"validation {self.running} is being judged; one at a time: try again when "
                                     "it is done")
        arrays, info = decode(body, size)
        run = self.build_run(p, arrays, info)
        with self.lock:
            if self.running is not None:
                raise HttpError(409, f"validation {self.running} is being judged; one at a time")
            ident, self.next_id = self.next_id, self.next_id + 1
            self.running = ident
            run.folder = Path(f"validation {ident} of /validate, in memory")   # what the report names
            self.results[ident] = {"id": ident, "state": "judging", "done": 0, "steps": 1, "note": "starting",
                                   "size": size, "frame": p["frame"], "yaw": p["yaw"], "pitch": p["pitch"],
                                   "gl": run.meta["gl"]}
            while len(self.results) > KEEP:
                old, _ = self.results.popitem(last=False)
                self.reports.pop(old, None)
        threading.Thread(target=self.judge, args=(ident, run), name=f"validate-{ident}", daemon=True).start()
        return 202, JSON, json.dumps({"id": ident, "status": f"/api/validate/status/{ident}"}).encode("utf-8")

    def build_run(self, p: dict, arrays: dict, info: dict):
        """A layout.Run of the page's arrays; run.json's meta checked as `refrender compare` checks it."""
        from refrender.port.run import run_meta

        if not isinstance(info, dict):
            raise HttpError(400, "body: the header's \"gl\": expected an object of glGetString's strings")
        bits = info.get("GL_SUBPIXEL_BITS")
        twin = SimpleNamespace(renderer=info.get("GL_RENDERER"), version=info.get("GL_VERSION"),
                               vendor=info.get("GL_VENDOR"), subpixel_bits=bits if type(bits) is int else None)
        cfg = self.cfg(p["size"])
        meta = run_meta(cfg, p["size"], p["frame"], p["yaw"], p["pitch"], twin, "refrender WebGL2 port, in the "
                        "browser of /validate (refrender serve)")
        if bits is not None:
            meta["gl"]["GL_SUBPIXEL_BITS"] = bits
        agent = info.get("user_agent")
        meta["provenance"]["webgl"] = {"user_agent": agent if isinstance(agent, str) else None}
        with tempfile.TemporaryDirectory(prefix="refrender-validate.") as tmp:
            path = Path(tmp) / "run.json"
            path.write_text(json.dumps(meta), encoding="utf-8")
            try:
                meta, cfg = layout.read_meta(tmp)
            except UserError as exc:
                raise HttpError(400, "body: " + str(exc).replace(f"{path}: ", "").replace(str(path), "run.json"))
        return layout.Run(Path("/validate"), meta, cfg, p["size"], p["frame"], p["yaw"], p["pitch"], arrays)

    def judge(self, ident: int, run) -> None:
        """compare_run under `gpu` (with the `exact` profile's verdict per stage) and the report."""
        from refrender.port.compare import compare_run, stage_work
        from refrender.port.judge import judge
        from refrender.port.profiles import load_profile
        from refrender.port.report import render_html

        started = time.monotonic()
        try:
            gpu, exact = load_profile("gpu"), load_profile("exact")
            select = layout.stages()
            self._update(ident, steps=stage_work(select, gpu))
            outcome = compare_run(run, gpu, select, advance=lambda note="": self._advance(ident, note))
            outcome.commands = {"port": None, "compare": f"refrender serve, then /validate?size={run.size}&frame="
                                f"{run.frame}&yaw={run.yaw:g}&pitch={run.pitch:g} in the same browser"}
            summary = outcome.summary()
            exacts = [judge(r.stage, outcome.reference[r.stage.name], run.arrays[r.stage.name], exact)
                      for r in outcome.results]
            report = render_html(outcome, summary).encode("utf-8")
            stages = [{"name": r.stage.name, "format": r.stage.fmt, "passed": r.passed, "exact_passed": e.passed,
                       "identical_share": r.figures["identical_share"], "within_share": r.figures["within_share"],
                       "failed": r.figures["counts"]["failed"], "max_abs_diff": r.figures["max_abs_diff"]}
                      for r, e in zip(outcome.results, exacts)]
            done = {"state": "done", "note": "done", "verdict": summary["verdict"],
                    "failing_stages": summary["failing_stages"], "profile": "gpu",
                    "exact_verdict": "pass" if all(e.passed for e in exacts) else "fail",
                    "exact_failing_stages": [e.stage.name for e in exacts if not e.passed],
                    "snap_shift_px": summary["snap_shift_px"], "stages": stages,
                    "report": f"/api/validate/report/{ident}", "seconds": round(time.monotonic() - started, 1)}
            with self.lock:
                if ident in self.results:
                    self.reports[ident] = report
            self._update(ident, **done)
        except UserError as exc:
            self._update(ident, state="failed", error=one_line(str(exc)))
        except Exception as exc:  # noqa: BLE001 (the server stays up; the page shows the reason in one line)
            self._update(ident, state="failed", error=f"internal error: {type(exc).__name__}: {one_line(str(exc))}")
        finally:
            with self.lock:
                self.running = None

    def _update(self, ident: int, **values) -> None:
        with self.lock:
            if ident in self.results:
                self.results[ident].update(values)

    def _advance(self, ident: int, note: str = "") -> None:
        with self.lock:
            if ident in self.results:
                r = self.results[ident]
                r["done"], r["note"] = min(r["done"] + 1, r["steps"]), note or r["note"]


def decode(body: bytes, size: int) -> tuple[dict, dict]:
    """(arrays in the exchange layout, the page's gl info) from packResult's message, decoded by
    the driver's own reader (refrender.port.webgl.driver); HttpError 400 unless it holds exactly
    every stage at `size` and a depth calibration, in port.js's types."""
    from refrender.port.webgl.driver import _unpack, depth24_from_float

    head = int.from_bytes(body[:4], "little")
    if not 2 <= head <= HEADER_MAX or 4 + head > len(body):
        raise HttpError(400, f"body: a header of {head} bytes: expected 2 to {HEADER_MAX} within the body "
                             "(port.js packResult)")
    try:
        info, raw = _unpack(body)
        used = 4 + head + sum(a.nbytes + (-a.nbytes) % 4 for a in raw.values())
    except (ValueError, TypeError, KeyError, AttributeError, RecursionError) as exc:
        raise HttpError(400, f"body: not port.js packResult's message ({type(exc).__name__}: {exc})") from None
    want = {s.name: ("|u1" if s.fmt == "unorm8" else "<f4", size * size * (1 if s.fmt == "depth24" else 4))
            for s in layout.stages()}
    n_cal = len(raw.get(CALIBRATION[0], ()))
    want.update({CALIBRATION[0]: ("<u4", n_cal), CALIBRATION[1]: ("<f4", n_cal)})
    wrong = [name for name in sorted(set(want) | set(raw)) if name not in raw or name not in want
             or raw[name].dtype != np.dtype(want[name][0]) or len(raw[name]) != want[name][1]]
    if wrong or not n_cal or used != len(body):
        what = (f"entries {', '.join(wrong[:4])}{' ...' if len(wrong) > 4 else ''} missing, unknown or of another "
                f"type or length" if wrong else "no depth calibration" if not n_cal else
                f"{len(body) - used} bytes beyond its entries")
        raise HttpError(400, f"body: {one_line(what)}; expected every stage at {size} px as port.js packResult "
                             "sends it (docs/porting.md, \"The WebGL2 port\")")
    arrays = {}
    for s in layout.stages():
        if s.fmt == "depth24":
            arrays[s.name] = depth24_from_float(raw[s.name].reshape(size, size), raw[CALIBRATION[0]],
                                                raw[CALIBRATION[1]])[0]
        else:
            arrays[s.name] = np.ascontiguousarray(raw[s.name].reshape(size, size, 4))
    return arrays, info


def _ident(text: str) -> int | None:
    return int(text) if text.isascii() and text.isdigit() and len(text) <= 9 else None


def _gone(ident: str, what: str):
    from refrender.errors import shown

    return HttpError(404, f"validation {shown(ident, 20)}: no such {what} (the last {KEEP} are kept, until the "
                          "server stops)")
