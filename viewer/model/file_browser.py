"""The in-window file browser's state: a folder, its entries filtered by extension, a selection.

Used when no native file dialog can be shown (on Linux portable-file-dialogs
needs zenity or kdialog). Plain data and the file system, no ImGui; the
window is drawn by :mod:`viewer.ui.browser_panel`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from kinematics.formats.dispatch import (
    AMC_SUFFIX,
    ASF_SUFFIX,
    BVH_SUFFIX,
    GLTF_SUFFIXES,
    JOINT_LIMITS_SUFFIXES,
)

FILTERS = {
    "Motion capture (.asf, .amc, .bvh, .glb, .gltf)": (
        ASF_SUFFIX,
        AMC_SUFFIX,
        BVH_SUFFIX,
        *GLTF_SUFFIXES,
    ),
    "Joint limits (.json, .toml)": JOINT_LIMITS_SUFFIXES,
    "All files": (),
}
"""The file-type choices, by label: the extensions shown (none: every file)."""
MAX_RECENT = 8
PURPOSES = {"open": "Open skeleton or motions", "retarget": "Retarget onto a skeleton"}
"""The browser's title for each purpose."""


@dataclass
class FileBrowser:
    """Where the browser is and what is picked.

    Attributes
    ----------
    folder : Path
        The folder listed.
    path_text : str
        The path field (a folder to go to, or a file to open).
    filter : str
        A key of :data:`FILTERS`.
    selected : list of str
        Names of the files picked in ``folder``, in the order picked.
    recent : list of Path
        Folders visited, latest first.
    error : str
        Why the last step failed ("" when it did not).
    purpose : {"open", "retarget"}
        What the files picked are for: to open, or the skeleton to retarget
        the selected motion onto (:data:`PURPOSES` titles it).
    """

    folder: Path
    path_text: str = ""
    filter: str = next(iter(FILTERS))
    selected: list[str] = field(default_factory=list)
    recent: list[Path] = field(default_factory=list)
    error: str = ""
    purpose: str = "open"

    def __post_init__(self) -> None:
        self.folder = Path(self.folder).expanduser().absolute()
        self.path_text = str(self.folder)
        self._remember(self.folder)

    def entries(self) -> tuple[list[str], list[str]]:
        """The sub-folders and the files of the filter in :attr:`folder`, sorted by name.

        Hidden entries (names starting with a dot) are left out. A folder
        that cannot be read gives no entries and sets :attr:`error`.
        """
        extensions = FILTERS[self.filter]
        folders, files = [], []
        try:
            children = sorted(self.folder.iterdir(), key=lambda p: p.name.lower())
        except OSError as problem:
            self.error = f"cannot list {self.folder}: {problem.strerror or problem}"
            return [], []
        for child in children:
            if child.name.startswith("."):
                continue
            try:
                is_folder = child.is_dir()
            except OSError:
                continue
            if is_folder:
                folders.append(child.name)
            elif not extensions or child.suffix.lower() in extensions:
                files.append(child.name)
        return folders, files

    def go(self, folder: Path | str) -> bool:
        """List ``folder`` instead; ``False`` (and :attr:`error`) when it is not a folder."""
        target = Path(folder).expanduser()
        if not target.is_absolute():
            target = self.folder / target
        if not target.is_dir():
            self.error = f"{target} is not a folder"
            return False
        self.folder, self.selected, self.error = target.resolve(), [], ""
        self.path_text = str(self.folder)
        self._remember(self.folder)
        return True

    def up(self) -> None:
        """List the parent folder."""
        self.go(self.folder.parent)

    def pick(self, name: str, add: bool = False) -> None:
        """Select file ``name`` (``add``: also keep the others, or drop it if it was picked)."""
        if not add:
            self.selected = [name]
        elif name in self.selected:
            self.selected.remove(name)
        else:
            self.selected.append(name)
        self.path_text = str(self.folder / name) if len(self.selected) == 1 else str(self.folder)

    def submit_path(self) -> list[Path]:
        """What the path field asks for: a folder is listed (returns []), a file is chosen."""
        target = Path(self.path_text.strip()).expanduser()
        if not target.is_absolute():
            target = self.folder / target
        if target.is_dir():
            self.go(target)
            return []
        if target.is_file():
            return [target]
        self.error = f"{target} does not exist"
        return []

    def chosen(self) -> list[Path]:
        """The picked files, full paths (a skeleton first, so its motions can be read)."""
        paths = [self.folder / name for name in self.selected]
        return sorted(paths, key=lambda p: p.suffix.lower() != ASF_SUFFIX)

    def _remember(self, folder: Path) -> None:
        self.recent = [folder] + [p for p in self.recent if p != folder][: MAX_RECENT - 1]
