"""The scene's shaders: numba functions (static.py, final.py, animated.py, with GLSL's
built-ins in glsl.py and shared helpers in common.py) and, beside them, their GLSL 4.30
twins (*.vert, *.geom, *.frag, *.glsl libraries); programs.py pairs them (docs/scene.md).
"""
