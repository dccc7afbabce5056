"""Object types from installed packages (``dexspec.assets`` entry points) as `dexspec validate` sees them.

As in ``test_plugins.py``: hand-written distributions (a ``*.dist-info`` with ``entry_points.txt``, the facts file
``<module>_asset.json`` beside the generator module) on ``PYTHONPATH`` of a subprocess, so ``importlib.metadata``
discovers them for real; the modules raise on import, which validate must never do.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from conftest import REPO, load

from dexspec.schema import asset_plugins
from dexspec.schema.catalog import ASSETS, Asset
from dexspec.schema.render import spec_yaml

KNOB = {"doc": "a knob", "params": {"radius": "length", "turns": "int"}}


def fake_asset(root: Path, package: str, entry: str, module: str, facts: dict | None) -> None:
    """An installed-looking distribution ``package`` 1.0 with the ``dexspec.assets`` entry ``entry = module``."""
    info = root / f"{package.replace('-', '_')}-1.0.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {package}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[dexspec.assets]\n{entry} = {module}\n")
    (root / f"{module}.py").write_text("raise ImportError('validate must not import an asset plugin')\n")
    if facts is not None:
        (root / f"{module}_asset.json").write_text(json.dumps(facts))


def spec_with_object(tmp_path: Path, obj: dict) -> Path:
    """valve_npg resolved, its object section replaced by ``obj``."""
    data = yaml.safe_load(spec_yaml(load("valve_npg.yaml")))
    data["object"] = obj
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def dexspec(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site), "MUJOCO_GL": "egl"}
    run = [sys.executable, "-c", "from dexspec.cli import main; main()", *args]
    return subprocess.run(run, capture_output=True, text=True, cwd=REPO, env=env, timeout=120)


def test_an_object_type_no_installed_plugin_provides_is_one_line_naming_it(tmp_path: Path) -> None:
    spec = spec_with_object(tmp_path, {"type": "knob", "params": {"radius": "2cm"}})
    out = dexspec(tmp_path / "site", "validate", str(spec))
    assert out.returncode == 1
    lines = [line for line in out.stderr.splitlines() if "knob" in line]
    assert len(lines) == 1, out.stderr
    assert "unknown object type 'knob' (not built in and no installed plugin provides it" in lines[0]
    assert "installed asset plugins: none" in lines[0] and "(known: valve, box, door, mjcf)" in lines[0]


def test_an_installed_object_type_validates_its_params_from_metadata_without_importing_it(tmp_path: Path) -> None:
    site = tmp_path / "site"
    fake_asset(site, "dexspec-knob", "object.knob", "knob_gen", KNOB)
    good = spec_with_object(tmp_path, {"type": "knob", "params": {"radius": "2cm", "turns": 3}})
    out = dexspec(site, "validate", str(good))
    assert out.returncode == 0, out.stdout + out.stderr
    shown = yaml.safe_load(dexspec(site, "show", str(good)).stdout)
    assert shown["object"]["params"] == {"radius": 0.02, "turns": 3}  # the length in metres, the int kept
    for params, why in (
        ({"spokes": 3}, "params.spokes: object type 'knob' (dexspec-knob) has no such param; its params: radius"),
        ({"radius": "two"}, "params.radius: expected a length"),
        ({"turns": 1.5}, "params.turns: expected an integer, got 1.5"),
    ):
        out = dexspec(site, "validate", str(spec_with_object(tmp_path, {"type": "knob", "params": params})))
        assert out.returncode == 1 and why in out.stderr, out.stderr


def test_clashing_robot_and_factless_asset_plugins_are_refused_with_one_line_each(tmp_path: Path) -> None:
    site = tmp_path / "site"
    fake_asset(site, "dexspec-a", "object.knob", "a_knob", KNOB)
    fake_asset(site, "dexspec-b", "object.knob", "b_knob", KNOB)
    fake_asset(site, "dexspec-v", "object.valve", "v_valve", KNOB)
    fake_asset(site, "dexspec-r", "robot.claw", "r_claw", KNOB)
    fake_asset(site, "dexspec-n", "object.nofacts", "n_gen", None)
    out = dexspec(site, "validate", str(spec_with_object(tmp_path, {"type": "knob"})))
    assert out.returncode == 1
    assert "unknown object type 'knob': plugins dexspec-a 1.0 and dexspec-b 1.0 refused: both declare" in out.stderr
    out = dexspec(site, "validate", str(spec_with_object(tmp_path, {"type": "valve"})))  # the built-in one stays
    assert out.returncode == 0, out.stderr
    text = out.stdout + out.stderr
    assert "its object type 'valve' is built into dexspec (both packages dexspec and dexspec-v declare it" in text
    assert "plugin dexspec-r 1.0 (dexspec.assets entry point 'robot.claw = r_claw') refused: only object" in text
    assert "(dexspec.assets entry point 'object.nofacts = n_gen') refused: no facts file" in text


def test_malformed_asset_facts_are_named() -> None:
    assert asset_plugins.check_asset_facts({"doc": "d", "params": {"r": "metres"}}) is not None
    assert asset_plugins.check_asset_facts({"params": {}}) is not None
    assert asset_plugins.check_asset_facts({"doc": "d", "params": {"r": "length", "n": "int"}}) is None


def test_a_plugin_generator_that_fails_to_import_or_disagrees_with_its_facts_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from dexspec.compile import model

    (tmp_path / "broken_gen.py").write_text("raise RuntimeError('needs a newer dm_control')\n")
    (tmp_path / "drifted_gen.py").write_text("PARAMS = {'radius': 0.04, 'depth': 0.1}\ndef build(spec): ...\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("broken_gen", "drifted_gen"):
        asset = Asset("object", name, name, package="dexspec-x", params={"radius": "length"})
        monkeypatch.setitem(ASSETS, ("object", name), asset)
    with pytest.raises(
        model.ModelBuildError,
        match=r"^object type 'broken_gen' \(dexspec-x\): importing broken_gen "
        r"failed: needs a newer dm_control$",
    ):
        model._load_builder(model.builders("object"), "object", "broken_gen")
    with pytest.raises(model.ModelBuildError, match=r"drifted_gen.PARAMS \(radius, depth\) differ from the params of"):
        model._load_builder(model.builders("object"), "object", "drifted_gen")
