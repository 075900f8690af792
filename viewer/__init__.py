"""Interactive viewer for Acclaim ASF/AMC motion capture (window, rendering, UI)."""
