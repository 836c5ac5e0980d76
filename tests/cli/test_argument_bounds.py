"""Issue 25, item 7 (``check-gains``): ``--dc 1e308`` overflowed the gain theory's arithmetic
into a traceback; it is now a usage error, one line, exit 2."""

from __future__ import annotations

import pytest

from ftic.cli import main
from ftic.cli.arguments import MAX_DC


@pytest.mark.parametrize("dc", ["1e308", "1e13", "nan", "inf", "-1"])
def test_an_absurd_dc_bound_is_a_usage_error(capsys, dc):
    with pytest.raises(SystemExit) as info:
        main(["check-gains", "paper_two_link", "--dc", dc])
    assert info.value.code == 2
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        f"error: argument --dc: expected a number in [0, {MAX_DC:g}], got {dc!r} "
        "(see 'ftic check-gains --help')"
    ]
