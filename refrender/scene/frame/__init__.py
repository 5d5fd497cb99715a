"""What it takes to draw a frame: cameras, the frame-indexed animation and the passes
on refrender.raster (docs/scene.md)."""
