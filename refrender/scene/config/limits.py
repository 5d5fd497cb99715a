"""What one config may ask of a render, together: combined limits, cross-keyword rules,
the generators' own checks, and how far the simulation may be asked to go.

Each keyword has its own limits (refrender/scene/config/keywords.py); the products and sums
of several are bounded here, so that memory and work stay within one machine
whatever the combination. Every figure comes from tools/measure_limits.py on the
reference machine (2 cores, --size 32); docs/config.md, "Combined limits", lists
them with their reasons. Config() checks the cross-keyword rules and COMBINED (so the
API refuses what a file refuses); ``check_scene`` runs the generators that can refuse
a config (what `refrender config check` and every command run before rendering).

Messages name the line of the keyword that was set last among those involved
(``Config.origins``), the keywords with their values, and the total against its limit.
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from dataclasses import dataclass

from refrender.errors import UserError

MIB = 2 ** 20


def seaweed_texture_height(cfg) -> int:
    """The seaweed texture's height (refrender/scene/generate/assets.py): the larger of swTexSize and sHeight."""
    return max(int(cfg.swTexSize), math.ceil(cfg.sHeight))


# What one unit costs on the reference machine (tools/measure_limits.py, --size 32, the largest
# figure of its cases): bytes of peak memory and microseconds. ``estimate`` sums them: an upper
# bound of the peak, since the transients of successive stages do not overlap. The table of
# docs/config.md, "What a render costs", and the limits' texts are generated from these.
COSTS = {  # quantity: (bytes, microseconds)
    "bubble": (400, 0.44), "ray": (670, 1.3), "seaweed bundle": (2100, 58.0), "static triangle": (210, 0.57),
    "texel 2D": (53, 0.26), "bubble texel": (190, 0.046), "ray texel": (130, 0.022), "texel 3D": (68, 0.030),
    "seaweed texel": (130, 0.016), "strand row": (8, 0.028), "strand texel": (0, 0.0015),
    "G-buffer texel": (30, 0.028), "rock pair": (0, 0.2), "placement try": (0, 7.0),
}
# quantity: (what is counted, how often it is paid, what makes the cost): the table's rows
COST_ROWS = {
    "bubble": ("bubble drawn (`bGenNum * bubblesPerGen`)", " a frame", "vertex and geometry shading, set-up"),
    "ray": ("sun ray (`raysNum`)", " a frame", "generation, geometry shader, set-up"),
    "seaweed bundle": ("seaweed bundle (`sClustersNum * swNum`)", "", "built in Python, then drawn every frame "
                       "(6 triangles)"),
    "static triangle": ("static triangle (sand, rocks x instances)", "", "drawn into the six cube faces"),
    "texel 2D": ("2D texel (sand, green, rock textures)", "", "float64 noise layers while building"),
    "bubble texel": ("bubble texture texel", "", "float64 arrays while building (hence its limit of 1024)"),
    "ray texel": ("ray texture texel", "", "float64 arrays while building (hence its limit of 1024)"),
    "texel 3D": ("3D caustics texel (`textureWHD^3`)", "", "F1, F2 and the intensity in float64"),
    "seaweed texel": ("seaweed texel", "", "the float64 RGBA image being painted"),
    "strand row": ("seaweed strand row (`swObj` x the texture's height)", "", "each strand's path"),
    "strand texel": ("seaweed strand texel painted", "", "the strand tracer"),
    "G-buffer texel": ("G-buffer texel (`6 * winSize^2`)", "", "albedo, normal, position, depth"),
    "rock pair": ("rock pair tested while placing", "", "a try tests the rock against every rock placed before"),
    "placement try": ("placement try that fails (a seaweed centre or bundle)", "", "the distances to every rock"),
}
BASE_BYTES = 200 * MIB  # the interpreter, numpy, numba and the compiled pipeline


def _figure(x: float) -> str:
    """Two significant digits, without an exponent: 0.034, 1.4, 48, 2100."""
    return f"{float(f'{x:.2g}'):,g}" if x < 1000 else f"{round(x, -int(math.log10(x)) + 1):,.0f}"


def bytes_text(n: float) -> str:
    """'400 B', '2.1 KB', '3 GB' (decimal units)."""
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("KB", 1e3)):
        if n >= size:
            return f"{_figure(n / size)} {unit}"
    return f"{_figure(n)} B"


