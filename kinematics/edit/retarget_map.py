"""Which bones of one skeleton drive which of another: the map of a retarget, and its JSON file.

A map is a list of *groups*, each a chain of source bones paired with a
chain of target bones (each bone of a chain above the next, the top one
first): one onto one (``lhumerus`` onto ``mixamorig:LeftArm``), several
onto one (CMU's neck ``lowerneck upperneck`` onto Mixamo's ``Neck``) or
one onto several; :func:`kinematics.retarget` turns each target chain as
its source chain turns, sharing the rotation out along a chain. Target
bones in no group keep their rest pose.

:func:`find_retarget_map` pairs the body segments both skeletons have
(:func:`kinematics.core.body.body_segments`: the hips, the spine, neck and
head, and the limbs' segments), then the remaining bones of the same name.
The JSON file::

    {
      "groups": [
        {"source": ["root"], "target": ["mixamorig:Hips"]},
        {"source": ["lowerneck", "upperneck"], "target": ["mixamorig:Neck"]},
        {"source": "lhumerus", "target": "mixamorig:LeftArm"}
      ]
    }

a one-bone chain may be written as the bone's name alone.
"""

from __future__ import annotations

import difflib
import json
import re
from dataclasses import dataclass
from pathlib import Path

from ..core.body import body_segments, compact
from ..core.skeleton import Skeleton
from ..formats.atomic import atomic_write_text
from ..formats.errors import FormatError, shown
from ..formats.textfile import read_text

SEGMENT_ORDER = (
    "hips",
    "spine",
    "neck",
    "head",
    *(
        f"{side} {part}"
        for side in ("left", "right")
        for part in ("clavicle", "upper arm", "forearm", "hand")
    ),
    *(f"{side} {part}" for side in ("left", "right") for part in ("thigh", "shin", "foot", "toes")),
)
"""The body segments :func:`find_retarget_map` pairs, parents first."""


@dataclass(frozen=True)
class RetargetMap:
    """Chains of source bones paired with chains of target bones, by name.

    Attributes
    ----------
    groups : tuple of (tuple of str, tuple of str)
        Per group, the source chain and the target chain, each top bone
        first; parents' groups before their children's. A bone is in one
        group at most.
    """

    groups: tuple[tuple[tuple[str, ...], tuple[str, ...]], ...]

    def check(self, source: Skeleton, target: Skeleton) -> None:
        """Raise ``ValueError`` naming the group unless this map fits the two skeletons.

        Each bone must be a joint (not a helper) of its skeleton, in one
        group only, and each chain must run down the hierarchy.
        """
        for sides in ((source, 0, "source"), (target, 1, "target")):
            skeleton, index, side = sides
            seen: set[str] = set()
            for number, group in enumerate(self.groups, start=1):
                problem, _ = chain_problem(skeleton, group[index], seen)
                if problem:
                    raise ValueError(f"retarget map group {number}: {side} {problem}")
                seen.update(group[index])

    def to_json(self) -> str:
        """The map as the JSON text :func:`read_retarget_map` reads, one group a line."""
        lines = [
            json.dumps({"source": list(source), "target": list(target)})
            for source, target in self.groups
        ]
        body = ",\n    ".join(lines)
        return '{\n  "groups": [\n    ' + body + "\n  ]\n}\n" if lines else '{"groups": []}\n'


def find_retarget_map(source: Skeleton, target: Skeleton) -> RetargetMap:
    """The map between two skeletons found by their joint names.

    The body segments both have (:data:`SEGMENT_ORDER`, found by
    :func:`kinematics.core.body.body_segments`) are paired; a spine or neck of
    as many bones on both sides is paired bone by bone, one of different
    lengths as one group. Then every other joint of the source whose name
    (without case, namespace or punctuation) is a target joint's, and neither
    is in a group yet, is paired with it, parents first.

    Parameters
    ----------
    source, target : Skeleton

    Returns
    -------
    mapping : RetargetMap
        Groups in the target's bone order (parents first); none when the
        roots are all that pair.
    """
    found, taken_source, taken_target = [], set(), set()
    source_parts, target_parts = body_segments(source), body_segments(target)
    for segment in SEGMENT_ORDER:
        if segment not in source_parts or segment not in target_parts:
            continue
        ours, theirs = source_parts[segment], target_parts[segment]
        pairs = list(zip(ours, theirs, strict=True)) if len(ours) == len(theirs) else []
        for chains in [((a,), (b,)) for a, b in pairs] or [(ours, theirs)]:
            found.append(chains)
            taken_source.update(chains[0])
            taken_target.update(chains[1])
    by_name = {}
    for bone in source.visible_bones:
        if bone not in taken_source:
            by_name.setdefault(compact(source.bone_names[bone]), bone)
    for bone in target.visible_bones:
        name = compact(target.bone_names[bone])
        if bone not in taken_target and name in by_name:
            found.append(((by_name.pop(name),), (bone,)))
            taken_target.add(bone)
    if [chains for chains in found if chains != ((0,), (0,))] == []:
        return RetargetMap(())  # the roots alone: nothing of the body was found on both
    found.sort(key=lambda chains: chains[1][0])
    return RetargetMap(
        tuple(
            (
                tuple(source.bone_names[b] for b in chains[0]),
                tuple(target.bone_names[b] for b in chains[1]),
            )
            for chains in found
        )
    )


