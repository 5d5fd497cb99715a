"""Fixtures for the raster tests. The OpenGL twin fixture (`twin`, Mesa llvmpipe through
moderngl/EGL) lives in tests/conftest.py, shared with the scene cross-checks.
"""
