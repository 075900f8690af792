"""The atomic writer's errors name the user's path, and a failed write leaves nothing behind."""

import os
import tempfile

import pytest

from kinematics import Posture, read_asf, write_amc
from kinematics.formats.atomic import atomic_write, atomic_write_text, check_writable


def test_a_directory_is_refused_by_name(tmp_path):
    with pytest.raises(IsADirectoryError, match=f"^cannot write {tmp_path}: it is a directory$"):
        atomic_write_text(tmp_path, "text")
    assert list(tmp_path.iterdir()) == []


def test_a_missing_folder_is_refused_by_name(tmp_path):
    path = tmp_path / "missing" / "out.txt"
    message = f"^cannot write {path}: the folder {path.parent} does not exist$"
    with pytest.raises(FileNotFoundError, match=message):
        atomic_write_text(path, "text")


def test_a_file_in_place_of_the_folder_is_refused(tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(OSError, match="the folder .*file is not a folder"):
        check_writable(tmp_path / "file" / "out.txt")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write in any folder")
def test_a_folder_without_write_permission_is_refused(tmp_path):
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(PermissionError, match=f"no permission to write in the folder {folder}"):
            atomic_write_text(folder / "out.txt", "text")
    finally:
        folder.chmod(0o700)


def test_an_error_of_the_system_names_the_users_path(tmp_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied", str(tmp_path / ".out.txt.x1.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    path = tmp_path / "out.txt"
    with pytest.raises(PermissionError) as caught:
        atomic_write_text(path, "text")
    assert str(caught.value) == f"cannot write {path}: permission denied"


def test_a_failed_write_leaves_no_temporary_file_and_the_old_content(tmp_path):
    path = tmp_path / "out.txt"
    path.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(path) as stream:
        stream.write("new")
        raise RuntimeError("stop half way")
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"] and path.read_text() == "old"


def test_a_failed_rename_leaves_no_temporary_file(tmp_path, monkeypatch):
    def refuse(source, target):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", refuse)
    path = tmp_path / "out.txt"
    with pytest.raises(OSError, match=f"^cannot write {path}: no space left on device$"):
        atomic_write_text(path, "text")
    assert list(tmp_path.iterdir()) == []


def test_write_amc_to_a_directory_names_it(tmp_path, tiny_asf):
    """The viewer's "Save as AMC" writes through write_amc, so it gets the same message."""
    skeleton = read_asf(tiny_asf)
    folder = tmp_path / "motion.amc"
    folder.mkdir()
    with pytest.raises(IsADirectoryError, match=f"cannot write {folder}: it is a directory"):
        write_amc(folder, Posture.rest(skeleton), skeleton)
    assert list(folder.iterdir()) == []
