"""refrender: a CPU reference implementation of an OpenGL 4.3 rendering pipeline.

``refrender.raster`` is the emulated GL 4.3 pipeline; ``refrender.scene`` is the
animated underwater skybox drawn with it.
"""

__version__ = "0.1.0"

from refrender import jitcache as _jitcache

_jitcache.configure()
