"""A tiny kernel and shaders for tests/raster/test_specialize.py (importable by name)."""

import numpy as np
from numba import njit


@njit(nogil=True)
def scale_rows(fn, lo, hi, values, out):
    for i in range(lo, hi):
        out[i] = fn(values[i])


@njit
def triple(x):
    return x * np.float32(3)
