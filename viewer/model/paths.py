"""Where the viewer finds its shaders and default assets.

In a source checkout they are the top-level ``shaders/`` and ``assets/``
directories beside the ``viewer`` package; after a regular install they are
package data of the ``kinematics_data`` package.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

DEFAULT_SKELETON = "skeleton.asf"
DEFAULT_MOTION = "walk.amc"


def data_directory(name: str) -> Path:
    """Locate a shipped data directory.

    Parameters
    ----------
    name : {"assets", "shaders"}
        Which directory.

    Returns
    -------
    path : Path
        The existing directory.

    Raises
    ------
    FileNotFoundError
        When neither the source tree nor an installed ``kinematics_data``
        package holds it.
    """
    source = Path(__file__).resolve().parents[2] / name
    if source.is_dir():
        return source
    spec = importlib.util.find_spec("kinematics_data")
    if spec is not None and spec.submodule_search_locations:
        for location in spec.submodule_search_locations:
            installed = Path(location) / name
            if installed.is_dir():
                return installed
    raise FileNotFoundError(f"cannot find the {name!r} directory (source tree or kinematics_data)")


def shader_directory() -> Path:
    """The directory holding the GLSL sources ``*.vert`` and ``*.frag``."""
    return data_directory("shaders")


def default_files() -> list[Path]:
    """The bundled default skeleton and motion, those of them that exist.

    Returns
    -------
    paths : list of Path
        ``[assets/skeleton.asf, assets/walk.amc]``, or fewer when missing.
    """
    try:
        assets = data_directory("assets")
    except FileNotFoundError:
        return []
    return [p for p in (assets / DEFAULT_SKELETON, assets / DEFAULT_MOTION) if p.is_file()]
