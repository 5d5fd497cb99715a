"""Every config keyword: type, default, limits and meaning (docs/original.md section 2).

This table is data; refrender.scene.config parses files against it and the docs
are generated from it. The original's keywords keep their spellings (and the
sample file's variant ``sHeigh`` as an alias); refrender's own keywords follow.

Types: ``uint`` (decimal integer >= 0), ``float`` (finite decimal),
``vec3`` (three finite floats separated by commas, e.g. ``0.3,1,0.2``).
``lo``/``hi`` are inclusive limits checked after parsing (``lo_open=True`` makes
``lo`` exclusive: the value must be greater, e.g. a persistence that eq. (1)
divides by); ``hi`` on sizes keeps a render within one machine's memory and time
(the reason is in ``why``). vec3 limits apply to each component.
"""

from __future__ import annotations

from dataclasses import dataclass

from refrender.scene.config.limits import COSTS, ROCKS_FULL_S, bytes_text, time_text


@dataclass(frozen=True)
class Keyword:
    name: str
    type: str  # "uint" | "float" | "vec3"
    default: object
    doc: str
    lo: float | None = None
    hi: float | None = None
    why: str = ""  # why the limits are what they are
    aliases: tuple[str, ...] = ()
    own: bool = False  # True: refrender's keyword, not the original's
    lo_open: bool = False  # True: the value must be > lo (lo itself excluded)
    direction: bool = False  # vec3 only: normalised on use, so its length must not be 0


_MEM = "larger renders exceed one machine's memory and time"

