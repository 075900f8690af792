"""Video, GIF and PNG export of a motion, with overlays."""
