"""``ftic schema``: the scenario file's JSON Schema, which every shipped scenario meets and a
misspelt key or a wrong type does not."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ftic.cli import main
from ftic.resources import shipped_configs
from ftic.scenario.schema import read_yaml

jsonschema = pytest.importorskip("jsonschema")


@pytest.fixture(scope="module")
def schema(tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("schema") / "scenario.schema.json"
    assert main(["schema", "-o", str(out)]) == 0
    return json.loads(out.read_text(encoding="utf-8"))


def test_it_prints_the_schema(capsys: pytest.CaptureFixture[str], schema: dict) -> None:
    assert main(["schema"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == schema
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert {"name", "robot", "timeline", "controller", "sim"} <= set(schema["properties"])
    jsonschema.Draft202012Validator.check_schema(schema)


@pytest.mark.parametrize("name", sorted(shipped_configs()))
def test_every_shipped_scenario_meets_it(name: str, schema: dict) -> None:
    data = read_yaml(Path(shipped_configs()[name]))
    jsonschema.validate(data, schema, cls=jsonschema.Draft202012Validator)


def test_a_misspelt_key_and_a_wrong_type_fail_it(schema: dict) -> None:
    data = read_yaml(Path(shipped_configs()["paper_two_link"]))
    validator = jsonschema.Draft202012Validator(schema)
    assert not list(validator.iter_errors(data))
    data["controler"] = {}
    assert any("controler" in e.message for e in validator.iter_errors(data))
    del data["controler"]
    data["sim"]["dt"] = "fast"
    assert list(validator.iter_errors(data))