KEYWORDS: tuple[Keyword, ...] = (
    # --- the original's keywords (docs/original.md section 2; the sample file's values) ---
    Keyword("winSize", "uint", 800, "window (and cube-face) size in pixels, square", 1, 4096, _MEM),
    Keyword("textureWHD", "uint", 32, "edge of the 3D caustics texture (w = h = d)", 2, 256, _MEM),
    Keyword("pointsNum", "uint", 70, "Voronoi generators in the caustics texture", 1, 100000,
            "more generators than this make cells smaller than a texel"),
    Keyword("stretch", "float", 0.1, "scale of world position into caustics texture space", 0.0, None,
            "zero would map the whole scene to one texel", lo_open=True),
    Keyword("raysNum", "uint", 500, "sun-ray particles", 0, 100000, _MEM),
    Keyword("bGenNum", "uint", 25, "bubble generators on the bottom", 0, 10000, _MEM),
    Keyword("bDepth", "float", 20.0, "depth of the bubble generators (positive = below the viewer)"),
    Keyword("rocksNum", "uint", 30, "rock instances", 0, 1000,
            "placing a rock tests it against every rock placed before, up to 2000 tries: 1000 rocks, "
            f"as many as fit, take about {time_text(ROCKS_FULL_S * 1e6)}"),
    Keyword("rpOctaves", "uint", 4, "Perlin octaves of the rock mesh", 1, 16, "beyond 16 octaves the frequencies leave float32 range"),
    Keyword("rpPersist", "float", 2.0, "Perlin persistence of the rock mesh (eq. 1, 2)", 0.0, None,
            "eq. (1) divides the frequency by it", lo_open=True),
    Keyword("rpFreq", "float", 1.0, "Perlin start frequency of the rock mesh", 0.0, None),
    Keyword("rpAmpl", "float", 0.7, "Perlin start amplitude of the rock mesh", 0.0, None),
    Keyword("rpHeighConst", "float", 10.0, "height multiplier of the rock mesh", 0.0, None),
    Keyword("rDepth", "float", 42.0, "depth of the rocks"),
    Keyword("sClustersNum", "uint", 20, "seaweed clusters", 0, 10000, _MEM),
    Keyword("swNum", "uint", 18, "seaweed objects (crossed-quad bundles) per cluster", 0, 10000, _MEM),
    Keyword("swObj", "uint", 12, "strands per seaweed texture", 0, 10000, _MEM),
    Keyword("sWidth", "float", 8.0, "strand width in the seaweed texture, texels", 0.0, 1024.0,
            "a strand needs a width; wider than 1024 texels leaves the texture", lo_open=True),
    Keyword("sHeight", "float", 120.0, "maximum strand height in the seaweed texture, texels", 0.0, 4096.0,
            "a strand needs a height; taller than 4096 texels leaves the texture",
            aliases=("sHeigh",), lo_open=True),
    Keyword("swDepth", "float", 25.0, "depth at which seaweed is planted"),
    Keyword("swFogPos", "float", 140.0, "fog distance for seaweed", 0.0, None,
            "the fog factor grows with distance / fog distance", lo_open=True),
    Keyword("spOctaves", "uint", 4, "Perlin octaves of the sand", 1, 16, "beyond 16 octaves the frequencies leave float32 range"),
    Keyword("spPersist", "float", 2.9, "Perlin persistence of the sand (eq. 1, 2)", 0.0, None,
            "eq. (1) divides the frequency by it", lo_open=True),
    Keyword("spFreq", "float", 1.8, "Perlin start frequency of the sand", 0.0, None),
    Keyword("spAmpl", "float", 0.8, "Perlin start amplitude of the sand", 0.0, None),
    Keyword("spHeighConst", "float", 1.5, "height multiplier of the sand", 0.0, None),
    Keyword("sDepth", "float", 20.0, "depth of the sand"),
    Keyword("srFog", "float", 85.0, "fog distance for sand and rocks", 0.0, None,
            "the fog factor grows with distance / fog distance", lo_open=True),
    Keyword("wLvlHeight", "float", 100.0, "height of the water surface above the viewer"),
    # --- refrender's own keywords ---
    Keyword("seed", "uint", 1, "seed of every random choice (numpy Generator)", 0, 2**63 - 1, own=True),
    Keyword("timeStep", "float", 0.04, "simulated seconds per animation frame (frame-indexed time)", 0.0, 10.0, own=True),
    Keyword("texSize", "uint", 256, "edge of the 2D sand, green-patch and rock textures, texels", 4, 4096, _MEM, own=True),
    Keyword("sandGrid", "uint", 128, "sand grid resolution: quads per side", 1, 2048, _MEM, own=True),
    Keyword("sandExtent", "float", 200.0, "half-width of the square sand terrain, world units", 0.0, None,
            "a terrain needs an extent", own=True, lo_open=True),
    Keyword("sandTexRepeat", "float", 16.0, "how many times the sand texture repeats across the terrain", 0.0, None,
            "zero would stretch one texel over the whole terrain", own=True, lo_open=True),
    Keyword("rockGrid", "uint", 24, "rock template mesh resolution: quads per side", 2, 512, _MEM, own=True),
    Keyword("rockSize", "float", 6.0, "horizontal radius of the rock template mesh, world units", 0.0, None,
            "a rock needs a size", own=True, lo_open=True),
    Keyword("lightDir", "vec3", (0.3, 1.0, 0.2), "direction toward the sun (normalised on use)", own=True,
            direction=True),
    Keyword("seaColor", "vec3", (0.0, 0.22, 0.32), "sea (background and fog) colour, RGB in [0, 1]", 0.0, 1.0, own=True),
    Keyword("lightColor", "vec3", (1.0, 0.97, 0.9), "light colour, RGB in [0, 1]", 0.0, 1.0, own=True),
    Keyword("ambient", "float", 0.35, "ambient term of the lighting (eq. 17)", 0.0, 1.0, own=True),
)

