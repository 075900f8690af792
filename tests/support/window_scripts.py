"""Scripts that drive a real :class:`viewer.window.ViewerWindow` frame by frame, for the tests.

Run as ``python tests/window_scripts.py NAME ARGS...`` on an X display (see
``xwindow.run_script``); each prints one JSON line with what it saw.
"""

from __future__ import annotations

import json
import sys

from viewer.edit.bake_save import bake_selected
from viewer.edit.commands import add_target, switch_scene
from viewer.model.scene import load_files
from viewer.model.state import ViewerState
from viewer.window import ViewerWindow


def scene_record(state: ViewerState) -> dict:
    """What a script reports about the state after a step."""
    return {
        "message": state.message,
        "error": state.message_is_error,
        "motions": [m.name for m in state.scene.motions],
        "prompt": state.prompt and state.prompt.action,
        "unsaved": state.unsaved(),
    }


def drop_bad_then_good(skeleton: str, motion: str, bad: str, good: str) -> list[dict]:
    """Drop a bad file, then a good one, on a window showing ``skeleton`` and ``motion``."""
    state = ViewerState()
    switch_scene(state, load_files([skeleton, motion], None), "opened")
    scene = state.scene
    window = ViewerWindow(state, (320, 240))
    steps = []
    for paths in ([bad], [good]):
        window.frame(0.01)
        window.on_drop(window.window, paths)
        window.frame(0.01)
        steps.append({"same_scene": state.scene is scene, **scene_record(state)})
    window.close()
    return steps


def open_over_unsaved(skeleton: str, rest: str, wave: str) -> list[dict]:
    """Bake, drop another motion (the unsaved-changes prompt), then answer "discard"."""
    state = ViewerState()
    switch_scene(state, load_files([skeleton, rest], None), "opened")
    add_target(state, "lhumerus:lhand")
    window = ViewerWindow(state, (640, 480))
    window.frame(0.01)
    bake_selected(state)
    steps = []
    window.on_drop(window.window, [wave])
    window.frame(0.01)
    steps.append(scene_record(state))
    window._answer("discard")
    window.frame(0.01)
    steps.append(scene_record(state))
    window.close()
    return steps


SCRIPTS = {"drop": drop_bad_then_good, "open-over-unsaved": open_over_unsaved}

if __name__ == "__main__":
    print(json.dumps(SCRIPTS[sys.argv[1]](*sys.argv[2:])))
