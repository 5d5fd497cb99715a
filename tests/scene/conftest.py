"""Shared scene fixtures: one small Scene per test session (its JIT work is shared too)."""

import pytest

from refrender.scene.config import load_config

GOLDEN_SIZE = 48


@pytest.fixture(scope="session")
def small_scene():
    from refrender.scene.render import Scene

    return Scene(load_config().replace(winSize=GOLDEN_SIZE))