def time_text(us: float) -> str:
    """'3.4 ns', '0.27 us', '48 us', '1.2 ms', '25 s', '3 min' from microseconds."""
    if us < 0.1:
        return f"{_figure(us * 1000)} ns"
    for unit, size in (("min", 60e6), ("s", 1e6), ("ms", 1e3)):
        if us >= size:
            return f"{_figure(us / size)} {unit}"
    return f"{_figure(us)} us"


@dataclass(frozen=True)
class Combined:
    what: str  # what is counted ("bubbles drawn per frame")
    formula: str  # in keywords, as docs/config.md writes it
    keywords: tuple  # those the formula reads, in the order the message lists them
    total: object  # cfg -> int (Python ints: exact, never overflows)
    hi: int
    why: str


COMBINED = (
    Combined("bubbles drawn per frame", "bGenNum * bubblesPerGen", ("bGenNum", "bubblesPerGen"),
             lambda c: c.bGenNum * c.bubblesPerGen, 1_000_000,
             f"each costs about {bytes_text(COSTS['bubble'][0])} and {time_text(COSTS['bubble'][1])} a frame "
             f"(vertex and geometry shading, set-up): at most {bytes_text(1e6 * COSTS['bubble'][0])} and "
             f"{time_text(1e6 * COSTS['bubble'][1])} a frame"),
    Combined("seaweed bundles", "sClustersNum * swNum", ("sClustersNum", "swNum"),
             lambda c: c.sClustersNum * c.swNum, 20_000,
             f"each takes about {bytes_text(COSTS['seaweed bundle'][0])} and {time_text(COSTS['seaweed bundle'][1])} "
             f"to build, and its 6 triangles are drawn every frame: at most {bytes_text(2e4 * COSTS['seaweed bundle'][0])} "
             f"and {time_text(2e4 * COSTS['seaweed bundle'][1])} (the placement tries are bounded too: docs/config.md)"),
    Combined("static triangles", "2 * sandGrid^2 + 2 * rockGrid^2 * rocksNum", ("sandGrid", "rockGrid", "rocksNum"),
             lambda c: 2 * c.sandGrid ** 2 + 2 * c.rockGrid ** 2 * c.rocksNum, 10_000_000,
             f"each is drawn into the six cube faces at about {bytes_text(COSTS['static triangle'][0])} and "
             f"{time_text(COSTS['static triangle'][1])}: at most {bytes_text(1e7 * COSTS['static triangle'][0])} and "
             f"{time_text(1e7 * COSTS['static triangle'][1])}"),
    Combined("seaweed strand texels painted",
             "swObj * max(swTexSize, ceil(sHeight)) * min(ceil(sWidth) + 1, swTexSize)",
             ("swObj", "swTexSize", "sHeight", "sWidth"),
             lambda c: c.swObj * seaweed_texture_height(c) * min(math.ceil(c.sWidth) + 1, c.swTexSize),
             2_000_000_000, f"painting one costs about {time_text(COSTS['strand texel'][1])}: at most "
             f"{time_text(2e9 * COSTS['strand texel'][1])}"),
    Combined("bytes of generated textures",
             "4 * (3 * texSize^2 + swTexSize * max(swTexSize, ceil(sHeight)) + bubbleTexSize^2 "
             "+ rayTexSize^2 + textureWHD^3)",
             ("texSize", "swTexSize", "sHeight", "bubbleTexSize", "rayTexSize", "textureWHD"),
             lambda c: 4 * (3 * c.texSize ** 2 + c.swTexSize * seaweed_texture_height(c) + c.bubbleTexSize ** 2
                            + c.rayTexSize ** 2 + c.textureWHD ** 3), 512 * MIB,
             "the textures as uploaded (RGBA8); the keywords' own limits keep this at 328 MiB, so it "
             "binds only if one of them is raised"),
)
TOTAL = {limit.what: limit.total for limit in COMBINED}


def combined_markdown() -> str:
    """The combined limits as a Markdown table (docs/config.md, generated)."""
    rows = ["| what | total | limit | why |\n|---|---|---|---|\n"]
    for limit in COMBINED:
        rows.append(f"| {limit.what} | `{limit.formula}` | {limit.hi:,} | {limit.why} |\n")
    return "".join(rows)


