"""The newcomer's commands: ``ftic --version``, ``ftic list``, ``ftic show``, scenario names."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import pytest
import yaml

from ftic.cli import main
from ftic.errors import ConfigError
from ftic.resources import shipped_configs, shipped_sweeps
from ftic.scenario.schema import load_scenario


def test_version_comes_from_the_package_metadata(capsys) -> None:
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"ftic {importlib.metadata.version('ftic')}\n"


def test_list_names_every_shipped_scenario_with_its_description(capsys) -> None:
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    shipped, sweeps = shipped_configs(), shipped_sweeps()
    assert [line.split()[0] for line in lines[: len(shipped)]] == list(shipped)
    # then the sweeps, under their own heading
    assert lines[len(shipped)] == "sweeps (ftic sweep NAME):"
    assert [line.split()[0] for line in lines[len(shipped) + 1 : -1]] == list(sweeps) != []
    for line, path in zip(
        [*lines[: len(shipped)], *lines[len(shipped) + 1 :]],
        [*shipped.values(), *sweeps.values()],
        strict=False,
    ):
        description = yaml.safe_load(path.read_text())["description"]
        assert line.split(None, 1)[1] == " ".join(description.split())
    assert lines[-1] == "robots: see 'ftic robots'"


@pytest.mark.parametrize("name", sorted(shipped_configs()))
def test_show_prints_a_scenario_that_loads_from_anywhere(name, tmp_path: Path, capsys) -> None:
    assert main(["show", name]) == 0
    text = capsys.readouterr().out
    assert "#" in text  # the comments are kept: it is the file to start from
    mine = tmp_path / "elsewhere" / "mine.yaml"
    mine.parent.mkdir()
    mine.write_text(text)
    assert load_scenario(mine).to_dict() == load_scenario(shipped_configs()[name]).to_dict()


def test_show_an_unknown_name_lists_the_shipped_ones(capsys) -> None:
    assert main(["show", "nope"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: no shipped scenario 'nope'; the shipped ones are: ")
    assert "paper_two_link" in err


def test_load_scenario_takes_the_names_the_cli_takes() -> None:
    assert load_scenario("paper_two_link").name == "paper_two_link"
    assert load_scenario("generic_arm", ["sim.duration=1.0"]).duration == 1.0
    with pytest.raises(ConfigError, match="expected a YAML file or one of the shipped scenarios"):
        load_scenario("no_such_scenario")


def test_docstrings_cite_only_files_that_exist() -> None:
    # "Project files cite only files in the project": every ``something.md`` a module cites
    import re

    root = Path(__file__).resolve().parents[1]
    cited = set()
    for module in (root / "src" / "ftic").rglob("*.py"):
        cited |= set(re.findall(r"``([\w./-]+\.md)``", module.read_text(encoding="utf-8")))
    assert cited  # the notes are cited
    missing = [name for name in cited if not (root / name).is_file()]
    assert not missing, missing
