"""A pixel history as a trace for people: numbered steps, each with its rule and aligned
"name  value" lines (what `refrender explain` prints)."""

from __future__ import annotations

import textwrap

WIDTH = 100  # rules are wrapped to this many columns


def num(v) -> str:
    """A number for reading: integers as they are, floats with 6 significant digits."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "(" + ", ".join(num(c) for c in v) + ")"
    return str(v)


class Trace:
    """Lines of steps: step(title, rule), then rows of label/value, aligned per step."""

    def __init__(self):
        self.lines: list[str] = []
        self.rows: list[tuple[str, str]] = []
        self.n = 0

    def step(self, title: str, rule: str | None = None) -> None:
        self.flush()
        self.n += 1
        self.lines.append(f"{self.n}. {title}")
        if rule:
            self.lines += textwrap.wrap(rule, WIDTH, initial_indent="   rule: ", subsequent_indent="         ",
                                        break_on_hyphens=False)

    def row(self, label: str, value) -> None:
        self.rows.append((label, value if isinstance(value, str) else num(value)))

    def flush(self) -> None:
        width = max((len(label) for label, _ in self.rows), default=0)
        self.lines += [f"   {label:<{width}}  {value}" for label, value in self.rows]
        self.rows = []

    def text(self) -> str:
        self.flush()
        return "\n".join(self.lines) + "\n"


def history_text(h: dict) -> str:
    p = h["pixel"]
    t = Trace()
    t.lines.append(f"Pixel ({p['x']}, {p['y']}) of the {p['size']} x {p['size']} window (image row "
                   f"{p['image_row']} from the top), frame {p['frame']} (t = {p['time']:g} s), "
                   f"yaw {p['yaw']:g}, pitch {p['pitch']:g}")
    _lookup(t, h)
    _static(t, h["static"])
    g = h["gbuffer"]
    t.step(f"G-buffer texel ({g['texel'][0]}, {g['texel'][1]}) of face {g['face']}", g["rule"])
    for key in ("color", "normal", "position", "depth24", "depth"):
        t.row(key, g[key])
    t.row("written by", g["written_by"] or "nothing (cleared)")
    _final(t, h["final"])
    _animated(t, h["animated"])
    o = h["output"]
    t.step("Output", o["rule"])
    t.row("RGBA8", o["color"])
    t.row("framebuffer", f"{num(o['framebuffer'])} ({'agrees' if o['agrees'] else 'DISAGREES'})")
    t.row("every re-run step agrees with the rasterizer", o["recomputed_steps_agree"])
    return t.text()


def _lookup(t: Trace, h: dict) -> None:
    d, f, x = h["direction"], h["face"], h["texel"]
    t.step("View direction (final pass, ComputeVector)", d["rule"])
    t.row("gl_FragCoord.xy", d["frag_coord"])
    t.row("Ind", d["ind"])
    t.row("mv[0] right, [1] up, [2] back", f"{num(d['mv_right'])}, {num(d['mv_up'])}, {num(d['mv_back'])}")
    t.row("dir", d["result"])
    t.step(f"Cube face {f['face']} ({f['target']})", f["rule"])
    t.row("|dir.x|, |dir.y|, |dir.z|", f["abs"])
    t.row("major axis", f"{f['major_axis']}, so face {f['face']}; m_a = {num(f['m_a'])}")
    t.row("s_c, t_c", f"{num(f['s_c'])} (= {f['s_c_is']}), {num(f['t_c'])} (= {f['t_c_is']})")
    t.row("s, t", (f["s"], f["t"]))
    t.step(f"Texel ({x['i']}, {x['j']}) of face {x['face']}, {x['size']} x {x['size']}", x["rule"])
    t.row("s * N, t * N", (x["s_times_n"], x["t_times_n"]))
    t.row("i, j", (x["i"], x["j"]))


def _static(t: Trace, s: dict) -> None:
    t.step(f"Static pass on face {s['face']}, texel ({s['texel'][0]}, {s['texel'][1]}): "
           f"{len(s['fragments'])} fragment(s), in submission order", s["rule"])
    t.row("cleared depth", f"{s['clear_depth']} (1.0)")
    for k, fr in enumerate(s["fragments"], 1):
        inst = f", instance {fr['instance']}" if fr["object"] == "rocks" else ""
        verdict = f"{fr['depth24']} {fr['depth_func']} {fr['stored_before']}: {'passes' if fr['passed'] else 'fails'}"
        wrote = "written" if fr["written"] else ("not written: " + fr["result"].replace("_", " "))
        t.row(f"#{k} {fr['object']}", f"triangle {fr['primitive']}{inst}, vertices {num(fr['vertices'])}, "
                                      f"z_w {fr['z_w']:.9g} -> {verdict}; {wrote}")
        if fr["written"]:
            t.row("", f"albedo out {num(fr['albedo_out'])} -> RGBA8 {num(fr['albedo_bytes'])}")
        else:
            t.row("", "not shaded (its outputs could not reach the buffer; GL 4.3 §14.9 early tests)")
    t.row("stored depth after", f"{s['final_depth24']} ({'agrees with' if s['agrees'] else 'DIFFERS from'} "
                                "the G-buffer)")


def _final(t: Trace, f: dict) -> None:
    t.step("Final pass (lighting), one fragment", f["rule"])
    t.row("albedo", f["albedo"])
    t.row("encoded normal", f["encoded_normal"])
    t.row("position", f["position"])
    for term in f["terms"]:
        t.row(f"[{term['term']}]", term["rule"])
        for key, value in term["values"].items():
            t.row(f"  {key}", value)
        t.row(f"  c after {term['term']}", term["color"])
    t.row("fragColor", f["output"])
    t.row("RGBA8", f"{num(f['bytes'])} (RNE(c * 255), GL 4.3 eq. 2.3)")
    t.row("agrees with the rasterizer", f["agrees"])


def _animated(t: Trace, draws: list) -> None:
    t.step("Animated pass: seaweed, bubbles, rays, fish, snow, blended (SRC_ALPHA, ONE_MINUS_SRC_ALPHA)",
           "each draw's fragments at this pixel in order; discarded where the texel is transparent or "
           "the point is behind the static scene (docs/scene.md, Animated pass)")
    if not any(d["fragments"] for d in draws):
        t.row("fragments", "none reached this pixel")
    for d in draws:
        for k, fr in enumerate(d["fragments"], 1):
            src = ", ".join(f"{key} {num(v)}" for key, v in fr["source"].items() if key != "note")
            t.row(f"{d['object']} #{k}", src)
            if "point" in fr:      # a point sprite (GL 4.3 §14.4): its size, square and gl_PointCoord
                pt = fr["point"]
                t.row("  point", f"gl_Position {num(pt['gl_Position'])}, gl_PointSize {num(pt['gl_PointSize'])} "
                                 f"({pt['size_rule']})")
                t.row("  square", f"window {num(pt['window'])}, side {pt['side_256ths']}/256 px, covers x "
                                  f"{pt['covered']['x'][0]}..{pt['covered']['x'][1]}, y {pt['covered']['y'][0]}.."
                                  f"{pt['covered']['y'][1]} ({pt['square_rule']})")
                t.row("  gl_PointCoord", f"{num(fr['shader']['uv'])} ({pt['point_coord_rule']}: "
                                         f"{num(pt['point_coord_formula'])} in float64)")
            sh = fr["shader"]
            t.row("  texel", sh["texel"])
            if "fog" in sh:
                t.row("  fog", f"distance {num(sh['fog']['distance'])}, factor {num(sh['fog']['factor'])}")
            if not sh["kept"]:
                t.row("  discarded", sh["reason"])
                continue
            b = fr["blend"]
            t.row("  source", f"{num(sh['color'])} -> RGBA8 {num(b['source'])}")
            t.row("  blend", f"s {num(b['source'])} * {b['source_factor']}/255 + d {num(b['destination'])} * "
                             f"{b['destination_factor']}/255 = {num(b['after'])}")
