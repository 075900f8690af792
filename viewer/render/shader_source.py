"""GLSL sources with ``#include "file"``: the one step GLSL itself lacks.

A line ``#include "name"`` (alone on its line, leading spaces allowed) is
replaced by the text of the file ``name`` in the same directory, expanded the
same way. A file is pasted at most once per program (later includes of it are
dropped, like a C include guard), so two parts can both include the shared
lighting code. An include naming a missing file, or a file that includes
itself through a chain of includes, is an error located as ``FILE:LINE``.
"""

from __future__ import annotations

import re
from pathlib import Path

from kinematics import FormatError

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')


def expand(path: str | Path) -> str:
    """The source of the shader ``path`` with its includes pasted in.

    Parameters
    ----------
    path : str or Path
        A ``.vert`` or ``.frag`` file.

    Returns
    -------
    source : str
        GLSL text without ``#include`` lines.

    Raises
    ------
    FormatError
        ``FILE:LINE: ...`` for an include of a missing file or an include cycle.
    """
    pieces: list[str] = []
    _paste(Path(path), [], set(), pieces)
    return "".join(pieces)


def _paste(path: Path, chain: list[Path], pasted: set[Path], pieces: list[str]) -> None:
    """Append ``path``'s lines to ``pieces``, following includes depth first.

    ``chain`` is the stack of files being expanded (for cycles), ``pasted``
    every file already pasted into this program.
    """
    chain.append(path)
    pasted.add(path)
    for number, line in enumerate(path.read_text().splitlines(keepends=True), start=1):
        match = INCLUDE.match(line)
        if match is None:
            pieces.append(line if line.endswith("\n") else line + "\n")
            continue
        included = path.parent / match.group(1)
        if included in chain:
            cycle = " -> ".join(p.name for p in chain[chain.index(included) :] + [included])
            raise FormatError(path, number, f"include cycle: {cycle}")
        if not included.is_file():
            raise FormatError(path, number, f'cannot include "{match.group(1)}": no such file')
        if included not in pasted:
            _paste(included, chain, pasted, pieces)
    chain.pop()
