"""refrender.scene: the animated underwater skybox (docs/original.md) drawn with refrender.raster."""