def chain_problem(
    skeleton: Skeleton, chain: tuple[str, ...], taken: set[str]
) -> tuple[str, str | None]:
    """What is wrong with ``chain`` as one side of a group, and the bone it is about.

    Parameters
    ----------
    skeleton : Skeleton
    chain : tuple of str
        Bone names, the top one first.
    taken : set of str
        Bones already in a group on this side.

    Returns
    -------
    problem : str
        "" when nothing is wrong.
    bone : str or None
        The name the problem is about.
    """
    if not chain:
        return "chain is empty", None
    joints = [skeleton.bone_names[b] for b in skeleton.visible_bones]
    for name in chain:
        if name not in joints:
            close = difflib.get_close_matches(name, joints, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            owner = skeleton.name or "the skeleton"
            return f"bone {shown(name)} is not a joint of {owner}{hint}", name
        if name in taken or chain.count(name) > 1:
            return f"bone {name} is in more than one group", name
    for upper, lower in zip(chain[:-1], chain[1:], strict=True):
        if skeleton.bone_index(upper) not in skeleton.ancestors(skeleton.bone_index(lower))[1:]:
            return f"chain is not a chain: {upper} is not above {lower}", lower
    return "", None


def write_retarget_map(path: str | Path, mapping: RetargetMap) -> None:
    """Write ``mapping`` as JSON (:meth:`RetargetMap.to_json`), atomically."""
    atomic_write_text(path, mapping.to_json())


def read_retarget_map(path: str | Path, source: Skeleton, target: Skeleton) -> RetargetMap:
    """Read a retarget map written as JSON (see the module docstring) for two skeletons.

    Parameters
    ----------
    path : str or Path
    source, target : Skeleton
        The skeletons the map's source and target names must be joints of.

    Returns
    -------
    mapping : RetargetMap

    Raises
    ------
    FormatError
        ``FILE:LINE: message`` (the line of the offending group or name where
        it can be found) for text that is not JSON, a document without a
        ``groups`` list, a group that is not an object with ``source`` and
        ``target`` chains of names, an unknown bone, a bone in two groups,
        or a chain whose bones are not each above the next.
    """
    text = read_text(path)
    try:
        document = json.loads(text)
    except json.JSONDecodeError as error:
        raise FormatError(path, error.lineno, f"not valid JSON: {error.msg}") from None
    groups = document.get("groups") if isinstance(document, dict) else None
    if not isinstance(groups, list):
        raise FormatError(
            path, 1, 'expected an object with a "groups" list of {"source": ..., "target": ...}'
        )
    found, starts = [], _item_offsets(text, _key_offset(text, "groups", 0))
    taken: dict[str, set[str]] = {"source": set(), "target": set()}
    offset = 0
    for number, group in enumerate(groups, start=1):
        offset = starts[number - 1] if number <= len(starts) else offset
        line = _line(text, offset)
        if not isinstance(group, dict) or set(group) != {"source", "target"}:
            raise FormatError(
                path, line, f'group {number}: expected {{"source": ..., "target": ...}}'
            )
        chains = []
        for side, skeleton in (("source", source), ("target", target)):
            offset = _key_offset(text, side, offset)
            chain = group[side]
            chain = [chain] if isinstance(chain, str) else chain
            if not isinstance(chain, list) or not all(isinstance(n, str) for n in chain):
                raise FormatError(
                    path, _line(text, offset), f"group {number}: {side} must be a list of names"
                )
            problem, bone = chain_problem(skeleton, tuple(chain), taken[side])
            if problem:
                line = _name_line(text, [bone] if bone else chain, offset)
                raise FormatError(path, line, f"group {number}: {side} {problem}")
            taken[side].update(chain)
            chains.append(tuple(chain))
        found.append(tuple(chains))
    return RetargetMap(tuple(found))


def _item_offsets(text: str, start: int) -> list[int]:
    """Where each item of the JSON list after offset ``start`` begins in ``text``."""
    decoder, offsets, space = json.JSONDecoder(), [], re.compile(r"\s*")
    at = text.find("[", start) + 1
    while 0 < at < len(text):
        at = space.match(text, at).end()
        if at >= len(text) or text[at] == "]":
            break
        offsets.append(at)
        try:
            at = decoder.raw_decode(text, at)[1]
        except ValueError:
            break
        at = space.match(text, at).end()
        at += text.startswith(",", at)
    return offsets


def _key_offset(text: str, key: str, start: int) -> int:
    """Where the next ``"key":`` at or after ``start`` is in ``text`` (``start`` if nowhere)."""
    found = re.compile(rf"{re.escape(json.dumps(key))}\s*:").search(text, start)
    return start if found is None else found.start()


def _name_line(text: str, chain: list[str], start: int) -> int:
    """The line of the first name of ``chain`` written plainly after ``start``."""
    for name in chain:
        at = text.find(json.dumps(name), start)
        if at >= 0:
            return _line(text, at)
    return _line(text, start)


def _line(text: str, offset: int) -> int:
    """The one-based line of ``offset`` in ``text``."""
    return text.count("\n", 0, offset) + 1
