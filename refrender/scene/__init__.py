"""refrender.scene: the animated underwater skybox (SCENE.md) drawn with refrender.raster."""
