"""A machine's first ``ftic run``: it says it is compiling the kernels (once) while it does, and
times the simulation apart; the speed ratio of a run slower than real time is not ``0×``."""

from __future__ import annotations

import os
import re
import select
import subprocess
import sys

import numba
import pytest

from ftic.cli.running import speed
from ftic.jit import CompileClock


@pytest.mark.parametrize(
    ("ratio", "text"),
    [(36.4, "36×"), (10.0, "10×"), (2.44, "2.4×"), (0.31, "0.31×"), (0.0437, "0.044×")],
)
def test_speed_ratio_keeps_two_digits_below_ten(ratio, text):
    assert speed(ratio) == text


def test_the_compile_clock_sees_compilation_only():
    announced = []
    with CompileClock(lambda: announced.append(True)) as clock:
        fresh = numba.njit(lambda x: 2.0 * x + 1.0)  # not cached: compiled at its first call
        assert fresh(1.0) == 3.0
        first = clock.seconds
        assert fresh(2.0) == 5.0  # compiled already
    assert announced == [True] and first > 0.0 and clock.seconds == first
    again = numba.njit(lambda x: x - 1.0)
    again(1.0)  # after the clock: not counted
    assert clock.seconds == first


def test_a_first_run_says_it_compiles_and_times_the_simulation_apart(tmp_path):
    """A fresh numba cache (``NUMBA_CACHE_DIR``), stderr a terminal, as a user's first run."""
    master, slave = os.openpty()
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "FTIC_WORKER": "0"}
    argv = ["run", "--out", str(tmp_path / "o"), "--set", "sim.duration=0.1"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "ftic.cli", *argv, "--no-figures", "--no-replay"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=slave,
        env=env,
    )
    os.close(slave)
    err = b""
    try:
        out, _ = proc.communicate(timeout=300)
        while select.select([master], [], [], 0.5)[0]:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the terminal's other end is closed
                break
            if not chunk:
                break
            err += chunk
    finally:
        os.close(master)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert b"compiling the controller's and the plant's kernels (once" in err, err
    line = out.decode().splitlines()[-1]
    match = re.fullmatch(
        r"paper_two_link: 0\.1 s simulated in (\S+) s \((\S+)× real time, \d+ µs per tick\), "
        r"after (\S+) s compiling the kernels \(once\); outputs in .*/",
        line,
    )
    assert match, line
    assert float(match[1]) < float(match[3])  # the compilation is not in the simulation's time
    assert float(match[2]) > 0.0  # "0×" no more
