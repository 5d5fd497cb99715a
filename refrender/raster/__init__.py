"""refrender.raster: a CPU emulation of the OpenGL 4.3 core rendering pipeline.

One module per stage, after the dEQP reference renderer's split. See
docs/raster.md for a walk-through and docs/semantics.md for the rules emulated.
"""

from refrender.raster.constants import *  # noqa: F401,F403
from refrender.raster.texture import *  # noqa: F401,F403  (Texture, sample, fetch, texture_2d, ...)
from refrender.raster.draw import draw_arrays, draw_elements  # noqa: F401
from refrender.raster.engine.overlap import finish, overlapped  # noqa: F401
from refrender.raster.framebuffer import Framebuffer  # noqa: F401
from refrender.raster.interface import Interface, Var  # noqa: F401
from refrender.raster.program import Program  # noqa: F401
from refrender.raster.state import State  # noqa: F401
