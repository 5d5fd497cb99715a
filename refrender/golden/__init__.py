"""Golden-image harness: exact regression tests of the CPU reference, and the
yardstick for GPU ports (GOLDEN.md §4; how to use it: docs/golden.md).

- ``encoding``: canonical pixels and their sha256, canonical PNG and .npz files;
- ``manifest``: tests/golden/manifest.json and provenance;
- ``compare``: exact, threshold (with dEQP position deviation) and fuzzy modes;
- ``store``: check a case, write or remove goldens, the update modes;
- ``artifacts`` / ``report``: what a failure leaves in results/golden and says;
- ``pytest_plugin``: the ``golden`` fixture and ``--update-goldens``;
- ``python -m refrender.golden``: list, verify, accept, remove.
"""

from refrender.golden.compare import Exact, Fuzzy, Threshold, compare_arrays, compare_images
from refrender.golden.encoding import array_sha256, read_png, write_png
from refrender.golden.store import (ENV_VAR, UPDATE_MODES, GoldenFailure, GoldenStore, make_case_id,
                                    resolve_update_mode)

__all__ = [
    "ENV_VAR", "UPDATE_MODES", "Exact", "Fuzzy", "GoldenFailure", "GoldenStore", "Threshold",
    "array_sha256", "compare_arrays", "compare_images", "make_case_id", "read_png",
    "resolve_update_mode", "write_png",
]
