"""The viewer's edits of motions and their undo history, no GL."""
