"""The autosave folder: writing a :class:`~viewer.model.autosave.Snapshot` and reading it back.

A folder holds ``autosave.json``, which names everything else, and for each
edited motion its base (the motion before its keys) as an AMC file (a BVH
file for a BVH skeleton; AMC, exact, for a glTF one) with its keys and locks in a sidecar beside it
(:mod:`kinematics.edit.sidecar`)::

    {"format": "kinematics-viewer-autosave", "version": 1, "written": 1718000000.5,
     "files": ["/home/me/walk/skeleton.asf", "/home/me/walk/walk.amc"],
     "skeleton": "skeleton.asf", "source": "asf", "selected": 0, "frame": 0,
     "motions": [{"name": "walk.amc", "path": "/home/me/walk/walk.amc", "modified": true,
                  "file": "motion0-17d5c1e.amc", "frame_rate": 120.0}],
     "targets": [{"chain": "lhumerus:lhand", "reference": "character", "orientation": "free",
                  "position": [1.5, 16.0, 7.25], "rotation": null}],
     "pins": [{"bone": "rfoot", "position": [-1.5, 0.9, 2.0],
               "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]}]}

The pins are written as a sidecar writes them (:mod:`kinematics.edit.sidecar`);
an autosave without ``"pins"`` (from before pins were kept) has none.

Every file is written atomically (:mod:`kinematics.formats.atomic`), the
motion files under names new to each write and ``autosave.json`` last, and
only then are the files of the previous write removed: a write cut short
leaves the previous autosave whole. Nothing is written outside the folder.
"""

from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from kinematics import Chain, Skeleton, read_amc, read_bvh
from kinematics.edit.edits import Edits
from kinematics.edit.sidecar import read_pin, read_sidecar, sidecar_path, write_sidecar
from kinematics.formats.atomic import atomic_write_text
from kinematics.formats.dispatch import AMC_SUFFIX, BVH_SUFFIX, write_motion
from kinematics.formats.errors import FormatError
from kinematics.ik.reference import REFERENCES

from ..model.autosave import MotionSnapshot, Snapshot, TargetSnapshot
from ..model.ik_session import ORIENTATIONS

MANIFEST = "autosave.json"
"""The file that names the rest of the folder; written last."""
FORMAT = "kinematics-viewer-autosave"
VERSION = 1


def _numbers(values) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1)]


def write_autosave(folder: Path, snapshot: Snapshot, skeleton: Skeleton) -> None:
    """Keep ``snapshot`` (of a scene of ``skeleton``) in ``folder``, replacing what it held.

    Raises
    ------
    OSError
        The folder cannot be made or written (what was there before stays).
    ValueError
        A motion the writers cannot hold.
    """
    folder.mkdir(parents=True, exist_ok=True)
    token = f"{time.time_ns():x}"
    suffix = BVH_SUFFIX if snapshot.source == "bvh" else AMC_SUFFIX
    motions, written = [], []
    for index, motion in enumerate(snapshot.motions):
        entry = {"name": motion.name, "path": None if motion.path is None else str(motion.path)}
        entry.update(modified=motion.modified, frame_rate=float(motion.base.frame_rate))
        if motion.modified:
            path = folder / f"motion{index}-{token}{suffix}"
            write_motion(path, skeleton, motion.base, asf_beside=False)
            written.append(path)
            if len(motion.edits.keys) or motion.edits.locks:
                write_sidecar(sidecar_path(path), motion.edits, skeleton, motion.base)
                written.append(sidecar_path(path))
            entry["file"] = path.name
        motions.append(entry)
    targets = [
        {
            "chain": target.chain,
            "reference": target.reference,
            "orientation": target.orientation,
            "position": _numbers(target.position),
            "rotation": None if target.rotation is None else _numbers(target.rotation),
        }
        for target in snapshot.targets
    ]
    pins = [
        {
            "bone": bone,
            "position": _numbers(held.position),
            "rotation": [_numbers(row) for row in held.rotation],
        }
        for bone, held in snapshot.pins.items()
    ]
    manifest = {
        "format": FORMAT,
        "version": VERSION,
        "written": snapshot.written,
        "files": list(snapshot.files),
        "skeleton": snapshot.skeleton,
        "source": snapshot.source,
        "selected": snapshot.selected,
        "frame": snapshot.frame,
        "motions": motions,
        "targets": targets,
        "pins": pins,
    }
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=1) + "\n")
    keep = {MANIFEST, *(path.name for path in written)}
    for path in folder.iterdir():
        if path.name not in keep and path.is_file():
            path.unlink(missing_ok=True)


def remove_autosave(folder: Path | None) -> None:
    """Delete the autosave ``folder`` (nothing if there is none)."""
    if folder is not None and folder.is_dir():
        shutil.rmtree(folder, ignore_errors=True)


