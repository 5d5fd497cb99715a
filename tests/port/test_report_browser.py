"""The comparison report in a real headless browser (Debian's chromium through Playwright):
every image decodes and is framed, the columns line up from stage to stage, the summary
table has each stage's failing count and largest difference, the failing values are listed
and ringed, run.json's strings stay text, the flip toggle and the zoom work from the keyboard.

The run is refrender's own stages, post-edited: one depth texel of face +Z and a block of
the fog stage, judged with the exact profile, so that every edited value fails and nothing
else does: the expected figures come from the edits, not from the judge.
REFRENDER_KEEP_SCREENSHOTS=DIR keeps the screenshots there (report-*.png)."""

import contextlib
import io
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from refrender.cli import main
from tests.port.conftest import edit_run_json

pytestmark = pytest.mark.slow  # the report in Chromium

BLOCK = (slice(28, 40), slice(6, 26))      # rows, columns of the fog stage made wrong (240 pixels)
TEXEL = (20, 33)                           # row, column of the depth texel made wrong
RENDERER = "evil <script>window.pwned = 1</script>\u001b[31m & \"q\"\u0007\ud800"
MAGENTA, RED = (255, 0, 255), (255, 0, 0)


def edit_run(run_copy):
    """Edit the run; returns what changed: {stage: (changed mask, refrender array, port array)}."""
    path = run_copy / "final" / "fog.png"
    before = np.asarray(Image.open(path)).copy()
    after = before.copy()
    after[BLOCK[0], BLOCK[1], :3] = np.clip(before[BLOCK[0], BLOCK[1], :3].astype(int) + 40, 0, 255)
    Image.fromarray(after).save(path)
    depth_path = run_copy / "gbuffer" / "posz" / "depth.npy"
    depth = np.load(depth_path)
    wrong = depth.copy()
    wrong[TEXEL] += 500
    np.save(depth_path, wrong)
    edit_run_json(run_copy, lambda meta: meta["gl"].update(GL_RENDERER=RENDERER))
    return {"final/fog": ((after != before).any(axis=-1), before, after),
            "gbuffer/posz/depth": (wrong != depth, depth, wrong)}


@pytest.fixture(scope="module")
def report(reference_run, tmp_path_factory):
    """(report.html, the edits), made once for this module's tests."""
    folder = tmp_path_factory.mktemp("report")
    run = folder / "run"
    shutil.copytree(reference_run, run)
    edits = edit_run(run)
    out = folder / "report.html"
    stdout = io.StringIO()
    with contextlib.redirect_stdout(stdout):
        rc = main(["compare", str(run), "--profile", "exact", "--report", str(out), "-q"])
    assert rc == 1 and "final/fog" in stdout.getvalue() and "gbuffer/posz/depth" in stdout.getvalue()
    return out, edits


def shot(page, locator):
    return np.asarray(Image.open(io.BytesIO(page.screenshot(clip=locator.bounding_box()))).convert("RGB"))


def content(page, img):
    """The screenshot of an image inside its 1 px frame."""
    return shot(page, img)[1:-1, 1:-1]


def is_colour(pixels, rgb, slack=40):
    return (np.abs(pixels.astype(int) - rgb) <= slack).all(axis=-1)


def keep(page, name, report_path):
    folder = os.environ.get("REFRENDER_KEEP_SCREENSHOTS")
    png = page.screenshot(full_page=False)
    (report_path.parent / f"report-{name}.png").write_bytes(png)
    if folder:
        (Path(folder) / f"report-{name}.png").write_bytes(png)


def open_report(browser_page, path):
    page = browser_page(width=1400, height=1000)
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(path.as_uri())
    page.wait_for_load_state("load")
    assert errors == []
    return page


