"""Rendering on Dask distributed: animations in chunks of frames, sweeps of items
(docs/distributed.md). ``executor`` runs tasks serially or on Dask, results in order;
``worker`` is what a worker process keeps (its Scenes, its identity); ``frames`` and
``sweep`` make the tasks. Dask is imported only when a Dask executor is opened."""
