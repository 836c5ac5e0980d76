"""``load_scenario`` takes the scenario as a dict too, as its YAML would read."""

from __future__ import annotations

import copy

import pytest
import yaml

from ftic.errors import ConfigError
from ftic.resources import shipped_configs
from ftic.scenario.schema import load_scenario


def test_a_dict_loads_as_its_file_does(monkeypatch):
    path = shipped_configs()["panda_compliant"]
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    before = copy.deepcopy(data)
    monkeypatch.chdir(path.parent)  # where its relative paths are relative to
    from_dict = load_scenario(data, ["sim.duration=1.0"])
    from_file = load_scenario(path, ["sim.duration=1.0"])
    assert from_dict == from_file
    assert data == before  # the override went into a copy
    with pytest.raises(ConfigError, match="controler"):
        load_scenario({**data, "controler": {}})
