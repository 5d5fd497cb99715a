"""docs/raster.md's examples must run as written (issue 2, deliverable 2)."""

import re
from pathlib import Path

DOC = Path(__file__).resolve().parents[2] / "docs" / "raster.md"


def test_examples_in_docs_raster_run():
    blocks = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), re.S)
    assert len(blocks) >= 2
    namespace = {}
    for block in blocks:          # later blocks use names from earlier ones
        exec(compile(block, str(DOC), "exec"), namespace)
