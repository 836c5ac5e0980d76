"""``ftic schema [-o FILE]``: the JSON Schema of a scenario file, from its pydantic model.

For editor completion and checks as you type: save it (``ftic schema -o scenario.schema.json``)
and point your editor's YAML support at it, e.g. a first line
``# yaml-language-server: $schema=scenario.schema.json`` for the YAML language server (VS Code's
YAML extension). It describes what :func:`ftic.scenario.schema.load_scenario` accepts field by
field; the checks across fields (segments that follow each other, gains that fit the arm) are
still made when the scenario loads.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ftic.files import write_atomic
from ftic.scenario.schema import Scenario

#: The JSON Schema dialect pydantic writes.
DIALECT = "https://json-schema.org/draft/2020-12/schema"


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file (:class:`~ftic.scenario.schema.Scenario`)."""
    return {"$schema": DIALECT, **Scenario.model_json_schema()}


def main(args: argparse.Namespace) -> int:
    text = json.dumps(scenario_schema(), indent=2, ensure_ascii=False) + "\n"
    if args.output is None:
        sys.stdout.write(text)
    else:
        write_atomic(args.output, text.encode("utf-8"))
        print(f"wrote {args.output}", file=sys.stderr)
    return 0
