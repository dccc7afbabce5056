"""The annotated example of docs/spec_format.md is a valid spec, in simulation and on the hardware backend."""

from __future__ import annotations

import re

import jsonschema
import yaml
from conftest import REPO

from dexspec.schema.json_schema import spec_json_schema


def _example() -> str:
    text = (REPO / "docs" / "spec_format.md").read_text()
    section = text.split("## An annotated spec", 1)[1]
    return re.search(r"```yaml\n(.*?)```", section, re.S).group(1)


def test_annotated_example_validates(spec_dir) -> None:
    spec_dir.write("example.yaml", _example())
    for overrides in ((), ("backend=hardware",), ("reward=r3", "+sim2real=C")):
        problems = spec_dir.problems("example.yaml", overrides)
        assert problems == [], f"{overrides}: " + "\n".join(map(str, problems))


def test_annotated_example_matches_the_editor_schema() -> None:
    validator = jsonschema.Draft202012Validator(spec_json_schema(editor=True))
    assert [e.message for e in validator.iter_errors(yaml.safe_load(_example()))] == []


def test_annotated_example_covers_every_section() -> None:
    from dexspec.schema import Spec

    assert set(Spec.model_fields) <= set(yaml.safe_load(_example()))
