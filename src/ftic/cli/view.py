"""``ftic view DIR``: replay a finished run in a live Meshcat viewer.

The run's ``log.npz`` is checked (:func:`ftic.sim.logfile.read_log`) before anything is drawn.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ftic.cli.common import held_warnings, release, show_viewer, wait_then_close
from ftic.errors import ConfigError
from ftic.files import show_path
from ftic.scenario.schema import load_scenario
from ftic.sim.builder import scenario_robot
from ftic.sim.logfile import read_log
from ftic.viz.live import replay_live
from ftic.viz.server import spawn_server


def main(args: argparse.Namespace) -> int:

    _check_folder(args.folder)
    # the server starts while the robot loads, so the URL comes as soon as it can
    server = spawn_server() if args.zmq_url is None else None
    try:
        return _view(args, server)
    finally:
        if server is not None:
            server.stop()  # idempotent: the viewer has stopped it already, unless it never began


def _check_folder(folder: Path) -> None:
    log_path, scenario_path = folder / "log.npz", folder / "scenario.yaml"
    for p in (log_path, scenario_path):
        try:
            present = p.is_file()
        except (OSError, ValueError):
            present = False
        if not present:
            raise ConfigError(f"{show_path(folder)} is not an ftic run folder: {p.name} is missing")


def _view(args: argparse.Namespace, server: Any) -> int:

    log_path, scenario_path = args.folder / "log.npz", args.folder / "scenario.yaml"
    with held_warnings() as caught:
        robot = scenario_robot(load_scenario(scenario_path))
        log = read_log(log_path, nq=robot.nq)
    release(caught)
    viewer = replay_live(  # closes the viewer if the playback fails
        robot,
        log,
        args.zmq_url,
        args.rate,
        on_ready=lambda live: show_viewer(live, args.wait),  # the URL before the playback
        server=server,
    )
    try:
        wait_then_close(viewer)
    finally:
        viewer.close()  # idempotent
    return 0
