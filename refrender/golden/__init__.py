"""Golden-image harness: exact regression tests of the CPU reference, and the
yardstick for GPU ports (how to use it: docs/golden.md).

- ``encoding``: canonical pixels and their sha256, canonical PNG and .npz files;
- ``manifest``: tests/golden/manifest.json and provenance;
- ``compare`` (with ``fuzzy`` and ``mask``): exact, threshold (with dEQP position
  deviation) and fuzzy modes, integer and ULP bounds for arrays;
- ``store``: check a case, write or remove goldens; ``switch``: the update modes
  and the CI guard; ``commands``: the commands it prints;
- ``artifacts`` / ``report``: what a failure leaves in results/golden and says;
- ``summary`` / ``review`` (on ``pages``): the run's report.html and summary.json,
  and review.html, old against new;
- ``pytest_plugin``: the ``golden`` fixture and ``--update-goldens``;
- ``python -m refrender.golden``: list, verify, accept, diff, report, remove.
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