# Further keywords that a generator or pass needs are appended here (own=True),
# each with a default that keeps the sample scene as it is.
KEYWORDS += (
    # --- generators and asset bundle (refrender/scene/{geometry,textures,particles}.py) ---
    Keyword("sandNoiseScale", "float", 25.0, "world units per noise unit of the sand heights (the sp* "
            "frequencies are per noise unit)", 0.0, None, "the noise needs a finite scale", own=True, lo_open=True),
    Keyword("swTexSize", "uint", 128, "width of the seaweed texture, texels (height: the larger of this and sHeight)",
            8, 4096, _MEM, own=True),
    Keyword("bubbleTexSize", "uint", 64, "edge of the bubble disc texture, texels", 4, 1024,
            "a bubble is drawn a few pixels wide; building the texture takes "
            f"{bytes_text(COSTS['bubble texel'][0])} a texel ({bytes_text(4096 ** 2 * COSTS['bubble texel'][0])} at 4096)",
            own=True),
    Keyword("rayTexSize", "uint", 64, "edge of the sun-ray strip texture, texels", 2, 1024,
            "the strip is a smooth ramp; building the texture takes "
            f"{bytes_text(COSTS['ray texel'][0])} a texel ({bytes_text(4096 ** 2 * COSTS['ray texel'][0])} at 4096)",
            own=True),
    Keyword("swQuadWidth", "float", 4.0, "width of each seaweed quad, world units", 0.0, None,
            "a quad needs a width", own=True, lo_open=True),
    Keyword("swQuadHeight", "float", 7.0, "mean height of the seaweed quads, world units (each bundle 0.7 to 1.3 times it)",
            0.0, None, "a quad needs a height", own=True, lo_open=True),
    Keyword("swClusterRadius", "float", 6.0, "radius of a seaweed cluster, world units", 0.0, None, own=True),
    Keyword("bubblesPerGen", "uint", 16, "bubbles in the particle set drawn at every generator", 0, 10000, _MEM, own=True),
    Keyword("rayLifeMin", "uint", 40, "shortest sun-ray lifetime, frames (eq. 21)", 1, 100000,
            "a lifetime of 0 frames divides by zero in eq. 21", own=True),
    Keyword("rayLifeMax", "uint", 120, "longest sun-ray lifetime, frames (at least rayLifeMin)", 1, 100000,
            "a lifetime of 0 frames divides by zero in eq. 21", own=True),
)

