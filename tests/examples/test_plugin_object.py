"""The object-type example of docs/plugins.md, as a user runs it: install examples/plugin_object, validate, train.

Installed as ``test_plugin.py`` installs the term example (pip ``--target`` a temporary folder, ``--no-deps
--no-build-isolation --no-index``), so dexspec finds the ``knob`` type only through the ``dexspec.assets`` entry
point pip wrote and the ``knob_asset.json`` installed beside the generator module.
"""

from __future__ import annotations

import csv
from pathlib import Path

import pytest
from conftest import REPO

from examples.installed import install_example, run

SPEC = REPO / "examples" / "plugin_object" / "knob_npg.yaml"
TINY = ["algorithm.iterations=2", "algorithm.trajectories_per_iter=12", "algorithm.horizon=12", "evaluation.rollouts=2"]
CLI = "from dexspec.cli import main; main()"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example object plugin, installed by pip into a folder of its own."""
    return install_example("plugin_object", tmp_path_factory.mktemp("plugin_object"))


@pytest.mark.slow
def test_the_installed_knob_validates_without_importing_its_generator(site: Path) -> None:
    assert (site / "dexspec_example_knob" / "knob_asset.json").is_file()
    probe = (
        "import sys; sys.argv = ['dexspec', 'validate', sys.argv[1]]\n"
        "from dexspec.cli import main\n"
        "try:\n    main()\nexcept SystemExit as e:\n    code = e.code\n"
        "print('code', code, 'imported', 'dexspec_example_knob.knob' in sys.modules)"
    )
    out = run(site, "-c", probe, str(SPEC))
    assert "code 0 imported False" in out.stdout, out.stdout + out.stderr
    bad = run(site, "-c", CLI, "validate", str(SPEC), "+object.params.spokes=3")
    assert bad.returncode == 1 and "object type 'knob' (dexspec-example-knob) has no such param" in bad.stderr


@pytest.mark.slow
def test_training_on_the_plugin_knob_builds_it_from_its_params(site: Path, tmp_path: Path) -> None:
    probe = (
        "import sys\nfrom dexspec.schema.loader import load_spec\nfrom dexspec.compile.model import build_object\n"
        "knob = build_object(load_spec(sys.argv[1], ['object.params.radius=3cm'])).mjcf_root\n"
        "print(knob.find('geom', 'cap').size[0], 'dexspec_example_knob.knob' in sys.modules)"
    )
    out = run(site, "-c", probe, str(SPEC))
    assert out.stdout.split() == ["0.03", "True"], out.stdout + out.stderr
    folder = tmp_path / "run"
    out = run(site, "-c", CLI, "run", str(SPEC), *TINY, f"hydra.run.dir={folder}", "--quiet", timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    with open(folder / "metrics.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 and all(float(r["reward.angle_error"]) < 0 for r in rows)
