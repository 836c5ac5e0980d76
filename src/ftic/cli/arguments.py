"""Every command's arguments: argparse only, so that ``ftic --help`` and a usage error load
nothing else (:mod:`ftic.cli` imports a command's module only once its arguments parsed).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ftic.cli.common import checked

#: ``ftic export``'s formats (:data:`ftic.outputs.export.FORMATS`, here without NumPy)
FORMATS = ("csv", "hdf5", "parquet")
#: ``ftic tune``: rounds of run → estimate → tune.
ROUNDS = 5
#: ``ftic tune --target certificate``: the default margin over the ``C`` a run needs.
MARGIN = 1.5

_positive = checked(float, lambda x: x > 0, "a number > 0")
_count = checked(int, lambda n: n >= 1, "a whole number ≥ 1")
#: ``ftic sweep --workers``: at most this many processes of a local cluster.
MAX_WORKERS = 256
_workers = checked(int, lambda n: 1 <= n <= MAX_WORKERS, f"a whole number in [1, {MAX_WORKERS}]")
#: ``ftic check-gains --dc``: the largest bound on ``|ḋ|`` [rad/s³] it takes (the gain theory's
#: arithmetic on ``d_c²`` and beyond overflows long before 1e308; no arm needs near this).
MAX_DC = 1e12
_dc = checked(float, lambda x: 0 <= x <= MAX_DC, f"a number in [0, {MAX_DC:g}]")
_margin = checked(float, lambda x: 1 < x <= 100, "a number in (1, 100]")
_rounds = checked(int, lambda n: n >= 2, "an integer ≥ 2")
_after = checked(float, lambda x: 0 <= x < 1e6, "a number ≥ 0")


def add_run_parser(sub: Any) -> argparse.ArgumentParser:
    run = sub.add_parser("run", help="run a scenario and write its log, metrics and figures")
    run.add_argument(
        "config",
        nargs="?",
        help="scenario YAML file or the name of a shipped scenario (default: paper_two_link)",
    )
    run.add_argument("--out", type=Path, help="output folder (default: results/<name>/)")
    override_option(run)
    robot_option(run)
    run.add_argument("--no-figures", action="store_true", help="skip the figures")
    run.add_argument(
        "--figure-format",
        choices=("png", "svg", "pdf"),
        default="png",
        help="format of the figures (default png; svg or pdf for papers)",
    )
    run.add_argument("--no-replay", action="store_true", help="skip replay.html")
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="write into an output folder even if it holds files ftic did not write",
    )
    viewer_options(run)
    run.add_argument("--view", action="store_true", help="animate the run in a live Meshcat viewer")
    return run


def override_option(
    p: argparse.ArgumentParser,
    help: str = "override a scenario value, e.g. --set controller.phi.k1=10 (repeatable)",
) -> None:
    """``--set KEY=VALUE`` (repeatable), shared by the commands that load a scenario."""
    p.add_argument(
        "--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help
    )


def robot_option(p: argparse.ArgumentParser) -> None:
    """``--robot NAME_OR_URDF``, shared by the commands that run one scenario (``run``,
    ``compare``, ``check-gains``, ``tune``): :func:`ftic.scenario.schema.robot_overrides`."""
    p.add_argument(
        "--robot",
        metavar="NAME_OR_URDF",
        help="run the scenario on another arm: a name from 'ftic robots' or a URDF file "
        "(its interaction frame and locked joints become the arm's defaults)",
    )


def viewer_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--zmq-url", help="connect to a running meshcat server (default: start one on localhost)"
    )
    p.add_argument(
        "--rate",
        type=_positive,
        default=1.0,
        help="viewer speed, simulated seconds per second (default 1: real time; inf: no pacing)",
    )
    p.add_argument(
        "--wait",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="hold the start until a browser has connected to the viewer "
        "(default: wait when run in a terminal)",
    )


def add_view_parser(sub: Any) -> argparse.ArgumentParser:
    view = sub.add_parser("view", help="replay a finished run in a live Meshcat viewer")
    view.add_argument("folder", type=Path, help="output folder of an ftic run")
    viewer_options(view)
    return view


def add_export_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser("export", help="write a run's log.npz as CSV, HDF5 or Parquet")
    p.add_argument("folder", type=Path, help="output folder of an ftic run")
    p.add_argument(
        "--to",
        dest="fmt",
        choices=FORMATS,
        default="csv",
        help="csv (units on a commented first line), hdf5 (extra [hdf5]), parquet "
        "(extra [parquet]); default csv",
    )
    p.add_argument("--out", type=Path, help="file to write (default: DIR/log.<csv|h5|parquet>)")
    return p


def add_robots_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "robots",
        help="list the arms ftic runs (example-robot-data's robots, by name)",
        description="List the arms ftic runs: example-robot-data's fixed-base robots.",
    )
    p.add_argument("--json", action="store_true", help="print the entries as JSON")
    p.add_argument(
        "--all",
        action="store_true",
        help="also list floating-base robots (they need robot.fixed_base: true) and the models "
        "ftic refuses, with the reason",
    )
    return p


def add_sweep_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "sweep",
        help="run a scenario over many points (grid, zip, random draws, arms) on a Dask cluster",
        description="Run every point of a sweep file, on all local cores or a Dask cluster; "
        "write one table (results.csv) and a figure (sweep.png).",
    )
    p.add_argument("file", help="sweep YAML file, or the name of a shipped sweep (sweeps/)")
    p.add_argument("--out", type=Path, help="output folder (default: results/<sweep name>/)")
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler (tcp://host:8786); default: a local cluster",
    )
    p.add_argument(
        "--workers",
        type=_workers,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    p.add_argument(
        "--keep",
        choices=("none", "failed", "all"),
        default="failed",
        help="which points keep their run folder under points/ (default: failed)",
    )
    p.add_argument(
        "--robot",
        action="append",
        metavar="NAME_OR_URDF",
        help="an arm to sweep over (repeatable; replaces the file's robot axis): a name from "
        "'ftic robots' or a URDF file",
    )
    p.add_argument(
        "--samples",
        type=_count,
        metavar="N",
        help="N random draws instead of the file's random.samples (a quick trial: the draws "
        "are the full sweep's first N)",
    )
    override_option(
        p,
        help="fix a scenario value for every point, e.g. --set sim.duration=9 (repeatable; "
        "added to the file's set)",
    )
    p.add_argument("--no-figure", action="store_true", help="skip sweep.png")
    return p


def add_compare_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "compare", help="run a scenario with several controllers and compare them (Fig. 6)"
    )
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument(
        "--controllers",
        help="comma-separated: ftic, ftic_no_phi, adaptive, ctc, pd_gravity, smc, sta "
        "(default: all)",
    )
    p.add_argument("--out", type=Path, help="output folder (default: results/<name>_compare/)")
    p.add_argument(
        "--phi",
        choices=("on", "off"),
        help="run every law (ftic_no_phi aside) with or without ϕ at its switches "
        "(default: as the scenario says, ϕ on)",
    )
    p.add_argument(
        "--scales",
        help="comma-separated gain scales (e.g. 0.5,1,2,4,8): run each controller family at "
        "each, on the sweep runner, and write pareto.csv, pareto.png, pareto.txt "
        "(default output folder: results/<name>_pareto/)",
    )
    p.add_argument(
        "--workers", type=_count, metavar="N", help="with --scales: local Dask worker processes"
    )
    override_option(p)
    robot_option(p)
    p.add_argument("--overwrite", action="store_true", help="write into a foreign folder")
    return p


def add_check_gains_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "check-gains", help="check a scenario's gains against eqs. (16)-(32) and the certificate"
    )
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument("--dc", type=_dc, help="bound d_c on |ḋ| [rad/s³] (default: estimated)")
    p.add_argument("--from-run", type=Path, help="estimate d_c from this run folder's log.npz")
    p.add_argument(
        "--after",
        type=_dc,
        default=None,
        help="the certificate covers each segment from S s after its start, or from when ϕ "
        "has settled if later (default 0.5)",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument(
        "--strict", action="store_true", help="exit 1 when the certificate does not hold"
    )
    override_option(p)
    robot_option(p)
    return p


def add_tune_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "tune", help="write a scenario whose gains the certificate (or eq. (16)) holds for"
    )
    p.add_argument("config", help="scenario YAML file or the name of a shipped scenario")
    p.add_argument(
        "--target",
        choices=("certificate", "16"),
        default="certificate",
        help="what the gains must satisfy: the certificate (default) or the paper's (16)",
    )
    p.add_argument(
        "--margin",
        type=_margin,
        default=None,
        help=f"factor over the needed C (certificate, default {MARGIN:g}) or over each bound of "
        "(16) (default 1.1)",
    )
    p.add_argument(
        "--after",
        type=_after,
        default=None,
        help="the certificate covers each segment from S s after its start (default 0.5)",
    )
    p.add_argument(
        "--rounds", type=_rounds, default=ROUNDS, help=f"run/tune rounds (default {ROUNDS})"
    )
    p.add_argument(
        "--min-scale",
        type=_after,
        default=1.0,
        help="certificate: the smallest factor on the scenario's gains (default 1: tune only "
        "raises them; below 1 the certified gains may track worse, as on UR5)",
    )
    p.add_argument("-o", "--output", type=Path, help="write the scenario here (default: stdout)")
    robot_option(p)
    return p


def add_list_parser(sub: Any) -> argparse.ArgumentParser:
    return sub.add_parser(
        "list",
        help="list the shipped scenarios (see also: ftic robots)",
        description="List the shipped scenarios, one line each: name and description.",
    )


def add_schema_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "schema",
        help="print the scenario file's JSON Schema (for editor completion and checks)",
        description="Print the JSON Schema of a scenario file, generated from its pydantic "
        "model: point your editor's YAML support at it for completion and checks as you type.",
    )
    p.add_argument("-o", "--output", type=Path, help="write the schema here (default: stdout)")
    return p


def add_show_parser(sub: Any) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "show",
        help="print a shipped scenario to start your own from (ftic show NAME > mine.yaml)",
        description="Print a shipped scenario's YAML, its robot paths made absolute.",
    )
    p.add_argument("name", help="a shipped scenario's name (see ftic list)")
    return p