# --- where a setting came from -------------------------------------------------------------

def origin(cfg, name: str):
    """(rank, where, label) of a keyword set by a file line or an option ("on line 4",
    "from --size"), or None for a default."""
    return (getattr(cfg, "origins", None) or {}).get(name)


def locate(cfg, keywords) -> tuple[str, str]:
    """(where, keyword) for a message about several keywords: the one set last (highest line,
    options after lines), or the config itself when all are defaults."""
    given = [(origin(cfg, k), i, k) for i, k in enumerate(keywords) if origin(cfg, k)]
    if given:  # ties (options, Config(...)): the formula's last keyword
        (_, where, _), _, name = max(given, key=lambda item: (item[0][0], item[1]))
        return where, name
    return (getattr(cfg, "source", None) or "Config"), keywords[-1]


def named(cfg, name: str) -> str:
    """'rocksNum=300 on line 4', 'winSize=64 from --size', 'bGenNum=25 by default'."""
    o = origin(cfg, name)
    return f"{name}={getattr(cfg, name)} {o[2] if o else 'by default'}"


def fail(cfg, keywords, text: str):
    where, name = locate(cfg, keywords)
    said = text.startswith((f"{name}=", f"{name}:"))  # the text names the keyword already
    raise UserError(f"{where}: {text}" if said else f"{where}: {name}: {text}")


def quantities(cfg, size=None) -> dict:
    """How many of each COSTS unit a render of cfg (one frame at ``size``, default winSize) takes."""
    size = cfg.winSize if size is None else size
    swh = seaweed_texture_height(cfg)
    return {
        "texel 2D": 3 * cfg.texSize ** 2, "bubble texel": cfg.bubbleTexSize ** 2, "ray texel": cfg.rayTexSize ** 2,
        "texel 3D": cfg.textureWHD ** 3, "seaweed texel": cfg.swTexSize * swh,
        "strand texel": TOTAL["seaweed strand texels painted"](cfg), "strand row": cfg.swObj * swh,
        "static triangle": TOTAL["static triangles"](cfg), "seaweed bundle": TOTAL["seaweed bundles"](cfg),
        "bubble": TOTAL["bubbles drawn per frame"](cfg), "ray": cfg.raysNum, "G-buffer texel": 6 * size ** 2,
        "rock pair": cfg.rocksNum ** 2 // 2, "placement try": cfg.rocksNum + cfg.sClustersNum * (cfg.swNum + 1),
    }


def estimate(cfg, size=None) -> dict:
    """{"memory_bytes", "seconds"}: the cost model's figures for one frame (module doc)."""
    q = quantities(cfg, size)
    memory = BASE_BYTES + sum(n * COSTS[k][0] for k, n in q.items())
    return {"memory_bytes": int(memory), "seconds": sum(n * COSTS[k][1] for k, n in q.items()) / 1e6}


# --- Config's own checks ------------------------------------------------------------------

def check_config(cfg) -> None:
    """The cross-keyword rules and COMBINED; UserError naming the line."""
    if cfg.rayLifeMin > cfg.rayLifeMax:
        fail(cfg, ("rayLifeMin", "rayLifeMax"),
             f"{named(cfg, 'rayLifeMin')} is larger than {named(cfg, 'rayLifeMax')}; "
             "expected rayLifeMin <= rayLifeMax (eq. 21 draws a lifetime between them)")
    for limit in COMBINED:
        total = limit.total(cfg)
        if total > limit.hi:
            values = ", ".join(named(cfg, k) for k in limit.keywords)
            fail(cfg, limit.keywords,
                 f"{limit.formula} = {total:,} {limit.what} with {values}; expected at most {limit.hi:,} "
                 f"({limit.why}; docs/config.md, 'Combined limits')")


# --- the generators' checks ---------------------------------------------------------------

SAND_KEYWORDS = ("sandExtent", "sandNoiseScale", "spOctaves", "spFreq", "spPersist", "spAmpl", "spHeighConst",
                 "sDepth")
ROCK_KEYWORDS = ("rockSize", "rpOctaves", "rpFreq", "rpPersist", "rpAmpl", "rpHeighConst")


