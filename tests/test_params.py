"""The typed parameters (warpsph/config/params.py) have exactly the schema's keys, section by section,
and carry every resolved value of every shipped scene unchanged (lists as tuples)."""

import dataclasses
from pathlib import Path

import pytest

from warpsph.config.params import INITIAL_PARAMS, BodyParams, Params, _section_type
from warpsph.config.scene import PLANET_BODY, SCHEMA, Section, Union, load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.yaml"))


def _names(cls):
    return {f.name for f in dataclasses.fields(cls)} - {"kind", "base_dir"}


def _check_section(cls, section: Section, path: str):
    assert _names(cls) == set(section.keys), path
    for name, sub in section.keys.items():
        if isinstance(sub, Section):
            _check_section(_section_type(cls, name), sub, f"{path}.{name}")


def test_every_section_has_exactly_the_schema_keys():
    assert _names(Params) == set(SCHEMA.keys)
    for name, sub in SCHEMA.keys.items():
        if isinstance(sub, Union):
            assert set(INITIAL_PARAMS) == set(sub.variants)
            for kind, variant in sub.variants.items():
                _check_section(INITIAL_PARAMS[kind], variant, f"initial.{kind}")
        else:
            _check_section(_section_type(Params, name), sub, name)
    _check_section(BodyParams, PLANET_BODY, "initial.planets.bodies[]")


def _as_plain(value):
    if dataclasses.is_dataclass(value):
        return {f.name: _as_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple):
        return [_as_plain(v) for v in value]
    return value


@pytest.mark.parametrize("path", SCENES, ids=[p.stem for p in SCENES])
def test_shipped_scenes_carry_every_value(path):
    scene = load_scene(path)
    params = Params.from_scene(scene)
    plain = _as_plain(params)
    plain.pop("base_dir")
    for section, value in scene.data.items():
        assert plain[section] == value, section
    assert params.dimension == scene.dimension
    assert params.base_dir == scene.base_dir
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.gas.gamma = 2.0
