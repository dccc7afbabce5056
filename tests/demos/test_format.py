"""The demo file format: what the runtime writes, the spec language's header check reads."""

from __future__ import annotations

import numpy as np
from conftest import SPECS

from dexspec.demos.format import DemoEpisode, write_demos
from dexspec.schema.demo_meta import read_demo_meta
from dexspec.schema.loader import load_spec
from dexspec.schema.sizes import action_size, observation_size


def test_demo_meta_written_by_the_runtime_is_read(tmp_path) -> None:
    spec = load_spec(SPECS / "valve_npg.yaml")
    obs, act = observation_size(spec), action_size(spec)
    episode = DemoEpisode(observations=np.zeros((3, obs)), actions=np.zeros((3, act)))
    write_demos(tmp_path / "d.mcap", spec, [episode], source="test")
    meta = read_demo_meta(tmp_path / "d.mcap")
    assert (meta["observation_size"], meta["action_size"], meta["spec_name"]) == (obs, act, "valve_npg")
