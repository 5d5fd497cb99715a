"""Every ```python snippet in README.md and docs/*.md runs as written (issue 12).

- Per document, the snippets run in order in one namespace (a later one may use the
  names an earlier one defined), in a fresh working folder. The folder holds
  ``scene.cfg``, the shipped default config at a small winSize, for the snippets
  that load a user's config file.
- A snippet that defines test functions (a line ``def test_...``) is a pytest
  example: it runs as a test module, in a pytest of its own with refrender.golden's
  plugin, once with --update-goldens=missing (its goldens do not exist yet) and once
  without; both runs must pass.
- A snippet right after the line ``<!-- snippet: skip (reason) -->`` is not run.
  Keep that for what cannot run as a whole (an API synopsis with placeholders);
  the reason is required. A snippet that renders should do so at a small size.

A failure names the document, the snippet's number and first line, the error, and
the snippet's lines in the traceback (they carry the document's line numbers).
"""

import re
import subprocess
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import pytest

from golden_helpers import QUIET, no_update_env  # noqa: F401 (fixture)

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
SKIP = re.compile(r"^<!--\s*snippet:\s*skip\b\s*(?:\((?P<reason>.*)\))?\s*-->$")
TEST_FUNCTION = re.compile(r"^def test_\w*\(", re.M)


@dataclass
class Snippet:
    doc: Path
    number: int  # 1 = the document's first python snippet
    line: int  # the document's line of the snippet's first line of code
    code: str
    skip: str | None  # the reason, for a snippet marked to skip

    @property
    def where(self) -> str:
        name = self.doc.relative_to(ROOT) if self.doc.is_relative_to(ROOT) else self.doc
        return f"{name}, snippet {self.number} (line {self.line})"


def snippets(doc: Path) -> list[Snippet]:
    text = doc.read_text(encoding="utf-8")
    found = []
    for number, match in enumerate(FENCE.finditer(text), 1):
        line = text.count("\n", 0, match.start(1)) + 1
        before = text[:match.start()].rstrip().rsplit("\n", 1)[-1].strip()
        marker = SKIP.match(before)
        skip = None
        if marker:
            skip = (marker.group("reason") or "").strip()
            if not skip:
                pytest.fail(f"{doc}, snippet {number} (line {line}): '<!-- snippet: skip -->' needs a "
                            "reason: <!-- snippet: skip (why it cannot run) -->", pytrace=False)
        found.append(Snippet(doc, number, line, match.group(1), skip))
    return found


def _error_text(snippet: Snippet, exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    lines = [f"  line {f.lineno}: {f.line}" for f in frames if f.filename == str(snippet.doc)]
    if frames and frames[-1].filename != str(snippet.doc):
        lines.append(f"  raised in {frames[-1].filename}, line {frames[-1].lineno}")
    message = "".join(traceback.format_exception_only(type(exc), exc)).strip()
    return f"{snippet.where}: {message}\n" + "\n".join(lines)


def run_snippet(snippet: Snippet, namespace: dict) -> str | None:
    """Run one snippet; the error text, or None when it ran."""
    # Padded with newlines so that tracebacks give the document's own line numbers.
    code = compile("\n" * (snippet.line - 1) + snippet.code, str(snippet.doc), "exec")
    try:
        exec(code, namespace)
    except Exception as exc:  # noqa: BLE001 (any error of the snippet is the finding)
        return _error_text(snippet, exc)
    return None


def run_test_snippet(snippet: Snippet, workdir: Path) -> str | None:
    """Run a snippet that defines tests as a pytest module (goldens created, then checked).

    In a pytest of its own, as a reader would run it: an in-process run (pytester)
    would drop the modules it imported, and numpy's cannot be imported twice."""
    error = run_snippet(snippet, {"__name__": f"doc_snippet_{snippet.number}"})  # named import errors
    if error:
        return error
    module = workdir / f"test_doc_snippet_{snippet.number}.py"
    module.write_text(snippet.code, encoding="utf-8")
    for args in (["--update-goldens=missing"], []):
        result = subprocess.run([sys.executable, "-m", "pytest", "-p", "refrender.golden.pytest_plugin", *QUIET,
                                 "-q", *args, module.name], cwd=workdir, capture_output=True, text=True)
        if result.returncode != 0:
            tail = "\n".join(result.stdout.splitlines()[-40:])
            return f"{snippet.where}: its tests fail under pytest {' '.join(args)}:\n{tail}"
    return None


def check_doc(doc: Path, workdir: Path) -> None:
    """Run every snippet of one document in workdir (the cwd); fail with the first error, named."""
    from refrender.scene.config import format_config, load_config

    (workdir / "pytest.ini").write_text("[pytest]\n", encoding="utf-8")
    (workdir / "scene.cfg").write_text(format_config(load_config().replace(winSize=64)), encoding="utf-8")
    namespace = {"__name__": f"doc_snippets_{doc.stem}"}
    error = None
    for snippet in snippets(doc):
        if snippet.skip is not None:
            continue
        if TEST_FUNCTION.search(snippet.code):
            error = run_test_snippet(snippet, workdir)
        else:
            error = run_snippet(snippet, namespace)
        if error:
            break
    if error:  # outside any except block: pytest prints it once
        pytest.fail(error, pytrace=False)


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    folder = tmp_path / "work"
    folder.mkdir()
    monkeypatch.chdir(folder)
    return folder


@pytest.mark.parametrize("doc", [d for d in DOCS if FENCE.search(d.read_text(encoding="utf-8"))],
                         ids=lambda d: str(d.relative_to(ROOT)))
def test_doc_snippets_run(doc, workdir):
    check_doc(doc, workdir)


# -- the runner itself ----------------------------------------------------------------------
SAMPLE = """# A doc

```python
x = 2
```

Text.

<!-- snippet: skip (a synopsis: draw(fb, state, ...)) -->
```python
draw(fb, state, ...)
```

```python
y = x * 3
assert y == 6
print(undefined_name)
```
"""


def test_a_broken_snippet_is_named(workdir, tmp_path):
    doc = tmp_path / "guide.md"
    doc.write_text(SAMPLE)
    found = snippets(doc)
    assert [(s.number, s.line, s.skip) for s in found] == [
        (1, 4, None), (2, 11, "a synopsis: draw(fb, state, ...)"), (3, 15, None)]
    with pytest.raises(pytest.fail.Exception) as failure:
        check_doc(doc, workdir)
    assert str(failure.value) == (f"{doc}, snippet 3 (line 15): NameError: name 'undefined_name' is not "
                                  "defined\n  line 17: print(undefined_name)")


def test_a_skip_needs_a_reason(tmp_path):
    doc = tmp_path / "guide.md"
    doc.write_text("<!-- snippet: skip -->\n```python\nx = 1\n```\n")
    with pytest.raises(pytest.fail.Exception, match=r"snippet 1 \(line 3\): .* needs a reason"):
        snippets(doc)


def test_a_failing_test_snippet_is_named(workdir, tmp_path):
    doc = tmp_path / "guide.md"
    doc.write_text("```python\ndef test_sample(golden):\n    assert False, 'the example is wrong'\n```\n")
    with pytest.raises(pytest.fail.Exception) as failure:
        check_doc(doc, workdir)
    message = str(failure.value)
    assert message.startswith(f"{doc}, snippet 1 (line 2): its tests fail under pytest --update-goldens=missing")
    assert "the example is wrong" in message
