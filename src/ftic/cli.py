"""The ``ftic`` command line.

``ftic run [CONFIG] [--out DIR] [--set key=value …]`` runs a scenario (default: the paper's
Section 4) and writes ``log.npz``, ``metrics.json``, ``scenario.yaml`` and ``figures/`` into
``DIR`` (default ``results/<scenario name>/``).

Exit codes: 0 success; 1 the simulation diverged (the partial log is still written); 2 bad input
(one ``error: …`` line, no traceback unless ``--debug``).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import yaml

from .errors import FticError, OutputExists, SimulationDiverged

MARKER = ".ftic-run"
#: What a run writes into its folder (figures/ holds PNGs only); a rerun removes these first.
OUTPUTS = ("log.npz", "metrics.json", "scenario.yaml", "replay.html")


class _Parser(argparse.ArgumentParser):
    """Usage errors as one ``error: …`` line, exit code 2, like every other bad input."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"error: {message} (see '{self.prog} --help')\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="ftic", description="Finite-time interactive control (Yang & Sun 2022) on Pinocchio"
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks on errors")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser("run", help="run a scenario and write its log, metrics and figures")
    run.add_argument(
        "config",
        nargs="?",
        help="scenario YAML file or the name of a shipped scenario (default: paper_two_link)",
    )
    run.add_argument("--out", type=Path, help="output folder (default: results/<name>/)")
    run.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario value, e.g. --set controller.phi.k1=10 (repeatable)",
    )
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--no-replay", action="store_true", help="skip replay.html")
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an output folder even if it holds files ftic did not write",
    )
    _viewer_options(run)
    run.add_argument("--view", action="store_true", help="animate the run in a live Meshcat viewer")
    view = sub.add_parser("view", help="replay a finished run in a live Meshcat viewer")
    view.add_argument("folder", type=Path, help="output folder of an ftic run")
    _viewer_options(view)
    for command in (run, view):
        command.add_argument(
            "--debug",
            action="store_true",
            default=argparse.SUPPRESS,
            help="show tracebacks on errors",
        )
    return p


def _viewer_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--zmq-url", help="connect to a running meshcat server (default: start one on localhost)"
    )
    p.add_argument(
        "--rate",
        type=_positive,
        default=1.0,
        help="viewer speed, simulated seconds per second (default 1: real time; inf: no pacing)",
    )


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}")
    return value


def _config_path(config: str | None) -> Path:
    from .resources import default_scenario, shipped_configs

    if config is None:
        return default_scenario()
    path = Path(config)
    if path.exists() or path.suffix in (".yaml", ".yml") or "/" in config:
        return path
    shipped = shipped_configs()
    if config in shipped:
        return shipped[config]
    from .errors import ConfigError

    raise ConfigError(
        f"scenario {config!r} not found: expected a YAML file or one of the shipped scenarios: "
        + ", ".join(shipped)
    )


