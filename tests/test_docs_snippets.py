"""Every ```python, ```sh and ```bash block in README.md and docs/*.md runs as written
(issues 12 and 27).

- Per document, the blocks run in order, in a fresh working folder: a later block may
  use what an earlier one made (a python block, the names an earlier one defined: the
  python blocks share one namespace). The folder holds a copy of the clone's
  ``examples/`` (the sweep file, its config, the golden expectations file: the docs
  name them ``examples/...``) and ``scene.cfg``, the shipped default config at a small
  winSize, for the snippets that load a user's config file.
- A shell block runs in ``bash -xeuo pipefail`` with this environment's ``refrender``
  and ``python`` first on PATH; it must exit 0. A document whose shell blocks run
  ``refrender port run`` needs OpenGL: it is skipped where there is none, as the
  llvmpipe cross-check is (a failure under REFRENDER_REQUIRE_LLVMPIPE=1).
- A python block that defines test functions (a line ``def test_...``) is a pytest
  example: it runs as a test module, in a pytest of its own, once with
  --update-goldens=missing (its goldens do not exist yet) and once without; both runs
  must pass. The plugin is loaded by the folder's pytest.ini where the document gives
  one (below), else with ``-p refrender.golden.pytest_plugin``.
- A block right after the line ``<!-- snippet: file (NAME) -->`` is a file, written as
  it stands to NAME in the folder (``pytest.ini``: what a reader pastes).
- A block right after the line ``<!-- snippet: skip (reason) -->`` is not run. Keep that
  for what cannot run here: an API synopsis with placeholders, a cluster, other hosts,
  a server that runs until stopped, this repository's own suite; the reason is required.
  A block that renders should do so at a small size.
- Blocks are numbered among the document's fenced blocks that name a language.

A failure names the document, the block's number and first line, the error, and the
snippet's lines in the traceback (they carry the document's line numbers), or for a
shell block its exit status and the end of its output (bash -x shows each command).
"""

import os
import re
import shutil
import subprocess
import sys
import traceback
from dataclasses import dataclass
from pathlib import Path

import pytest

from golden_helpers import QUIET, no_update_env  # noqa: F401 (fixture)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(?P<lang>[A-Za-z0-9_+-]+)[ \t]*\n(?P<code>.*?)^```[ \t]*$", re.S | re.M)
MARKER = re.compile(r"^<!--\s*snippet:\s*(?P<verb>[a-z]+)\b\s*(?:\((?P<arg>.*)\))?\s*-->$")
RUN = {"python", "sh", "bash"}
SHELL = {"sh", "bash"}
TEST_FUNCTION = re.compile(r"^def test_\w*\(", re.M)
NEEDS_OPENGL = re.compile(r"^\s*refrender port run\b", re.M)
SHELL_TIMEOUT = 900  # s: a cold numba cache compiles the pipeline first (minutes on 2 busy cores)


@dataclass
class Snippet:
    doc: Path
    number: int  # 1 = the document's first fenced block that names a language
    line: int  # the document's line of the snippet's first line of code
    code: str
    skip: str | None  # the reason, for a snippet marked to skip
    lang: str = "python"
    file: str | None = None  # the file name, for a block marked as a file

    @property
    def runs(self) -> bool:
        return self.skip is None and self.file is None and self.lang in RUN

    @property
    def where(self) -> str:
        name = self.doc.relative_to(ROOT) if self.doc.is_relative_to(ROOT) else self.doc
        return f"{name}, snippet {self.number} (line {self.line})"


def snippets(doc: Path) -> list[Snippet]:
    text = doc.read_text(encoding="utf-8")
    found = []
    for number, match in enumerate(FENCE.finditer(text), 1):
        line = text.count("\n", 0, match.start("code")) + 1
        before = text[:match.start()].rstrip().rsplit("\n", 1)[-1].strip()
        marker = MARKER.match(before)
        skip = file = None
        if marker:
            verb, arg = marker.group("verb"), (marker.group("arg") or "").strip()
            where = f"{doc}, snippet {number} (line {line})"
            if verb not in ("skip", "file"):
                pytest.fail(f"{where}: unknown marker 'snippet: {verb}'; expected "
                            "<!-- snippet: skip (why it cannot run) --> or <!-- snippet: file (NAME) -->",
                            pytrace=False)
            if not arg:
                example = "skip (why it cannot run)" if verb == "skip" else "file (NAME)"
                pytest.fail(f"{where}: '<!-- snippet: {verb} -->' needs a "
                            f"{'reason' if verb == 'skip' else 'file name'}: <!-- snippet: {example} -->",
                            pytrace=False)
            if verb == "skip":
                skip = arg
            else:
                file = arg
        found.append(Snippet(doc, number, line, match.group("code"), skip, match.group("lang"), file))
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


