"""The comparison report in a real headless browser (Debian's chromium through Playwright):
every image decodes, the failing stage's mask shows its failure in the screenshot, the flip
toggle and the zoom work from the keyboard."""

import io
import os

import numpy as np
from PIL import Image

from tests.port.conftest import cli

BLOCK = (slice(30, 38), slice(8, 16))      # rows, columns of the fog stage made wrong


def failing_report(capsys, run_copy, tmp_path):
    path = run_copy / "final" / "fog.png"
    img = np.asarray(Image.open(path)).copy()
    img[BLOCK[0], BLOCK[1], :3] = np.clip(img[BLOCK[0], BLOCK[1], :3].astype(int) + 40, 0, 255)
    Image.fromarray(img).save(path)
    report = tmp_path / "report.html"
    rc, out, err = cli(capsys, "compare", run_copy, "--profile", "gpu", "--report", report, "-q")
    assert rc == 1 and "final/fog" in out, out + err
    return report


def shot(page, locator):
    return np.asarray(Image.open(io.BytesIO(page.screenshot(clip=locator.bounding_box()))).convert("RGB"))


def red(pixels):
    return (pixels[..., 0] > 200) & (pixels[..., 1] < 60) & (pixels[..., 2] < 60)


def test_report_in_headless_chromium(capsys, run_copy, tmp_path, browser_page):
    report = failing_report(capsys, run_copy, tmp_path)
    page = browser_page(width=1400, height=1000)
    if True:
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(report.as_uri())
        page.wait_for_load_state("load")
        assert errors == []
        total, decoded = page.evaluate(
            "[document.images.length, Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length]")
        assert total == decoded and total == 34 * 5 + 4, (total, decoded)     # 5 per stage, 4 crops for the failure
        section = page.locator("section.fail")
        assert section.count() == 1 and "final/fog" in section.inner_text()
        section.scroll_into_view_if_needed()
        mask = section.locator("img.mask")
        pixels = shot(page, mask)
        full = page.screenshot(full_page=False)
        (tmp_path / "report-fog.png").write_bytes(full)
        if os.environ.get("REFRENDER_KEEP_SCREENSHOTS"):
            (report.parent / "screenshot.png").write_bytes(full)
        # the wrong 8 x 8 block shows red at the block's place in the mask, scaled by the zoom
        h, w = pixels.shape[:2]
        y0, y1 = BLOCK[0].start * h // 48, BLOCK[0].stop * h // 48
        x0, x1 = BLOCK[1].start * w // 48, BLOCK[1].stop * w // 48
        assert red(pixels[y0:y1, x0:x1]).mean() > 0.8
        assert red(pixels).mean() < 0.2
        passing = page.locator("section.pass img.mask").first
        passing.scroll_into_view_if_needed()
        assert not red(shot(page, passing)).any()
        # flip from the keyboard: the button is focusable and toggles with Space
        section.scroll_into_view_if_needed()
        button = section.locator("button.flip")
        button.focus()
        page.keyboard.press("Space")
        assert button.get_attribute("aria-pressed") == "true" and "port" in button.inner_text()
        same = page.evaluate("""() => { const s = document.querySelector('section.fail');
            return s.querySelector('img.flipview').src === s.querySelectorAll('img.z')[1].src; }""")
        assert same
        page.keyboard.press("f")          # F flips every row: this one back to refrender
        assert button.get_attribute("aria-pressed") == "false"
        width = mask.bounding_box()["width"]
        page.keyboard.press("+")
        assert mask.bounding_box()["width"] == 2 * width