def _prepare_out(out: Path, overwrite: bool) -> bool:
    """Create ``out``; refuse a non-empty folder ftic did not write. True if replacing a run."""
    if out.exists() and not out.is_dir():
        raise OutputExists(f"output {str(out)!r} exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        if (out / MARKER).is_file():
            _remove_previous_outputs(out)
            return True
        if not overwrite:
            raise OutputExists(
                f"output folder {str(out)!r} is not empty and was not written by ftic; "
                "choose another --out or pass --overwrite"
            )
    try:
        out.mkdir(parents=True, exist_ok=True)
        (out / MARKER).write_text(
            "written by ftic run; its files may be replaced by the next run\n"
        )
    except OSError as exc:
        raise FticError(
            f"cannot create output folder {str(out)!r}: {exc.strerror or exc}"
        ) from None
    return False


def _remove_previous_outputs(out: Path) -> None:
    """Delete what an earlier run wrote, so no stale file sits beside the new ones."""
    for name in OUTPUTS:
        (out / name).unlink(missing_ok=True)
    figures = out / "figures"
    if figures.is_dir():
        for png in figures.glob("*.png"):
            png.unlink()


def _progress(name: str):
    if not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        end = "\n" if fraction >= 1.0 else ""
        print(f"\rrunning {name}: {fraction:4.0%}", end=end, file=sys.stderr, flush=True)

    return show


def _write_outputs(result, experiment, out: Path, figures: bool, replay: bool) -> list[Any]:
    """Write the run's files into ``out``; returns its segment metrics (for the summary)."""
    from .metrics import save_metrics, segment_metrics
    from .simulation import write_atomic

    s = experiment.scenario
    result.save(out / "log.npz")
    metrics = segment_metrics(result)
    save_metrics(
        metrics,
        out / "metrics.json",
        scenario=s.name,
        complete=result.complete,
        dt=s.sim.dt,
        duration=float(result.t[-1] + result.dt) if len(result.t) else 0.0,
    )
    text = yaml.safe_dump(s.to_dict(), sort_keys=False, allow_unicode=True)
    write_atomic(out / "scenario.yaml", text.encode())
    if figures and len(result.t) > 1:
        from .plots import save_figures

        save_figures(result, out / "figures")
    if replay and len(result.t) > 0:
        from .viz import write_replay

        write_replay(out / "replay.html", experiment.robot, result.arrays())
    return metrics


def _wait_then_close(viewer) -> None:
    """Keep a viewer we started open until the user is done (never waits without a terminal)."""
    if sys.stdin.isatty():
        try:
            input(f"viewer at {viewer.url()}; press Enter to close it ")
        except (EOFError, KeyboardInterrupt):
            pass
    viewer.close()


def cmd_run(args: argparse.Namespace) -> int:
    from .experiment import build
    from .metrics import summary_table
    from .scenario import load_scenario

    path = _config_path(args.config)
    scenario = load_scenario(path, args.overrides)
    experiment = build(scenario)
    out = args.out if args.out is not None else Path("results") / scenario.name
    if path.resolve().parent == out.resolve() and path.name in OUTPUTS:
        raise OutputExists(
            f"the scenario {str(path)!r} is an output of the run folder {str(out)!r}, which this "
            "run would replace; copy it elsewhere or choose another --out"
        )
    viewer = None
    if args.view:  # before touching any file: a viewer that cannot start costs nothing
        from .viz import LiveViewer

        viewer = LiveViewer(experiment.robot, args.zmq_url, args.rate)
        print(f"viewer at {viewer.url()}", file=sys.stderr)
    ran = False
    try:
        replacing = _prepare_out(out, args.overwrite)
        if replacing:
            print(f"replacing the previous run in {out}/", file=sys.stderr)
        kwargs: dict = {}
        if viewer is not None:
            kwargs = {
                "on_frame": viewer.update,
                "frame_every": max(round(1 / (30 * scenario.sim.dt)), 1),
            }
        outputs = {"figures": not args.no_figures, "replay": not args.no_replay}
        start = time.perf_counter()
        try:
            result = experiment.run(progress=_progress(scenario.name), **kwargs)
        except SimulationDiverged as exc:
            ran = True
            _write_outputs(exc.result, experiment, out, **outputs)
            print(f"error: {exc}; partial log written to {out}/log.npz", file=sys.stderr)
            return 1
        wall = time.perf_counter() - start
        ran = True
    finally:
        if viewer is not None:
            if ran:
                _wait_then_close(viewer)
            else:
                viewer.close()
    print(summary_table(_write_outputs(result, experiment, out, **outputs)))
    steps = len(result.t)
    simulated = steps * result.dt
    print(
        f"{scenario.name}: {simulated:g} s simulated in {wall:.2f} s "
        f"({simulated / wall:.0f}× real time, {1e6 * wall / steps:.0f} µs per tick); "
        f"outputs in {out}/"
    )
    return 0


def cmd_view(args: argparse.Namespace) -> int:
    import numpy as np

    from .errors import ConfigError
    from .experiment import scenario_robot
    from .scenario import load_scenario
    from .viz import replay_live

    folder: Path = args.folder
    log_path, scenario_path = folder / "log.npz", folder / "scenario.yaml"
    for p in (log_path, scenario_path):
        if not p.is_file():
            raise ConfigError(f"{str(folder)!r} is not an ftic run folder: {p.name} is missing")
    robot = scenario_robot(load_scenario(scenario_path))
    try:
        with np.load(log_path) as data:
            log = {name: data[name] for name in data.files}
    except (OSError, ValueError) as exc:
        raise ConfigError(f"cannot read {str(log_path)!r}: {exc}") from None
    viewer = replay_live(robot, log, args.zmq_url, args.rate)
    _wait_then_close(viewer)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ftic`` console script."""
    args = _parser().parse_args(argv)
    try:
        if args.command == "run":
            return cmd_run(args)
        if args.command == "view":
            return cmd_view(args)
    except FticError as exc:
        if args.debug:
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 2  # pragma: no cover - argparse requires a command


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