def run_test_snippet(snippet: Snippet, workdir: Path, plugin_from_ini: bool = False) -> str | None:
    """Run a snippet that defines tests as a pytest module (goldens created, then checked).

    In a pytest of its own, as a reader would run it: an in-process run (pytester)
    would drop the modules it imported, and numpy's cannot be imported twice. With
    ``plugin_from_ini`` the folder's pytest.ini (the document's) loads the plugin."""
    error = run_snippet(snippet, {"__name__": f"doc_snippet_{snippet.number}"})  # named import errors
    if error:
        return error
    module = workdir / f"test_doc_snippet_{snippet.number}.py"
    module.write_text(snippet.code, encoding="utf-8")
    plugin = [] if plugin_from_ini else ["-p", "refrender.golden.pytest_plugin"]
    for args in (["--update-goldens=missing"], []):
        result = subprocess.run([sys.executable, "-m", "pytest", *plugin, *QUIET, "-q", *args, module.name],
                                cwd=workdir, capture_output=True, text=True)
        if result.returncode != 0:
            tail = "\n".join((result.stdout + result.stderr).splitlines()[-40:])
            return f"{snippet.where}: its tests fail under pytest {' '.join(args)}:\n{tail}"
    return None


def shell_env() -> dict:
    """This environment's refrender and python first on PATH, as an activated venv has them."""
    return dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")


def run_shell(snippet: Snippet, workdir: Path) -> str | None:
    """Run a shell block as written; the error text (its exit status, the end of its output),
    or None when it exits 0."""
    try:
        done = subprocess.run(["bash", "-xeuo", "pipefail", "-c", snippet.code], cwd=workdir, env=shell_env(),
                              stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True, timeout=SHELL_TIMEOUT)
    except subprocess.TimeoutExpired:
        return (f"{snippet.where}: still running after {SHELL_TIMEOUT} s (make it smaller, or mark it: "
                "<!-- snippet: skip (why) -->)")
    if done.returncode == 0:
        return None
    tail = "\n".join(done.stdout.splitlines()[-30:])
    return f"{snippet.where}: exit status {done.returncode}; the end of its output:\n{tail}"


def prepare_workdir(workdir: Path) -> None:
    """The folder a document's blocks run in: examples/ (as in a clone) and scene.cfg."""
    from refrender.scene.config import format_config, load_config

    (workdir / "pytest.ini").write_text("[pytest]\n", encoding="utf-8")
    (workdir / "scene.cfg").write_text(format_config(load_config().replace(winSize=64)), encoding="utf-8")
    if EXAMPLES.is_dir():
        shutil.copytree(EXAMPLES, workdir / "examples")


def needs_opengl(doc: Path) -> bool:
    return any(s.runs and s.lang in SHELL and NEEDS_OPENGL.search(s.code) for s in snippets(doc))


def check_doc(doc: Path, workdir: Path) -> None:
    """Run every block of one document in workdir (the cwd), in order; fail with the first
    error, named."""
    prepare_workdir(workdir)
    namespace = {"__name__": f"doc_snippets_{doc.stem}"}
    error = None
    ini_from_doc = False
    for snippet in snippets(doc):
        if snippet.skip is not None:
            continue
        if snippet.file is not None:
            (workdir / snippet.file).parent.mkdir(parents=True, exist_ok=True)
            (workdir / snippet.file).write_text(snippet.code, encoding="utf-8")
            ini_from_doc = ini_from_doc or snippet.file == "pytest.ini"
            continue
        if snippet.lang in SHELL:
            error = run_shell(snippet, workdir)
        elif snippet.lang != "python":
            continue
        elif TEST_FUNCTION.search(snippet.code):
            error = run_test_snippet(snippet, workdir, plugin_from_ini=ini_from_doc)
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


def _runnable(doc: Path) -> bool:
    return any(s.runs for s in snippets(doc))


@pytest.mark.slow  # every fenced block of the docs, run as written
@pytest.mark.parametrize("doc", [d for d in DOCS if _runnable(d)], ids=lambda d: str(d.relative_to(ROOT)))
def test_doc_snippets_run(doc, workdir, request):
    if needs_opengl(doc):
        request.getfixturevalue("twin")  # skips where there is no OpenGL (tests/conftest.py)
    check_doc(doc, workdir)


def toml_block(doc: Path, first_line: str) -> str:
    (found,) = [s.code for s in snippets(doc) if s.lang == "toml" and s.code.startswith(first_line)]
    return found


