"""Shared by the distributed tests' modules (the fixtures are in conftest.py)."""

import sys

import pytest


def needs_dask():
    """Skip the calling module (reported) where Dask is not installed."""
    return pytest.importorskip("distributed", reason="needs the dask extra: pip install -e '.[dask]'")


def register_by_value(module_name: str) -> None:
    """Functions of a test module go to the workers by value (they cannot import tests/)."""
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[module_name])