def has_autosave(folder: Path | None) -> bool:
    """Whether ``folder`` holds an autosave (its ``autosave.json``)."""
    return folder is not None and (folder / MANIFEST).is_file()


def read_autosave(folder: Path, files: tuple[str, ...], skeleton: Skeleton) -> Snapshot:
    """The snapshot kept in ``folder`` by a session started with ``files`` on ``skeleton``.

    The motions' data is read back with the readers of their formats; the
    motions without unsaved edits come without data (their ``base`` is None).

    Raises
    ------
    FormatError
        ``FILE[:LINE]: message`` for anything that cannot be read: not JSON,
        another format or version, the autosave of other files or of another
        skeleton, a bad value, a motion file or sidecar that fails to read.
    OSError
        A file cannot be read.
    """
    path = folder / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise FormatError(path, None, f"not UTF-8 text ({error.reason})") from None
    except json.JSONDecodeError as error:
        raise FormatError(path, error.lineno, f"not JSON: {error.msg}") from None
    except (ValueError, RecursionError) as error:
        raise FormatError(path, None, f"not JSON: {error}") from None
    try:
        return _snapshot(folder, manifest, files, skeleton)
    except FormatError:
        raise
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as error:
        message = str(error.args[0] if error.args else error)
        raise FormatError(path, None, f"not an autosave of the viewer: {message}") from None


def _expect(condition: bool, message: str) -> None:
    if not condition:
        raise ValueError(message)


def _snapshot(folder: Path, manifest, files: tuple[str, ...], skeleton: Skeleton) -> Snapshot:
    path = folder / MANIFEST
    _expect(isinstance(manifest, dict) and manifest.get("format") == FORMAT, "no format line")
    if manifest.get("version") != VERSION:
        version = manifest.get("version")
        raise FormatError(path, None, f"autosave version {version!r}, not {VERSION}")
    if manifest.get("files") != list(files):
        raise FormatError(path, None, "the autosave of other files")
    source = manifest["source"]
    _expect(source in ("asf", "bvh", "gltf"), f"source {source!r}")
    motions = tuple(_motion(folder, item, source, skeleton) for item in manifest["motions"])
    targets = tuple(_target(item, skeleton) for item in manifest["targets"])
    pins, items = {}, manifest.get("pins", [])
    _expect(isinstance(items, list), "pins: a list")
    for item in items:
        bone, held = read_pin(item, skeleton)
        _expect(bone not in pins, f"pin of {bone} twice")
        pins[bone] = held
    selected, frame, written = manifest["selected"], manifest["frame"], manifest["written"]
    _expect(isinstance(selected, int) and isinstance(frame, int), "selected and frame: numbers")
    _expect(isinstance(written, (int, float)) and math.isfinite(written), "written: a time")
    return Snapshot(
        tuple(files),
        str(manifest["skeleton"]),
        source,
        motions,
        targets,
        selected,
        frame,
        float(written),
        pins,
    )


def _motion(folder: Path, item: dict, source: str, skeleton: Skeleton) -> MotionSnapshot:
    name, path, modified = item["name"], item["path"], item["modified"]
    _expect(isinstance(name, str) and isinstance(modified, bool), "a motion's name and modified")
    _expect(path is None or isinstance(path, str), "a motion's path")
    rate = item["frame_rate"]
    _expect(isinstance(rate, (int, float)) and rate > 0 and math.isfinite(rate), "frame_rate")
    base, edits = None, Edits()
    if modified:
        file = folder / Path(item["file"]).name
        if source == "bvh":
            read_skeleton, base = read_bvh(file)
            if read_skeleton.bone_names != skeleton.bone_names:
                raise FormatError(file, None, "the motion of another skeleton")
            base = replace(base, skeleton=skeleton)
        else:
            base = read_amc(file, skeleton, frame_rate=float(rate))
        if sidecar_path(file).is_file():
            edits = read_sidecar(sidecar_path(file), skeleton, base)
    return MotionSnapshot(name, None if path is None else Path(path), modified, base, edits)


def _target(item: dict, skeleton: Skeleton) -> TargetSnapshot:
    chain = Chain.parse(skeleton, item["chain"])
    reference, orientation = item["reference"], item["orientation"]
    _expect(reference in REFERENCES, f"reference {reference!r}")
    _expect(orientation in ORIENTATIONS, f"orientation {orientation!r}")
    position = np.array(item["position"], dtype=np.float64)
    _expect(position.shape == (3,) and np.isfinite(position).all(), "a target's position")
    rotation = item["rotation"]
    if rotation is not None:
        rotation = np.array(rotation, dtype=np.float64).reshape(3, 3)
        _expect(bool(np.isfinite(rotation).all()), "a target's rotation")
    return TargetSnapshot(str(chain), reference, orientation, position, rotation)
