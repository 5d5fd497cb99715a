"""A seeded fuzz test of the config loader (issue 13, "Done means").

A few thousand mutated config files (tools/fuzz_sweep.py: values at and beyond every
limit, huge and malformed numbers, control characters, every line ending, duplicates,
spaces around '=', truncated lines, stray bytes): each is either refused with a
UserError naming a line of the file, or accepted and then within the bounds that
docs/config.md states, computed here from the docs' formulas and per-unit costs
(nothing is rendered). Any other exception fails the test.
"""

import math
import re

from fuzz_sweep import mutated_configs

from refrender.errors import UserError
from refrender.scene.config import parse_config

COUNT = 3000
GIB = 2 ** 30


def lines_of(data: bytes) -> int:
    return len(re.split(rb"\r\n|\r|\n", data))


def peak_bytes(c) -> float:
    """docs/config.md, "What a render costs": bytes per unit, summed (an upper bound)."""
    swh = max(c.swTexSize, math.ceil(c.sHeight))
    return (200 * 2 ** 20 + 53 * 3 * c.texSize ** 2 + 190 * c.bubbleTexSize ** 2 + 130 * c.rayTexSize ** 2
            + 68 * c.textureWHD ** 3 + 130 * c.swTexSize * swh + 8 * c.swObj * swh
            + 210 * (2 * c.sandGrid ** 2 + 2 * c.rockGrid ** 2 * c.rocksNum) + 2100 * c.sClustersNum * c.swNum
            + 400 * c.bGenNum * c.bubblesPerGen + 670 * c.raysNum + 30 * 6 * c.winSize ** 2)


def within_bounds(c) -> list[str]:
    """The limits docs/config.md states that this config passes; empty when all hold."""
    swh = max(c.swTexSize, math.ceil(c.sHeight))
    checks = {
        "bubbles": c.bGenNum * c.bubblesPerGen <= 1_000_000,
        "bundles": c.sClustersNum * c.swNum <= 20_000,
        "static triangles": 2 * c.sandGrid ** 2 + 2 * c.rockGrid ** 2 * c.rocksNum <= 10_000_000,
        "strand texels": c.swObj * swh * min(math.ceil(c.sWidth) + 1, c.swTexSize) <= 2_000_000_000,
        "texture bytes": 4 * (3 * c.texSize ** 2 + c.swTexSize * swh + c.bubbleTexSize ** 2 + c.rayTexSize ** 2
                              + c.textureWHD ** 3) <= 512 * 2 ** 20,
        "rays": c.raysNum <= 100_000, "rocks": c.rocksNum <= 1000, "size": 1 <= c.winSize <= 4096,
        "lifetimes": 1 <= c.rayLifeMin <= c.rayLifeMax,
        "memory": peak_bytes(c) <= 12 * GIB,
    }
    return [name for name, ok in checks.items() if not ok]


def test_every_mutated_config_is_refused_with_a_line_or_within_the_bounds():
    refused = accepted = 0
    for data in mutated_configs(seed=2024, count=COUNT):
        try:
            cfg = parse_config(data, "fuzz.cfg")
        except UserError as exc:  # any other exception type fails the test
            message = str(exc)
            named = re.match(r"fuzz\.cfg:([0-9]+): ", message)
            assert named and 1 <= int(named[1]) <= lines_of(data), (message, data[:300])
            assert message.isprintable() and len(message) < 600, message
            refused += 1
            continue
        assert within_bounds(cfg) == [], (within_bounds(cfg), data[:300])
        accepted += 1
    assert refused + accepted == COUNT
    assert refused > COUNT // 4 and accepted > COUNT // 10  # the mutations reach both sides
