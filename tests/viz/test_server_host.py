"""Issue 25, item 10: the meshcat server ftic starts listens on 127.0.0.1 only, unless
``FTIC_VIEWER_HOST`` asks for another interface. Checked against the kernel's socket table."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ftic.viz.server import HOST_VARIABLE, SERVER_START_TIMEOUT, start_server, stop_server

pytest.importorskip("meshcat")


def listening(port: int) -> set[str]:
    """The local addresses (hex, as ``/proc/net/tcp*`` writes them) of the sockets listening on
    ``port``."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, _, state = line.split()[1:4]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:
                found.add(address)
    return found


@pytest.mark.parametrize(("host", "expected"), [(None, "0100007F"), ("0.0.0.0", "00000000")])
def test_the_web_page_listens_where_asked(monkeypatch, host, expected):
    if host is None:
        monkeypatch.delenv(HOST_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(HOST_VARIABLE, host)
    proc, zmq_url, web_url = start_server(SERVER_START_TIMEOUT)
    try:
        web = re.search(r":(\d+)/", web_url)
        zmq = re.search(r":(\d+)$", zmq_url)
        assert web and zmq
        assert listening(int(web[1])) == {expected}
        assert listening(int(zmq[1])) == {"0100007F"}  # meshcat's own ZeroMQ socket
    finally:
        stop_server(proc)