def test_the_examples_are_the_docs_examples():
    """examples/ holds the files the docs show and their commands name: the sweep file of
    docs/distributed.md (with the busy.cfg it names) and the expectations file of docs/golden.md."""
    assert (EXAMPLES / "sweep.toml").read_text(encoding="utf-8") == toml_block(
        ROOT / "docs" / "distributed.md", "# configs x sizes x frames x cameras")
    assert (EXAMPLES / "gl43-mesa.toml").read_text(encoding="utf-8") == toml_block(
        ROOT / "docs" / "golden.md", "# examples/gl43-mesa.toml")
    for doc, name in (("README.md", "examples/sweep.toml"), ("docs/golden.md", "examples/gl43-mesa.toml")):
        assert name in (ROOT / doc).read_text(encoding="utf-8"), (doc, name)


def test_the_examples_are_valid():
    """As refrender reads them: the sweep's 24 items (its first line's count) with busy.cfg's
    settings under the file's `set`, and the expectations' profiles by case."""
    from refrender.distributed.sweep_spec import load_spec
    from refrender.golden.compare import Fuzzy, Threshold
    from refrender.golden.expectations import Expectations

    items = load_spec(EXAMPLES / "sweep.toml")
    assert len(items) == 2 * 2 * 3 * 2
    busy = next(item.cfg for item in items if item.config_name == "busy")
    assert (busy.raysNum, busy.bGenNum, busy.rocksNum, busy.bubblesPerGen, busy.seed) == (1000, 40, 45, 400, 7)
    expectations = Expectations(EXAMPLES / "gl43-mesa.toml")
    assert isinstance(expectations.profile_for("caustics/x"), Fuzzy)
    assert isinstance(expectations.profile_for("frame/x"), Threshold)


def test_the_pasted_pytest_ini_loads_the_plugin(workdir):
    """docs/golden.md's pytest.ini, pasted as it stands: the plugin loads (the entry point reads
    refrender_golden) and golden_dir / golden_results_dir are the folders the comments name."""
    (ini,) = [s for s in snippets(ROOT / "docs" / "golden.md") if s.file == "pytest.ini"]
    (workdir / "pytest.ini").write_text(ini.code, encoding="utf-8")
    (workdir / "conftest.py").write_text(
        "def test_the_ini(pytestconfig):\n"
        "    assert pytestconfig.pluginmanager.hasplugin('refrender.golden.pytest_plugin')\n"
        "    assert pytestconfig.getini('golden_dir') == 'tests/golden'\n"
        "    assert pytestconfig.getini('golden_results_dir') == 'results/golden'\n", encoding="utf-8")
    (workdir / "conftest.py").rename(workdir / "test_ini.py")
    result = subprocess.run([sys.executable, "-m", "pytest", *QUIET, "-q", "test_ini.py"], cwd=workdir,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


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


def failure_of(text: str, tmp_path, workdir) -> tuple[Path, str]:
    """(the document, check_doc's failure message) for a document of the given text."""
    doc = tmp_path / "guide.md"
    doc.write_text(text)
    with pytest.raises(pytest.fail.Exception) as failure:
        check_doc(doc, workdir)
    return doc, str(failure.value)


def test_a_failing_test_snippet_is_named(workdir, tmp_path):
    doc, message = failure_of("```python\ndef test_sample(golden):\n    assert False, 'the example is wrong'\n```\n",
                              tmp_path, workdir)
    assert message.startswith(f"{doc}, snippet 1 (line 2): its tests fail under pytest --update-goldens=missing")
    assert "the example is wrong" in message


def test_a_failing_shell_block_is_named_with_its_command(workdir, tmp_path):
    doc, message = failure_of("```sh\necho made > out.txt\ntest -s out.txt\nls missing-file\necho not reached\n```\n",
                              tmp_path, workdir)
    assert message.startswith(f"{doc}, snippet 1 (line 2): exit status 2; the end of its output:\n")
    assert "+ ls missing-file" in message and "not reached" not in message


def test_a_file_block_is_written_and_later_blocks_see_it(workdir, tmp_path):
    doc = tmp_path / "guide.md"
    doc.write_text("<!-- snippet: file (conf/app.ini) -->\n```ini\n[app]\nkey = 1\n```\n\n"
                   "```sh\ngrep -qx 'key = 1' conf/app.ini\ntest -f examples/sweep.toml\n```\n\n"
                   "```toml\nnot = 'run'\n```\n")
    found = snippets(doc)
    assert [(s.lang, s.file, s.runs) for s in found] == [("ini", "conf/app.ini", False), ("sh", None, True),
                                                         ("toml", None, False)]
    check_doc(doc, workdir)
    assert (workdir / "conf" / "app.ini").read_text() == "[app]\nkey = 1\n"


def test_an_unknown_marker_is_refused(tmp_path):
    doc = tmp_path / "guide.md"
    doc.write_text("<!-- snippet: skipp (typo) -->\n```sh\ntrue\n```\n")
    with pytest.raises(pytest.fail.Exception, match=r"snippet 1 \(line 3\): unknown marker 'snippet: skipp'"):
        snippets(doc)
