"""One LocalCluster of 2 worker processes shared by the distributed tests (starting one takes
seconds), stopped when they are done. The expected bytes always come from the serial commands (no --dask), an independent
path. Without Dask installed the tests skip, except under REFRENDER_REQUIRE_DASK=1 (.ci/run),
where that is a failure."""

import os

import pytest

REQUIRE_DASK = os.environ.get("REFRENDER_REQUIRE_DASK") == "1"
try:
    import distributed
except ImportError:
    if REQUIRE_DASK:
        raise ImportError("REFRENDER_REQUIRE_DASK=1 but Dask distributed is not installed: "
                          "pip install -e '.[dask]'") from None
    distributed = None


@pytest.fixture(scope="package")
def cluster():
    """(LocalCluster, Client) with 2 worker processes, one thread each. The pipeline's kernels
    are loaded in this process first, so the workers find them in numba's disk cache."""
    from refrender.distributed.worker import warm

    warm()
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  silence_logs=50, env={"NUMBA_NUM_THREADS": "1"}) as local, \
            distributed.Client(local) as client:
        import refrender

        found = client.run(lambda: __import__("refrender").__file__)
        assert set(found.values()) == {refrender.__file__}, found  # the workers import this checkout
        yield local, client


@pytest.fixture
def address(cluster):
    """The scheduler's address, with both workers up (a test may have killed one)."""
    local, client = cluster
    client.wait_for_workers(2, timeout=120)
    return local.scheduler_address
