"""The spec format version (issue #20): the schema knows it, `dexspec show` writes it, earlier formats migrate step by
step, a newer one is refused in one line, and the version never enters ``spec_sha256``."""

from __future__ import annotations

import copy
import inspect

import pytest
from conftest import SPECS, copy_spec_tree
from typer.testing import CliRunner

from dexspec.cli import app
from dexspec.runtime.run_folder import sha256_text, spec_to_yaml
from dexspec.schema import Spec, migrate
from dexspec.schema.loader import SpecError, load_spec
from dexspec.schema.run_spec import run_spec_text

#: specs/valve_npg.yaml's spec_sha256 as every run folder of it has recorded (tests/schema/test_tracking_fields.py)
VALVE_NPG_SHA = "70649bb10aeef02277c4265b3d6d97abc52ed8f99e1950feaa9988b87fffcfec"


def v1_dict() -> dict:
    """A format-1 spec.yaml as a run wrote it before formats had versions: the resolved spec, no version key."""
    return load_spec(SPECS / "valve_npg.yaml").model_dump(mode="json")


def test_there_is_one_documented_pure_step_per_earlier_format() -> None:
    assert len(migrate.STEPS) == migrate.FORMAT_VERSION - migrate.UNVERSIONED
    for step in migrate.STEPS:
        doc = inspect.getdoc(step) or ""
        assert "->" in doc.splitlines()[0] and len(doc.splitlines()) > 2, step.__name__  # what changed, and why


def test_format_1_to_2_adds_the_version_first_and_changes_nothing_else() -> None:
    old = v1_dict()
    before = copy.deepcopy(old)
    new = migrate.STEPS[0](old)
    assert old == before  # pure: the input is not changed
    assert list(new)[0] == "format_version" and new["format_version"] == 2
    assert {k: v for k, v in new.items() if k != "format_version"} == old


def test_upgrade_reads_a_missing_version_as_the_caller_says() -> None:
    old = v1_dict()
    assert migrate.upgrade(old, unversioned=1)["format_version"] == migrate.FORMAT_VERSION  # a run folder's
    assert migrate.upgrade(old)["format_version"] == migrate.FORMAT_VERSION  # a user's spec: already current
    assert migrate.version_of(old, unversioned=1) == 1 and migrate.version_of(old) == migrate.FORMAT_VERSION


@pytest.mark.parametrize(
    ("version", "says"),
    [
        (migrate.FORMAT_VERSION + 1, "is newer than this dexspec reads (format versions 1 to 2)"),
        (0, "expected a whole number (format versions 1 to 2), got 0"),
        ("2", "expected a whole number (format versions 1 to 2), got '2'"),
        (True, "got True"),
    ],
)
def test_a_format_this_dexspec_cannot_read_is_refused(version: object, says: str) -> None:
    with pytest.raises(migrate.FormatVersionError) as caught:
        migrate.upgrade({**v1_dict(), "format_version": version})
    assert says in str(caught.value) and "\n" not in str(caught.value)


def test_the_version_is_not_in_the_resolved_spec_nor_its_hash() -> None:
    spec = load_spec(SPECS / "valve_npg.yaml")
    assert spec.format_version == migrate.FORMAT_VERSION
    assert "format_version" not in spec.model_dump() and "format_version" not in spec_to_yaml(spec)
    assert sha256_text(spec_to_yaml(spec)) == VALVE_NPG_SHA
    assert run_spec_text(spec) == f"format_version: {migrate.FORMAT_VERSION}\n{spec_to_yaml(spec)}"


def test_a_spec_naming_an_earlier_format_is_migrated_on_validation() -> None:
    spec = Spec.model_validate({**v1_dict(), "format_version": 1})
    assert spec.format_version == migrate.FORMAT_VERSION
    assert spec_to_yaml(spec) == spec_to_yaml(Spec.model_validate(v1_dict()))


def test_show_writes_the_version_first_and_its_output_loads_back(tmp_path) -> None:
    shown = CliRunner().invoke(app, ["show", str(SPECS / "valve_npg.yaml")])
    assert shown.exit_code == 0, shown.output
    assert shown.stdout.splitlines()[0] == f"format_version: {migrate.FORMAT_VERSION}"
    (tmp_path / "shown.yaml").write_text(shown.stdout)
    assert sha256_text(spec_to_yaml(load_spec(tmp_path / "shown.yaml", require_demos=False))) == VALVE_NPG_SHA
    as_json = CliRunner().invoke(app, ["show", "--json", str(SPECS / "valve_npg.yaml")])
    assert as_json.stdout.lstrip("{\n ").startswith('"format_version": 2')


def test_a_spec_file_of_a_newer_format_is_one_error_naming_file_line_and_field(tmp_path) -> None:
    specs = copy_spec_tree(tmp_path)
    path = specs / "newer.yaml"
    path.write_text("format_version: 3\n" + (SPECS / "valve_npg.yaml").read_text())
    with pytest.raises(SpecError) as caught:
        load_spec(path)
    message = str(caught.value)
    assert f"{path}:1:" in message and "format_version: 3 is newer than this dexspec reads" in message
    assert "\n" not in message
