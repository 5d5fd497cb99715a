"""The scene's nine programs, each a numba shader set with its GLSL 4.30 twin, and the GL
state of the draws that use them.

A GLSL twin is composed from files in this folder: ``#version 430``, the declarations the
program's Interface generates (raster/interface.py: the same names, types, qualifiers,
locations and bindings as the numba side reads), the shared libraries, then the stage's
own file. ``refrender port shaders -o DIR`` writes the composed sources for reading.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources

from refrender import raster as gl
from refrender.scene.shaders import animated as SA
from refrender.scene.shaders import final as SF
from refrender.scene.shaders import static as SS

GLSL_VERSION = "#version 430 core"
STAGES = ("vertex", "geometry", "fragment")


@dataclass(frozen=True)
class SceneProgram:
    """One program: numba shaders, interface, and the GLSL files of its twin per stage
    (libraries first, the stage's own file last); compile_s, what it adds to a process's cold
    compile (measured: the comment above the rows), balances the compile pool's shares (refrender/precompile.py)."""
    name: str
    interface: gl.Interface
    vertex: object
    fragment: object
    glsl: dict = field(default_factory=dict)
    geometry: object = None
    compile_s: float = 0.0

    def program(self, lanes: bool = True) -> gl.Program:
        """The raster program; its fragment shader runs eight fragments at once unless lanes=False
        (the same source, the same bits: tests/scene/test_scene_lanes.py)."""
        return gl.Program(self.vertex, self.fragment, geometry=self.geometry, interface=self.interface,
                          lanes=lanes)

    def glsl_source(self, stage: str, array_sizes=None, read=None) -> str:
        """The complete GLSL 4.30 source of one stage of the twin. read(name) -> text reads
        one file (default: the shipped one, read_glsl); `refrender port run --shaders DIR`
        passes a reader of DIR."""
        read = read or read_glsl
        parts = [GLSL_VERSION, f"// refrender program '{self.name}', {stage} shader: declarations "
                               "generated from its Interface", self.interface.glsl_declarations(stage, array_sizes)]
        for name in self.glsl[stage]:
            parts.append(f"// ---- {name}")
            parts.append(read(name))
        return "\n".join(parts)


def read_glsl(name: str) -> str:
    """The text of a shipped GLSL file of this folder (package data)."""
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def glsl_files() -> list[str]:
    """Every GLSL file the programs use, sorted."""
    return sorted({name for p in SCENE_PROGRAMS.values() for files in p.glsl.values() for name in files})


STATIC_FRAGMENT_LIBS = ("gbuffer.glsl",)
OCCLUSION_LIBS = ("fog.glsl", "occlusion.glsl")              # every animated program's
ANIMATED_FRAGMENT_LIBS = OCCLUSION_LIBS + ("animated.glsl",)   # those with a 2D objectTex

# compile_s: what each program adds to a process's cold compile, in seconds. Measured
# 2026-12-25 11:35 UTC on the 2-core development machine (AMD EPYC, other work on it: load
# average 2.5-3.9) with tools/bench_cold_start.py --programs's "in_order" run: one process with
# an empty cache draws the seven programs one after another (precompile.draw_program over
# stand_in_assets, taskset -c 0) and times each draw: 20.9 s for sea, the first, then the
# figures below; sea's own part is taken as rock's (both are the static pass's plainest
# shaders), the rest of its 20.9 s is precompile.SHARED_S, what every process compiles once.
# Each program alone in a fresh process took 20-68 s there, under a load that moved between
# runs: the absolute figures move with the load, their ratios much less, and only the ratios
# matter: they balance the pool's shares. A new program measures its own with the same tool.

SEA = SceneProgram("sea", SS.INTERFACE, SS.terrain_vertex, SS.sea_fragment,
                   {"vertex": ("terrain.vert",), "fragment": STATIC_FRAGMENT_LIBS + ("sea.frag",)},
                   compile_s=4.3)
SAND = SceneProgram("sand", SS.INTERFACE, SS.terrain_vertex, SS.sand_fragment,
                    {"vertex": ("terrain.vert",), "fragment": STATIC_FRAGMENT_LIBS + ("sand.frag",)},
                    compile_s=7.9)
ROCK = SceneProgram("rock", SS.INTERFACE, SS.rock_vertex, SS.rock_fragment,
                    {"vertex": ("rock.vert",), "fragment": STATIC_FRAGMENT_LIBS + ("rock.frag",)},
                    compile_s=4.3)
FINAL = SceneProgram("final", SF.INTERFACE, SF.final_vertex, SF.final_fragment,
                     {"vertex": ("final.vert",), "fragment": ("fog.glsl", "final.frag")},
                     compile_s=27.6)
SEAWEED = SceneProgram("seaweed", SA.SEAWEED, SA.seaweed_vertex, SA.seaweed_fragment,
                       {"vertex": ("seaweed.vert",), "fragment": ANIMATED_FRAGMENT_LIBS + ("seaweed.frag",)},
                       compile_s=10.7)
BUBBLE = SceneProgram("bubble", SA.BUBBLE, SA.bubble_vertex, SA.bubble_fragment,
                      {"vertex": ("bubble.vert",), "geometry": ("bubble.geom",),
                       "fragment": ANIMATED_FRAGMENT_LIBS + ("bubble.frag",)}, geometry=SA.bubble_geometry,
                      compile_s=8.5)
RAY = SceneProgram("ray", SA.RAY, SA.ray_vertex, SA.ray_fragment,
                   {"vertex": ("ray.vert",), "geometry": ("ray.geom",),
                    "fragment": ANIMATED_FRAGMENT_LIBS + ("ray.frag",)}, geometry=SA.ray_geometry,
                   compile_s=8.3)

# snow's compile_s: 7.28 s, eighth in the in_order run of the same tool (2026-12-25 16:38 UTC,
# load 2.2-2.5, the seven others 79.5 s in all), scaled by the ratio of the seven others' sums
# in the two runs (88.2 / 79.5)
SNOW = SceneProgram("snow", SA.SNOW, SA.snow_vertex, SA.snow_fragment,
                    {"vertex": ("snow.vert",), "fragment": ANIMATED_FRAGMENT_LIBS + ("snow.frag",)},
                    compile_s=8.1)

# fish's compile_s: 5.66 s in the in_order run of 2026-12-25 17:23 UTC (load 1.0-1.1; the seven
# first programs 59.1 s in all, snow 5.41), scaled by the ratio of those seven's sums (88.2 / 59.1);
# that run's snow, scaled the same way, is 8.1, its figure above
FISH = SceneProgram("fish", SA.FISH, SA.fish_vertex, SA.fish_fragment,
                    {"vertex": ("fish.vert",), "fragment": OCCLUSION_LIBS + ("fish.frag",)},
                    compile_s=8.4)

SCENE_PROGRAMS = {p.name: p for p in (SEA, SAND, ROCK, FINAL, SEAWEED, BUBBLE, RAY, FISH, SNOW)}

# GL state of the three passes' draws (§17.3.6 depth, §17.3.8 blending); culling is off
# everywhere (GL's initial state), so winding never removes a triangle.
GBUFFER_STATE = gl.State(depth_test=True, depth_func=gl.LEQUAL)
FINAL_STATE = gl.State()
BLEND_STATE = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA)
# the snow's points take their size from the vertex shader (§14.4 PROGRAM_POINT_SIZE)
SPRITE_STATE = gl.State(blend=True, blend_src=gl.SRC_ALPHA, blend_dst=gl.ONE_MINUS_SRC_ALPHA,
                        program_point_size=True)
