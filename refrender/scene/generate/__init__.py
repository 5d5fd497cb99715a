"""The scene's generators: noise, Voronoi caustics, textures, meshes, particle start states,
and the asset bundle that gathers them (docs/original.md sections 3-5)."""
