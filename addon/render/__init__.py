"""The GPU renderer: the GLSL twin of the core, drawn by the viewport, the bake and the tests."""