def test_report_in_headless_chromium(report, browser_page):
    path, edits = report
    page = open_report(browser_page, path)
    total, decoded = page.evaluate(
        "[document.images.length, Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length]")
    assert total == decoded and total == 36 * 5 + 2 * 4, (total, decoded)     # 5 per stage, 4 crops per failure
    keep(page, "top", path)
    section = page.locator("section.fail", has_text="final/fog")
    assert page.locator("section.fail").count() == 2
    section.scroll_into_view_if_needed()
    keep(page, "fog", path)
    mask = section.locator("img.mask")
    # every texel the edit changed is red at its place in the mask, and no other is
    z = page.evaluate("Number(getComputedStyle(document.documentElement).getPropertyValue('--zoom'))")
    centres = content(page, mask)[z // 2::z, z // 2::z]
    changed = edits["final/fog"][0]
    assert centres.shape[:2] == changed.shape
    assert is_colour(centres[changed], RED).all()
    assert is_colour(centres, RED).sum() == changed.sum()
    passing = page.locator("section.pass img.mask").first
    passing.scroll_into_view_if_needed()
    assert not is_colour(content(page, passing), RED).any()
    # flip from the keyboard: the button is focusable and toggles with Space
    section.scroll_into_view_if_needed()
    button = section.locator("button.flip")
    button.focus()
    page.keyboard.press("Space")
    assert button.get_attribute("aria-pressed") == "true" and "port" in button.inner_text()
    same = page.evaluate("""() => { const s = [...document.querySelectorAll('section.fail')].find(
            e => e.textContent.includes('final/fog'));
        return s.querySelector('img.flipview').src === s.querySelectorAll('img.z')[1].src; }""")
    assert same
    page.keyboard.press("f")          # F flips every row: this one back to refrender
    assert button.get_attribute("aria-pressed") == "false"
    width = mask.bounding_box()["width"] - 2
    page.keyboard.press("+")
    assert mask.bounding_box()["width"] - 2 == 2 * width


def test_summary_table_has_failing_counts_and_largest_differences(report, browser_page):
    path, edits = report
    page = open_report(browser_page, path)
    table = page.locator("table.stages")
    head = table.locator("tr").first.locator("th").all_inner_texts()
    assert "failing" in head and "max |difference| per channel" in head, head
    col = {name: head.index(name) for name in ("failing", "max |difference| per channel")}
    cells = {row[0]: row for row in (r.locator("td").all_inner_texts() for r in table.locator("tr").all()[1:])}
    assert len(cells) == 36
    changed, before, after = edits["final/fog"]
    delta = np.abs(after.astype(int) - before.astype(int)).max(axis=(0, 1))
    assert cells["final/fog"][col["failing"]] == str(int(changed.sum()))
    assert cells["final/fog"][col["max |difference| per channel"]] == ", ".join(
        f"{c} {d}" for c, d in zip("RGBA", delta))
    assert cells["gbuffer/posz/depth"][col["failing"]] == "1"
    assert cells["gbuffer/posz/depth"][col["max |difference| per channel"]] == "k 500"
    assert cells["gbuffer/posz/position"][col["max |difference| per channel"]] == "x 0, y 0, z 0, w 0; 0 ulp"
    assert all(row[col["failing"]] == "0" for name, row in cells.items() if name not in edits)


def test_the_single_failing_texel_is_listed_and_ringed(report, browser_page):
    path, edits = report
    page = open_report(browser_page, path)
    section = page.locator("section.fail", has_text="gbuffer/posz/depth")
    _, ref, port = edits["gbuffer/posz/depth"]
    rows = section.locator("table.failures tr").all()
    assert len(rows) == 2
    where, r, p, diff, _, allowed = rows[1].locator("td").all_inner_texts()
    # the layout's words for file column 33, row 20 of face +Z (docs/porting.md, "Comparing")
    assert where == f"face +Z texel (s index {TEXEL[1]}, t index {TEXEL[0]})"
    assert (r, p, diff) == (str(ref[TEXEL]), str(port[TEXEL]), "500")
    assert allowed == f"[{ref[TEXEL]}, {ref[TEXEL]}]"    # exact: the envelope is refrender's value
    section.scroll_into_view_if_needed()
    keep(page, "depth-texel", path)
    for zoom_steps in (0, 2):                      # the page's zoom (4x at 48 px), then 1x
        for _ in range(zoom_steps):
            page.keyboard.press("-")
        z = page.evaluate("Number(getComputedStyle(document.documentElement).getPropertyValue('--zoom'))")
        for img in (section.locator("img.mask"), section.locator("img.diff")):
            img.scroll_into_view_if_needed()
            pixels = content(page, img)
            row, x = TEXEL[0] * z + z // 2, TEXEL[1] * z + z // 2
            # the texel itself is not covered; a magenta and black ring lies within 16 px of it
            near = pixels[max(row - 16, 0):row + 17, max(x - 16, 0):x + 17]
            assert not is_colour(pixels[row:row + 1, x:x + 1], MAGENTA, 60).any()
            assert is_colour(near, MAGENTA, 60).sum() >= 8, z
            assert is_colour(near, (0, 0, 0), 30).sum() >= 8, z
            far = np.ones(pixels.shape[:2], bool)
            far[max(row - 20, 0):row + 21, max(x - 20, 0):x + 21] = False
            assert not is_colour(pixels[far], MAGENTA, 60).any()
    keep(page, "depth-texel-1x", path)


def test_every_image_is_framed_on_one_grid(report, browser_page):
    path, _ = report
    page = open_report(browser_page, path)
    frames = page.evaluate("""Array.from(document.images).map(i => { const s = getComputedStyle(i);
        return ['Top', 'Right', 'Bottom', 'Left'].map(k => [s['border' + k + 'Style'], s['border' + k + 'Width'],
                                                             s['border' + k + 'Color']]); })""")
    assert len(frames) == 36 * 5 + 2 * 4
    for sides in frames:
        for style, width, colour in sides:
            rgb = [int(v) for v in colour[colour.index("(") + 1:colour.index(")")].split(",")[:3]]
            # 1 px of a grey at least 64 levels from both white (the card) and black, opaque
            assert style == "solid" and width == "1px" and colour.startswith("rgb(")
            assert all(64 <= v <= 191 for v in rgb), colour
    boxes = page.evaluate("""Array.from(document.querySelectorAll('section')).map(s =>
        Array.from(s.querySelectorAll('.row img')).map(i => { const b = i.getBoundingClientRect();
                                                             return [b.x, b.y, b.width]; }))""")
    assert len(boxes) == 36 and all(len(row) == 5 for row in boxes)
    columns = [[x for x, _, _ in row] for row in boxes]
    assert all(xs == columns[0] for xs in columns), columns        # rows 1, 2, ...: the same x per column
    assert all(len({y for _, y, _ in row}) == 1 for row in boxes)  # and the five share a top edge
    assert len({w for row in boxes for _, _, w in row}) == 1


def test_run_json_strings_stay_text(report, browser_page):
    path, _ = report
    page = open_report(browser_page, path)
    assert page.evaluate("window.pwned") is None
    assert page.evaluate("document.scripts.length") == 1
    header = page.locator("header").inner_text()
    assert "evil <script>window.pwned = 1</script>\\x1b[31m & \"q\"\\x07\\ud800" in header
    assert "\x1b" not in path.read_text(encoding="utf-8")
