"""Shared scene fixtures: one small Scene per test session (its JIT work is shared too), and
refrender serve's App on it with a server on a free loopback port (per test module)."""

import threading

import pytest

from refrender.scene.config import load_config

GOLDEN_SIZE = 48


@pytest.fixture(scope="session")
def small_scene():
    from refrender.scene.render import Scene

    return Scene(load_config().replace(winSize=GOLDEN_SIZE))


@pytest.fixture(scope="module")
def app(small_scene):
    from refrender.web.app import App

    return App(small_scene.cfg, scene=small_scene)


@pytest.fixture(scope="module")
def server(app):
    """The app's URL ("http://127.0.0.1:PORT/"), served until the module's tests end."""
    from refrender.web.server import make_server

    httpd = make_server(app, "127.0.0.1", 0)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()
