"""Drawing with moderngl: the renderer, picking rays, offscreen rendering."""
