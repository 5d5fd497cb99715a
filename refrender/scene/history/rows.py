"""A pixel history as rows of events, as RenderDoc's pixel history lists them: one row per
GL command of the frame that touched the pixel (docs/explain.md, "refrender serve").

    rows = history_rows(h, scene.events(frame))

`h` is pixel_history's dict, the events are Scene.events' (frame/events.py). The rows, in
submission order: the glClear of the pixel's cube face, every static fragment at its
G-buffer texel (with the depth test), the final pass's fragment, every animated fragment at
the window pixel (discarded, or blended), and what is stored at the end. Each row's keys:

    event       the event number (Scene.events), None for the stored value at the end
    pass, object, call, primitive, instance    which draw and which primitive of it
    target      what the event wrote: "gbuffer face -Z texel (36, 39)" or "window pixel (x, y)"
    test        the depth test or the discard, in words (None where none applies)
    outcome     "cleared", "written", "depth test failed", "discarded", "blended", "stored"
    source      the fragment's colour as RGBA8 (None for a clear)
    before, after   the target's RGBA8 colour before and after the event
    depth_before, depth_after   the DEPTH24 value before and after (static events only)
    texel       [face, i, j]: the G-buffer texel a static row wrote (face 0 to 5), else None
    image       {"event", "attachment", "mark": [x, y, w, h]}: /api/image's targets after
                the event, and the box of the pixel (or texel) in that image's pixels
"""

from __future__ import annotations

from refrender.scene.frame import passes
from refrender.scene.history.lookup import FACE_NAMES
from refrender.scene.stage_images import cross_box

CLEAR_COLOR = [round(255 * c) for c in passes.FACE_CLEAR_COLOR]   # the G-buffer's glClear colour as RGBA8


def _event_of(events: list, pass_name: str, obj=None, face=None) -> dict:
    return next(e for e in events if e["pass"] == pass_name and e["object"] == obj and e["face"] == face)


def _row(event: dict | None, target: str, image: dict | None, **values) -> dict:
    row = {"event": None if event is None else event["event"], "pass": event and event["pass"],
           "object": event and event["object"], "call": event and event["call"], "primitive": None,
           "instance": None, "target": target, "test": None, "source": None, "before": None, "after": None,
           "depth_before": None, "depth_after": None, "texel": None, "image": image}
    row.update(values)
    return row


def history_rows(h: dict, events: list) -> list[dict]:
    p, s = h["pixel"], h["static"]
    face, (i, j) = s["face"], s["texel"]
    n = p["size"]
    in_gbuffer = f"gbuffer face {face} texel ({i}, {j})"
    where = [FACE_NAMES.index(face), i, j]
    box = list(cross_box(n, *where))
    window = f"window pixel ({p['x']}, {p['y']})"
    mark = [p["x"], p["image_row"], 1, 1]

    def image(event: dict, attachment: str = "color") -> dict:
        return {"event": event["event"], "attachment": attachment, "mark": box if event["pass"] == "static" else mark}

    clear = _event_of(events, "static", None, face)
    rows = [_row(clear, in_gbuffer, image(clear), outcome="cleared", before=None, after=CLEAR_COLOR, texel=where,
                 depth_after=s["clear_depth"], test="glClear: colour (0, 0, 0, 0), depth 1.0")]
    color = CLEAR_COLOR
    for fr in s["fragments"]:
        e = _event_of(events, "static", fr["object"], face)
        test = f"depth {fr['depth24']} {fr['depth_func']} {fr['stored_before']}: {'passes' if fr['passed'] else 'fails'}"
        if fr["result"] == "discarded":
            test += "; discarded by the fragment shader"
        after = fr["albedo_bytes"] if fr["written"] else color
        outcome = {"written": "written", "depth_fail": "depth test failed"}.get(fr["result"], "discarded")
        rows.append(_row(e, in_gbuffer, image(e), texel=where, primitive=fr["primitive"], instance=fr["instance"],
                         test=test, outcome=outcome, source=fr.get("albedo_bytes"), before=color, after=after,
                         depth_before=fr["stored_before"], depth_after=fr["depth24"] if fr["written"] else
                         fr["stored_before"]))
        color = after
    final = _event_of(events, "final", "final")
    f = h["final"]
    rows.append(_row(final, window, image(final), primitive=None, test="none (depth test and blending off)",
                     outcome="written", source=f["bytes"], after=f["bytes"]))
    color = f["bytes"]
    for d in h["animated"]:
        e = _event_of(events, "animated", d["object"])
        for fr in d["fragments"]:
            sh = fr["shader"]
            values = {"primitive": fr["primitive"], "instance": fr["instance"], "before": color}
            if not sh["kept"]:
                rows.append(_row(e, window, image(e), test=sh["reason"], outcome="discarded", after=color, **values))
                continue
            b = fr["blend"]
            rows.append(_row(e, window, image(e), outcome="blended", source=b["source"], after=b["after"],
                             test=f"kept; blend s * {b['source_factor']}/255 + d * {b['destination_factor']}/255",
                             **values))
            color = b["after"]
    o = h["output"]
    last = max(e["event"] for e in events)
    rows.append(_row(None, window, {"event": last, "attachment": "color", "mark": mark}, outcome="stored",
                     after=o["framebuffer"], test="the framebuffer's value " +
                     ("agrees with" if o["agrees"] else "DIFFERS from") + " the re-run steps"))
    return rows
