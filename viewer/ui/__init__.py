"""Dear ImGui panels, the gizmo and input: plain functions of the state."""
