"""The ``#include`` step of the shader sources (viewer/render/shader_source.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from kinematics import FormatError
from viewer.render.shader_source import expand

SHADERS = Path(__file__).resolve().parents[3] / "shaders"


def write(folder: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        (folder / name).write_text(text)


def test_include_pastes_the_file_in_place(tmp_path):
    write(
        tmp_path,
        {
            "main.frag": '#version 330 core\n#include "a.frag"\nvoid main() {}\n',
            "a.frag": "float a() { return 1.0; }",
        },
    )
    assert expand(tmp_path / "main.frag") == (
        "#version 330 core\nfloat a() { return 1.0; }\nvoid main() {}\n"
    )


def test_nested_and_repeated_includes_paste_each_file_once(tmp_path):
    write(
        tmp_path,
        {
            "main.frag": '#include "a.frag"\n  #  include "b.frag"\n#include "a.frag"\nmain\n',
            "a.frag": '#include "common.frag"\na\n',
            "b.frag": '#include "common.frag"\nb\n',
            "common.frag": "common\n",
        },
    )
    assert expand(tmp_path / "main.frag").splitlines() == ["common", "a", "b", "main"]


def test_missing_include_is_located(tmp_path):
    write(tmp_path, {"main.frag": 'x\n#include "nowhere.frag"\n'})
    with pytest.raises(FormatError) as error:
        expand(tmp_path / "main.frag")
    assert (
        str(error.value)
        == f'{tmp_path / "main.frag"}:2: cannot include "nowhere.frag": no such file'
    )


def test_include_cycle_is_located(tmp_path):
    write(
        tmp_path,
        {
            "main.frag": '#include "a.frag"\n',
            "a.frag": 'a\n#include "b.frag"\n',
            "b.frag": '\n\n#include "a.frag"\n',
        },
    )
    with pytest.raises(FormatError) as error:
        expand(tmp_path / "main.frag")
    assert str(error.value) == f"{tmp_path / 'b.frag'}:3: include cycle: a.frag -> b.frag -> a.frag"


def test_a_file_including_itself_is_a_cycle(tmp_path):
    write(tmp_path, {"main.frag": '#include "main.frag"\n'})
    with pytest.raises(FormatError, match="include cycle: main.frag -> main.frag"):
        expand(tmp_path / "main.frag")


def test_every_shipped_program_expands_to_plain_glsl():
    """Each file starting with #version is a program stage; the rest are its parts."""
    stages = [p for p in SHADERS.iterdir() if p.read_text().startswith("#version")]
    assert len(stages) >= 8
    for stage in stages:
        source = expand(stage)
        assert "#include" not in source, stage.name
        assert source.count("#version") == 1, stage.name
    parts = {p.name for p in SHADERS.iterdir()} - {p.name for p in stages}
    included = "".join(p.read_text() for p in stages)
    for part in parts:
        assert f'#include "{part}"' in included or any(
            f'#include "{part}"' in (SHADERS / other).read_text() for other in parts
        ), f"{part} is included nowhere"