ROCKS_FULL_S = 2.0  # 1000 rocks where that many just fit (rockSize=1.2): about ROCKS_FULL_TRIES tries
ROCKS_FULL_TRIES = 47_000
ROCK_TRIES = 100_000  # placement tries for all the rocks (each up to 1000 "rock pair" tests)
SEAWEED_TRIES = 100_000  # placement tries beyond two a bundle (a "placement try" each where nothing fits)
SEAWEED_KEYWORDS = ("rocksNum", "rockSize", "swClusterRadius", "swQuadWidth", "sClustersNum", "swNum")


@contextmanager
def _located(cfg, keywords):
    """A generator's UserError (FILE: message) again, at the line of the keyword set last."""
    try:
        yield
    except UserError as exc:
        text = str(exc)
        prefix = f"{cfg.source}: " if getattr(cfg, "source", None) else ""
        fail(cfg, keywords, text[len(prefix):] if text.startswith(prefix) else text)


class _Tries:
    """A Generator that counts its uniform() draws (the placement loops make a fixed number a
    try) and refuses more than ``draws``: the same draws as a render's, so a config that passes
    here places its objects within the budget there too."""

    def __init__(self, rng, draws: int, why: str):
        self.rng, self.left, self.why = rng, draws, why

    def uniform(self, *args, **kwargs):
        self.left -= 1
        if self.left < 0:
            raise UserError(self.why)
        return self.rng.uniform(*args, **kwargs)


def check_scene(cfg) -> None:
    """Run the generators that can refuse a config, as a render runs them (the same code and
    Generator streams): sand heights and the rock mesh within float32, every rock placed, and
    the rock and seaweed placements within their budgets of tries."""
    from refrender.scene.generate import geometry
    from refrender.scene.generate.assets import perm, sand_surface, stream

    with _located(cfg, SAND_KEYWORDS):
        sand = sand_surface(cfg)
    with _located(cfg, ROCK_KEYWORDS):
        template, _ = geometry.rock_template(cfg, perm(cfg.seed, "rock_mesh"))
    with _located(cfg, ("rockGrid",) + ROCK_KEYWORDS + ("srFog", "rocksNum")):
        rng = _Tries(stream(cfg.seed, "rock_offsets"), 3 * ROCK_TRIES,  # 3 draws a try
                     f"rocksNum={cfg.rocksNum}: placing the rocks takes more than {ROCK_TRIES:,} tries (they "
                     "nearly fill the ground within 0.9 * srFog); lower rocksNum or rockSize, or raise srFog")
        offsets = geometry.rock_offsets(cfg, rng, sand, template)
    bundles = cfg.sClustersNum * cfg.swNum
    with _located(cfg, SEAWEED_KEYWORDS):
        rng = _Tries(stream(cfg.seed, "seaweed_layout"), 2 * SEAWEED_TRIES + 6 * (bundles + cfg.sClustersNum),
                     f"placing {bundles} seaweed bundles takes more than {SEAWEED_TRIES:,} tries beyond two a "
                     "bundle: the rocks leave them no room (a bundle keeps swQuadWidth / 2 from every rock); "
                     "lower swQuadWidth, rocksNum or rockSize")
        geometry.seaweed_layout(cfg, rng, sand, offsets, geometry.rock_footprint(template))


# --- how far the simulation may go --------------------------------------------------------

MAX_FRAME = 1_000_000  # in any config: 11 hours at 25 frames per second
SIM_BUDGET_S = 300.0  # simulated frames before frame k cost at most this on the reference machine
STEP_US = (30.0, 0.13, 0.0071)  # one step: fixed, per bubble of the set, per ray (microseconds)
# What a current adds to a step per bubble: measure_limits' sim_bubble_current less its sim_bubble,
# one run (2026-12-25 14:02 UTC, other work on the machine: 0.2374 against 0.2028 us a bubble).
CURRENT_STEP_US = 0.035


def step_us(cfg) -> float:
    """Estimated cost of one simulation step, microseconds (tools/measure_limits.py)."""
    fixed, per_bubble, per_ray = STEP_US
    if float(cfg.currentSpeed) > 0.0:          # frame/currents.py: the noise at every bubble
        per_bubble += CURRENT_STEP_US
    return fixed + per_bubble * cfg.bubblesPerGen + per_ray * cfg.raysNum


