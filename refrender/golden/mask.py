"""The per-pixel mask of a comparison: four states, and their colours in mask.png.

dEQP's error mask has two colours (green = ok, red = failed); this one tells apart
what passed exactly, within the threshold, and only through leniency:

- EXACT (green): the pixels are identical;
- WITHIN (dark green): they differ, within the per-channel threshold;
- LENIENT (yellow): passed only through position deviation or the fuzzy
  neighbourhood search;
- FAILED (red).
"""

from __future__ import annotations

import numpy as np

EXACT, WITHIN, LENIENT, FAILED = 0, 1, 2, 3
MASK_COLOURS = {
    EXACT: (0, 255, 0),
    WITHIN: (0, 128, 0),
    LENIENT: (255, 255, 0),
    FAILED: (255, 0, 0),
}


def mask_image(mask: np.ndarray) -> np.ndarray:
    """The (h, w) mask of states as an RGB image in MASK_COLOURS."""
    palette = np.zeros((len(MASK_COLOURS), 3), np.uint8)
    for state, colour in MASK_COLOURS.items():
        palette[state] = colour
    return palette[mask]
