"""Terms are applicable by what they read (site roles, named MJCF elements), never by an object or robot name: the
catalogue's assets say what they provide (issue 24)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from conftest import SPECS

from dexspec.schema import catalog
from dexspec.schema.errors import SpecError
from dexspec.schema.loader import load_spec


def _slider_with_handle(tmp_path: Path) -> Path:
    """specs/slider_npg.yaml whose MJCF object names its site ``handle`` and which observes ``handle_position``."""
    (tmp_path / "assets").mkdir()
    xml = (SPECS / "assets" / "slider.xml").read_text().replace('name="marker"', 'name="handle"')
    (tmp_path / "assets" / "slider.xml").write_text(xml)
    text = (SPECS / "slider_npg.yaml").read_text().replace("sites: [marker]", "sites: [handle]")
    text = text.replace("terms: [joint_angles, object_angle,", "terms: [joint_angles, object_angle, handle_position,")
    shutil.copytree(SPECS / "action", tmp_path / "action")
    (tmp_path / "slider_handle.yaml").write_text(text)
    return tmp_path / "slider_handle.yaml"


def test_an_mjcf_object_with_a_handle_site_may_observe_it(tmp_path: Path) -> None:
    spec = load_spec(_slider_with_handle(tmp_path), require_demos=False)
    assert "handle_position" in spec.observation.names


def test_a_term_whose_site_role_nothing_provides_is_refused_naming_it() -> None:
    with pytest.raises(SpecError, match="needs site wrist, which robot 'dclaw' and object 'door' do not provide"):
        load_spec(SPECS / "door_npg.yaml", ["robot.type=dclaw"], require_demos=False)


def test_a_term_over_named_elements_needs_an_object_with_its_own_names() -> None:
    with pytest.raises(SpecError, match="reads named MJCF elements, which object 'valve' does not declare"):
        load_spec(
            SPECS / "valve_npg.yaml",
            ["+reward.d={term: site_distance, weight: 1.0, params: {a: x, b: y}}"],
            require_demos=False,
        )


def test_the_built_in_assets_register_like_any_other() -> None:
    assert catalog.OBJECTS == catalog.asset_names("object") and "mjcf" in catalog.OBJECTS
    assert catalog.ROBOT_TYPES == catalog.asset_names("robot")
    with pytest.raises(ValueError, match="name taken"):
        catalog.register_asset(catalog.Asset("object", "valve", "elsewhere"))