def max_frame(cfg) -> int:
    """The last frame that may be asked for: reaching frame k simulates frames 0..k-1 once."""
    return min(MAX_FRAME, int(SIM_BUDGET_S * 1e6 / step_us(cfg)))


def check_frame(cfg, frame: int, asked: str) -> None:
    """UserError when frame is beyond max_frame(cfg); ``asked`` says who asked ("--frame 2000000")."""
    last = max_frame(cfg)
    if frame > last:
        raise UserError(
            f"{asked}: expected a frame number at most {last:,} for this config: reaching frame k "
            f"simulates every frame before it, about {step_us(cfg):.0f} us each with bubblesPerGen="
            f"{cfg.bubblesPerGen} and raysNum={cfg.raysNum}, and the limit is {SIM_BUDGET_S / 60:g} minutes "
            f"of simulation (frame {MAX_FRAME:,} in any config)")


# --- per run ------------------------------------------------------------------------------

ANIMATION_PIXELS = 512 * MIB  # frames * winSize^2 held for one animated file


def check_animation(cfg, frames: int, size_option: str) -> None:
    """An animated file (not a folder) holds every frame until it is written: bound its pixels."""
    pixels = frames * cfg.winSize ** 2
    if pixels > ANIMATION_PIXELS:
        fit = max(1, ANIMATION_PIXELS // cfg.winSize ** 2)
        raise UserError(
            f"--frames {frames}: {frames} frames of {cfg.winSize}x{cfg.winSize} ({size_option}) are "
            f"{pixels:,} pixels, expected at most {ANIMATION_PIXELS:,} for an animated file (it holds every "
            f"frame, 3 bytes a pixel, until it is written); give at most {fit} frames, a smaller size, "
            "or a folder (frames are written one by one)")


# --- docs/config.md, "What a render costs" (generated) --------------------------------------

def costs_markdown(default, heavy) -> str:
    """The per-unit cost table and the work bounds derived from it, for docs/config.md.
    ``default`` and ``heavy`` are configs (the shipped one, and 10,000 bubbles a generator
    with 100,000 rays) whose frame limits the text quotes."""
    rows = ["| unit | peak memory | time | what makes it |\n|---|---|---|---|\n"]
    for key, (label, per, why) in COST_ROWS.items():
        memory, us = COSTS[key]
        rows.append(f"| {label} | {bytes_text(memory) if memory else ''} | {time_text(us) + per if us else ''} "
                    f"| {why} |\n")
    fixed, per_bubble, per_ray = STEP_US
    rows.append(f"| simulation step | | {time_text(fixed)} + {time_text(per_bubble)} a bubble of the set + "
                f"{time_text(per_ray)} a ray; with a current (`currentSpeed` > 0), {time_text(CURRENT_STEP_US)} "
                f"more a bubble | `Animation`: one frame's particle update |\n")
    worst_rock_try = 1000 * COSTS["rock pair"][1]
    rows.append(
        f"\nWork that memory does not bound: `rocksNum` is at most 1000, since placing a rock tests it "
        f"against every rock placed before (1000 rocks where just that many fit, `rockSize=1.2` with the "
        f"default `srFog`, take about {ROCKS_FULL_TRIES:,} tries and {time_text(ROCKS_FULL_S * 1e6)}: the work grows with the "
        f"square of the rocks placed). The placement budgets bound the rest: at most {ROCK_TRIES:,} "
        f"tries x {time_text(worst_rock_try)} (a try against 1000 rocks) = {time_text(ROCK_TRIES * worst_rock_try)} "
        f"for the rocks and {SEAWEED_TRIES:,} x {time_text(COSTS['placement try'][1])} = "
        f"{time_text(SEAWEED_TRIES * COSTS['placement try'][1])} of failing seaweed tries. A frame k is "
        f"refused beyond `min({MAX_FRAME:,}, {SIM_BUDGET_S:g} s / step)` with the step above "
        f"({SIM_BUDGET_S / 60:g} minutes of simulation): {max_frame(default):,} for the shipped default "
        f"({step_us(default):.0f} us a step), {max_frame(heavy):,} with {heavy.bubblesPerGen:,} bubbles a "
        f"generator and {heavy.raysNum:,} rays ({step_us(heavy):,.0f} us a step).\n")
    return "".join(rows)
