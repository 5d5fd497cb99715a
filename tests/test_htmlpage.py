"""The one page shell (refrender/htmlpage.py): the document it writes and its pieces."""

import re

from refrender import htmlpage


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
