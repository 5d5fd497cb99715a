"""The scene ported to WebGL2 / GLSL ES 3.00 (docs/porting.md, "The WebGL2 port").

    port.js       the port: an ES module, renderRun(gl, bundle, inputs, size, stages, {shaders})
    harness.html  the page that runs it headless and POSTs the read-back
    shaders/      the GLSL ES 3.00 files (declarations are generated from the bundle's interfaces)
    driver.py     Chromium through Playwright: serves the bundle and the frame's inputs, reads back

`refrender port run --backend webgl` is the command.
"""

# what `refrender port run --backend webgl` offers (here, so that building the CLI's parser imports nothing more)
CHROMIUM = ("/usr/bin/chromium-headless-shell", "/usr/bin/chromium")
BROWSER_ENV = "REFRENDER_BROWSER"
ANGLE_FLAGS = {
    "swiftshader": ["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
    "gl-egl": ["--use-gl=angle", "--use-angle=gl-egl", "--ignore-gpu-blocklist"],
}
ANGLE_BACKENDS = tuple(ANGLE_FLAGS)
DEFAULT_TIMEOUT = 300.0
