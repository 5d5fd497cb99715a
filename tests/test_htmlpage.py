"""The one page shell (refrender/htmlpage.py): the document it writes, and that each of
the three HTML pages (the golden run summary and review page, the stage book, the
compare report) begins with it, so a change to the shell reaches all of them.

Each page is made the way its own tests make it: the golden pages by a pytest run of a
generated project (tests/test_golden_review.py), the stage book by `refrender stages`
(tests/scene/test_stages.py), the report by `refrender compare` of refrender's own
stages (tests/port/conftest.py's reference_run)."""

import contextlib
import io
import re

from golden_helpers import MODULE_HEAD, no_update_env, run  # noqa: F401 (fixture)

from refrender import htmlpage
from refrender.cli import main
from tests.port.conftest import reference_run  # noqa: F401 (fixture)

pytest_plugins = ["pytester"]


def starts_with_the_shell(text: str, title: str) -> None:
    """The document is the shell's: its preamble, the title escaped, the shared stylesheet first."""
    head = f"{htmlpage.PREAMBLE}<title>{htmlpage.esc(title)}</title><style>{htmlpage.CSS}"
    assert text.startswith(head), text[:300]
    assert text.count("<!doctype") + text.count("<!DOCTYPE") == 1 and text.endswith("</body></html>\n")


def title_of(text: str) -> str:
    import html

    return html.unescape(re.search(r"<title>(.*?)</title>", text).group(1))


def test_the_shell_has_doctype_charset_viewport_and_an_escaped_title():
    doc = htmlpage.page('a <b>&"title"</b>', "<p>body</p>", extra_css=".mine { color: red; }", script="go();")
    assert doc.startswith("<!doctype html>\n<html lang=\"en\"><head>")
    assert '<meta charset="utf-8">' in doc
    assert '<meta name="viewport" content="width=device-width, initial-scale=1">' in doc
    assert "<title>a &lt;b&gt;&amp;&quot;title&quot;&lt;/b&gt;</title>" in doc and "<b>" not in doc
    # the page's own rules come after the shared ones (they win at equal specificity)
    assert doc.index(htmlpage.CSS) < doc.index(".mine { color: red; }") < doc.index("</style>")
    assert doc.endswith("<p>body</p><script>go();</script></body></html>\n")
    assert "<script>" not in htmlpage.page("t", "")


def test_the_stylesheet_frames_images_visibly_and_zooms_them_pixelated():
    img_rule = re.search(r"\nimg \{([^}]*)\}", htmlpage.CSS).group(1)
    assert "image-rendering: pixelated" in img_rule and "border: 1px solid #777" in img_rule
    for selector in ("header, section", ".row", "img.z", "nav.contents ul", "table", "figcaption"):
        assert f"\n{selector} {{" in htmlpage.CSS, selector


def test_img_and_figure():
    assert htmlpage.img("a b/x.png", 'the "x"', "crop", link=True) == (
        '<a href="a b/x.png"><img class="crop" src="a b/x.png" alt="the &quot;x&quot;"></a>')
    assert htmlpage.img(b"\x89PNG", "p", width=4, height=4) == (
        '<img src="data:image/png;base64,iVBORw==" alt="p" width="4" height="4">')
    assert htmlpage.img(None, "set later", ident="f1") == '<img id="f1" alt="set later">'
    assert htmlpage.figure("<img>", "cap", "half", "f-1") == (
        '<figure id="f-1" class="half"><img><figcaption>cap</figcaption></figure>')
    assert htmlpage.figure("<img>", "cap", caption_first=True) == "<figure><figcaption>cap</figcaption><img></figure>"


GOLDEN = MODULE_HEAD + """
def test_a(golden):
    golden.check("demo/a", image=image({a}))
"""


def test_the_golden_pages_use_the_shell(pytester):
    pytester.makeini("[pytest]\n")
    pytester.makepyfile(test_demo=GOLDEN.format(a=1))
    run(pytester, "--update-goldens=missing").assert_outcomes(passed=1)
    pytester.makepyfile(test_demo=GOLDEN.format(a=9))
    run(pytester).assert_outcomes(failed=1)
    results = pytester.path / "results/golden"
    report = (results / "report.html").read_text(encoding="utf-8")
    assert title_of(report) == "refrender golden images: 1 failed of 1"
    starts_with_the_shell(report, title_of(report))
    run(pytester, "--update-goldens=failed").assert_outcomes(passed=1)
    review = (results / "review.html").read_text(encoding="utf-8")
    starts_with_the_shell(review, "refrender golden review: 1 changed")


def test_the_stage_book_uses_the_shell(tmp_path):
    out = tmp_path / "stages"
    assert main(["stages", "-o", str(out), "--size", "16", "-q"]) == 0
    starts_with_the_shell((out / "index.html").read_text(encoding="utf-8"), "refrender stage book")


def test_the_compare_report_uses_the_shell(reference_run, tmp_path):  # noqa: F811 (the fixture)
    out = tmp_path / "report.html"
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["compare", str(reference_run), "--report", str(out), "-q"]) == 0
    text = out.read_text(encoding="utf-8")
    starts_with_the_shell(text, f"refrender compare: {reference_run}")
    assert "<script>" in text and text.count("<style>") == 1