KEYWORDS += (
    # --- the passes and the animation (refrender/scene/{passes,animation}.py) ---
    Keyword("causticSpeed", "float", 0.05, "caustics scroll: texture units per simulated second (T of docs/original.md section 4)",
            0.0, 100.0, own=True),
    Keyword("causticStrength", "float", 0.6, "brightness the caustics add on lit surfaces", 0.0, 10.0, own=True),
    Keyword("surfaceLimit", "float", 0.25, "the water surface is seen where the view direction's y exceeds this",
            -1.0, 1.0, "it is compared with the y of a unit vector", own=True),
    Keyword("surfaceColor", "vec3", (0.55, 0.85, 0.9), "brightest colour of the shimmering water surface, RGB in [0, 1]",
            0.0, 1.0, own=True),
    Keyword("surfaceStretch", "float", 0.01, "scale of positions on the water surface into caustics texture space "
            "(the surface is far away: a finer scale than stretch would alias)", 0.0, None, own=True),
    Keyword("rayLength", "float", 60.0, "length of a sun ray's quad, from the surface away from the sun, world units",
            0.0, None, own=True),
    Keyword("bubbleRise", "float", 30.0, "height above its generator at which a bubble vanishes and respawns",
            0.0, None, "a bubble needs room to rise", own=True, lo_open=True),
    Keyword("bubbleDensity", "float", 950.0, "effective density of a bubble (air plus the water it drags), kg/m^3: "
            "mass = density * volume at spawn (eq. 26, 27)", 1.0, 999.0,
            "below the water's 1000 kg/m^3, so that buoyancy wins and bubbles rise", own=True),
    Keyword("bubbleDrag", "float", 0.25, "linear drag of the water on a bubble, 1/s", 0.0, 10.0,
            "explicit Euler stays stable while drag * timeStep < 1", own=True),
    Keyword("bubbleJitter", "float", 0.3, "Brownian jitter of a bubble's horizontal velocity, units/s per sqrt(s)",
            0.0, 100.0, own=True),
    Keyword("swSwayStep", "float", 0.01, "seaweed tops move this far every frame, world units", 0.0, 10.0, own=True),
    Keyword("swSwayLimit", "float", 0.5, "seaweed tops turn back past this offset, world units", 0.0, 100.0, own=True),
    # --- beyond the original: its future work (docs/original.md section 7), off by default ---
    Keyword("currentSpeed", "float", 0.0, "peak speed of the water current, units/s per component; 0 turns "
            "currents off (docs/scene.md, Currents)", 0.0, 100.0,
            "faster than this a bubble crosses the default fog distance (srFog 140) in under 2 s", own=True),
    Keyword("currentScale", "float", 0.05, "how fast the current changes with depth, noise cells per world unit",
            0.0, 100.0, "beyond this the current turns within a hundredth of a unit of depth, far less than a bubble", own=True),
    Keyword("currentChange", "float", 0.2, "how fast the current changes with time, noise cells per second",
            0.0, 100.0, "beyond this the current turns several times a frame at the default timeStep", own=True),
    Keyword("swCurrentBend", "float", 0.5, "seaweed tops move this far per unit of current speed, seconds",
            0.0, 100.0, "a bend of 100 s at the peak speed moves the tops beyond the fog distance", own=True),
    Keyword("reefHeight", "float", 0.0, "height of the reef's ridges on the sand, world units; 0: no reef",
            0.0, 1000.0, "ridges higher than this reach beyond the water surface and the fog distance", own=True),
    Keyword("reefScale", "float", 30.0, "size of one cell of the reef's noise, world units", 0.0, 1e6,
            "with cells larger than this the sand under the fog distance is one flat slope", own=True, lo_open=True),
    Keyword("rockSpire", "float", 0.0, "draws each rock's top up into a spire, 1 + rockSpire times as high at "
            "the top; 0: the original's domes", 0.0, 100.0, "beyond this a rock is a needle a hundred times its height", own=True),
    Keyword("snowCount", "uint", 0, "flakes of marine snow drifting around the viewer, drawn as point sprites "
            "(docs/scene.md, Marine snow); 0: none", 0, 100000, _MEM, own=True),
    Keyword("snowRadius", "float", 12.0, "half the side of the cube of water centred on the viewer that the flakes "
            "fill, world units", 0.0, 1000.0, "a flake farther than this is beyond the default fog distance, srFog 140, "
            "for every direction", own=True, lo_open=True),
    Keyword("snowSize", "float", 0.08, "diameter of a flake, world units (its point size is this seen at its "
            "distance, 1 to 16 pixels)", 0.0, 10.0, "a flake of 10 units is a snowball: wider than a rock", own=True,
            lo_open=True),
    Keyword("fishCount", "uint", 0, "fish swimming circles around the viewer, billboards whose fins animate "
            "through the layers of a texture array (docs/scene.md, Fish); 0: none", 0, 200,
            "each fish may pass within about a unit of the viewer and cover the window: 200 full-window "
            "layers at winSize 4096 are 3.4 billion fragments, minutes of shading", own=True),
    Keyword("fishSize", "float", 1.2, "length of a fish, world units", 0.0, 5.0,
            "a fish longer than this is as wide as a rock, and one passing the viewer covers the window",
            own=True, lo_open=True),
    Keyword("fishSpeed", "float", 1.5, "how fast the fish swim, units/s", 0.0, 100.0,
            "faster than this a fish goes round its circle in under a second", own=True),
    Keyword("fishFinRate", "float", 6.0, "fin poses per second (the texture array's layers, in turn)", 0.0, 1000.0,
            "beyond this the fins change pose several times a frame at the default timeStep", own=True),
    Keyword("snowSink", "float", 0.15, "how fast the flakes sink, units/s (each flake 0.5 to 1.5 times this)",
            0.0, 100.0, "faster than this a flake crosses the snow cube in under a second", own=True),
)
