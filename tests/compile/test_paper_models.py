"""The shipped specs compile to the same MJCF, byte for byte: the paper's assets moved into
``dexspec/compile/assets/`` and the catalogue's registry (issue 24) with no change to any model, and a later change
to a generator, the arena or the assembly cannot alter one silently.

The digests are of ``dexspec compile SPEC --mjcf`` output under MuJoCo 4.2.0 and dm_control 1.0.54, whose XML
writers they depend on: under other versions the byte test is skipped (saying so) rather than failing on formatting.
A deliberate model change updates the digest here, in the same commit, saying why.
"""

from __future__ import annotations

import hashlib
from importlib.metadata import version
from pathlib import Path

import pytest
from conftest import SPECS
from typer.testing import CliRunner

from dexspec.cli import app

# sha256 of the compiled MJCF, recorded before the move (commit 70c901a) and unchanged after it.
DIGESTS = {
    "allegro_valve_npg": "754831a611da04414e773cd37fb8953d7b51400718ed45de2cb10d652d57d87e",
    "box_dapg": "95ab1668c62b39bf9a7477091c398bc756bf3cd9b194cb816fcc2a0117ceb80a",
    "box_npg": "d83d9546835fb6e9f1f24183eeed08af2d9669388e0fbac19759efc176088a26",
    "claw4_valve_npg": "cbff051dbd5d26cc7967847b48944062cc8224d66aca57473cdb7877fa2931c7",
    "door_npg": "1368b989cf759ecbba867c9290cd480014b4c7867488ca3f4197084e894e96bc",
    "foam_valve_npg": "e28db7b3465e174017d5dc4987df4abf14930421f0fe01ec9cc4962d225f54cb",
    "slider_npg": "81f2d4f5fb6b28c0675146dee6438d75559e40c01282a43ce6c5974e074c2d6e",
    "valve_dapg": "55a031ed14a85f013c890713ab82cb2a83498c42daf5ce24dea8d94406939b10",
    "valve_dapg_wide": "4d6d1cffb234250d4db620ac884acfb7f133dbe52531c05c1041004666858c1b",
    "valve_hw": "065068be381bcf5f664df5cb738d9f15e1a6b43289943a37542d9f95fae30a64",
    "valve_npg": "1adf29d845901250a2cf9f756fe671d2f26aa2fae2992a0c6aab1ae802bec35b",
    "valve_random_goal_npg": "4a8fe17c74c67e58214b7e48bab52752283189d5a18b0c485b064c5492963901",
}


PINNED = {"mujoco": "4.2.0", "dm-control": "1.0.54"}


def test_every_pinned_spec_is_still_shipped():
    assert set(DIGESTS) <= {p.stem for p in SPECS.glob("*.yaml")}


@pytest.mark.parametrize("name", sorted(DIGESTS))
def test_compiled_mjcf_is_byte_identical(tmp_path: Path, name: str):
    installed = {dist: version(dist) for dist in PINNED}
    if installed != PINNED:
        pytest.skip(f"digests recorded under {PINNED}, installed {installed}")
    out = tmp_path / f"{name}.xml"
    result = CliRunner().invoke(app, ["compile", str(SPECS / f"{name}.yaml"), "--mjcf", str(out)])
    assert result.exit_code == 0, result.output
    assert hashlib.sha256(out.read_bytes()).hexdigest() == DIGESTS[name]
