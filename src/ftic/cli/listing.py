"""``ftic list`` and ``ftic show NAME``: the shipped scenarios, and one of them to start from.

``ftic list`` prints one line per shipped scenario (its name and description) and points to
``ftic robots`` for the arms; ``ftic show NAME > mine.yaml`` prints a shipped scenario's YAML as
shipped, with its comments, and with its relative robot paths made absolute so the copy runs
from any folder.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from ftic.errors import ConfigError
from ftic.resources import shipped_configs, shipped_sweeps
from ftic.scenario.schema import read_yaml


def _description(path: Path) -> str:

    data = read_yaml(path)
    text = data.get("description", "") if isinstance(data, dict) else ""
    return " ".join(str(text).split())


def list_main(args: argparse.Namespace) -> int:

    shipped, sweeps = shipped_configs(), shipped_sweeps()
    width = max(len(name) for name in [*shipped, *sweeps])
    for name, path in shipped.items():
        print(f"{name:<{width}}  {_description(path)}")
    if sweeps:
        print("sweeps (ftic sweep NAME):")
        for name, path in sweeps.items():
            print(f"{name:<{width}}  {_description(path)}")
    print("robots: see 'ftic robots'")
    return 0


#: ``urdf: ../robots/x.urdf`` lines of a shipped scenario (relative to its folder).
_URDF = re.compile(r"^(?P<lead>\s*(?:-\s*)?(?:nominal:\s*\{\s*)?urdf:\s*)(?P<path>\.\.?/[^\s#}]+)")
#: ``path: data/x.csv`` of a recorded (``file``) signal, block or flow style.
_FILE_PATH = re.compile(r"(?P<lead>(?:^|[{,])\s*(?:-\s*)?path:\s*)(?P<path>[^\s,#}/][^\s,#}]*)")


def _absolute_file(m: re.Match[str], folder: Path) -> str:
    """A recorded signal's relative path made absolute, where it names a shipped file."""
    target = folder / m["path"]
    return m["lead"] + str(target.resolve()) if target.is_file() else m[0]


def show_main(args: argparse.Namespace) -> int:

    shipped = shipped_configs()
    if args.name not in shipped:
        raise ConfigError(
            f"no shipped scenario {args.name!r}; the shipped ones are: " + ", ".join(shipped)
        )
    path = shipped[args.name]
    lines = []
    for line in path.read_text(encoding="utf-8").splitlines():
        m = _URDF.match(line)
        if m:
            absolute = (path.parent / m["path"]).resolve()
            line = m["lead"] + str(absolute) + line[m.end() :]
        line = _FILE_PATH.sub(lambda f: _absolute_file(f, path.parent), line)
        lines.append(line)
    print("\n".join(lines))
    return 0
